"""`screwdoe export`: turn a fitted model file into C, Structured Text or runtime JSON."""

from __future__ import annotations

import argparse
import logging

NAME = "export"
HELP = "export a fitted surrogate (model JSON) as a C function, an IEC 61131-3 ST block or JSON"

log = logging.getLogger(__name__)

_FORMATS = ("c", "st", "json")
_SUFFIX = {"c": ".c", "st": ".st", "json": ".runtime.json"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe export`."""
    parser.add_argument("model", metavar="MODEL.json", help="model file written by screwdoe fit")
    parser.add_argument("--format", required=True, choices=_FORMATS, help="c, st or json")
    parser.add_argument(
        "--out",
        default=None,
        metavar="PATH",
        help="output file (default: next to the model, .c / .st / .runtime.json)",
    )
    parser.add_argument(
        "--name",
        default=None,
        help="C function / ST function-block name (default from the response)",
    )


def run(args) -> int:
    """Write the export and print its path."""
    from pathlib import Path

    from screwdoe.studies._paths import output_file
    from screwdoe.surrogate import ResponseSurface
    from screwdoe.surrogate._model_file import read_document, write_document

    src = Path(args.model)
    out = Path(args.out) if args.out else src.with_name(src.stem + _SUFFIX[args.format])
    output_file(out, option="--out")
    doc = read_document(src)
    if out.resolve() == src.resolve():
        raise ValueError(f"--out must differ from the model file, got {out}")
    if args.format == "json":
        runtime_doc = {k: v for k, v in doc.items() if k != "data"}
        if doc.get("model_type") == "response_surface":
            from screwdoe.surrogate._codegen import hull_facets
            from screwdoe.surrogate._extrapolation import HULL_ATOL

            facets = hull_facets(ResponseSurface.load(src))
            if facets is not None:  # the runtime has no data to build it from
                runtime_doc["design_region"] = {
                    "facets": facets.tolist(),
                    "tolerance": HULL_ATOL,
                    "units": "coded",
                }
        write_document(runtime_doc, out)
        from screwdoe.surrogate import runtime

        runtime.load(out)  # the written file is loadable by the numpy-only runtime
    else:
        if doc.get("model_type") != "response_surface":
            raise ValueError(
                f"--format {args.format} needs a response_surface model, got "
                f"{doc.get('model_type')!r}"
            )
        rs = ResponseSurface.load(src)
        if args.format == "c":
            rs.to_c(out, function_name=args.name)
        else:
            rs.to_structured_text(out, block_name=args.name)
    print(f"wrote {out}")
    return 0

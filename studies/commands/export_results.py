"""`screwdoe export-results`: the design points and their responses as CSV."""

from __future__ import annotations

import argparse

NAME = "export-results"
HELP = (
    "write a study's design points and responses (with standard errors, and normalised "
    "responses where the spec asks) as CSV"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="study output directory")
    parser.add_argument("--csv", required=True, metavar="FILE", help="CSV file to write")
    parser.add_argument(
        "--all", action="store_true", help="include confirmation runs (default: design points only)"
    )


def run(args) -> int:
    from screwdoe.studies._normalise import add_normalised
    from screwdoe.studies._paths import output_file
    from screwdoe.studies._spec import parse_spec
    from screwdoe.studies._store import RunStore

    csv = output_file(args.csv, option="--csv")
    with RunStore(args.directory, readonly=True) as store:
        frame = store.points_frame(None if args.all else "design")
        study = store.study()
    if study is not None and len(frame):
        spec = parse_spec(study["spec_text"], source=str(args.directory))
        design = frame[frame["role"] == "design"]
        normalised = add_normalised(spec, design)
        for column in normalised.columns.difference(frame.columns):
            frame[column] = normalised[column]  # aligned on the index; confirmation rows NaN
    frame.to_csv(csv, index=False)
    print(f"{len(frame)} points written to {csv}")
    return 0

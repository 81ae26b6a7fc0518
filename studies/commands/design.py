"""`screwdoe design`: make a design (CCD, Box-Behnken, factorials, PB, LHS, OFAT), print it with
its properties (runs, resolution and aliases, VIF, D-efficiency) and write it as CSV.

Factor values stay in the units typed on the command line: ``--factor clearance=2:10:mm`` keeps
2..10 with the label "mm"; nothing is converted.
"""

from __future__ import annotations

import argparse
import re

from screwdoe.studies._paths import output_file
from screwdoe.studies._units import parse_number

NAME = "design"
HELP = (
    "make a design (ccd, bbd, ff, frac, pb, lhs, ofat), print it with runs, resolution, "
    "aliases, VIF and D-efficiency, and write it as CSV"
)

_KINDS = ("ccd", "bbd", "ff", "frac", "pb", "lhs", "ofat")
_MODELS = ("linear", "interaction", "quadratic", "cubic")
_ALPHA_RULES = ("rotatable", "orthogonal", "spherical", "face")
_FACTOR = re.compile(r"^\s*([A-Za-z_]\w*)\s*=\s*([^:]+?)\s*:\s*([^:]+?)\s*(?::\s*([^:]+?)\s*)?$")
_ROMAN = {3: "III", 4: "IV", 5: "V", 6: "VI", 7: "VII", 8: "VIII", 9: "IX", 10: "X"}


def _common(parser: argparse.ArgumentParser, *, randomize: bool = True) -> None:
    parser.add_argument(
        "--factor",
        action="append",
        required=True,
        metavar="NAME=LOW:HIGH[:UNIT]",
        help="a factor and its range, in the units you want the design in (repeat per "
        "factor, in order: the first is A); UNIT is a label kept in the design",
    )
    parser.add_argument("--out", default=None, metavar="DESIGN.csv", help="write the design")
    parser.add_argument(
        "--model", default=None, choices=_MODELS, help="model for VIF and D-efficiency"
    )
    parser.add_argument(
        "--alias-order",
        type=int,
        default=None,
        metavar="N",
        help="highest interaction order in the alias table (all up to 6 factors, else 3)",
    )
    parser.add_argument("--coded", action="store_true", help="print coded units as well")
    if randomize:
        parser.add_argument("--randomize", action="store_true", help="random run order")
    parser.add_argument("--seed", type=int, default=None, help="random seed")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe design KIND`."""
    sub = parser.add_subparsers(dest="kind", metavar="KIND", parser_class=type(parser))
    sub.required = True

    ccd = sub.add_parser("ccd", help="central composite design")
    _common(ccd)
    ccd.add_argument(
        "--alpha",
        default=None,
        metavar="RULE|NUMBER",
        help="rotatable (default), orthogonal, spherical, face, or the axial distance",
    )
    ccd.add_argument(
        "--placement", default="circumscribed", choices=("circumscribed", "inscribed", "faced")
    )
    ccd.add_argument(
        "--generators",
        action="append",
        default=None,
        metavar="E=ABCD[,F=...]",
        help="fractional cube, e.g. E=ABCD (signs allowed: E=-ABCD)",
    )
    ccd.add_argument("--center", default="4,2", metavar="N|CUBE,AXIAL", help="centre points")
    ccd.add_argument("--blocks", type=int, default=1, help="blocks (2: cube + axial)")
    ccd.add_argument("--replicates", type=int, default=1)
    ccd.add_argument(
        "--factorial-level",
        default=None,
        metavar="FRACTION",
        help="inscribed only: cube points at this fraction of the half-range (DesignXplorer)",
    )
    ccd.add_argument("--order", default=None, choices=("standard", "sorted"))

    bbd = sub.add_parser("bbd", help="Box-Behnken design")
    _common(bbd)
    bbd.add_argument("--center", type=int, default=None, help="centre points (per block)")
    bbd.add_argument(
        "--blocks", action="store_true", help="orthogonal blocks (4 factors: 3, 5 factors: 2)"
    )
    bbd.add_argument("--replicates", type=int, default=1)

    ff = sub.add_parser("ff", help="full factorial")
    _common(ff)
    ff.add_argument("--levels", default="2", metavar="N|N1,N2,...", help="levels per factor")
    ff.add_argument("--center", type=int, default=0)
    ff.add_argument("--replicates", type=int, default=1)

    frac = sub.add_parser("frac", help="two-level fractional factorial")
    _common(frac)
    frac.add_argument("--generators", action="append", default=None, metavar="E=ABCD[,...]")
    frac.add_argument("--resolution", type=int, default=None)
    frac.add_argument("--runs", type=int, default=None)
    frac.add_argument("--center", type=int, default=0)
    frac.add_argument("--replicates", type=int, default=1)

    pb = sub.add_parser("pb", help="Plackett-Burman screening design")
    _common(pb)
    pb.add_argument("--runs", type=int, default=None)

    lhs = sub.add_parser("lhs", help="Latin hypercube")
    _common(lhs, randomize=False)
    lhs.add_argument("--runs", type=int, required=True)
    lhs.add_argument("--criterion", default="maximin", choices=("maximin", "correlation", "none"))

    ofat = sub.add_parser("ofat", help="one factor at a time")
    _common(ofat)
    ofat.add_argument(
        "--baseline", action="append", default=[], metavar="NAME=VALUE", help="(range centre)"
    )
    ofat.add_argument(
        "--levels",
        action="append",
        default=None,
        metavar="N|NAME=V1,V2,...",
        help="levels for every factor (an int) or per factor (repeat)",
    )


def parse_factor(text: str):
    """`NAME=LOW:HIGH[:UNIT]` -> screwdoe.doe.Factor (values as typed; UNIT is a label)."""
    from screwdoe.doe import Factor

    match = _FACTOR.match(text)
    if not match:
        raise ValueError(f"--factor must be NAME=LOW:HIGH or NAME=LOW:HIGH:UNIT, got {text!r}")
    name, low, high, unit = match.groups()
    lo = parse_number(low, field=f"--factor {name} low")
    hi = parse_number(high, field=f"--factor {name} high")
    return Factor(name, lo, hi, unit)


def _generators(items):
    if items is None:
        return None
    return [g.strip() for item in items for g in item.split(",") if g.strip()]


def _int(text: str, field: str) -> int:
    value = parse_number(text, field=field)
    if value != int(value):
        raise ValueError(f"{field} must be an integer, got {text!r}")
    return int(value)


def _build(args, factors):
    from screwdoe import doe

    seed = args.seed
    randomize = getattr(args, "randomize", False)
    if args.kind == "ccd":
        parts = [p for p in str(args.center).split(",") if p.strip()]
        if len(parts) == 1:
            center = _int(parts[0], "--center")
        elif len(parts) == 2:
            center = (_int(parts[0], "--center cube"), _int(parts[1], "--center axial"))
        else:
            raise ValueError(f"--center must be N or CUBE,AXIAL, got {args.center!r}")
        alpha = args.alpha
        if alpha is None:
            alpha = "face" if args.placement == "faced" else "rotatable"
        elif alpha not in _ALPHA_RULES:
            try:
                alpha = float(alpha)
            except ValueError:
                raise ValueError(
                    f"--alpha must be one of {', '.join(_ALPHA_RULES)} or a number, "
                    f"got {args.alpha!r}"
                ) from None
        level = args.factorial_level
        if level is not None:
            level = parse_number(level, field="--factorial-level")
        return doe.central_composite(
            factors,
            alpha=alpha,
            placement=args.placement,
            generators=_generators(args.generators),
            center=center,
            blocks=args.blocks,
            replicates=args.replicates,
            randomize=randomize,
            seed=seed,
            factorial_level=level,
            order=args.order,
        )
    if args.kind == "bbd":
        return doe.box_behnken(
            factors,
            center=args.center,
            blocks=args.blocks,
            replicates=args.replicates,
            randomize=randomize,
            seed=seed,
        )
    if args.kind == "ff":
        counts = [_int(p, "--levels") for p in args.levels.split(",") if p.strip()]
        levels = counts[0] if len(counts) == 1 else counts
        return doe.full_factorial(
            factors,
            levels,
            center=args.center,
            replicates=args.replicates,
            randomize=randomize,
            seed=seed,
        )
    if args.kind == "frac":
        return doe.fractional_factorial(
            factors,
            _generators(args.generators),
            args.resolution,
            runs=args.runs,
            center=args.center,
            replicates=args.replicates,
            randomize=randomize,
            seed=seed,
        )
    if args.kind == "pb":
        return doe.plackett_burman(factors, runs=args.runs, randomize=randomize, seed=seed)
    if args.kind == "lhs":
        criterion = None if args.criterion == "none" else args.criterion
        return doe.latin_hypercube(factors, args.runs, criterion=criterion, seed=seed)
    # ofat
    baseline = {}
    for item in args.baseline:
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--baseline must be NAME=VALUE, got {item!r}")
        baseline[name.strip()] = parse_number(value, field=f"--baseline {name.strip()}")
    items = args.levels or ["3"]
    if len(items) == 1 and "=" not in items[0]:
        levels = _int(items[0], "--levels")
    else:
        levels = {}
        for item in items:
            name, sep, values = item.partition("=")
            if not sep:
                raise ValueError(f"--levels must be N or NAME=V1,V2,..., got {item!r}")
            name = name.strip()
            levels[name] = [
                parse_number(v, field=f"--levels {name}") for v in values.split(",") if v.strip()
            ]
    return doe.one_factor_at_a_time(factors, baseline, levels, randomize=randomize, seed=seed)


def _default_model(design) -> str:
    kind = design.kind
    if kind in ("central_composite", "box_behnken", "latin_hypercube"):
        return "quadratic"
    if kind == "full_factorial":
        return "quadratic" if min(design.metadata["levels"]) >= 3 else "interaction"
    if kind == "fractional_factorial":
        return "interaction" if (design.resolution or 99) >= 5 else "linear"
    return "linear"


def _format_table(frame) -> str:
    return frame.to_string(index=False, float_format=lambda v: f"{v:.6g}")


def report(design, model: str, alias_order: int | None, show_coded: bool) -> str:
    """The text `screwdoe design` prints: the run table and the design's properties."""
    factors = ", ".join(f.label for f in design.factors)
    lines = [f"{design.kind} design: {design.n_runs} runs, factors {factors}"]
    lines.append("natural units (as given; unit labels only, no conversion):")
    lines.append(_format_table(design.natural))
    if show_coded:
        lines.append("coded units:")
        lines.append(_format_table(design.coded))
    meta = design.metadata
    lines.append("")
    lines.append("properties:")
    lines.append(f"  runs: {design.n_runs}")
    if design.alpha is not None:
        lines.append(
            f"  alpha: {design.alpha:.6g} ({meta.get('alpha_rule') or 'given'}), "
            f"placement: {meta.get('placement')}"
        )
    res = design.resolution
    if res is None:
        lines.append("  resolution: full (no aliasing in the factorial part)")
    else:
        lines.append(f"  resolution: {_ROMAN.get(res, str(res))}")
    if design.generators:
        lines.append(f"  generators: {', '.join(design.generators)}")
    if meta.get("block_generators"):
        lines.append(f"  cube blocks confounded with: {', '.join(meta['block_generators'])}")
    k = len(design.factors)
    order = alias_order if alias_order is not None else (k if k <= 6 else 3)
    try:
        table = design.aliases(max_order=min(order, k))
    except ValueError as exc:
        lines.append(f"  aliases: {exc}")
    else:
        lines.append(f"  aliases (up to order {table.max_order}; letters A.. = factors in order):")
        lines.extend("    " + line for line in str(table).splitlines())
    summary = design.summary(model)
    lines.append(f"  model: {model} (figures in factor coding: -1 = low, +1 = high)")
    if summary.vif is None:
        lines.append(f"  VIF, D-efficiency: not available: {summary.note}")
    else:
        lines.append(f"  D-efficiency: {summary.d_efficiency:.4g} %")
        lines.append(f"  condition number: {summary.condition_number:.4g}")
        lines.append("  VIF:")
        width = max(len(t) for t in summary.vif)
        lines.extend(f"    {t:<{width}}  {v:.4g}" for t, v in summary.vif.items())
    return "\n".join(lines)


def run(args) -> int:
    """Build the design, print it and its properties, write the CSV if asked."""
    if args.out:
        output_file(args.out, option="--out")
    factors = [parse_factor(text) for text in args.factor]
    design = _build(args, factors)
    model = args.model or _default_model(design)
    print(report(design, model, args.alias_order, args.coded))
    if args.out:
        path = design.to_csv(args.out)
        print(f"wrote {path}")
    return 0

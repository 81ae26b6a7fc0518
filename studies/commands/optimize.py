"""`screwdoe optimize`: desirability optimisation over fitted response-surface models.

Goal spelling (``--goal RESPONSE=SPEC``)::

    max:LOW:HIGH            larger is better: d = 0 at LOW, 1 at HIGH
    min:LOW:HIGH            smaller is better: d = 1 at LOW, 0 at HIGH
    target:LOW:TARGET:HIGH  target is best: 0 at LOW and HIGH, 1 at TARGET
    range:LOW:HIGH          1 inside [LOW, HIGH], 0 outside

each optionally followed by ``,weight=W`` (``weight_low=``/``weight_high=`` for one side of a
target) and ``,importance=R``: ``--goal mass_flow=target:5.0:5.35:5.7,importance=2``.

Constraint spelling (``--constraint``): a linear inequality on natural factor values,
``"speed_rpm + 4*pitch <= 520"`` (terms ``[COEF*]NAME`` joined by + or -, then <= or >=, then
a number).
"""

from __future__ import annotations

import argparse
import math
import re

from screwdoe.studies._paths import output_file
from screwdoe.studies._units import parse_number

NAME = "optimize"
HELP = (
    "find the settings that best meet several response goals (Derringer-Suich desirability); "
    "exit status 1 when the goals cannot all be met"
)

_KINDS = {"max": 2, "min": 2, "target": 3, "range": 2}
_OPTIONS = {
    "max": ("weight", "importance"),
    "min": ("weight", "importance"),
    "target": ("weight", "weight_low", "weight_high", "importance"),
    "range": ("importance",),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe optimize`."""
    parser.add_argument(
        "--model",
        action="append",
        required=True,
        metavar="JSON",
        help="model file written by `screwdoe fit` (ResponseSurface.save); repeat per response",
    )
    parser.add_argument(
        "--goal",
        action="append",
        required=True,
        metavar="RESPONSE=SPEC",
        help="max:LOW:HIGH | min:LOW:HIGH | target:LOW:TARGET:HIGH | range:LOW:HIGH, "
        "optionally ,weight=W ,importance=R; repeat per response",
    )
    parser.add_argument("--region", default="cube", choices=("cube", "sphere"), help="(cube)")
    parser.add_argument(
        "--bound",
        default=None,
        metavar="B",
        help="coded half-width (cube) or radius (sphere); default: the fitted design's axial "
        "distance",
    )
    parser.add_argument(
        "--fixed",
        action="append",
        default=[],
        metavar="FACTOR=VALUE",
        help="hold a factor at a natural value; repeatable",
    )
    parser.add_argument(
        "--constraint",
        action="append",
        default=[],
        metavar="EXPR",
        help='linear inequality on natural values, e.g. "speed_rpm + 4*pitch <= 520"',
    )
    parser.add_argument("--n-starts", default="64", metavar="N", help="local searches (64)")
    parser.add_argument("--seed", default="0", metavar="SEED", help="start-set seed (0)")
    parser.add_argument("--top", default="5", metavar="K", help="alternatives listed (5)")
    parser.add_argument("--level", default="0.95", help="prediction-interval level (0.95)")
    parser.add_argument("--plot", default=None, metavar="PNG", help="write the optimisation plot")
    parser.add_argument("--json", default=None, metavar="PATH", help="write the result as JSON")


def parse_goal(text: str):
    """``RESPONSE=SPEC`` -> (response, Goal); ValueError naming the goal otherwise."""
    from screwdoe.surrogate import InRange, Maximize, Minimize, Target

    name, sep, spec = str(text).partition("=")
    name = name.strip()
    if not sep or not name or not spec:
        raise ValueError(f"--goal must be RESPONSE=SPEC such as mass_flow=max:5:6, got {text!r}")
    head, *options = [part.strip() for part in spec.split(",")]
    kind, *numbers = [part.strip() for part in head.split(":")]
    if kind not in _KINDS:
        raise ValueError(
            f"--goal {name} kind must be one of {', '.join(_KINDS)}, got {kind!r} in {text!r}"
        )
    if len(numbers) != _KINDS[kind]:
        form = {"target": "target:LOW:TARGET:HIGH"}.get(kind, f"{kind}:LOW:HIGH")
        raise ValueError(f"--goal {name} must be {form}, got {spec!r}")
    values = [parse_number(v, field=f"--goal {name} value") for v in numbers]
    extra = {}
    for option in options:
        key, sep, value = option.partition("=")
        key = key.strip()
        if not sep or key not in _OPTIONS[kind]:
            allowed = ", ".join(_OPTIONS[kind])
            raise ValueError(f"--goal {name} options must be {allowed}, got {option!r}")
        extra[key] = parse_number(value, field=f"--goal {name} {key}")
    if kind == "target":
        weight = extra.pop("weight", None)
        if weight is not None:
            extra.setdefault("weight_low", weight)
            extra.setdefault("weight_high", weight)
        return name, Target(*values, **extra)
    goal_type = {"max": Maximize, "min": Minimize, "range": InRange}[kind]
    return name, goal_type(*values, **extra)


_TERM = re.compile(
    r"^\s*(?:([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*\s*)?([A-Za-z_]\w*)\s*$"
)


def parse_constraint(text: str):
    """``"a*x + b*y <= c"`` -> LinearConstraint; ValueError naming the constraint otherwise."""
    from screwdoe.surrogate import LinearConstraint

    match = re.match(r"^(.*?)(<=|>=)(.*)$", str(text))
    if not match:
        raise ValueError(f"--constraint must contain <= or >=, got {text!r}")
    lhs, op, rhs = match.groups()
    coefficients: dict[str, float] = {}
    pieces = re.split(r"(?<![eE*])([+-])", lhs.replace(" ", ""))
    sign = 1.0
    for piece in pieces:
        if piece in ("+", "-"):
            sign = -sign if piece == "-" else sign
            continue
        if not piece:
            continue
        term = _TERM.match(piece)
        if not term:
            raise ValueError(f"--constraint terms must be [COEF*]NAME, got {piece!r} in {text!r}")
        coef = float(term.group(1)) if term.group(1) else 1.0
        coefficients[term.group(2)] = coefficients.get(term.group(2), 0.0) + sign * coef
        sign = 1.0
    if not coefficients:
        raise ValueError(f"--constraint needs at least one factor term, got {text!r}")
    value = parse_number(rhs.strip(), field="--constraint right-hand side")
    return LinearConstraint(coefficients, op, value)


def _parse_fixed(items) -> dict[str, float]:
    fixed = {}
    for item in items:
        name, sep, value = str(item).partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--fixed must be FACTOR=VALUE, got {item!r}")
        fixed[name.strip()] = parse_number(value.strip(), field=f"--fixed {name.strip()}")
    return fixed


def _factors_of(models: dict) -> list:
    """Union of the models' factors (in first-seen order); codings must agree."""
    factors, seen = [], {}
    for response, model in models.items():
        for factor in model.factors_:
            if factor.name not in seen:
                seen[factor.name] = (response, factor)
                factors.append(factor)
                continue
            other_response, other = seen[factor.name]
            if not (
                math.isclose(other.low, factor.low, rel_tol=1e-12, abs_tol=1e-12)
                and math.isclose(other.high, factor.high, rel_tol=1e-12, abs_tol=1e-12)
            ):
                raise ValueError(
                    f"factor {factor.name} must have one range in every model, got "
                    f"[{other.low:g}, {other.high:g}] in {other_response} and "
                    f"[{factor.low:g}, {factor.high:g}] in {response}"
                )
    return factors


def _fmt(value: float) -> str:
    return (
        "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.6g}"
    )


def format_result(opt, extra_predictions: dict | None = None) -> str:
    """Readable text of an `Optimum`: settings, D, the d's and predictions with intervals."""
    lines = []
    if opt.feasible:
        lines.append(
            f"optimum ({opt.region} region, coded bound {opt.bound:g}): "
            f"composite desirability D = {opt.desirability:.4f}"
        )
    else:
        lines.append(f"NO FEASIBLE POINT ({opt.region} region, coded bound {opt.bound:g})")
        lines.append(opt.message)
    lines.append("")
    lines.append(f"{'factor':<20} {'natural':>12} {'coded':>9}")
    for name in opt.natural.index:
        mark = "  (fixed)" if name in opt.fixed else ""
        lines.append(f"{name:<20} {opt.natural[name]:>12.6g} {opt.coded[name]:>9.4f}{mark}")
    lines.append("")
    pct = f"{opt.level * 100:g}% PI"
    lines.append(f"{'response':<20} {'predicted':>12} {pct:>27} {'d':>8}  goal")
    for response, row in opt.predictions.iterrows():
        interval = f"[{_fmt(row['lower'])}, {_fmt(row['upper'])}]"
        goal = opt.goals[response].describe()
        lines.append(
            f"{response:<20} {row['mean']:>12.6g} {interval:>27} "
            f"{opt.individual[response]:>8.4f}  {goal}"
        )
    for response, row in (extra_predictions or {}).items():
        interval = f"[{_fmt(row['lower'])}, {_fmt(row['upper'])}]"
        lines.append(f"{response:<20} {row['mean']:>12.6g} {interval:>27} {'-':>8}  (no goal)")
    if not opt.feasible and len(opt.misses):
        lines.append("")
        lines.append("goals missed at the closest point:")
        for response, row in opt.misses.iterrows():
            lines.append(
                f"  {response}: predicted {row['predicted']:.6g}, limit {row['limit']:.6g}, "
                f"short by {row['shortfall']:.6g}"
            )
    for c in opt.constraints:
        lines.append(f"constraint: {c.describe()} (slack {c.slack(opt.natural):.4g})")
    if len(opt.alternatives) > 1:
        lines.append("")
        ties = [a for a in opt.alternatives[1:] if a.desirability >= opt.desirability - 1e-9]
        if ties:
            lines.append(
                "note: other settings reach the same D (the optimum is not unique); "
                "of those found, the one nearest the design centre is reported"
            )
        lines.append("other local optima:")
        for alt in opt.alternatives[1:]:
            settings = ", ".join(f"{k}={v:.5g}" for k, v in alt.natural.items())
            lines.append(f"  D = {alt.desirability:.4f} at {settings}")
    return "\n".join(lines)


def run(args) -> int:
    """Load the models, optimise, print the result; 1 when no point meets every goal."""
    import json
    import warnings

    import pandas as pd

    from screwdoe.surrogate import InfeasibleGoalsWarning, ResponseSurface, optimize

    models = {}
    for path in args.model:
        model = ResponseSurface.load(path)
        response = model.response_
        if response in models:
            raise ValueError(f"--model files must be one per response, got {response} twice")
        models[response] = model
    goals = {}
    for text in args.goal:
        name, goal = parse_goal(text)
        if name not in models:
            raise ValueError(
                f"--goal response must be one of the models' responses {sorted(models)}, "
                f"got {name!r}"
            )
        if name in goals:
            raise ValueError(f"--goal must be given once per response, got {name} twice")
        goals[name] = goal
    for option, value in (("--json", args.json), ("--plot", args.plot)):
        if value:
            output_file(value, option=option)
    factors = _factors_of(models)
    bound = None if args.bound is None else parse_number(args.bound, field="--bound")
    n_starts = parse_number(args.n_starts, field="--n-starts")
    top = parse_number(args.top, field="--top")
    seed = parse_number(args.seed, field="--seed")
    if int(seed) != seed:
        raise ValueError(f"--seed must be an integer, got {args.seed!r}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InfeasibleGoalsWarning)  # reported in the text below
        opt = optimize(
            models,
            goals,
            factors,
            region=args.region,
            bound=bound,
            fixed=_parse_fixed(args.fixed),
            constraints=[parse_constraint(c) for c in args.constraint],
            n_starts=int(n_starts) if int(n_starts) == n_starts else n_starts,
            seed=int(seed),
            top=int(top) if int(top) == top else top,
            level=parse_number(args.level, field="--level"),
        )
    extra = {}
    X = pd.DataFrame([opt.natural.to_dict()])
    for response, model in models.items():
        if response not in goals:
            p = model.predict(X, interval="prediction", level=opt.level)
            extra[response] = {"mean": p.mean[0], "lower": p.lower[0], "upper": p.upper[0]}
    print(format_result(opt, extra))
    if args.plot:
        path = opt.plot(args.plot)
        print(f"\nwrote {path}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(opt.to_dict(), fh, indent=2)
        print(f"wrote {args.json}")
    return 0 if opt.feasible else 1

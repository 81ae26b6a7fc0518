"""`screwdoe fit`: fit a response surface to a CSV of runs, print the ANOVA, write model + plots."""

from __future__ import annotations

import argparse
import logging
import re

import screwdoe._validation as _validate
from screwdoe.studies._paths import output_directory
from screwdoe.studies._units import parse_number

NAME = "fit"
HELP = (
    "fit a response surface (Minitab-style ANOVA, coefficients, equation, summary); "
    "write the model JSON and plots"
)

log = logging.getLogger(__name__)

_MODELS = ("linear", "interaction", "quadratic", "cubic")
_FACTOR = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:=\s*([^:]+?)\s*:\s*([^:]+?)\s*)?$")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe fit`."""
    parser.add_argument("data", metavar="DATA.csv", help="runs, one row each, natural units")
    parser.add_argument("--response", required=True, help="response column")
    parser.add_argument("--response-unit", default=None, help="unit label of the response")
    parser.add_argument(
        "--factor",
        action="append",
        required=True,
        metavar="NAME=LOW:HIGH",
        help="factor column and the range coded to -1..+1 (repeat per factor); "
        "a bare NAME is a column already in coded units",
    )
    parser.add_argument("--model", default="quadratic", choices=_MODELS, help="model (quadratic)")
    parser.add_argument(
        "--terms",
        default=None,
        metavar="T1,T2,...",
        help="explicit term list instead of --model, e.g. A,B,A*B",
    )
    parser.add_argument("--blocks", default=None, metavar="COLUMN", help="block column")
    parser.add_argument(
        "--reduce",
        action="store_true",
        help="backward elimination of terms with p > alpha, keeping hierarchy",
    )
    parser.add_argument("--alpha", default="0.05", help="significance level (0.05)")
    parser.add_argument(
        "--hold",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="value of a factor held in contour/interaction plots (centre)",
    )
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")


def parse_factor(text: str):
    """`NAME=LOW:HIGH` -> FactorCoding, bare `NAME` -> the column name (already coded)."""
    from screwdoe.surrogate import FactorCoding

    match = _FACTOR.match(text)
    if not match:
        raise ValueError(f"--factor must be NAME=LOW:HIGH or NAME, got {text!r}")
    name, low, high = match.groups()
    if low is None:
        return name
    lo = parse_number(low, field=f"--factor {name} low")
    hi = parse_number(high, field=f"--factor {name} high")
    if not hi > lo:
        raise ValueError(f"--factor {name} high must be > low ({lo:g}), got {hi:g}")
    return FactorCoding(name=name, centre=(lo + hi) / 2, half_range=(hi - lo) / 2, low=lo, high=hi)


def _parse_hold(items) -> dict:
    hold = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--hold must be NAME=VALUE, got {item!r}")
        hold[name.strip()] = parse_number(value, field=f"--hold {name.strip()}")
    return hold


def _table(frame, digits: int = 6) -> str:
    return frame.to_string(float_format=lambda v: f"{v:.{digits}g}", na_rep="")


def report_text(rs) -> str:
    """The printed report: ANOVA, coefficients, equation, summary (and stationary point)."""
    parts = [
        f"Response: {rs.response_}  model terms: {', '.join(rs.terms_)}",
        "",
        "Analysis of Variance (adjusted SS)",
        _table(rs.anova()),
        "",
        "Coded Coefficients",
        _table(rs.coefficients()),
        "",
        "Regression Equation in Uncoded Units",
        str(rs.equation(coded=False)),
        "",
    ]
    s = rs.summary()
    parts += [
        "Model Summary",
        f"S = {s.s:.6g}  R-sq = {100 * s.r2:.2f}%  R-sq(adj) = {100 * s.r2_adj:.2f}%  "
        f"R-sq(pred) = {100 * s.r2_pred:.2f}%  PRESS = {s.press:.6g}  n = {s.n}  "
        f"DF error = {s.df_resid}",
    ]
    diag = rs.diagnostics()
    unusual = diag[diag["flag"] != ""]
    if len(unusual):
        parts += [
            "",
            "Fits and Diagnostics for Unusual Observations "
            "(R: |std resid| > 2, X: leverage > 3p/n)",
            _table(unusual),
        ]
    try:
        sp = rs.stationary_point()
    except ValueError:
        pass
    else:
        where = ", ".join(f"{k} = {v:.6g}" for k, v in sp.point.items())
        parts += [
            "",
            f"Stationary point ({sp.nature}, {'inside' if sp.inside else 'outside'} "
            f"the fitted range): {where}; predicted {rs.response_} = "
            f"{sp.predicted:.6g}",
        ]
    return "\n".join(parts) + "\n"


def run(args) -> int:
    """Fit, print, and write DIR/<response>.json, DIR/<response>_anova.csv and the plots."""
    import warnings
    from pathlib import Path

    import pandas as pd

    from screwdoe.surrogate import ResponseSurface, write_standard_plots

    out = output_directory(args.out, option="--out")
    alpha = _validate.probability("--alpha", parse_number(args.alpha, field="--alpha"))
    factors = [parse_factor(f) for f in args.factor]
    hold = _parse_hold(args.hold)
    path = Path(args.data)
    try:
        data = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise ValueError(
            f"data file {path} must contain a header and runs, got an empty file"
        ) from None
    except pd.errors.ParserError as exc:
        first = str(exc).splitlines()[0]
        raise ValueError(f"data file {path} must be CSV, got a parse error: {first}") from None
    model = [t.strip() for t in args.terms.split(",") if t.strip()] if args.terms else args.model
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rs = ResponseSurface(model, response_unit=args.response_unit).fit(
            data, args.response, factors, blocks=args.blocks
        )
        if args.reduce:
            rs = rs.reduce(alpha=alpha, hierarchical=True)
        text = report_text(rs)
        out.mkdir(parents=True, exist_ok=True)
        model_path = out / f"{args.response}.json"
        rs.save(model_path)
        rs.anova().to_csv(out / f"{args.response}_anova.csv")
        rs.coefficients().to_csv(out / f"{args.response}_coefficients.csv")
        rs.diagnostics().to_csv(out / f"{args.response}_diagnostics.csv")
        plots = [] if args.no_plots else write_standard_plots(rs, out, alpha=alpha, hold=hold)
    for w in caught:
        log.warning("%s", str(w.message).splitlines()[0])
    print(text, end="")
    print(f"wrote {model_path}")
    for p in plots:
        log.info("wrote %s", p.path)
    if plots:
        print(f"wrote {len(plots)} figures to {out}")
    return 0

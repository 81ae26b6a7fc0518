"""The report's parts of a multi-fidelity study: the "Fidelity" section and each response's
corrected model.

Every number comes from the store (costs, the high-point selection) or from the fitted
`surrogate.MultiFidelity` models (`summary`, `shared_points`, `main_effects`, `coefficients`,
`loo`) and `screwdoe.studies._multifidelity_analysis.conclusions`; nothing is recomputed here.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from screwdoe.studies._html import HtmlDocument
from screwdoe.studies._multifidelity_analysis import (
    SETTING_CHANGE_CODED,
    conclusions,
    corrected_export_refusal,
)
from screwdoe.studies._multifidelity_study import level_costs
from screwdoe.studies._report import _label, _units
from screwdoe.studies._spec import StudySpec
from screwdoe.surrogate import display_name


def fidelity_text(spec: StudySpec) -> str:
    """The levels in words: ``quick (every design point) + fine (7 points)``."""
    mf = spec.multifidelity
    n = mf.n_high(len(spec.factors))
    return f"{mf.low} (every design point) + {mf.high} ({n} points)"


def high_points_finished(spec: StudySpec, high: pd.DataFrame | None) -> str:
    """``, + 7 of 7 high-fidelity (fine) points`` (the counts `screwdoe status` prints)."""
    mf = spec.multifidelity
    planned = mf.n_high(len(spec.factors))
    done = int((high["status"] == "done").sum()) if high is not None and len(high) else 0
    return f", + {done} of {planned} high-fidelity ({mf.high}) points"


def fidelity_section(
    doc: HtmlDocument,
    spec: StudySpec,
    analysis,
    points: pd.DataFrame,
    high: pd.DataFrame | None,
    selection,
    figures: Path,
) -> None:
    """The "Fidelity" section: levels and costs, the high-point selection, low against high
    at the shared points per response, main-effect signs, the conclusions that change, and
    why no surrogate is exported."""
    mf = spec.multifidelity
    fid = analysis.fidelity
    units = _units(spec)
    high = high if high is not None else pd.DataFrame(columns=["status"])
    doc.heading("Fidelity")
    doc.paragraph(
        f"Every design point ran at the low fidelity ({mf.low}); {mf.n_high(len(spec.factors))} "
        f"of them also at the high fidelity ({mf.high}). Each response's corrected model is "
        f"{mf.high} = rho * {mf.low} + delta(x), with the {mf.low} response surface as the low "
        f"model and delta {mf.delta!r} ('auto': linear, or a Gaussian process when there are "
        "enough high points and it has the smaller leave-one-out error). The corrected models "
        "drive the optimum, its prediction intervals and the confirmation run; the response "
        "sections show them beside the low-level response surfaces."
    )
    costs = level_costs(spec, points, high)
    doc.table(
        costs.rename(
            columns={
                "cpu_median": "CPU per point, median [s]",
                "cpu_total": "CPU total [s]",
                "wall_median": "wall time per point, median [s]",
                "cost_ratio": "cost ratio",
            }
        ),
        caption="Cost of each level, from the store: the worker's CPU time per finished point "
        "(each point runs on one numba thread); cost ratio = median CPU per point over the "
        "low level's",
        formats={"cost ratio": ".3g"},
    )
    if selection is not None:
        chosen = ", ".join(str(i) for i in selection.design_indices)
        matrix = "[low, 1, x]" if selection.delta == "linear" else "[low, 1]"
        doc.paragraph(
            f"High points: design index {chosen} (centre: {selection.centre_index}), "
            f"chosen from {selection.n_candidates} finished low points as the subset that is "
            f"D-optimal for the {selection.delta} correction model {matrix}, on the low values of "
            f"{selection.response} (one subset for every response; the criterion sees a "
            f"response only through its low column): D-efficiency "
            f"{selection.d_efficiency:.4g}, log det(X'X) {selection.log_det:.4g}. The selection "
            "is recorded in the store, so a resumed study runs the same points."
        )
    _resolution(doc, spec)
    _summaries(doc, spec, fid, units)
    for cfit in fid.corrected.values():
        if cfit.model is None:
            continue
        _shared_points(doc, spec, cfit, units)
        _main_effects(doc, cfit, units)
    _shared_plot(doc, spec, fid, units, figures)
    _conclusions(doc, spec, analysis, units)
    doc.verdict("warn", "Surrogates not exported", [corrected_export_refusal(analysis)])


def _resolution(doc: HtmlDocument, spec: StudySpec) -> None:
    """The resolution guard's flags at the high fidelity (the low ones are in each response's
    section)."""
    from screwdoe.studies._report import resolution_flags

    for flag in resolution_flags(spec, spec.multifidelity.high):
        doc.verdict("warn", "Not resolved at the high fidelity either", [flag.message()])


def _summaries(doc: HtmlDocument, spec: StudySpec, fid, units: dict) -> None:
    rows = []
    for name, cfit in fid.corrected.items():
        if cfit.model is None:
            rows.append({"response": _label(name, units.get(name)), "verdict": cfit.error,
                         "status": "fail"})  # fmt: skip
            continue
        s = cfit.model.summary(level=0.95)
        delta = s.delta if s.delta == s.delta_requested else f"{s.delta} ({s.delta_requested})"
        rows.append({
            "response": _label(name, units.get(name)),
            "high points": s.n_high,
            "ratio high/low": s.ratio,
            "correlation": s.correlation,
            "rho": s.rho.value,
            "rho lower": s.rho.lower,
            "rho upper": s.rho.upper,
            "delta": delta,
            "LOO RMSE": s.loo_rmse[s.delta],
            "LOO RMSE constant": s.loo_rmse.get("constant"),
            "LOO RMSE linear": s.loo_rmse.get("linear"),
            "LOO RMSE gp": s.loo_rmse.get("gp"),
            "residual s": s.noise_std,
            "verdict": cfit.verdict.verdict,
            "status": cfit.verdict.status,
        })  # fmt: skip
    doc.table(
        pd.DataFrame(rows),
        index=False,
        caption="Low against high at the shared points and the fitted correction, per response: "
        "ratio = mean(high) / mean(low observed) and their Pearson correlation over the high "
        "points; rho with its 95% interval; delta used (requested); leave-one-out RMSE of the "
        "delta used and of each candidate, and the correction's residual standard deviation, "
        "in the response's unit; the corrected model's verdict (rules in each response's section)",
        status_column="status",
    )


def _shared_points(doc: HtmlDocument, spec: StudySpec, cfit, units: dict) -> None:
    shared = cfit.model.shared_points()
    loo = cfit.model.loo()
    shared["LOO predicted"] = loo.predicted
    shared["LOO residual"] = loo.residuals
    headers = {f.name: _label(f.name, f.unit) for f in spec.factors}
    headers.update({"low_observed": "low observed", "low_predicted": "low model",
                    "ratio": "ratio high/low"})  # fmt: skip
    doc.table(
        shared.rename(columns=headers),
        index=False,
        caption=f"{_label(cfit.name, units.get(cfit.name))}: the shared points (natural units), "
        f"low observed and low model there, high observed, ratio high / low observed, and the "
        "corrected model's prediction with that point left out",
    )


def _main_effects(doc: HtmlDocument, cfit, units: dict) -> None:
    effects = cfit.model.main_effects(level=0.95)
    effects.index = [display_name(n, units.get(n)) for n in effects.index]
    table = pd.DataFrame(
        {
            "low effect": effects["low_effect"],
            "low lower": effects["low_lower"],
            "low upper": effects["low_upper"],
            "low sign": effects["low_sign"],
            "corrected effect": effects["effect"],
            "lower": effects["lower"],
            "upper": effects["upper"],
            "corrected sign": effects["sign"],
            "status": ["pass" if a else "warn" for a in effects["signs_agree"]],
        },
        index=effects.index,
    )
    inherited = (
        "; with the constant delta the corrected effect is rho times the low one, and its "
        "interval carries the low model's uncertainty as well as rho's"
        if cfit.model.delta_ == "constant"
        else ""
    )
    doc.table(
        table.rename_axis("factor"),
        caption=f"{_label(cfit.name, units.get(cfit.name))}: main effects (change from coded -1 "
        "to +1, the other factors at the centre) of the low model and of the corrected model, "
        f"with 95% intervals; sign + or - where the interval excludes 0, else 0{inherited}",
        status_column="status",
    )


def _shared_plot(doc: HtmlDocument, spec: StudySpec, fid, units: dict, figures: Path) -> None:
    import matplotlib.pyplot as plt

    fitted = [c for c in fid.corrected.values() if c.model is not None]
    if not fitted:
        return
    n = len(fitted)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, cfit in zip(axes.flat, fitted, strict=True):
        shared = cfit.model.shared_points()
        low = shared["low_observed"].where(shared["low_observed"].notna(), shared["low_predicted"])
        ax.scatter(low, shared["high"], color="C0", zorder=3)
        lo = float(min(low.min(), shared["high"].min()))
        hi = float(max(low.max(), shared["high"].max()))
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="high = low")
        unit = units.get(cfit.name)
        ax.set_xlabel(_label(cfit.name, unit, f"({fid.low})"))
        ax.set_ylabel(_label(cfit.name, unit, f"({fid.high})"))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = figures / "fidelity_shared_points.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    doc.figure(path, f"High ({fid.high}) against low ({fid.low}) at the shared points, one panel "
               "per response; dashed: equal values", wide=True)  # fmt: skip


def _conclusions(doc: HtmlDocument, spec: StudySpec, analysis, units: dict) -> None:
    table = conclusions(spec, analysis)
    changed = table[table["changes"]]
    if analysis.fidelity.low_optimum is None and spec.goals:
        doc.paragraph(
            f"No low-only optimum to compare: {analysis.fidelity.low_optimum_error}", "note"
        )
    items = [
        f"{row['conclusion']}: {row['response'] + ', ' if row['response'] else ''}{row['item']}: "
        f"{row['low only']} -> {row['corrected']}"
        for _, row in changed.iterrows()
    ]
    if len(changed):
        doc.verdict(
            "warn",
            f"{len(changed)} of {len(table)} conclusions change between the low-only and the "
            "corrected model",
            ["A study run at the low fidelity alone would have concluded otherwise on:"],
            items,
        )
    else:
        doc.verdict(
            "pass",
            f"None of {len(table)} conclusions changes between the low-only and the corrected "
            "model",
        )
    shown = table.copy()
    shown["item"] = [display_name(i, units.get(i)) for i in shown["item"]]
    doc.table(
        shown,
        index=False,
        caption="Conclusions of the low-only analysis beside the corrected one. Rules: a "
        "main-effect sign changes when the signs from the 95% intervals differ (0: interval "
        "includes 0); a verdict when its words differ; an optimum setting when the two optima "
        f"differ by more than {SETTING_CHANGE_CODED:g} coded units; a predicted value when the "
        "corrected model's mean at the low-only optimum lies outside the low model's "
        "prediction interval there; the desirability when the low-only optimum misses a goal on "
        "the corrected models or the optima differ in feasibility",
        status_column="status",
    )


def corrected_response(doc: HtmlDocument, spec: StudySpec, cfit, units: dict) -> None:
    """One response's corrected model: verdict, coefficients with intervals, leave-one-out."""
    mf = spec.multifidelity
    doc.heading(f"Corrected model: {mf.high} = rho * {mf.low} + delta(x)", level=3)
    if cfit is None or cfit.model is None:
        doc.paragraph(f"No corrected model: {cfit.error if cfit else 'not fitted'}", "note")
        return
    for message in cfit.warnings:
        doc.paragraph(f"Warning while fitting the correction: {message}", "note")
    model, verdict = cfit.model, cfit.verdict
    reasons = [c.statement for c in verdict.checks if c.status in ("warn", "fail")]
    doc.verdict(verdict.status, f"Verdict: {verdict.verdict}", reasons or ["every check passed"])
    doc.table(
        verdict.to_frame().reset_index()[["check", "status", "statement", "rule"]],
        index=False,
        caption="Checks behind the corrected model's verdict: does not predict = negative "
        "leave-one-out R-sq(pred) at the high points; use with care = rho's interval includes 0",
        status_column="status",
    )
    unit = f" [{cfit.unit}]" if cfit.unit else ""
    if model.delta_ in ("constant", "linear"):
        terms = (
            "Constant is the constant delta"
            if model.delta_ == "constant"
            else "Constant and the factor terms are the linear delta"
        )
        coefficients = model.coefficients(level=0.95).rename(
            index=lambda t: display_name(t, units.get(t)),
            columns={"coef": f"Coef{unit}", "se": f"SE Coef{unit}", "lower": "lower",
                     "upper": "upper"},
        )  # fmt: skip
        doc.table(
            coefficients.rename_axis("term"),
            caption=f"Coefficients of the correction (coded units) with 95% Student-t "
            f"intervals on {_residual_df(model)} residual DF: rho (no unit) scales the {mf.low} "
            f"model; {terms}",
        )
    else:
        rho = model.rho(level=0.95)
        doc.table(
            pd.DataFrame([rho.to_dict()]).set_index("name")[["value", "std", "lower", "upper"]],
            caption="rho of the GP correction with its 95% normal interval (universal kriging; "
            "the kernel's hyperparameters are taken as known); the GP delta has no coefficients",
        )
    doc.paragraph(
        "No ANOVA table for the corrected model: it is not one least-squares fit of polynomial "
        "terms, so it has no sums of squares to partition. Its evidence is the intervals above, "
        "the main effects with intervals and the leave-one-out residuals at the high points "
        "(Fidelity section)."
    )


def _residual_df(model) -> int | str:
    """Residual degrees of freedom of a corrected model's intervals ("normal" for the GP)."""
    df = model.rho(level=0.95).df
    return "normal" if df is None else int(df)

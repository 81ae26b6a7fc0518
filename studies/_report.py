"""The optimisation report: `DIR/report.html` (self-contained) and `DIR/figures/`.

Built only from the store and the spec, so `screwdoe report DIR` rebuilds it at any time.
"""

from __future__ import annotations

import logging
import platform
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from studies._analysis import StudyAnalysis  # noqa: E402
from studies._html import HtmlDocument  # noqa: E402
from studies._normalise import add_normalised, sweeps  # noqa: E402
from studies._spec import StudySpec, baseline_design, outer_factors  # noqa: E402

log = logging.getLogger("screwdoe.report")

_BOOKKEEPING = ["design_index", "run_order", "point_type", "seed", "status"]


def write_report(
    spec: StudySpec,
    analysis: StudyAnalysis,
    points: pd.DataFrame,
    confirmation,
    study_row: dict,
    out_dir: str | Path,
) -> Path:
    """Write `out_dir/report.html` and its figures; returns the report path.

    Parameters
    ----------
    spec : StudySpec
    analysis : StudyAnalysis
        Fits and optimum (`studies._analysis.analyse`).
    points : DataFrame
        All design points (`RunStore.points_frame()`), finished or not.
    confirmation : surrogate.Confirmation or None
    study_row : dict
        The store's study record (versions, creation time).
    """
    out_dir = Path(out_dir)
    figures = out_dir / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    doc = HtmlDocument(title=f"screwdoe study: {spec.name}")
    points = add_normalised(spec, points)
    _summary(doc, spec, points)
    _design(doc, spec, points)
    _results(doc, spec, points)
    if baseline_design(spec.design):
        _sensitivity(doc, spec, analysis, points, figures)
    for response in spec.responses:
        _response(doc, analysis.fits[response.name], figures, analysis)
    _optimisation(doc, spec, analysis, figures)
    _confirmation(doc, spec, confirmation)
    _metadata(doc, spec, points, study_row)
    return doc.write(out_dir / "report.html")


def _summary(doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame) -> None:
    doc.heading("Study summary")
    if spec.description:
        doc.paragraph(spec.description)
    done = int((points["status"] == "done").sum()) if len(points) else 0
    failed = points[points["status"] != "done"] if len(points) else points
    rows = {
        "design": _design_text(spec.design),
        "factors": ", ".join(
            f"{f.name} [{f.low:g}, {f.high:g}] {f.unit or ''}".strip() for f in spec.factors
        ),
        "responses": ", ".join(r.name for r in spec.responses),
        "material": spec.material["name"],
        "mode / fidelity": f"{spec.mode} / {spec.fidelity}",
        "points finished": f"{done} of {len(points)}",
    }
    doc.table(pd.DataFrame({"value": rows}).rename_axis("item"))
    if len(failed):
        doc.paragraph(
            f"{len(failed)} design point(s) have no result; the fits below use the "
            "remaining points, with fewer error degrees of freedom.",
            "note",
        )
        cols = [c for c in ["design_index", "status", "attempts", "error"] if c in failed]
        doc.table(failed[cols], index=False, caption="Points without a result")


def _design_text(design) -> str:
    """The `[design]` table in words, e.g. "ccd, alpha=2" or "crossed: inner ofat (...) x
    outer grid (...)"."""

    def value(v) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k}: {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return f"{v:g}" if isinstance(v, float) else str(v)

    if design["type"] == "crossed":
        inner, outer = design["inner"], design["outer"]
        return (
            f"crossed: inner {_design_text(inner)} x outer {_design_text(outer)}, every inner "
            "run at every outer run"
        )
    options = [f"{k}={value(v)}" for k, v in design.items() if k != "type"]
    return design["type"] + (f" ({'; '.join(options)})" if options else "")


def _design(doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame) -> None:
    doc.heading("Design")
    names = [f.name for f in spec.factors]
    cols = [c for c in _BOOKKEEPING[:4] if c in points] + names
    doc.table(
        points[cols],
        index=False,
        caption="Design points in natural units (as written in the study file)",
    )


def _results(doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame) -> None:
    doc.heading("Results")
    cols = ["design_index", "status"]
    for r in spec.responses:
        cols += [c for c in (r.name, f"{r.name}_stderr") if c in points]
        if r.normalise:
            n = r.normalised_name
            cols += [c for c in (n, f"{n}_stderr") if c in points]
    if "steady" in points and points["steady"].notna().any():
        cols.append("steady")
    if "wall_time" in points:
        cols.append("wall_time")
    caption = "Responses with batch-means standard errors; wall time in s"
    if "steady" in cols:
        caption += "; steady: the run reached a steady window before its duration ran out"
    if any(r.normalise for r in spec.responses):
        caption += "; <name>_norm: divided by the baseline point " + _baseline_phrase(spec)
    doc.table(points[cols], index=False, caption=caption)
    if "warnings" in points:
        warned = points[points["warnings"].fillna("") != ""]
        if len(warned):
            doc.table(
                warned[["design_index", "warnings"]],
                index=False,
                caption="Warnings of the simulations (one row per point that raised any)",
            )


def _baseline_phrase(spec: StudySpec) -> str:
    outer = outer_factors(spec.design)
    return f"at the same {', '.join(outer)}" if outer else "(one baseline for all points)"


def _sensitivity(
    doc: HtmlDocument, spec: StudySpec, analysis: StudyAnalysis, points, figures: Path
) -> None:
    """One-factor-at-a-time sensitivity: each swept factor's effect at every operating point
    (seed 002 Figs. 3 and 4), normalised where the spec asks."""
    doc.heading("Sensitivity (one factor at a time)")
    outer = [n for n in outer_factors(spec.design) if n in points]
    if outer:
        doc.paragraph(
            f"Every material setting was run at every combination of {', '.join(outer)}; "
            "each panel moves one factor away from the baseline with the others held there, one "
            "line per operating point. These main-effect curves per operating point are what "
            "the design supports."
        )
    note = _estimability_note(spec, analysis)
    if note:
        doc.paragraph(note, "note")
    swept = sweeps(spec, points)
    if not swept:
        doc.paragraph("No finished baseline and sweep points yet.", "note")
        return
    for response in spec.responses:
        column = response.normalised_name if response.normalise else response.name
        if column not in points:
            continue
        label = (
            f"{response.name} / baseline {_baseline_phrase(spec)}"
            if response.normalise
            else f"{response.name}{f' [{response.unit}]' if response.unit else ''}"
        )
        table = _sweep_table(swept, column, outer)
        doc.table(table, caption=f"{label}: one factor at a time")
        path = figures / f"sensitivity_{response.name}.png"
        _sweep_plot(spec, swept, column, outer, label, path)
        doc.figure(path, f"{label}: each factor alone, one line per operating point")


def _estimability_note(spec: StudySpec, analysis: StudyAnalysis) -> str | None:
    """Say whether a full quadratic surface can be fitted to this design (an OFAT inner array
    cannot estimate the interactions of its own factors)."""
    import surrogate
    from studies._plan import doe_factors

    data = analysis.data
    response = next((r.name for r in spec.responses if r.name in data), None)
    if response is None or not len(data):
        return None
    usable = data.dropna(subset=[response])
    try:
        surrogate.ResponseSurface("quadratic").fit(
            usable, response=response, factors=doe_factors(spec)
        )
    except ValueError as exc:
        return f"A quadratic response surface is not estimable from this design: {exc}"
    return None


def _group_label(key, outer) -> str:
    return ", ".join(f"{n}={v:g}" for n, v in zip(outer, key, strict=True)) or "all"


def _sweep_table(swept: dict, column: str, outer: list) -> pd.DataFrame:
    rows = []
    for name, frame in swept.items():
        for _, row in frame.iterrows():
            key = tuple(float(row[n]) for n in outer)
            rows.append(
                {
                    "factor": name,
                    "level": float(row[name]),
                    "operating point": _group_label(key, outer),
                    "value": row[column],
                }
            )
    table = pd.DataFrame(rows).pivot_table(
        index=["factor", "level"], columns="operating point", values="value", sort=False
    )
    table.columns.name = None
    return table


def _sweep_plot(spec, swept: dict, column: str, outer: list, label: str, path: Path) -> None:
    import matplotlib.pyplot as plt

    units = {f.name: f.unit for f in spec.factors}
    n = len(swept)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, (name, frame) in zip(axes.flat, swept.items(), strict=False):
        groups = frame.groupby(outer, sort=True) if outer else [((), frame)]
        for key, group in groups:
            key = key if isinstance(key, tuple) else (key,)
            ax.plot(group[name], group[column], marker="o", label=_group_label(key, outer))
        unit = f" [{units[name]}]" if units.get(name) else ""
        ax.set_xlabel(f"{name}{unit}")
        ax.set_ylabel(column)
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    height = fig.get_size_inches()[1]
    bottom = 0.0
    if len(labels) > 1:
        ncol = min(len(labels), 3)
        fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
        bottom = (0.25 * -(-len(labels) // ncol) + 0.1) / height
    fig.suptitle(label, fontsize=10)
    fig.tight_layout(rect=(0, bottom, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _response(doc: HtmlDocument, fit, figures: Path, analysis: StudyAnalysis) -> None:
    from surrogate import ResponseSurface, write_standard_plots

    unit = f" [{fit.unit}]" if fit.unit else ""
    doc.heading(f"Response: {fit.name}{unit}")
    if fit.model is None:
        doc.paragraph(f"No surrogate: {fit.error}", "note")
        return
    for message in fit.warnings:
        doc.paragraph(f"Warning while fitting: {message}", "note")
    model = fit.model
    if not isinstance(model, ResponseSurface):
        doc.paragraph(f"{type(model).__name__} surrogate fitted on {fit.n_points} points.")
        return
    summary = model.summary()
    doc.table(
        pd.DataFrame(
            [
                {
                    "S": summary.s,
                    "R-sq": summary.r2,
                    "R-sq(adj)": summary.r2_adj,
                    "R-sq(pred)": summary.r2_pred,
                    "PRESS": summary.press,
                    "n": summary.n,
                    "error DF": summary.df_resid,
                }
            ]
        ),
        index=False,
        caption="Model summary",
    )
    doc.table(model.anova(), caption="Analysis of variance (adjusted sums of squares)")
    doc.table(model.coefficients(coded=True), caption="Coded coefficients")
    doc.paragraph("Regression equation in natural units:")
    doc.preformatted(str(model.equation(coded=False)))
    doc.paragraph("Regression equation in coded units:")
    doc.preformatted(str(model.equation(coded=True)))
    hold = None
    if analysis.optimum is not None:
        hold = {k: float(v) for k, v in analysis.optimum.natural.items()}
    try:
        plots = write_standard_plots(model, figures, prefix=fit.name, hold=hold)
    except ValueError as exc:
        doc.paragraph(f"Figures not drawn: {exc}", "note")
        return
    for plot in plots:
        doc.figure(plot.path, _caption(plot.path.stem, fit.name))


def _caption(stem: str, response: str) -> str:
    kind = stem[len(response) + 1 :] if stem.startswith(response + "_") else stem
    names = {
        "pareto": "Pareto chart of standardized effects (alpha = 0.05)",
        "normal_effects": "Normal probability plot of standardized effects",
        "normal_residuals": "Normal probability plot of residuals",
        "residuals_vs_fits": "Residuals versus fits",
        "residuals_vs_order": "Residuals versus run order",
        "main_effects": "Main effects",
        "interaction": "Interaction plot",
    }
    for key, text in names.items():
        if kind == key:
            return f"{response}: {text}"
    if kind.startswith("contour_"):
        return f"{response}: contour over {kind[len('contour_') :].replace('_', ' ', 1)}"
    if kind.startswith("surface_"):
        return f"{response}: surface over {kind[len('surface_') :].replace('_', ' ', 1)}"
    return f"{response}: {kind}"


def _optimisation(
    doc: HtmlDocument, spec: StudySpec, analysis: StudyAnalysis, figures: Path
) -> None:
    doc.heading("Optimisation")
    for note in analysis.notes:
        doc.paragraph(note, "note")
    if not spec.goals:
        doc.paragraph("The study sets no goals.")
        return
    doc.table(
        pd.DataFrame(
            [
                {
                    "response": g.response,
                    "goal": g.kind,
                    "low": g.low,
                    "target": g.target,
                    "high": g.high,
                    "weight": g.weight,
                    "importance": g.importance,
                }
                for g in spec.goals
            ]
        ),
        index=False,
        caption="Goals (Derringer-Suich desirability)",
    )
    opt = analysis.optimum
    if opt is None:
        doc.paragraph(f"No optimum: {analysis.optimum_error}", "note")
        return
    doc.paragraph(opt.message, None if opt.feasible else "note")
    doc.paragraph(
        f"Composite desirability D = {opt.desirability:.4f} "
        f"(search region: {opt.region}, coded bound {opt.bound:g})."
    )
    settings = pd.DataFrame({"natural": opt.natural, "coded": opt.coded})
    doc.table(settings.rename_axis("factor"), caption="Optimum settings")
    predictions = opt.predictions.copy()
    predictions["d"] = opt.individual.reindex(predictions.index)
    doc.table(
        predictions.rename_axis("response"),
        caption=f"Predictions with {opt.level:.0%} prediction intervals and individual "
        "desirabilities",
    )
    if not opt.feasible and len(opt.misses):
        doc.table(opt.misses.rename_axis("response"), caption="Goals missed at the closest point")
    path = figures / "optimisation.png"
    try:
        opt.plot(path)
        doc.figure(
            path,
            "Optimisation plot: response and desirability traces across each "
            "factor, optimum marked",
        )
    except ValueError as exc:
        doc.paragraph(f"Optimisation plot not drawn: {exc}", "note")


def _confirmation(doc: HtmlDocument, spec: StudySpec, confirmation) -> None:
    doc.heading("Confirmation run")
    if not spec.confirmation:
        doc.paragraph("Confirmation is off in the study file.")
        return
    if confirmation is None:
        doc.paragraph("No confirmation run (no feasible optimum, or it has not finished).", "note")
        return
    settings = pd.DataFrame({"value": pd.Series(confirmation.settings, dtype=float)})
    doc.table(settings.rename_axis("factor"), caption="Settings simulated")
    doc.table(
        confirmation.table.rename_axis("response"),
        caption="Predicted versus simulated (error % = |simulated - predicted| / |predicted|)",
    )


def _metadata(doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame, study_row: dict) -> None:
    doc.heading("Run metadata")
    rows = {
        "fidelity": spec.fidelity,
        "mode": spec.mode,
        "spec hash": spec.spec_hash[:16],
        "machine": f"{platform.node()} ({platform.machine()}, {platform.system()})",
        "python": platform.python_version(),
    }
    for name, version in sorted(study_row.get("versions", {}).items()):
        rows[f"version: {name}"] = version
    if len(points) and "wall_time" in points and points["wall_time"].notna().any():
        wall = points["wall_time"].dropna()
        rows["wall time per point (s)"] = (
            f"median {wall.median():.1f}, min {wall.min():.1f}, "
            f"max {wall.max():.1f}, total {wall.sum():.0f}"
        )
    if len(points) and "host" in points:
        rows["hosts"] = ", ".join(sorted({str(h) for h in points["host"].dropna() if h}))
    doc.table(pd.DataFrame({"value": rows}).rename_axis("item"))

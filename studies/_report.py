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

from screwdoe.studies._analysis import StudyAnalysis, study_confirmation_verdict  # noqa: E402
from screwdoe.studies._html import HtmlDocument  # noqa: E402
from screwdoe.studies._normalise import add_normalised, sweeps  # noqa: E402
from screwdoe.studies._spec import StudySpec, baseline_design, outer_factors  # noqa: E402
from screwdoe.surrogate import display_name, format_p  # noqa: E402

log = logging.getLogger("screwdoe.report")

_BOOKKEEPING = ["design_index", "run_order", "point_type", "seed", "status"]


def write_report(
    spec: StudySpec,
    analysis: StudyAnalysis,
    points: pd.DataFrame,
    confirmation,
    study_row: dict,
    out_dir: str | Path,
    *,
    high_points: pd.DataFrame | None = None,
    selection=None,
    wall_regions: pd.DataFrame | None = None,
    confirmation_key: str | None = None,
) -> Path:
    """Write `out_dir/report.html` and its figures; returns the report path.

    Parameters
    ----------
    spec : StudySpec
    analysis : StudyAnalysis
        Fits and optimum (`screwdoe.studies._analysis.analyse`).
    points : DataFrame
        All design points (`RunStore.points_frame()`), finished or not.
    confirmation : screwdoe.surrogate.Confirmation or None
    study_row : dict
        The store's study record (versions, creation time).
    high_points : DataFrame, optional
        A multi-fidelity study's high points (`RunStore.points_frame("high")`).
    selection : screwdoe.studies._multifidelity_study.HighSelection, optional
        Its recorded high-point selection.
    wall_regions : DataFrame, optional
        Every finished point's screw loads per pitch and surface class
        (`RunStore.wall_regions_frame(None)`), for the "Where the screw wears" section.
    confirmation_key : str, optional
        The store key of the confirmation run shown in `confirmation`.
    """
    out_dir = Path(out_dir)
    figures = out_dir / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    doc = HtmlDocument(title=f"screwdoe study: {spec.name}")
    points = add_normalised(spec, points)
    _summary(doc, spec, points, analysis, confirmation, high_points)
    _design(doc, spec, points)
    _results(doc, spec, points)
    if high_points is not None and len(high_points):
        _results(doc, spec, high_points, level=spec.multifidelity.high)
    if baseline_design(spec.design):
        _sensitivity(doc, spec, analysis, points, figures)
    if analysis.fidelity is not None:
        from screwdoe.studies._fidelity_report import fidelity_section

        fidelity_section(doc, spec, analysis, points, high_points, selection, figures)
    flags = resolution_flags(spec)
    for response in spec.responses:
        _response(doc, spec, analysis.fits[response.name], figures, analysis, flags)
    _optimisation(doc, spec, analysis, figures)
    _confirmation(doc, spec, analysis, confirmation)
    if wall_regions is not None:
        _wear(doc, spec, wall_regions, points, confirmation_key, figures)
    _metadata(doc, spec, points, study_row)
    return doc.write(out_dir / "report.html")


def resolution_flags(spec: StudySpec, fidelity: str | None = None) -> list:
    """The resolution guard's flags of the spec's design at `fidelity` (default its own; none
    for a spec whose points cannot be planned here, e.g. an unknown material)."""
    from screwdoe.studies._plan import plan_study
    from screwdoe.studies._resolution import resolution_guard

    try:
        return resolution_guard(spec, plan_study(spec), fidelity)
    except ValueError:
        return []


def _label(name: str, unit: str | None, suffix: str = "") -> str:
    """Table header or axis label: spaces for underscores, then `suffix`, the unit in
    brackets (``mass flow s.e. [t/h]``)."""
    text = display_name(name, unit) + (f" {suffix}" if suffix else "")
    return f"{text} [{unit}]" if unit else text


def _units(spec: StudySpec) -> dict[str, str | None]:
    """Unit of every factor and response by name (None when the spec gives none)."""
    return {**{f.name: f.unit for f in spec.factors}, **{r.name: r.unit for r in spec.responses}}


def _term_label(term: str, units: dict) -> str:
    """A model term with factor labels: ``speed_rpm*clearance`` -> ``speed*clearance``."""
    return "*".join(display_name(part, units.get(part)) for part in term.split("*"))


def points_finished(points: pd.DataFrame, confirmation, high: str = "") -> str:
    """``27 of 27 design points, + 1 confirmation``: the same counts as `screwdoe status`;
    `high` (a multi-fidelity study's high-point count, ``", + 8 of 8 ..."``) goes between."""
    done = int((points["status"] == "done").sum()) if len(points) else 0
    text = f"{done} of {len(points)} design points{high}"
    return text + (", + 1 confirmation" if confirmation is not None else "")


def _fidelity_words(spec: StudySpec) -> str:
    """The study's fidelity: its preset, or both levels of a multi-fidelity study."""
    if spec.multifidelity is None:
        return spec.fidelity
    from screwdoe.studies._fidelity_report import fidelity_text

    return fidelity_text(spec)


def _high_finished(spec: StudySpec, high: pd.DataFrame | None) -> str:
    if spec.multifidelity is None:
        return ""
    from screwdoe.studies._fidelity_report import high_points_finished

    return high_points_finished(spec, high)


def _summary(
    doc: HtmlDocument,
    spec: StudySpec,
    points: pd.DataFrame,
    analysis: StudyAnalysis,
    confirmation,
    high: pd.DataFrame | None = None,
) -> None:
    doc.heading("Study summary")
    if spec.description:
        doc.paragraph(spec.description)
    failed = points[points["status"] != "done"] if len(points) else points
    rows = {
        "design": _design_text(spec.design),
        "factors": ", ".join(
            f"{_label(f.name, f.unit)} from {f.low:g} to {f.high:g}" for f in spec.factors
        ),
        "responses": ", ".join(_label(r.name, r.unit) for r in spec.responses),
        "material": spec.material["name"],
        "mode / fidelity": f"{spec.mode} / {_fidelity_words(spec)}",
        "points finished": points_finished(points, confirmation, _high_finished(spec, high)),
    }
    doc.table(pd.DataFrame({"value": rows}).rename_axis("item"))
    verdicts = [f.verdict for f in analysis.fits.values() if f.verdict is not None]
    if verdicts:
        doc.table(
            pd.DataFrame(
                [
                    {
                        "response": _label(v.response, _units(spec).get(v.response)),
                        "verdict": v.verdict,
                        "status": v.status,
                        "model p": format_p(v.model_p),
                        "lack-of-fit p": format_p(v.lack_of_fit_p) or "not tested",
                        "R-sq (%)": 100 * v.r2,
                        "R-sq(pred) (%)": 100 * v.r2_pred,
                    }
                    for v in verdicts
                ]
            ),
            index=False,
            caption=f"Model verdicts (alpha = {verdicts[0].alpha:g}; rules in each response's "
            "section)"
            + (
                ""
                if spec.multifidelity is None
                else f" of the low-level ({spec.multifidelity.low}) response surfaces; the "
                "corrected models' verdicts are in the Fidelity section"
            ),
            formats={"R-sq (%)": ".2f", "R-sq(pred) (%)": ".2f"},
            status_column="status",
        )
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
    headers = {f.name: _label(f.name, f.unit) for f in spec.factors}
    headers.update({c: c.replace("_", " ") for c in _BOOKKEEPING})
    doc.table(
        points[cols].rename(columns=headers),
        index=False,
        caption="Design points in natural units (as written in the study file); points with "
        "the same settings (centre points, replicates) run with successive packing seeds",
    )


def _results(
    doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame, level: str | None = None
) -> None:
    """The responses of every point; `level` names a multi-fidelity study's high level (its
    own section, after the design points')."""
    doc.heading("Results" if level is None else f"Results at the high fidelity ({level})")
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
    caption = "Responses with batch-means standard errors (s.e.)"
    if spec.multifidelity is not None:
        caption += f" at {level or spec.multifidelity.low} fidelity"
    if "steady" in cols:
        caption += "; steady: the run reached a steady window before its duration ran out"
    if any(r.normalise for r in spec.responses):
        caption += "; <name> norm: divided by the baseline point " + _baseline_phrase(spec)
    headers = {"design_index": "design index", "wall_time": "wall time [s]"}
    for r in spec.responses:
        headers[r.name] = _label(r.name, r.unit)
        headers[f"{r.name}_stderr"] = _label(r.name, r.unit, "s.e.")
        if r.normalise:
            headers[r.normalised_name] = _label(r.normalised_name, "1")
            headers[f"{r.normalised_name}_stderr"] = _label(r.normalised_name, "1", "s.e.")
    doc.table(points[cols].rename(columns=headers), index=False, caption=caption)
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
    from screwdoe import surrogate
    from screwdoe.studies._plan import doe_factors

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


def _response(
    doc: HtmlDocument, spec: StudySpec, fit, figures: Path, analysis: StudyAnalysis, flags=()
) -> None:
    from screwdoe.surrogate import ResponseSurface, write_standard_plots

    doc.heading(f"Response: {fit.name}{f' [{fit.unit}]' if fit.unit else ''}")
    units = _units(spec)
    if analysis.fidelity is not None:
        from screwdoe.studies._fidelity_report import corrected_response

        low = spec.multifidelity.low
        doc.paragraph(
            f"Two models: the corrected model, which the optimum rests on, and below it the "
            f"low-level ({low}) response surface fitted on every design point, whose ANOVA, "
            "coefficients, equations and figures follow."
        )
        corrected_response(doc, spec, analysis.fidelity.corrected.get(fit.name), units)
        doc.heading(f"Low-level model: {low}, {fit.n_points} design points", level=3)
    if fit.model is None:
        doc.paragraph(f"No surrogate: {fit.error}", "note")
        return
    for message in fit.warnings:
        doc.paragraph(f"Warning while fitting: {message}", "note")
    model = fit.model
    if not isinstance(model, ResponseSurface):
        doc.paragraph(f"{type(model).__name__} surrogate fitted on {fit.n_points} points.")
        return
    _verdict(doc, fit.verdict)
    for flag in flags:
        if fit.name in flag.responses:
            doc.verdict("warn", "Not resolved at this fidelity", [flag.message()])
    transform = model.transform_
    scale = fit.unit
    if transform.active:
        scale = transform.label(fit.unit or "1")
        doc.paragraph(
            f"Transform: {transform.describe()}. The model summary, ANOVA, coefficients and "
            f"equations below are on the transformed scale ({transform.label(fit.name)}); "
            "predictions, intervals and figures of the response are back on its own scale."
        )
    summary = model.summary()
    doc.table(
        pd.DataFrame(
            [
                {
                    _label("S", scale): summary.s,
                    "R-sq (%)": 100 * summary.r2,
                    "R-sq(adj) (%)": 100 * summary.r2_adj,
                    "R-sq(pred) (%)": 100 * summary.r2_pred,
                    _label("PRESS", f"({scale})^2" if scale else None): summary.press,
                    "n": summary.n,
                    "error DF": summary.df_resid,
                }
            ]
        ),
        index=False,
        caption="Model summary",
        formats={"R-sq (%)": ".2f", "R-sq(adj) (%)": ".2f", "R-sq(pred) (%)": ".2f"},
    )
    square = f" [({scale})^2]" if scale else ""
    anova = model.anova().rename(
        index=lambda t: _term_label(t, units),
        columns={"Adj SS": f"Adj SS{square}", "Adj MS": f"Adj MS{square}"},
    )
    doc.table(
        anova.rename_axis("source"),
        caption="Analysis of variance (adjusted sums of squares; p-values to 3 decimals)",
        formats={"F-Value": ".2f", "P-Value": ".3f"},
    )
    unit = f" [{scale}]" if scale else ""
    coefficients = model.coefficients(coded=True).rename(
        index=lambda t: _term_label(t, units),
        columns={"coef": f"Coef{unit}", "se": f"SE Coef{unit}", "t": "T-Value", "p": "P-Value",
                 "vif": "VIF"},
    )  # fmt: skip
    doc.table(
        coefficients,
        caption="Coded coefficients (factors coded -1 to +1 over their ranges)",
        formats={"T-Value": ".2f", "P-Value": ".3f", "VIF": ".2f"},
    )
    doc.paragraph("Regression equation in natural units (lengths as in the study file):")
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
    if hold is not None:
        doc.paragraph(
            "Interaction, contour and surface plots hold the other factors at the optimum; "
            "parts outside the convex hull of the design points (settings the design never "
            "sampled) are dotted, hatched or drawn as a gray mesh."
        )
    for plot in plots:
        doc.figure(
            plot.path,
            _caption(plot, fit.name, units),
            wide=plot.kind in ("main_effects", "interaction"),
        )


def _verdict(doc: HtmlDocument, verdict) -> None:
    """The model verdict as a coloured box and a table of its checks with their rules."""
    if verdict is None:
        return
    headline = f"Verdict: {verdict.verdict}"
    reasons = [c.statement for c in verdict.checks if c.status in ("warn", "fail")]
    doc.verdict(verdict.status, headline, reasons or ["every check passed"])
    frame = verdict.to_frame().reset_index()
    doc.table(
        frame[["check", "status", "statement", "rule"]],
        index=False,
        caption="Checks behind the verdict: does not predict = model not significant, or "
        "R-sq(pred) negative or far below R-sq(adj); use with care = significant lack of fit",
        status_column="status",
    )


_KINDS = {
    "pareto": "Pareto chart of standardized effects (alpha = 0.05)",
    "normal_effects": "Normal probability plot of standardized effects",
    "normal_residuals": "Normal probability plot of residuals",
    "residuals_vs_fits": "Residuals versus fits",
    "residuals_vs_order": "Residuals versus run order",
    "main_effects": "Main effects (data means)",
    "interaction": "Interaction plot (fitted means)",
}


def _caption(plot, response: str, units: dict) -> str:
    """A figure's caption from what it shows: factor labels, hold values, hull marking."""
    label = _label(response, units.get(response))
    if plot.kind in _KINDS:
        return f"{label}: {_KINDS[plot.kind]}"
    if plot.kind in ("contour", "surface"):
        x, y = plot.data.columns[:2]
        held = ", ".join(
            f"{display_name(n, units.get(n))} = {v:.4g}{f' {units[n]}' if units.get(n) else ''}"
            for n, v in plot.values.get("hold", {}).items()
        )
        text = f"{label}: {plot.kind} over {_label(x, units.get(x))} and {_label(y, units.get(y))}"
        text += f"; hold {held}" if held else ""
        if plot.data["outside_hull"].any():
            share = float(plot.data["outside_hull"].mean())
            text += f"; {100 * share:.0f}% of the plotted area lies outside the design's hull"
        return text
    return f"{label}: {plot.kind}"


def _optimisation(
    doc: HtmlDocument, spec: StudySpec, analysis: StudyAnalysis, figures: Path
) -> None:
    doc.heading("Optimisation")
    for note in analysis.notes:
        doc.paragraph(note, "note")
    if not spec.goals:
        doc.paragraph("The study sets no goals.")
        return
    units = _units(spec)
    doc.table(
        pd.DataFrame(
            [
                {
                    "response": _label(g.response, units.get(g.response)),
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
        caption="Goals (Derringer-Suich desirability; low, target and high in the response's unit)",
    )
    opt = analysis.optimum
    if opt is None:
        doc.paragraph(f"No optimum: {analysis.optimum_error}", "note")
        return
    if analysis.fidelity is not None:
        doc.paragraph(
            f"The optimum, its predictions and their intervals are the corrected models' "
            f"({analysis.fidelity.high} = rho * {analysis.fidelity.low} + delta); the low "
            "models' own optimum is compared with it in the Fidelity section."
        )
    doc.paragraph(opt.message, None if opt.feasible else "note")
    verdicts = analysis.driving_verdicts()
    poor = [name for name in opt.goals if name in verdicts and verdicts[name].status == "fail"]
    text = (
        f"Composite desirability D = {opt.desirability:.4f} of the predictions "
        f"(search region: {opt.region}, coded bound {opt.bound:g})."
    )
    if poor:
        doc.verdict(
            "fail",
            text,
            [
                f"D is computed from the models of {', '.join(poor)}, whose verdict is 'does not "
                "predict': it is the models' guess, not a property of the conveyor; only the "
                "confirmation run below tests it."
            ],
        )
    else:
        doc.paragraph(text)
    _extrapolation(doc, analysis, units)
    settings = pd.DataFrame(
        {
            "natural": opt.natural,
            "coded": opt.coded,
            "unit": [units.get(n) for n in opt.natural.index],
        }
    )
    doc.table(
        settings.rename(index=lambda n: display_name(n, units.get(n))).rename_axis("factor"),
        caption="Optimum settings (natural: in the unit shown; coded: -1 to +1 over the range)",
    )
    predictions = opt.predictions.copy()
    predictions.insert(0, "unit", [units.get(r) for r in predictions.index])
    predictions["d"] = opt.individual.reindex(predictions.index)
    doc.table(
        predictions.rename_axis("response"),
        caption=f"Predictions with {opt.level:.0%} prediction intervals (lower, upper) and "
        "individual desirabilities d (0 to 1)",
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
            wide=True,
        )
    except ValueError as exc:
        doc.paragraph(f"Optimisation plot not drawn: {exc}", "note")


def _extrapolation(doc: HtmlDocument, analysis: StudyAnalysis, units: dict) -> None:
    """Extrapolation flags of the optimum: distance from the design's convex hull (coded) and
    predictions beyond the observed range."""
    flags = analysis.extrapolation
    if not flags:
        return
    rows = []
    for name, flag in flags.items():
        rows.append(
            {
                "response": name,
                "unit": units.get(name),
                "hull distance (coded)": flag.hull_distance,
                "predicted": flag.predicted,
                "observed min": flag.observed_min,
                "observed max": flag.observed_max,
                "beyond observed range": flag.beyond_range,
                "status": "warn" if flag.extrapolated else "pass",
            }
        )
    flagged = [f for f in flags.values() if f.extrapolated]
    if flagged:
        doc.verdict(
            "warn",
            "The optimum is an extrapolation",
            [f"{f.response}: {f.statement}" for f in flagged],
        )
    doc.table(
        pd.DataFrame(rows),
        index=False,
        caption="Extrapolation at the optimum: Euclidean distance in coded units from the "
        "convex hull of the design points (0 inside), and how far each prediction lies beyond "
        "the range of the observed values (response units)"
        + (
            f"; the corrected prediction against the high-fidelity ({analysis.fidelity.high}) "
            "observations"
            if analysis.fidelity is not None
            else ""
        ),
        status_column="status",
    )


def _confirmation(
    doc: HtmlDocument, spec: StudySpec, analysis: StudyAnalysis, confirmation
) -> None:
    doc.heading("Confirmation run")
    if not spec.confirmation:
        doc.paragraph("Confirmation is off in the study file.")
        return
    if confirmation is None:
        doc.paragraph("No confirmation run (no feasible optimum, or it has not finished).", "note")
        return
    units = _units(spec)
    opt = analysis.optimum
    if spec.multifidelity is not None:
        doc.paragraph(
            f"Simulated at the high fidelity ({spec.multifidelity.high}), against the corrected "
            "models' predictions."
        )
    if opt is not None:
        verdict = study_confirmation_verdict(analysis, confirmation)
        doc.verdict(
            verdict.status,
            verdict.text,
            [g.statement for g in verdict.goals],
            [f"Next: {a}" for a in verdict.advice],
        )
        frame = verdict.to_frame()
        table = pd.DataFrame(
            {
                "unit": [units.get(r) for r in frame.index],
                "goal": frame["goal"],
                "predicted": frame["predicted"],
                "simulated": frame["simulated"],
                "met": frame["met"],
                "missed by": frame["shortfall"].where(~frame["met"]),
                "limit missed": frame["limit"],
                "inside interval": frame["inside_interval"],
                "d predicted": frame["d_predicted"],
                "d simulated": frame["d_simulated"],
                "status": ["pass" if m and i is not False else "fail"
                           for m, i in zip(frame["met"], frame["inside_interval"], strict=True)],
            },
            index=frame.index,
        )  # fmt: skip
        doc.table(
            table.rename_axis("response"),
            caption="Confirmation per goal: met = the simulated value lies in the goal's "
            "acceptable range (d > 0); missed by = its distance to the limit it breaks",
            status_column="status",
        )
    settings = pd.DataFrame(
        {
            "value": pd.Series(confirmation.settings, dtype=float),
            "unit": [units.get(n) for n in confirmation.settings],
        }
    )
    doc.table(
        settings.rename(index=lambda n: display_name(n, units.get(n))).rename_axis("factor"),
        caption="Settings simulated",
    )
    table = confirmation.table.copy()
    table.insert(0, "unit", [units.get(r) for r in table.index])
    doc.table(
        table.rename_axis("response"),
        caption=f"Predicted versus simulated ({confirmation.level:.0%} prediction interval "
        "pi_lower to pi_upper; error % = |simulated - predicted| / |predicted|)",
    )


def _wear(doc, spec: StudySpec, wall_regions: pd.DataFrame, points: pd.DataFrame,
          confirmation_key: str | None, figures: Path) -> None:  # fmt: skip
    """The "Where the screw wears" section: each fidelity level's points, and the per-pitch
    loads of the confirmation run (else the first centre point)."""
    from screwdoe.studies._wear_report import wear_section

    roles = wall_regions["role"] if len(wall_regions) else pd.Series(dtype=str)
    levels = [(spec.fidelity, wall_regions[roles == "design"], resolution_flags(spec))]
    if spec.multifidelity is not None:
        high = spec.multifidelity.high
        levels.append((high, wall_regions[roles == "high"], resolution_flags(spec, high)))
    keys = wall_regions["key"] if len(wall_regions) else pd.Series(dtype=str)
    detail, label = None, ""
    if confirmation_key is not None and (keys == confirmation_key).any():
        detail, label = wall_regions[keys == confirmation_key], "the confirmation run"
    elif "point_type" in points:
        centres = points[(points["point_type"] == "center") & (points["status"] == "done")]
        if len(centres):
            detail = wall_regions[keys == str(centres["key"].iloc[0])]
            label = f"the centre point (design point {int(centres['design_index'].iloc[0])})"
    wear_section(doc, levels, figures, detail=detail, detail_label=label)


def _metadata(doc: HtmlDocument, spec: StudySpec, points: pd.DataFrame, study_row: dict) -> None:
    doc.heading("Run metadata")
    rows = {
        "fidelity": _fidelity_words(spec),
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

"""The calibration report: ``DIR/calibration.html`` (self-contained) and ``DIR/figures/``.

In the studies' style (`screwdoe.studies._html.HtmlDocument`): the verdicts, the targets against the
surrogates' prediction and the confirmation run, the best set and the consistent ranges, the
consistent region in every pair of parameters, the sensitivities, the surrogates' fit quality,
every bulk-test point and the run's metadata.
"""

from __future__ import annotations

import itertools
import platform
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from screwdoe.studies._calibration_tests import QUANTITIES  # noqa: E402
from screwdoe.studies._html import HtmlDocument  # noqa: E402

#: Grid of each pair plot, per axis.
GRID = 121
#: Pair plots drawn at most (the first pairs of the parameters in spec order).
MAX_PAIRS = 10


def _unit(q: str) -> str:
    return QUANTITIES[q].unit


def write_calibration_report(spec, plan, analysis, confirmation, material_file,
                             confirmation_points: pd.DataFrame, study_row: dict,
                             path: Path, rounds: tuple = ()) -> Path:  # fmt: skip
    """Write the report to ``path`` (figures beside it in ``figures/``); returns ``path``.

    Parameters
    ----------
    spec : CalibrationSpec
    plan : CalibrationPlan
    analysis : CalibrationAnalysis
    confirmation : ConfirmationCheck or None
    material_file : Path or None
    confirmation_points : pandas.DataFrame
        The store's confirmation rows (`RunStore.points_frame("confirmation")`).
    study_row : dict
        The store's study record (versions).
    path : Path
    rounds : tuple of RefinementRound
        Every best set and its confirmation, the last one's shown above the others.
    """
    figures = Path(path).parent / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    doc = HtmlDocument(title=f"screwdoe calibration: {spec.name}")
    solution = analysis.solution
    _summary(doc, spec, analysis, confirmation, material_file, confirmation_points)
    _targets(doc, spec, solution, confirmation)
    if len(rounds) > 1:
        _rounds(doc, spec, rounds)
    if solution is not None:
        _parameters(doc, spec, solution)
        _region(doc, spec, analysis, figures)
        _sensitivity(doc, spec, solution, figures)
        _reach(doc, solution)
    _quality(doc, spec, analysis, confirmation, figures)
    design = analysis.data
    if "role" in design:
        design = design[design["role"] == "design"]
    _points(doc, spec, design, confirmation_points)
    _metadata(doc, spec, plan, analysis.data, study_row)
    return doc.write(path)


def _summary(doc, spec, analysis, confirmation, material_file, confirmation_points) -> None:
    doc.heading("Summary")
    if spec.description:
        doc.paragraph(spec.description)
    solution = analysis.solution
    if solution is None:
        doc.verdict("fail", "no calibration yet", [analysis.error or ""])
    else:
        v = solution.verdict
        doc.verdict(v.status, v.headline, v.lines)
    if confirmation is not None:
        doc.verdict("pass" if confirmation.confirmed else "fail", confirmation.text)
    elif solution is not None and solution.verdict.status != "fail":
        failed = confirmation_points[confirmation_points["status"] == "failed"] if len(
            confirmation_points) else confirmation_points  # fmt: skip
        if len(failed):
            doc.verdict("fail", f"{len(failed)} confirmation run(s) failed",
                        [str(e) for e in failed["error"]])  # fmt: skip
        else:
            doc.verdict("warn", "the confirmation runs have not finished")
    if material_file is not None:
        doc.paragraph(f"Material file: {material_file} (screwdoe simulate --material "
                      f"{material_file}; a study's [material] name = "
                      f"\"{material_file}\").")  # fmt: skip
    else:
        doc.paragraph("No material file was written: it needs a solution that meets the "
                      "targets and a finished confirmation.")  # fmt: skip


def _targets(doc, spec, solution, confirmation) -> None:
    doc.heading("Targets against the confirmation")
    rows = []
    for t in spec.targets:
        row = {"quantity": t.quantity, "unit": _unit(t.quantity), "target": t.value,
               "uncertainty": t.uncertainty, "source": t.source}  # fmt: skip
        if solution is not None:
            p = solution.predictions.loc[t.quantity]
            row.update({"predicted": p["predicted"], "predicted s.e.": p["predicted_se"]})
        if confirmation is not None:
            c = confirmation.table.loc[t.quantity]
            row.update({"confirmation": c["measured"], "confirmation s.e.": c["measured_se"],
                        "deviation": c["deviation"], "repeatability": c["repeatability"],
                        "status": c["status"]})  # fmt: skip
        rows.append(row)
    doc.table(pd.DataFrame(rows).set_index("quantity"), status_column="status",
              caption="Each target with its uncertainty; the surrogates' prediction at the best "
              "set; the bulk tests at the best set (mean of the confirmation runs), pass when "
              "within the uncertainty; repeatability: one bulk test's standard deviation "
              "between packing seeds at equal parameters (replicated design points).")  # fmt: skip
    matches = None if confirmation is None else confirmation.design_matches
    if matches is not None and len(matches):
        doc.table(matches.rename_axis("design_index"), caption="Design points whose own bulk "
                  "tests met every target within its uncertainty: measured sets, not "
                  "surrogate predictions.")  # fmt: skip


def _rounds(doc, spec, rounds) -> None:
    doc.heading("Refinement rounds")
    rows = []
    for r in rounds:
        row = {"round": r.index, "points fitted": r.points, **r.best}
        if r.confirmation is not None:
            row.update(r.confirmation.table["measured"].to_dict())
            row["status"] = "pass" if r.confirmation.confirmed else "fail"
        rows.append(row)
    doc.table(pd.DataFrame(rows).set_index("round"), status_column="status",
              caption="Each round's best set and its confirmation (mean of the runs). Round 0 "
              "is fitted on the design points; each later round adds the confirmation runs "
              "of the rounds before it, measured where the surrogates had been wrong.")  # fmt: skip


def _parameters(doc, spec, solution) -> None:
    doc.heading("Best set and consistent ranges")
    frame = solution.ranges.copy()
    frame["fields"] = [", ".join(p.fields) for p in spec.parameters]
    doc.table(frame, caption=(
        f"Weighted least squares over the ranges (objective {solution.objective:.3g}); the "
        f"consistent range of each parameter over the {len(solution.consistent)} of "
        f"{solution.n_samples} sampled sets that meet every target within its band "
        f"({100 * solution.consistent_fraction:.2f} % of the box)."))  # fmt: skip
    singular = ", ".join(f"{s:.3g}" for s in solution.singular_values)
    direction = ", ".join(f"{v:+.2f} {n}" for n, v in solution.weakest_direction.items())
    doc.paragraph(f"Singular values of the scaled sensitivities: {singular}. The direction the "
                  f"targets fix least (range units): {direction}.")  # fmt: skip


def _region(doc, spec, analysis, figures: Path) -> None:
    doc.heading("Consistent region")
    path = figures / "consistent_region.png"
    region_plot(analysis.problem, analysis.solution, analysis.data, path)
    k = len(spec.parameters)
    caption = ("Each target's band (solid: the target, dashed: +- its band) over each pair of "
               "parameters, the others at the best set; shaded where every target is met in "
               "that slice; grey dots: the sampled consistent sets of the whole box projected; "
               "crosses: design points; star: the best set."
               if k > 1 else
               "Each target's normalised residual (prediction - target) / uncertainty over the "
               "parameter; shaded where every target is met.")  # fmt: skip
    doc.figure(path, caption, wide=True)


def region_plot(problem, solution, data: pd.DataFrame, path: Path) -> Path:
    """The consistent-region figure (see the report's caption); returns ``path``."""
    names, k = problem.names, len(problem.names)
    best = np.array([solution.best[n] for n in names])
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    if k == 1:
        fig, ax = plt.subplots(figsize=(6.5, 4.0))
        x = np.linspace(problem.low[0], problem.high[0], 400)[:, None]
        mean, se = problem.predict(x)
        band = problem.band(se)
        for i, q in enumerate(problem.quantities):
            ax.plot(x[:, 0], (mean[:, i] - problem.values[i]) / problem.uncertainties[i],
                    color=colours[i % len(colours)], label=q)  # fmt: skip
        ok = (np.abs(mean - problem.values) <= band).all(axis=1)
        ax.fill_between(x[:, 0], -1, 1, where=ok, color="tab:green", alpha=0.2)
        ax.axhline(1, color="grey", ls=":")
        ax.axhline(-1, color="grey", ls=":")
        ax.axvline(best[0], color="red", ls="--")
        ax.set_xlabel(names[0])
        ax.set_ylabel("(prediction - target) / uncertainty")
        ax.legend(fontsize=8)
    else:
        pairs = list(itertools.combinations(range(k), 2))[:MAX_PAIRS]
        cols = min(3, len(pairs))
        rows = -(-len(pairs) // cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 4.0 * rows), squeeze=False)
        for ax in axes.flat[len(pairs) :]:
            ax.axis("off")
        for ax, (a, b) in zip(axes.flat, pairs, strict=False):
            _pair(ax, problem, solution, data, best, a, b, colours)
        handles = [plt.Line2D([], [], color=colours[i % len(colours)], label=q)
                   for i, q in enumerate(problem.quantities)]  # fmt: skip
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8)
        fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _pair(ax, problem, solution, data, best, a, b, colours) -> None:
    names = problem.names
    xa = np.linspace(problem.low[a], problem.high[a], GRID)
    xb = np.linspace(problem.low[b], problem.high[b], GRID)
    ga, gb = np.meshgrid(xa, xb)
    points = np.tile(best, (ga.size, 1))
    points[:, a], points[:, b] = ga.ravel(), gb.ravel()
    mean, se = problem.predict(points)
    band = problem.band(se)
    ok = (np.abs(mean - problem.values) <= band).all(axis=1).reshape(ga.shape)
    ax.contourf(ga, gb, ok.astype(float), levels=[0.5, 1.5], colors=["tab:green"], alpha=0.25)
    for i in range(len(problem.quantities)):
        c = colours[i % len(colours)]
        f = mean[:, i].reshape(ga.shape)
        t, u = problem.values[i], float(np.median(band[:, i]))
        if f.min() <= t <= f.max():
            ax.contour(ga, gb, f, levels=[t], colors=[c], linewidths=1.5)
        levels = [v for v in (t - u, t + u) if f.min() <= v <= f.max()]
        if levels:
            ax.contour(ga, gb, f, levels=levels, colors=[c], linewidths=1.0, linestyles="--")
    cons = solution.consistent
    if len(cons):
        ax.scatter(cons[names[a]], cons[names[b]], s=2, color="grey", alpha=0.3, lw=0)
    done = data[data["status"] == "done"] if "status" in data else data
    if len(done):
        ax.scatter(done[names[a]], done[names[b]], marker="x", color="black", s=20)
    ax.scatter([best[a]], [best[b]], marker="*", color="red", s=120, zorder=5)
    ax.set_xlabel(names[a])
    ax.set_ylabel(names[b])
    ax.set_xlim(problem.low[a], problem.high[a])
    ax.set_ylim(problem.low[b], problem.high[b])


def _sensitivity(doc, spec, solution, figures: Path) -> None:
    doc.heading("Sensitivities at the best set")
    frame = solution.sensitivities.copy()
    frame["unit"] = [f"{_unit(q)} per unit" for q in frame["quantity"]]
    doc.table(frame.set_index("quantity"), caption=(
        "derivative: of the quantity by the parameter at the best set; range effect: the change "
        "of the quantity from the parameter's low to its high end, the others at the best set; "
        "scaled: derivative x range / uncertainty, the number of uncertainty bands the "
        "parameter sweeps."), formats={"derivative": ".4g", "range_effect": ".4g",
                                        "scaled": ".3g"})  # fmt: skip
    path = figures / "sensitivities.png"
    pivot = frame.pivot(index="parameter", columns="quantity", values="scaled")
    pivot = pivot.loc[[p.name for p in spec.parameters], [t.quantity for t in spec.targets]]
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(pivot.index) * len(pivot.columns) ** 0.5, 3.6))
    pivot.plot.bar(ax=ax, rot=0)
    ax.axhline(0, color="black", lw=0.8)
    ax.set_ylabel("derivative x range / uncertainty")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    doc.figure(path, "Scaled sensitivity of each target to each parameter at the best set.")


def _reach(doc, solution) -> None:
    doc.heading("Reach of the targets")
    doc.table(solution.reach, caption=(
        "The lowest and highest value of each quantity over the box of ranges (surrogates); a "
        "target farther outside that span than its band is unreachable."))  # fmt: skip


def _quality(doc, spec, analysis, confirmation, figures: Path) -> None:
    doc.heading("Surrogate fit quality")
    frame = analysis.quality.copy()
    doc.table(frame, status_column="status", caption=(
        "Per measured quantity: the surrogate, the points it was fitted on, R-sq and R-sq(pred) "
        "(leave one out), the residual and leave-one-out RMS errors (quantity units), the "
        "leave-one-out error over the target's uncertainty (above 1: the surrogate is coarser "
        "than the band it is asked to hit) and the model verdict."),
        formats={"r2": ".4f", "r2_pred": ".4f"})  # fmt: skip
    fitted = {q: f.model for q, f in analysis.fits.items() if f.model is not None}
    if not fitted:
        return
    path = figures / "fit_quality.png"
    n = len(fitted)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.8), squeeze=False)
    for ax, (q, model) in zip(axes.flat, fitted.items(), strict=True):
        from screwdoe.studies._calibration_fit import _predict

        observed = model.data_[q].to_numpy(dtype=float)
        predicted = _predict(model, model.data_)[0]
        ax.scatter(observed, predicted, color="black", s=14, label="design points")
        t = spec.target(q)
        lo, hi = min(observed.min(), t.value), max(observed.max(), t.value)
        ax.plot([lo, hi], [lo, hi], color="grey", lw=0.8)
        ax.axvspan(t.value - t.uncertainty, t.value + t.uncertainty, color="tab:green", alpha=0.2,
                   label="target band")  # fmt: skip
        if confirmation is not None:
            c = confirmation.table.loc[q]
            ax.scatter([c["measured"]], [c["predicted"]], marker="*", color="red", s=120,
                       label="confirmation", zorder=5)  # fmt: skip
        ax.set_xlabel(f"measured {q} [{_unit(q)}]")
        ax.set_ylabel(f"surrogate [{_unit(q)}]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    doc.figure(path, "Surrogate against the bulk tests at the design points, with the target's "
               "band and the confirmation run.", wide=n > 2)  # fmt: skip


def _points(doc, spec, data: pd.DataFrame, confirmation_points: pd.DataFrame) -> None:
    doc.heading("Bulk-test points")
    columns = ["design_index", "point_type", "seed", "status"]
    columns += [p.name for p in spec.parameters]
    for t in spec.targets:
        columns += [t.quantity, f"{t.quantity}_stderr"]
    columns += ["wall_time", "error"]
    for label, frame in (("design", data), ("confirmation", confirmation_points)):
        if not len(frame):
            continue
        shown = frame[[c for c in columns if c in frame]].set_index("design_index")
        doc.table(shown, caption=f"{label} points: parameters, measured quantities (s.e.: a "
                  "heap's flank difference / 2, a shear locus's slope error), "
                  "wall time (s)")  # fmt: skip


def _metadata(doc, spec, plan, data: pd.DataFrame, study_row: dict) -> None:
    from screwdoe.studies._calibration_material import code_commit

    doc.heading("Run metadata")
    s = plan.scaling
    any_inputs = next(iter(plan.inputs.values()))
    rows = {
        "fidelity": spec.fidelity,
        "scaling": s.source,
        "scale": f"{s.scale:.4g} (parcel radius {s.radius * 1e3:.3g} mm)",
        "particle Young's modulus (Pa)": f"{s.youngs_modulus:.4g}",
        "tests": "; ".join(f"{k}: {v}" for k, v in any_inputs["tests"].items()),
        "design": f"{spec.design}, {spec.replicates} replicates, "
                  f"{spec.confirmation_runs} confirmation runs",
        "base material": spec.material["name"],
        "spec hash": spec.spec_hash[:16],
        "commit": code_commit(),
        "machine": f"{platform.node()} ({platform.machine()}, {platform.system()})",
    }  # fmt: skip
    for name, version in sorted(study_row.get("versions", {}).items()):
        rows[f"version: {name}"] = version
    if len(data) and "wall_time" in data and data["wall_time"].notna().any():
        wall = data["wall_time"].dropna()
        rows["wall time per point (s)"] = (f"median {wall.median():.1f}, max {wall.max():.1f}, "
                                           f"total {wall.sum():.0f}")  # fmt: skip
    doc.table(pd.DataFrame({"value": rows}).rename_axis("item"))

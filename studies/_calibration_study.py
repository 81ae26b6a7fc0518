"""A whole calibration: bulk tests over the design, surrogates, inverse problem, confirmation,
material file and report, resumable like a study.

`run_calibration` uses a study's machinery throughout: the run store in the output directory
(`screwdoe.studies._store.RunStore`, bound to the spec's hash), the points' content keys
(`studies._hashing.content_key`), the runner (`studies._runner.run_points`: local pool or Dask,
progress on stderr, a Ctrl-C or SIGTERM keeps every finished point) and the kernel warm-up. A
second call with the same spec runs only what is missing; the fits, the solution and the files
are made again from the store (seconds).

The confirmation runs the bulk tests at the best set (``confirmation_runs`` seeds, averaged) as
points of role "confirmation"; a best set that moves (more points finished) is a new one. The
material file is written once a confirmation has run, and records whether it met the targets.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from screwdoe.studies._calibration_fit import (
    ConfirmationCheck,
    InverseProblem,
    InverseSolution,
    confirm,
    fit_quality,
    fit_quantities,
    solve_inverse,
)
from screwdoe.studies._calibration_plan import (
    CalibrationPlan,
    build,
    plan_calibration,
    point_inputs,
)
from screwdoe.studies._calibration_spec import CalibrationSpec
from screwdoe.studies._campaign import check_planned, package_versions
from screwdoe.studies._hashing import content_key
from screwdoe.studies._runner import PointTask, run_points
from screwdoe.studies._store import PlannedPoint, RunStore

log = logging.getLogger("screwdoe.calibration")

CONFIRMATION_ROLE = "confirmation"
REPORT_FILENAME = "calibration.html"
RECORD_FILENAME = "calibration.json"
CONSISTENT_FILENAME = "consistent.csv"


@dataclass(frozen=True)
class CalibrationAnalysis:
    """The fits of the stored design points and the inverse problem's solution (None, with
    ``error``, when a quantity has no surrogate yet)."""

    data: pd.DataFrame
    fits: dict
    quality: pd.DataFrame
    problem: InverseProblem | None
    solution: InverseSolution | None
    error: str | None = None


@dataclass(frozen=True)
class RefinementRound:
    """One best set and its confirmation: round 0 from the design points, round r > 0 with the
    confirmation runs of rounds 0 .. r - 1 in the fit as well."""

    index: int
    best: dict
    points: int
    confirmation: ConfirmationCheck | None

    def to_dict(self) -> dict:
        c = self.confirmation
        return {"round": self.index, "best": dict(self.best), "points_fitted": self.points,
                "confirmed": None if c is None else c.confirmed,
                "measured": None if c is None else c.table["measured"].to_dict(),
                "text": None if c is None else c.text}  # fmt: skip


@dataclass(frozen=True)
class CalibrationOutcome:
    """What a calibration run produced."""

    out_dir: Path
    report: Path
    material_file: Path | None
    done: int
    failed: int
    analysis: CalibrationAnalysis
    confirmation: ConfirmationCheck | None
    plan: CalibrationPlan
    rounds: tuple[RefinementRound, ...] = ()

    @property
    def calibrated(self) -> bool:
        """A solution that meets the targets and a confirmation that does too."""
        s = self.analysis.solution
        return (s is not None and s.verdict.status != "fail" and self.confirmation is not None
                and self.confirmation.confirmed)  # fmt: skip

    def to_dict(self) -> dict:
        s = self.analysis.solution
        return {
            "out_dir": str(self.out_dir),
            "report": str(self.report),
            "material_file": None if self.material_file is None else str(self.material_file),
            "done": self.done,
            "failed": self.failed,
            "calibrated": self.calibrated,
            "solution": None if s is None else s.to_dict(),
            "analysis_error": self.analysis.error,
            "confirmation": None if self.confirmation is None else self.confirmation.to_dict(),
            "rounds": [r.to_dict() for r in self.rounds],
            "fit_quality": self.analysis.quality.reset_index().to_dict(orient="records"),
            "scaling": self.plan.scaling.to_dict(),
        }


def _default_evaluate():
    from screwdoe.studies._calibration_tests import bulk_test_point

    return bulk_test_point


def run_calibration(spec: CalibrationSpec, out_dir: str | Path, pool, *,
                    evaluate: Callable | None = None,
                    progress: bool = True) -> CalibrationOutcome:  # fmt: skip
    """Run (or resume) a calibration in ``out_dir`` on ``pool`` (LocalPool or DaskPool).

    Parameters
    ----------
    spec : CalibrationSpec
    out_dir : str or Path
        Holds the store, the report, the record and the material file.
    pool : LocalPool or DaskPool
    evaluate : callable, optional
        ``evaluate(inputs) -> PointOutcome``; default the bulk tests
        (`screwdoe.studies._calibration_tests.bulk_test_point`), whose kernels are compiled once per
        machine before the pool starts when numba's cache is cold.
    progress : bool
        Progress on stderr.

    Raises
    ------
    SpecError
        For a spec whose points cannot be planned (before anything runs).
    SpecMismatchError
        When ``out_dir`` holds another study or calibration.
    ValueError
        When ``out_dir`` holds this calibration's results under other point keys.
    """
    real = evaluate is None
    evaluate = evaluate or _default_evaluate()
    out_dir = Path(out_dir)
    plan = plan_calibration(spec)
    log.info("bulk tests at scale %.4g, E %.3g Pa (%s)", plan.scaling.scale,
             plan.scaling.youngs_modulus, plan.scaling.source)  # fmt: skip
    with RunStore(out_dir) as store:
        store.bind_study(spec.name, spec.text, spec.spec_hash, package_versions())
        store.plan(plan.points)
        check_planned(store, plan.points, out_dir, role="design", what="calibration points")
        tasks = [PointTask(p.key, plan.inputs[p.key]) for p in plan.points]
        todo = [t for t in tasks if store.point(t.key)["status"] != "done"]
        log.info("%d calibration points, %d to run, %s", len(tasks), len(todo), pool.describe())
        if real and todo:
            _warm_kernels(pool, todo[0].inputs, progress)
        run_points(store, tasks, evaluate, pool, progress=progress, label="bulk-test points")
        analysis, confirmation, rounds = _solve_and_confirm(spec, plan, store, evaluate, pool,
                                                            progress)  # fmt: skip
        material = None
        if confirmation is not None:
            material = _write_material(spec, plan, analysis, confirmation, out_dir)
        report = _write_outputs(spec, plan, analysis, confirmation, material, store, out_dir,
                                rounds)  # fmt: skip
        counts = store.progress()
    return CalibrationOutcome(out_dir=out_dir, report=report, material_file=material,
                              done=counts.done, failed=counts.failed, analysis=analysis,
                              confirmation=confirmation, plan=plan, rounds=rounds)  # fmt: skip


def _solve_and_confirm(spec, plan, store: RunStore, evaluate, pool, progress: bool):
    """Solve the inverse problem on the design points and confirm the best set; while the
    confirmation misses and ``spec.refinements`` allows, fit again with the confirmation runs
    added (measurements where the surrogates were wrong) and confirm the new best set.

    A resumed run replays the same rounds: each round's data are the design points and the
    confirmation runs of the rounds before it, selected by their keys. It stops early when a
    round's best set is one already confirmed (no new information).

    Returns
    -------
    (CalibrationAnalysis, ConfirmationCheck or None, tuple of RefinementRound)
        The last round's analysis and confirmation, and every round.
    """
    design = store.points_frame("design")
    analysis = analyse(spec, design)
    confirmation, rounds, joined, seen = None, [], [], set()
    for index in range(spec.refinements + 1):
        solution = analysis.solution
        if solution is None or solution.verdict.status == "fail":
            break
        tasks = _confirmation_tasks(spec, plan, solution.best, store)
        label = "confirmation" if index == 0 else f"confirmation, refinement {index}"
        run_points(store, tasks, evaluate, pool, progress=progress, label=label)
        confirmation = _confirmation_from_store(spec, plan, solution, store, analysis.data)
        rounds.append(RefinementRound(index, dict(solution.best), len(analysis.data),
                                      confirmation))  # fmt: skip
        keys = tuple(t.key for t in tasks)
        if confirmation is None or confirmation.confirmed or keys in seen:
            break
        if index == spec.refinements:
            break
        seen.add(keys)
        joined += keys
        confirmations = store.points_frame(CONFIRMATION_ROLE)
        added = confirmations[confirmations["key"].isin(joined)
                              & (confirmations["status"] == "done")]  # fmt: skip
        log.info("refinement %d: the confirmation missed; fitting again with %d confirmation "
                 "runs added", index + 1, len(added))  # fmt: skip
        analysis = analyse(spec, pd.concat([design, added], ignore_index=True))
    return analysis, confirmation, tuple(rounds)


def analyse(spec: CalibrationSpec, data: pd.DataFrame) -> CalibrationAnalysis:
    """Fit every target's quantity over the finished points and solve the inverse problem."""
    fits = fit_quantities(spec, data)
    quality = fit_quality(spec, fits)
    missing = [f"{q}: {fit.error}" for q, fit in fits.items() if fit.model is None]
    if missing:
        error = "no surrogate for " + "; ".join(missing)
        log.warning(error)
        return CalibrationAnalysis(data, fits, quality, None, None, error)
    problem = InverseProblem(spec, {q: fit.model for q, fit in fits.items()})
    solution = solve_inverse(spec, problem, fit_quality_frame=quality)
    return CalibrationAnalysis(data, fits, quality, problem, solution)


def _warm_kernels(pool, inputs, progress: bool) -> None:
    """Compile the bulk tests' kernels once per machine of ``pool`` if the cache is cold."""
    from screwdoe.studies._calibration_tests import warmup_bulk_tests
    from screwdoe.studies._warmup import warm_kernels

    if hasattr(pool, "warm_up"):
        for outcome in pool.warm_up(warm_kernels, inputs, progress, warmup_bulk_tests):
            log.info("kernel warm-up: %s", outcome.to_dict())


def _confirmation_points(spec: CalibrationSpec, plan: CalibrationPlan, best: dict):
    """(key, inputs) of each confirmation run at ``best`` (seeds spec seed, +1, ...)."""
    out = []
    for run in range(spec.confirmation_runs):
        inputs = point_inputs(spec, plan.scaling, best, spec.seed + run)
        out.append((content_key({**inputs, "role": CONFIRMATION_ROLE}), inputs))
    return out


def _confirmation_tasks(spec, plan, best: dict, store: RunStore) -> list[PointTask]:
    """Plan the confirmation runs at ``best`` after the ones already stored."""
    existing = store.keys(role=CONFIRMATION_ROLE)
    planned, tasks = [], []
    for key, inputs in _confirmation_points(spec, plan, best):
        index = existing.index(key) if key in existing else len(existing) + len(planned)
        planned.append(PlannedPoint(key=key, design_index=index, role=CONFIRMATION_ROLE,
                                    coded={}, natural=dict(best), seed=inputs["seed"],
                                    point_type=CONFIRMATION_ROLE))  # fmt: skip
        tasks.append(PointTask(key=key, inputs=inputs))
    store.plan(planned)
    return tasks


def _confirmation_from_store(spec, plan, solution: InverseSolution, store: RunStore,
                             design: pd.DataFrame) -> ConfirmationCheck | None:  # fmt: skip
    """The confirmation check from the stored runs at the best set, once all have finished
    (``design``: the design points, for the repeatability and the points that met the
    targets)."""
    keys = [key for key, _ in _confirmation_points(spec, plan, solution.best)]
    frame = store.points_frame(CONFIRMATION_ROLE)
    rows = frame[frame["key"].isin(keys) & (frame["status"] == "done")] if len(frame) else frame
    if len(rows) < len(keys):
        return None
    measured = {}
    for q in solution.predictions.index:
        values = rows[q].to_numpy(dtype=float)
        if len(values) > 1:
            se = float(values.std(ddof=1) / np.sqrt(len(values)))
        else:
            se = rows[f"{q}_stderr"].iloc[0]
            se = None if se is None or pd.isna(se) else float(se)
        measured[q] = (float(values.mean()), se)
    return confirm(solution, measured, design, runs=len(rows))


def _write_material(spec, plan, analysis: CalibrationAnalysis, confirmation,
                    out_dir: Path) -> Path:  # fmt: skip
    from screwdoe.studies._calibration_material import material_document, write_material

    material = build(spec, analysis.solution.best, "the best set")
    n_points = int((analysis.data["status"] == "done").sum())
    text = material_document(spec, material, analysis.solution, confirmation, plan.scaling,
                             n_points)  # fmt: skip
    return write_material(out_dir / f"{spec.output_name}.toml", text)


def _write_outputs(spec, plan, analysis, confirmation, material, store: RunStore,
                   out_dir: Path, rounds: tuple = ()) -> Path:  # fmt: skip
    """The record (JSON), the consistent samples (CSV) and the report; returns the report."""
    from screwdoe.studies._calibration_report import write_calibration_report

    solution = analysis.solution
    record = {
        "spec": spec.name,
        "scaling": plan.scaling.to_dict(),
        "material_file": None if material is None else str(material),
        "analysis_error": analysis.error,
        "fit_quality": analysis.quality.reset_index().to_dict(orient="records"),
        "solution": None if solution is None else solution.to_dict(),
        "confirmation": None if confirmation is None else confirmation.to_dict(),
        "rounds": [r.to_dict() for r in rounds],
    }
    text = json.dumps(_plain(record), indent=1, allow_nan=False)
    (out_dir / RECORD_FILENAME).write_text(text + "\n", encoding="utf-8")
    if solution is not None:
        solution.consistent.to_csv(out_dir / CONSISTENT_FILENAME, index=False)
    return write_calibration_report(
        spec, plan, analysis, confirmation, material, store.points_frame(CONFIRMATION_ROLE),
        store.study() or {}, out_dir / REPORT_FILENAME, rounds=rounds,
    )  # fmt: skip


def _plain(value):
    """Plain JSON data: numpy scalars as numbers, NaN and infinities as null."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value

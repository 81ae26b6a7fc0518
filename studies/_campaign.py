"""A whole study: design, simulations, fits, optimisation, confirmation, report, surrogates.

`run_study` is resumable: the store in the output directory keeps every finished point, and a
second call (or `--resume` after a kill) runs only what is missing. `rebuild_report` redoes the
analysis and the report from the store alone.

A multi-fidelity study (`[multifidelity]`) runs its design points at the low preset, then the
chosen subset at the high preset (`studies._multifidelity_study`), both in the same store; its
optimum comes from the corrected models and its confirmation runs at the high preset.

Before the first point of a local pool or cluster starts, the solver's kernels are compiled once
per machine if numba's cache is cold (`studies._warmup`), instead of by every worker at once.

The report and the exported surrogates are keyed by what they are made of: the store's rows
(every point's status, responses, errors and times, and the study record), the spec text, the
package versions and the source of the packages that analyse and draw (`studies`, `surrogate`,
`doe`). `run_study` records the key in `DIR/report.key` after writing them, and when a re-run
finds nothing new to run and the same key, it keeps the report and surrogates as they are
instead of drawing them again. The analysis (fits and the optimisation) is kept the same way,
keyed by the design points' rows, the spec, the versions and that source, in the user's own
cache directory (`analysis_cache_path`; never in the results directory, so that a results
directory from elsewhere cannot hand this process a pickle).
"""

from __future__ import annotations

import functools
import hashlib
import logging
import os
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from screwdoe.studies._analysis import StudyAnalysis, analyse
from screwdoe.studies._hashing import content_key
from screwdoe.studies._multifidelity_analysis import corrected_export_refusal
from screwdoe.studies._multifidelity_study import (
    HIGH_ROLE,
    high_spec,
    level_label,
    run_high_stage,
    stored_selection,
)
from screwdoe.studies._plan import plan_study, point_inputs, solver_version
from screwdoe.studies._report import write_report
from screwdoe.studies._resolution import resolution_guard
from screwdoe.studies._runner import PointTask, run_points
from screwdoe.studies._spec import StudySpec, parse_spec
from screwdoe.studies._store import PlannedPoint, RunStore

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger("screwdoe.campaign")

#: the file beside the report that holds the key of the report and surrogates written last
REPORT_KEY_FILENAME = "report.key"


@dataclass(frozen=True)
class StudyOutcome:
    """What a study run produced."""

    out_dir: Path
    report: Path
    done: int
    failed: int
    analysis: StudyAnalysis
    confirmation: object | None

    def to_dict(self) -> dict:
        opt = self.analysis.optimum
        return {
            "out_dir": str(self.out_dir),
            "report": str(self.report),
            "done": self.done,
            "failed": self.failed,
            "optimum": None if opt is None else opt.to_dict(),
        }


def package_versions() -> dict[str, str]:
    """Versions recorded with a study (screwdoe and the numerical stack)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"screwdoe": solver_version()}
    for name in ("numpy", "scipy", "numba", "pandas", "statsmodels", "scikit-learn", "trimesh"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:  # pragma: no cover
            out[name] = "not installed"
    return out


def _default_evaluate():
    from screwdoe.studies._evaluate import simulate_point

    return simulate_point


def run_study(
    spec: StudySpec,
    out_dir: str | Path,
    pool,
    *,
    evaluate: Callable | None = None,
    progress: bool = True,
) -> StudyOutcome:
    """Run (or resume) a study in `out_dir` on `pool` (LocalPool or DaskPool).

    Parameters
    ----------
    spec : StudySpec
    out_dir : str or Path
        Holds the store, the report and the surrogates.
    pool : LocalPool or DaskPool
    evaluate : callable, optional
        `evaluate(inputs) -> PointOutcome`; default the DEM simulation
        (`screwdoe.studies._evaluate.simulate_point`), whose kernels are compiled once per machine
        before the pool starts when numba's cache is cold.
    progress : bool
        Progress on stderr (`screwdoe.studies._progress`).

    Raises
    ------
    SpecError
        For an invalid spec or design point (before anything runs).
    SpecMismatchError
        When `out_dir` holds another study.
    ValueError
        When `out_dir` holds this study's results under other point keys (results of another
        version of the solver or geometry code).
    """
    real_solver = evaluate is None
    evaluate = evaluate or _default_evaluate()
    out_dir = Path(out_dir)
    plan = plan_study(spec)  # validates every point before anything runs
    mf = spec.multifidelity
    for fidelity in (spec.fidelity,) if mf is None else (mf.low, mf.high):
        for flag in resolution_guard(spec, plan, fidelity):
            log.warning(flag.message())
    with RunStore(out_dir) as store:
        store.bind_study(spec.name, spec.text, spec.spec_hash, package_versions())
        store.plan(plan.points)
        check_planned(store, plan.points, out_dir)
        tasks = [PointTask(p.key, plan.inputs[p.key]) for p in plan.points]
        todo = [t for t in tasks if store.point(t.key)["status"] != "done"]
        label = level_label(spec, "low")
        log.info("%d %s, %d to run, %s", len(tasks), label, len(todo), pool.describe())
        if real_solver and todo:
            _warm_kernels(pool, todo[0].inputs, progress)
        ran = run_points(store, tasks, evaluate, pool, progress=progress, label=label)
        if mf is not None:
            more = run_high_stage(spec, plan, store, evaluate, pool, progress=progress)
            ran = _sum_runs(ran, more)
        analysis = _analyse_cached(spec, store, out_dir)
        confirmation = None
        if spec.confirmation and analysis.optimum is not None and analysis.optimum.feasible:
            task = _confirmation_task(spec, analysis, store)
            label = "confirmation" if mf is None else f"confirmation ({mf.high})"
            more = run_points(store, [task], evaluate, pool, progress=progress, label=label)
            ran = _sum_runs(ran, more)
            confirmation = _confirmation_from_store(spec, analysis, store)
        report = _finish(spec, analysis, confirmation, store, out_dir, reuse=_nothing_ran(ran))
        counts = store.progress()
    return StudyOutcome(
        out_dir=out_dir,
        report=report,
        done=counts.done,
        failed=counts.failed,
        analysis=analysis,
        confirmation=confirmation,
    )


def check_planned(store: RunStore, points, out_dir: Path, *, role: str | None = None,
                  what: str = "design points", results: str = "results") -> None:  # fmt: skip
    """Every planned key (of ``role``) is in the store (a row with the same design index but
    another key is kept by `RunStore.plan`: results of other solver or geometry code)."""
    stored = set(store.keys(role=role))
    missing = [p for p in points if p.key not in stored]
    if missing:
        raise ValueError(
            f"{out_dir} holds this study's {results} from another version of the solver or "
            f"geometry code ({len(missing)} of {len(points)} {what} have other keys); "
            "run it into a new --out directory"
        )


def _warm_kernels(pool, inputs, progress: bool) -> None:
    """Compile the kernels once per machine of `pool` if the cache is cold (`warm_kernels`)."""
    from screwdoe.studies._warmup import warm_kernels

    if not hasattr(pool, "warm_up"):
        return
    for outcome in pool.warm_up(warm_kernels, inputs, progress):
        log.info("kernel warm-up: %s", outcome.to_dict())


def _nothing_ran(progress) -> bool:
    return progress.done == 0 and progress.failed == 0


def _sum_runs(a, b):
    from dataclasses import replace

    return replace(a, done=a.done + b.done, failed=a.failed + b.failed)


def rebuild_report(out_dir: str | Path) -> StudyOutcome:
    """Redo the analysis, report and exported surrogates from the store in `out_dir`."""
    out_dir = Path(out_dir)
    with RunStore(out_dir, readonly=True) as store:
        study = store.study()
        if study is None:
            raise ValueError(f"{out_dir} holds no study (empty store)")
        spec = parse_spec(study["spec_text"], source=str(out_dir))
        analysis = analyse(spec, store.points_frame("design"), _high_frame(spec, store))
        confirmation = _confirmation_from_store(spec, analysis, store)
        report = _finish(spec, analysis, confirmation, store, out_dir, reuse=False)
        counts = store.progress()
    return StudyOutcome(
        out_dir=out_dir,
        report=report,
        done=counts.done,
        failed=counts.failed,
        analysis=analysis,
        confirmation=confirmation,
    )


def _high_frame(spec: StudySpec, store: RunStore):
    """The store's high points of a multi-fidelity study, else None."""
    return None if spec.multifidelity is None else store.points_frame(HIGH_ROLE)


def _confirmation_point(spec: StudySpec, analysis: StudyAnalysis) -> tuple[str, dict, dict]:
    """Key, natural settings and simulation inputs of the confirmation run at the optimum (at
    the high preset in a multi-fidelity study)."""
    settings = {k: float(v) for k, v in analysis.optimum.natural.items()}
    at = spec if spec.multifidelity is None else high_spec(spec)
    inputs = point_inputs(at, settings, spec.seed)
    return content_key({**inputs, "role": "confirmation"}), settings, inputs


def _confirmation_task(spec: StudySpec, analysis: StudyAnalysis, store: RunStore) -> PointTask:
    """Plan the confirmation run at the current optimum. An optimum that moved (more design
    points finished since) is a new confirmation point, after the ones already stored."""
    key, settings, inputs = _confirmation_point(spec, analysis)
    existing = store.keys(role="confirmation")
    coded = {k: float(v) for k, v in analysis.optimum.coded.items()}
    store.plan(
        [
            PlannedPoint(
                key=key,
                design_index=existing.index(key) if key in existing else len(existing),
                role="confirmation",
                coded=coded,
                natural=settings,
                seed=spec.seed,
                point_type="confirmation",
            )
        ]
    )
    return PointTask(key=key, inputs=inputs)


def _confirmation_from_store(spec: StudySpec, analysis: StudyAnalysis, store: RunStore):
    """The confirmation table from the stored confirmation run at this optimum, if finished."""
    from screwdoe import surrogate

    if analysis.optimum is None:
        return None
    key = _confirmation_point(spec, analysis)[0]
    frame = store.points_frame("confirmation")
    if not len(frame):
        return None
    rows = frame[(frame["key"] == key) & (frame["status"] == "done")]
    if not len(rows):
        return None
    row = rows.iloc[-1]
    names = list(analysis.optimum.predictions.index)

    def stored(_settings):
        return {name: float(row[name]) for name in names if name in row}

    return surrogate.confirm(analysis.optimum, stored)


def _finish(spec, analysis, confirmation, store, out_dir: Path, *, reuse: bool) -> Path:
    """Write the surrogates and the report, or keep them when `reuse` and their key matches."""
    report = out_dir / "report.html"
    key = report_key(spec, store)
    key_file = out_dir / REPORT_KEY_FILENAME
    if reuse and _current(key_file, key) and report.exists() and (out_dir / "surrogates").is_dir():
        log.info("report and surrogates are current (key %s): kept", key[:12])
        return report
    key_file.unlink(missing_ok=True)  # a report half-written below is never taken as current
    export_surrogates(analysis, out_dir / "surrogates")
    written = write_report(
        spec,
        analysis,
        store.points_frame("design"),
        confirmation,
        store.study() or {},
        out_dir,
        high_points=_high_frame(spec, store),
        selection=stored_selection(store) if spec.multifidelity is not None else None,
        wall_regions=store.wall_regions_frame(None),
        confirmation_key=(
            _confirmation_point(spec, analysis)[0] if confirmation is not None else None
        ),
    )
    key_file.write_text(key + "\n", encoding="utf-8")
    return written


def _current(key_file: Path, key: str) -> bool:
    try:
        return key_file.read_text(encoding="utf-8").strip() == key
    except OSError:
        return False


def report_key(spec: StudySpec, store: RunStore) -> str:
    """Hex SHA-256 of what the report and surrogates are made of.

    Parameters
    ----------
    spec : StudySpec
    store : RunStore
        Its every point row (all roles and statuses, with responses, errors and times) and its
        study record.

    Returns
    -------
    str
        Changes with any stored value, the spec text, a package version or the source of the
        analysis and report code (`analysis_source_digest`).
    """
    digest = hashlib.sha256()
    for part in (
        spec.text,
        content_key(package_versions()),
        analysis_source_digest(),
        content_key({k: str(v) for k, v in (store.study() or {}).items()}),
        store.points_frame(None).sort_values("key").to_csv(index=False),
    ):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def analysis_key(spec: StudySpec, design: pd.DataFrame, high: pd.DataFrame | None = None) -> str:
    """Hex SHA-256 of what `analyse` reads: the design points' rows (and a multi-fidelity
    study's high points'), the spec text, the package versions and the analysis source
    (`analysis_source_digest`)."""
    digest = hashlib.sha256()
    high_rows = "" if high is None or not len(high) else high.sort_values("key").to_csv(index=False)
    for part in (
        spec.text,
        content_key(package_versions()),
        analysis_source_digest(),
        design.sort_values("key").to_csv(index=False),
        high_rows,
    ):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def analysis_cache_path(out_dir: Path) -> Path:
    """Where the analysis of the study in `out_dir` is kept: one file per study directory in
    ``$SCREWDOE_CACHE_DIR/analysis`` or the user's cache directory (``screwdoe/analysis``)."""
    own = os.environ.get("SCREWDOE_CACHE_DIR")
    if own:
        root = Path(own)
    else:
        from screwdoe.solver._kernel_cache import user_cache_root

        root = user_cache_root() / "screwdoe"
    name = hashlib.sha256(str(Path(out_dir).resolve()).encode("utf-8")).hexdigest()[:24]
    return root / "analysis" / f"{name}.pickle"


def _analyse_cached(spec: StudySpec, store: RunStore, out_dir: Path) -> StudyAnalysis:
    """`analyse` of the stored design points, or the kept analysis of the same content."""
    design = store.points_frame("design")
    high = _high_frame(spec, store)
    key = analysis_key(spec, design, high)
    path = analysis_cache_path(out_dir)
    try:
        kept = pickle.loads(path.read_bytes())
        if kept["key"] == key:
            log.info("analysis is current (key %s): kept", key[:12])
            return kept["analysis"]
    except Exception:  # noqa: BLE001 - no usable cache entry: analyse
        pass
    analysis = analyse(spec, design, high)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_bytes(pickle.dumps({"key": key, "analysis": analysis}))
        partial.replace(path)
    except Exception as exc:  # noqa: BLE001 - a cache that cannot be written is only slower
        log.debug("analysis not kept (%s)", exc)
    return analysis


@functools.cache
def analysis_source_digest() -> str:
    """SHA-256 (12 hex digits) of the source of the packages that fit, optimise and draw:
    `studies`, `surrogate` and `doe` (the solver and geometry are in every point's key)."""
    from screwdoe import doe, studies, surrogate
    from screwdoe.solver._kernel_cache import namespace_neutral

    digest = hashlib.sha256()
    for package in (doe, studies, surrogate):
        root = Path(next(iter(package.__path__)))
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root.parent).as_posix().encode())
            digest.update(namespace_neutral(path.read_bytes()))
    return digest.hexdigest()[:12]


#: The file that says why a multi-fidelity study's surrogates directory holds no model.
NOT_EXPORTED_FILENAME = "NOT-EXPORTED.txt"


def export_surrogates(analysis: StudyAnalysis, directory: Path) -> list[Path]:
    """Write every fitted response surface as JSON, C and Structured Text (not those fitted
    with a response transform: model files and generated code evaluate the plain polynomial).

    A multi-fidelity study exports nothing: its corrected models have no model file, and its
    low-level models are not the answer. `NOT_EXPORTED_FILENAME` in `directory` says so.
    """
    from screwdoe.surrogate import ResponseSurface

    directory.mkdir(parents=True, exist_ok=True)
    if analysis.fidelity is not None:
        message = corrected_export_refusal(analysis)
        log.warning("surrogates: %s", message)
        (directory / NOT_EXPORTED_FILENAME).write_text(message + "\n", encoding="utf-8")
        return []
    written = []
    for name, fit in analysis.fits.items():
        if fit.model is None:
            continue
        if getattr(getattr(fit.model, "transform_", None), "active", False):
            log.warning("%s: fitted with a response transform; not exported", name)
            continue
        json_path = directory / f"{name}.json"
        fit.model.save(json_path)
        written.append(json_path)
        if isinstance(fit.model, ResponseSurface):
            for suffix, method in ((".c", fit.model.to_c), (".st", fit.model.to_structured_text)):
                path = directory / f"{name}{suffix}"
                method(path)
                written.append(path)
    return written

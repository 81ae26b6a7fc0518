"""The studies pipeline as Python calls: `run_study` runs (or resumes) a study as
``screwdoe run`` does, and `load_results` reads a study directory back.

Both are thin: they check their arguments, then call the same code as the command line
(`studies._campaign`, `studies._store`), so a study run from Python and one run from the shell
give the same store, report and surrogates, and either can resume the other.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

    from screwdoe.studies._analysis import StudyAnalysis
    from screwdoe.studies._campaign import StudyOutcome
    from screwdoe.studies._spec import StudySpec
    from screwdoe.studies._store import StoreProgress


def run_study(
    spec,
    *,
    out: str | os.PathLike | None = None,
    fidelity: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    evaluate: Callable | None = None,
) -> StudyOutcome:
    """Run a study: design, DEM simulations, fits, optimisation, confirmation and report.

    The study is resumable: `out` keeps every finished point, and a second call with the same
    study and `out` runs only what is missing.

    Parameters
    ----------
    spec : str, path-like or StudySpec
        The study file (TOML), or a study already read (`screwdoe.studies._spec.load_spec`).
    out : str or path-like, optional
        The output directory (store, report, surrogates); default ``results/<study name>``.
    fidelity : {"smoke", "quick", "fine", "paper"}, optional
        Run the study at this preset instead of its own (refused for a multi-fidelity study).
    workers : int, optional
        Local worker processes (default: the cores). Not with `scheduler`.
    scheduler : str, optional
        Address of an existing Dask distributed cluster (``tcp://HOST:PORT``).
    resume : bool
        Require `out` to hold the study already (a resume is also what happens by default
        when `out` holds the same study).
    progress : bool
        Progress on stderr, as the command line shows it.
    evaluate : callable, optional
        ``evaluate(inputs) -> PointOutcome`` instead of the DEM simulation; a module-level
        function, since worker processes import it.

    Returns
    -------
    StudyOutcome
        The output directory, the report's path, the counts of finished and failed points,
        the analysis (fits and optimum) and the confirmation.

    Raises
    ------
    TypeError
        For an argument of the wrong type.
    ValueError
        For a bad value (`SpecError` for the study itself, naming the key, the rule and the
        value), an output directory that holds another study, or `resume` without one.
    FileNotFoundError
        When the study file does not exist.
    """
    from screwdoe.studies._campaign import run_study as run_campaign
    from screwdoe.studies._paths import output_directory
    from screwdoe.studies._runner import DaskPool, LocalPool
    from screwdoe.studies._store import STORE_FILENAME

    spec = _spec_of(spec)
    if fidelity is not None:
        if not isinstance(fidelity, str):
            raise TypeError(f"fidelity must be a preset name (str), got {fidelity!r}")
        spec = spec.with_fidelity(fidelity)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
        raise TypeError(f"workers must be an int >= 1, got {workers!r}")
    if scheduler is not None:
        if workers is not None:
            raise ValueError(
                "workers must not be given with scheduler (the cluster's workers run the "
                f"points), got workers={workers} and scheduler={scheduler!r}"
            )
        if not isinstance(scheduler, str) or not scheduler.startswith(("tcp://", "tls://")):
            raise ValueError(
                f"scheduler must be an address like tcp://HOST:PORT, got {scheduler!r}"
            )
    if evaluate is not None and not callable(evaluate):
        raise TypeError(f"evaluate must be a callable evaluate(inputs) or None, got {evaluate!r}")
    out_dir = output_directory(
        Path("results") / spec.name if out is None else _path("out", out), option="out"
    )
    if resume and not (out_dir / STORE_FILENAME).exists():
        raise ValueError(f"resume needs an existing study in {out_dir}, found no {STORE_FILENAME}")
    pool = DaskPool(scheduler) if scheduler is not None else LocalPool(workers)
    try:
        return run_campaign(spec, out_dir, pool, evaluate=evaluate, progress=progress)
    finally:
        pool.close()


@dataclass(frozen=True)
class StudyResults:
    """A study directory as read back by `load_results`.

    Attributes
    ----------
    out_dir : Path
    spec : StudySpec
        The study as stored with its results.
    points : DataFrame
        One row per finished point (every role: ``design``, ``high`` in a multi-fidelity
        study, ``confirmation``): bookkeeping columns (``key``, ``role``, ``design_index``,
        ``seed``, ``wall_time``, ...), the factors in natural units, and each response with
        its standard error (``<name>``, ``<name>_stderr``).
    progress : StoreProgress
        Counts of all points by status (pending, running, done, failed).
    analysis : StudyAnalysis or None
        The fits of every response (``analysis.fits[name].model``) and the optimum, as the
        report shows them; None when no design point has finished.
    confirmation : screwdoe.surrogate.Confirmation or None
        The confirmation run at the optimum, when it has finished.
    """

    out_dir: Path
    spec: StudySpec
    points: pd.DataFrame
    progress: StoreProgress
    analysis: StudyAnalysis | None
    confirmation: object | None

    @property
    def models(self) -> dict:
        """The model each response's optimum rests on, by response name (a corrected model in
        a multi-fidelity study); only the responses that have one. Empty without analysis."""
        if self.analysis is None:
            return {}
        return {n: m for n, m in self.analysis.driving_models().items() if m is not None}

    def to_dict(self) -> dict:
        opt = None if self.analysis is None else self.analysis.optimum
        return {
            "out_dir": str(self.out_dir),
            "study": self.spec.name,
            "points": len(self.points),
            "progress": self.progress.to_dict(),
            "models": sorted(self.models),
            "optimum": None if opt is None else opt.to_dict(),
        }


def load_results(out_dir: str | os.PathLike, *, analyse: bool = True) -> StudyResults:
    """Read a study directory: its finished points and, from them, its fits and optimum.

    Safe while the study runs (the store is opened read-only). The analysis is the one the
    report shows: deterministic, and kept in the user's cache directory keyed by the stored
    points, so reading a finished study again does not refit it.

    Parameters
    ----------
    out_dir : str or path-like
        A study's output directory (holding ``campaign.sqlite``).
    analyse : bool
        Fit the responses and optimise (default); False reads the points only.

    Returns
    -------
    StudyResults

    Raises
    ------
    TypeError
        When `out_dir` is not a path.
    FileNotFoundError
        When `out_dir` holds no study store.
    ValueError
        When the store holds no study.
    """
    from screwdoe.studies._campaign import _analyse_cached, _confirmation_from_store
    from screwdoe.studies._spec import parse_spec
    from screwdoe.studies._store import STORE_FILENAME, RunStore

    directory = _path("out_dir", out_dir)
    try:
        store = RunStore(directory, readonly=True)
    except FileNotFoundError:
        raise FileNotFoundError(
            f"out_dir must be a study directory holding {STORE_FILENAME}, got {str(directory)!r}"
        ) from None
    with store:
        study = store.study()
        if study is None:
            raise ValueError(f"out_dir must hold a study, got {str(directory)!r} (empty store)")
        spec = parse_spec(study["spec_text"], source=str(directory))
        frame = store.points_frame(None)
        points = frame[frame["status"] == "done"].reset_index(drop=True) if len(frame) else frame
        analysis = confirmation = None
        has_design = len(points) and (points["role"] == "design").any()
        if analyse and has_design:
            analysis = _analyse_cached(spec, store, directory)
            confirmation = _confirmation_from_store(spec, analysis, store)
        progress = store.progress()
    return StudyResults(
        out_dir=directory,
        spec=spec,
        points=points,
        progress=progress,
        analysis=analysis,
        confirmation=confirmation,
    )


def _spec_of(spec) -> StudySpec:
    from screwdoe.studies._spec import StudySpec, load_spec

    if isinstance(spec, StudySpec):
        return spec
    if isinstance(spec, (str, os.PathLike)):
        return load_spec(spec)
    raise TypeError(f"spec must be a study file path or a StudySpec, got {spec!r}")


def _path(name: str, value) -> Path:
    if isinstance(value, (str, os.PathLike)):
        return Path(value)
    raise TypeError(f"{name} must be a path (str or path-like), got {value!r}")

"""`screwdoe run`: a whole study from design to report, resumable."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

NAME = "run"
HELP = "run a study (design, DEM simulations, fits, optimisation, confirmation, report)"

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC.toml", help="study file")
    parser.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output directory (default: results/<study name>)",
    )
    parser.add_argument(
        "--fidelity",
        default=None,
        choices=("smoke", "quick", "fine", "paper"),
        help="override the study's fidelity preset (refused for a multi-fidelity study: "
        "its [multifidelity] levels say it)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the cores)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing Dask distributed cluster",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the study in DIR (also the default when DIR holds the "
        "same study); finished points are kept",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from screwdoe.studies._analysis import study_confirmation_verdict
    from screwdoe.studies._campaign import run_study
    from screwdoe.studies._paths import output_directory
    from screwdoe.studies._spec import load_spec
    from screwdoe.studies._store import STORE_FILENAME
    from screwdoe.studies.commands._pool import make_pool

    spec = load_spec(args.spec)
    if args.fidelity:
        spec = spec.with_fidelity(args.fidelity)
    out = output_directory(
        Path(args.out) if args.out else Path("results") / spec.name, option="--out"
    )
    if args.resume and not (out / STORE_FILENAME).exists():
        raise ValueError(f"--resume needs an existing study in {out}, found no {STORE_FILENAME}")
    pool = make_pool(args.workers, args.scheduler)
    try:
        outcome = run_study(spec, out, pool, progress=not args.no_progress)
    finally:
        pool.close()
    opt = outcome.analysis.optimum
    print(f"study {spec.name}: {outcome.done} points done, {outcome.failed} failed")
    if opt is not None:
        print(opt.message)
    elif outcome.analysis.optimum_error:
        print(f"no optimum: {outcome.analysis.optimum_error}")
    not_predicting = [n for n, v in outcome.analysis.driving_verdicts().items()
                      if v.status == "fail"]  # fmt: skip
    if opt is not None and not_predicting:
        print(f"the optimum rests on models that do not predict: {', '.join(not_predicting)}")
    verdict = study_confirmation_verdict(outcome.analysis, outcome.confirmation)
    if verdict is not None:
        print(verdict.text)
        for goal in verdict.goals:
            print(f"  {goal.statement}")
        for advice in verdict.advice:
            print(f"  next: {advice}")
    print(f"report: {outcome.report}")
    return 0 if outcome.failed == 0 else 1

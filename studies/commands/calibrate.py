"""`screwdoe calibrate`: DEM parameters from measured bulk properties, resumable like a study."""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "calibrate"
HELP = ("calibrate DEM parameters on bulk tests (design, bulk tests, surrogates, least squares, "
        "confirmation, material file, report)")  # fmt: skip


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC.toml", help="calibration file")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output directory (default: results/<calibration name>); a second "
                        "run into the same DIR resumes it")  # fmt: skip
    parser.add_argument("--fidelity", default=None, choices=("smoke", "quick", "fine", "paper"),
                        help="override the calibration's fidelity preset")  # fmt: skip
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="local worker processes (default: the cores)")  # fmt: skip
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="run on an existing Dask distributed cluster")  # fmt: skip
    parser.add_argument("--no-progress", action="store_true", help="no progress output")


def run(args) -> int:
    """Exit status 0 when calibrated and confirmed, 1 when points failed or the targets are not
    met (unreachable, inconsistent, or missed by the confirmation)."""
    from screwdoe.studies._calibration_spec import load_calibration_spec
    from screwdoe.studies._calibration_study import run_calibration
    from screwdoe.studies._paths import output_directory
    from screwdoe.studies.commands._pool import make_pool

    spec = load_calibration_spec(args.spec)
    if args.fidelity:
        spec = spec.with_fidelity(args.fidelity)
    out = output_directory(
        Path(args.out) if args.out else Path("results") / spec.name, option="--out"
    )
    pool = make_pool(args.workers, args.scheduler)
    try:
        outcome = run_calibration(spec, out, pool, progress=not args.no_progress)
    finally:
        pool.close()
    design = int((outcome.analysis.data["status"] == "done").sum())
    print(f"calibration {spec.name}: {design} design points and {outcome.done - design} "
          f"confirmation runs done, {outcome.failed} failed")  # fmt: skip
    solution = outcome.analysis.solution
    if solution is None:
        print(f"no solution: {outcome.analysis.error}")
    else:
        print(solution.verdict.headline)
        for line in solution.verdict.lines:
            print(f"  {line}")
    if outcome.confirmation is not None:
        print(outcome.confirmation.text)
    if outcome.material_file is not None:
        print(f"material: {outcome.material_file}")
    print(f"report: {outcome.report}")
    return 0 if outcome.calibrated and outcome.failed == 0 else 1

"""`screwdoe convergence`: one operating point at three or more resolutions, with evidence of how
far each response still moves with the parcel size (resumable, same store as studies)."""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "convergence"
HELP = "run one conveyor point at a ladder of resolutions and assess convergence per response"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "spec", metavar="SPEC.toml", help="convergence file (a [convergence] table)"
    )
    parser.add_argument(
        "--out", default=None, metavar="DIR", help="output directory (default: results/<name>)"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, default=None, metavar="N", help="local worker processes"
    )
    where.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT", help="an existing Dask cluster"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress output")


def run(args) -> int:
    from screwdoe.studies._convergence_study import load_convergence_spec, run_convergence
    from screwdoe.studies._paths import output_directory
    from screwdoe.studies.commands._pool import make_pool

    spec = load_convergence_spec(args.spec)
    out = output_directory(
        Path(args.out) if args.out else Path("results") / spec.name, option="--out"
    )
    pool = make_pool(args.workers, args.scheduler)
    try:
        outcome = run_convergence(spec, out, pool, progress=not args.no_progress)
    finally:
        pool.close()
    print(outcome.table.to_string(index=False))
    for name, evidence in outcome.evidence.items():
        print(f"{name}: {evidence.verdict.replace('_', ' ')}: {evidence.reason}")
    print(f"report: {out / 'convergence.html'}")
    return 0 if outcome.failed == 0 else 1

"""`screwdoe report`: rebuild the report and exported surrogates from a study's store."""

from __future__ import annotations

import argparse

NAME = "report"
HELP = "rebuild DIR/report.html and DIR/surrogates from the run store"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="study output directory")


def run(args) -> int:
    from screwdoe.studies._campaign import rebuild_report

    outcome = rebuild_report(args.directory)
    print(f"report: {outcome.report}")
    return 0

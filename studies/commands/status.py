"""`screwdoe status`: progress of a study directory, read while the runner writes."""

from __future__ import annotations

import argparse

NAME = "status"
HELP = "show the progress of a study directory (safe while it runs)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="study output directory")


def run(args) -> int:
    from screwdoe.studies._store import RunStore

    with RunStore(args.directory, readonly=True) as store:
        study = store.study()
        progress = store.progress()
        frame = store.points_frame(None)
    name = study["name"] if study else "(no study recorded)"
    design = _counts(frame, "design")
    confirmation = _counts(frame, "confirmation")
    high = _counts(frame, "high")
    extra = ""
    if high.total:
        extra += (
            f"; high fidelity {high.done}/{high.total} done, {high.running} running, "
            f"{high.pending} pending, {high.failed} failed"
        )
    extra += f"; + {confirmation.done} confirmation" if confirmation.done else ""
    print(
        f"study {name}: {design.done}/{design.total} design points done, {design.running} "
        f"running, {design.pending} pending, {design.failed} failed{extra}"
    )
    if len(frame) and frame["wall_time"].notna().any():
        done = frame[frame["status"] == "done"]
        if len(done):
            per_point = done["wall_time"].median()
            remaining = progress.pending + progress.running
            print(
                f"median wall time per point {per_point:.1f} s; "
                f"about {per_point * remaining:.0f} s of simulation left"
            )
    failed = frame[frame["status"] == "failed"] if len(frame) else frame
    for _, row in failed.iterrows():
        print(f"failed: {row['role']} point {row['design_index']}: {row['error']}")
    return 0


def _counts(frame, role: str):
    """Counts by status of the points of one role (the report counts the same way)."""
    from screwdoe.studies._store import STATUSES, StoreProgress

    rows = frame[frame["role"] == role] if len(frame) else frame
    counts = rows["status"].value_counts() if len(rows) else {}
    return StoreProgress(**{s: int(counts.get(s, 0)) for s in STATUSES})

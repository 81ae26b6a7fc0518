"""`screwdoe status`: progress of a study directory, read while the runner writes."""

from __future__ import annotations

import argparse
import time

NAME = "status"
HELP = "show the progress of a study directory (safe while it runs)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="study output directory")


def run(args) -> int:
    from screwdoe.studies._store import RunStore

    with RunStore(args.directory, readonly=True) as store:
        study = store.study()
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
    for line in time_left(frame, time.time()):
        print(line)
    failed = frame[frame["status"] == "failed"] if len(frame) else frame
    for _, row in failed.iterrows():
        print(f"failed: {row['role']} point {row['design_index']}: {row['error']}")
    return 0


#: Point roles in the order a study runs them, with their names in the status lines.
ROLE_NAMES = {"design": "design points", "high": "high-fidelity points",
              "confirmation": "confirmation"}  # fmt: skip


#: Roles whose points are a ladder of resolutions (`screwdoe convergence`): their costs differ
#: by design, so a median of the finished ones says nothing of the next.
LADDER_ROLES = {"convergence"}


def time_left(frame, now: float) -> list[str]:
    """Lines estimating the simulation time left, role by role (a multi-fidelity study's high
    points cost many times its low ones, so one median would mislead): a role's median wall
    time per finished point times its pending and running points; for a role with none
    finished yet, the longest-running point's elapsed time as a lower bound of each pending
    point's (points of one level cost alike). Times are of one worker (divide by the workers
    that run them).

    Parameters
    ----------
    frame : pandas.DataFrame
        `RunStore.points_frame(None)`: role, status, wall_time (s), started (epoch s).
    now : float
        Epoch seconds.
    """
    if not len(frame):
        return []
    lines, total, bound = [], 0.0, False
    roles = list(ROLE_NAMES) + sorted(set(frame["role"]) - set(ROLE_NAMES))
    for role in roles:
        name = ROLE_NAMES.get(role, f"{role} points")
        rows = frame[frame["role"] == role]
        counts = _counts(frame, role)
        left = counts.pending + counts.running
        done = rows[(rows["status"] == "done") & rows["wall_time"].notna()]
        if not left and not len(done):
            continue
        if role in LADDER_ROLES:
            if left:
                lines.append(f"{name}: {len(done)} done, {left} left; each level is finer "
                             "and costlier than the last: no time is estimated")  # fmt: skip
                bound = True
            continue
        if len(done):
            per_point = float(done["wall_time"].median())
            lines.append(f"{name}: median {per_point:.1f} s per point ({len(done)} done); "
                         f"{left} left: about {per_point * left:.0f} s of simulation")  # fmt: skip
            total += per_point * left
            continue
        running = rows[(rows["status"] == "running") & rows["started"].notna()]
        pending = counts.pending
        if len(running):
            elapsed = float(now - running["started"].min())
            lines.append(f"{name}: none finished yet; the longest running has run {elapsed:.0f} "
                         f"s, so at least {elapsed * pending:.0f} s of simulation for the "
                         f"{pending} pending (points of a level cost alike)")  # fmt: skip
            total += elapsed * pending
        else:
            lines.append(f"{name}: none finished or running yet; {left} left, time not known")
        bound = True
    if lines and (total > 0.0 or not bound):
        word = "at least" if bound else "about"
        lines.append(f"in all: {word} {total:.0f} s of simulation left (one worker)")
    return lines


def _counts(frame, role: str):
    """Counts by status of the points of one role (the report counts the same way)."""
    from screwdoe.studies._store import STATUSES, StoreProgress

    rows = frame[frame["role"] == role] if len(frame) else frame
    counts = rows["status"].value_counts() if len(rows) else {}
    return StoreProgress(**{s: int(counts.get(s, 0)) for s in STATUSES})

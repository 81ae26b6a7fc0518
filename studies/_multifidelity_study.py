"""The high stage of a multi-fidelity study: which design points also run at the high fidelity.

A study with `[multifidelity]` runs every design point at the low preset first (role
"design", as any study). Once that stage has finished, the points to run again at the high
preset are chosen by `surrogate.select_high_points`: the subset of the finished design points,
centre included, that is D-optimal for the linear correction model ``high = rho * low + b0 +
b . x`` on the coded design, whatever `multifidelity.delta` says (`selection_delta`): that
criterion also spreads the low values the constant delta and the GP's trend need, and it
spreads the points over every factor, so the linear delta can be tried against the constant
one. Only a constant delta with fewer high points than the linear delta needs (``k + 3``) is
chosen on the constant delta's matrix ``[low, 1]``. The criterion sees the responses only
through the one ``low`` column, so one subset serves every response; it is chosen on the low
values of
``multifidelity.select_on`` (by default the first response), and the choice is recorded in the
store (meta ``multifidelity.selection``) before any high point runs. A resumed study reuses the
recorded subset, so an interrupted high stage runs only its missing points and never moves.

High points are stored with role "high" and the design index of their design point; their
inputs are the design point's at the high preset (same settings, same packing seed), so their
keys differ from the low ones only through the fidelity and resume works across the levels.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from screwdoe.studies._hashing import content_key
from screwdoe.studies._plan import StudyPlan, check_point, point_inputs
from screwdoe.studies._runner import CampaignProgress, PointTask, run_points
from screwdoe.studies._spec import SpecError, StudySpec
from screwdoe.studies._store import RunStore

log = logging.getLogger("screwdoe.multifidelity")

#: Role of the high-fidelity runs of the design points in the store.
HIGH_ROLE = "high"

#: Meta entry of the store that records the high-point selection (JSON).
SELECTION_META = "multifidelity.selection"


@dataclass(frozen=True)
class HighSelection:
    """The design points chosen to run at the high level, as recorded in the store.

    Attributes
    ----------
    design_indices : tuple of int
        Design indices (0-based, the store's) of the chosen points, ascending.
    centre_index : int
        Design index of the centre point among them.
    response : str
        Response whose low values entered the D-criterion.
    log_det, d_efficiency : float
        ``log det(X'X)`` and ``det(X'X)^(1/p) / n`` of ``X = [low, 1, x]`` (linear) or
        ``[low, 1]`` (constant) on the subset (`screwdoe.surrogate.HighPointSelection`).
    n_candidates : int
        Finished low design points the subset was chosen from.
    delta : {"linear", "constant"}
        Correction model whose matrix the criterion used (`selection_delta`; "linear" in
        stores recorded before the constant delta existed).
    """

    design_indices: tuple[int, ...]
    centre_index: int
    response: str
    log_det: float
    d_efficiency: float
    n_candidates: int
    delta: str = "linear"

    def to_dict(self) -> dict:
        """Plain dict, JSON-ready."""
        return {
            "design_indices": list(self.design_indices),
            "centre_index": self.centre_index,
            "response": self.response,
            "log_det": self.log_det,
            "d_efficiency": self.d_efficiency,
            "n_candidates": self.n_candidates,
            "delta": self.delta,
        }

    @classmethod
    def from_dict(cls, data: dict) -> HighSelection:
        """The selection from `to_dict`'s form."""
        return cls(
            design_indices=tuple(int(i) for i in data["design_indices"]),
            centre_index=int(data["centre_index"]),
            response=str(data["response"]),
            log_det=float(data["log_det"]),
            d_efficiency=float(data["d_efficiency"]),
            n_candidates=int(data["n_candidates"]),
            delta=str(data.get("delta", "linear")),
        )


def selection_delta(n_points: int, n_factors: int) -> str:
    """The correction model the high points are chosen D-optimal for: the linear delta
    whenever `n_points` can fit it, whatever `multifidelity.delta` is (see the module
    docstring), else the constant delta (only a constant `multifidelity.delta` accepts fewer
    than ``n_factors + 3`` points)."""
    from screwdoe.surrogate import min_high_points

    return "linear" if n_points >= min_high_points("linear", n_factors) else "constant"


def high_spec(spec: StudySpec) -> StudySpec:
    """The study at its high preset (for the high points' and the confirmation's inputs)."""
    return replace(spec, fidelity=spec.multifidelity.high)


def level_label(spec: StudySpec, level: str) -> str:
    """What the points of a level are, for progress and log lines.

    Parameters
    ----------
    level : {"low", "high"}
    """
    mf = spec.multifidelity
    if mf is None:
        return "design points"
    if level == "low":
        return f"low-fidelity ({mf.low}) design points"
    return f"high-fidelity ({mf.high}) points"


def check_plan(spec: StudySpec, plan: StudyPlan) -> None:
    """The rules of `[multifidelity]` that need the design, before anything runs.

    The design must have a centre point (the high points always include it) and at least
    `high_points` points, and every design point must be valid at the high preset too.

    Raises
    ------
    SpecError
        Naming the field, the rule and the value.
    """
    mf = spec.multifidelity
    k = len(spec.factors)
    n = mf.n_high(k)
    if n > len(plan.points):
        raise SpecError(
            f"multifidelity.high_points must be <= the design's {len(plan.points)} points, got {n}"
        )
    centre = [p for p in plan.points if all(abs(v) < 1e-9 for v in p.coded.values())]
    if not centre:
        raise SpecError(
            "multifidelity needs a design with a centre point (all factors at coded 0; the "
            f"high points always include it), got none in {len(plan.points)} points of "
            f"design type {spec.design['type']!r}"
        )
    high = high_spec(spec)
    names = [f.name for f in spec.factors]
    for position, point in enumerate(plan.points):
        label = ", ".join(f"{name}={point.natural[name]:g}" for name in names)
        check_point(
            point_inputs(high, point.natural, point.seed),
            f"design point {position + 1} ({label}) at multifidelity.high = {mf.high!r}",
        )


def select_high(spec: StudySpec, plan: StudyPlan, low: pd.DataFrame) -> HighSelection:
    """Choose the high points from the finished low design points.

    Parameters
    ----------
    spec : StudySpec
        A multi-fidelity study.
    plan : StudyPlan
    low : pandas.DataFrame
        The store's design points (`RunStore.points_frame("design")`).

    Raises
    ------
    ValueError
        When fewer low points finished with the selection response than the high stage needs,
        or no centre run is among them.
    """
    from screwdoe import surrogate

    mf = spec.multifidelity
    response = mf.select_on
    n = mf.n_high(len(spec.factors))
    done = low[(low["status"] == "done")] if len(low) else low
    if response in done:
        done = done[np.isfinite(done[response].astype(float))]
    else:
        done = done.iloc[:0]
    by_index = {p.design_index: p for p in plan.points}
    indices = [int(i) for i in done["design_index"]]
    if len(indices) < n:
        raise ValueError(
            f"multifidelity.high_points ({n}) needs as many finished low design points with "
            f"{response}, got {len(indices)} of {len(plan.points)}; run the study again to "
            "retry the failed points"
        )
    names = [f.name for f in spec.factors]
    coded = np.array([[by_index[i].coded[name] for name in names] for i in indices], dtype=float)
    if not np.any(np.all(np.abs(coded) < 1e-9, axis=1)):
        raise ValueError(
            f"the high points must include the centre point, got no finished centre run with "
            f"{response} at the low level ({mf.low}); run the study again to retry it"
        )
    values = done[response].to_numpy(dtype=float)
    try:
        target = selection_delta(n, len(names))
        chosen = surrogate.select_high_points(coded, values, n, delta=target, seed=spec.seed)
    except ValueError as exc:
        raise ValueError(f"high points: {exc}") from None
    return HighSelection(
        design_indices=tuple(sorted(indices[i] for i in chosen.indices)),
        centre_index=indices[chosen.centre_index],
        response=response,
        log_det=chosen.log_det,
        d_efficiency=chosen.d_efficiency,
        n_candidates=chosen.n_candidates,
        delta=chosen.delta,
    )


def stored_selection(store: RunStore) -> HighSelection | None:
    """The selection recorded in `store`, or None before the high stage was planned."""
    text = store.meta(SELECTION_META)
    return None if text is None else HighSelection.from_dict(json.loads(text))


def high_points(spec: StudySpec, plan: StudyPlan, selection: HighSelection):
    """The planned high points and their tasks (inputs at the high preset)."""
    high = high_spec(spec)
    by_index = {p.design_index: p for p in plan.points}
    planned, tasks = [], []
    for index in selection.design_indices:
        point = by_index[index]
        inputs = point_inputs(high, point.natural, point.seed)
        key = content_key(inputs)
        planned.append(replace(point, key=key, role=HIGH_ROLE))
        tasks.append(PointTask(key=key, inputs=inputs))
    return planned, tasks


def run_high_stage(
    spec: StudySpec, plan: StudyPlan, store: RunStore, evaluate, pool, *, progress: bool
) -> CampaignProgress:
    """Choose (or reuse) the high points, plan them in `store` and run the missing ones.

    Raises
    ------
    ValueError
        When too few low points finished to choose from (`select_high`), or when `store`
        holds high points of other solver or geometry code.
    """
    selection = stored_selection(store)
    if selection is None:
        selection = select_high(spec, plan, store.points_frame("design"))
        store.set_meta(SELECTION_META, json.dumps(selection.to_dict(), sort_keys=True))
        log.info(
            "high points chosen on the low values of %s: design index %s (D-efficiency %.3g)",
            selection.response,
            ", ".join(str(i) for i in selection.design_indices),
            selection.d_efficiency,
        )
    planned, tasks = high_points(spec, plan, selection)
    store.plan(planned)
    from screwdoe.studies._campaign import check_planned

    check_planned(store, planned, store.path.parent, role=HIGH_ROLE, what="high points",
                  results="high-fidelity results")  # fmt: skip
    todo = [t for t in tasks if store.point(t.key)["status"] != "done"]
    log.info("%d high-fidelity points, %d to run", len(tasks), len(todo))
    return run_points(
        store, tasks, evaluate, pool, progress=progress, label=level_label(spec, "high")
    )


def level_costs(spec: StudySpec, low: pd.DataFrame, high: pd.DataFrame) -> pd.DataFrame:
    """CPU and wall time per finished point of each level, from the store.

    Returns
    -------
    pandas.DataFrame
        Indexed by level ("low", "high"): ``preset``, ``points`` (finished), ``cpu_median``,
        ``cpu_total`` (s; the worker's CPU time per point, NaN where not recorded),
        ``wall_median`` (s) and ``cost_ratio`` (median CPU over the low level's).
    """
    mf = spec.multifidelity
    rows = {}
    for level, preset, frame in (("low", mf.low, low), ("high", mf.high, high)):
        done = frame[frame["status"] == "done"] if len(frame) else frame
        cpu = _column(done, "cpu_time")
        wall = _column(done, "wall_time")
        rows[level] = {
            "preset": preset,
            "points": len(done),
            "cpu_median": float(np.median(cpu)) if len(cpu) else float("nan"),
            "cpu_total": float(np.sum(cpu)) if len(cpu) else float("nan"),
            "wall_median": float(np.median(wall)) if len(wall) else float("nan"),
        }
    out = pd.DataFrame.from_dict(rows, orient="index")
    out["cost_ratio"] = out["cpu_median"] / out.loc["low", "cpu_median"]
    out.index.name = "level"
    return out


def _column(frame: pd.DataFrame, name: str) -> np.ndarray:
    if name not in frame or not len(frame):
        return np.zeros(0)
    values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
    return values[np.isfinite(values)]

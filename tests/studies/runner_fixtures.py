"""Deterministic stand-ins for a conveyor simulation, importable by worker processes."""

import math
import os
import time

from screwdoe.studies._runner import PointOutcome, PointTask
from screwdoe.studies._store import PlannedPoint, RunStore


def quadratic_point(inputs):
    """y = 3 + 2a - b + 0.5ab + seed/1000, after an optional delay (s) and failures."""
    time.sleep(inputs.get("delay", 0.0))
    if inputs.get("fail_marker") and not os.path.exists(inputs["fail_marker"]):
        open(inputs["fail_marker"], "w").close()  # fail once, then succeed
        raise RuntimeError("transient failure")
    if inputs.get("always_fail"):
        raise RuntimeError("solver diverged: NaN in positions")
    a, b = inputs["a"], inputs["b"]
    y = 3 + 2 * a - b + 0.5 * a * b + inputs["seed"] / 1000
    return PointOutcome(
        responses={"y": (y, 0.01 * abs(y)), "z": (math.exp(a), None)},
        record={"inputs": dict(inputs), "pid": os.getpid()},
    )


def plan_grid(store: RunStore, n: int, delay: float = 0.0, **extra):
    """Plan an n-point line of points a in [-1, 1], b = a^2; returns the tasks."""
    tasks, planned = [], []
    for i in range(n):
        a = -1 + 2 * i / max(n - 1, 1)
        inputs = {"a": a, "b": a * a, "seed": i, "delay": delay, **extra}
        key = f"p{i:03d}"
        planned.append(
            PlannedPoint(
                key=key, design_index=i, role="design", coded={"a": a}, natural={"a": a}, seed=i
            )
        )
        tasks.append(PointTask(key=key, inputs=inputs))
    store.plan(planned)
    return tasks


def analytic_conveyor(inputs):
    """A smooth stand-in for the conveyor simulation: 80 % of the theoretical capacity,
    power ~ speed x torque, shear intensity falling with clearance; seed-dependent scatter."""
    import numpy as np

    from screwdoe.geometry import ScrewConveyor

    conveyor = ScrewConveyor(**inputs["geometry"])
    speed = inputs["operating"]["speed_rpm"]
    rng = np.random.default_rng(inputs["seed"])
    capacity = conveyor.theoretical_capacity(speed, 1780.0)
    mass_flow = 0.8 * capacity * (1 + 0.01 * rng.normal())
    clearance_mm = inputs["geometry"]["clearance"] * 1e3
    power = 0.05 * speed * (1 + 2.0 / clearance_mm) * (1 + 0.01 * rng.normal())
    shear = 10 + 40 / clearance_mm + 0.02 * speed + 0.1 * rng.normal()
    return PointOutcome(
        responses={
            "mass_flow": (mass_flow, 0.01 * mass_flow),
            "mass_flow_tph": (3.6 * mass_flow, 0.036 * mass_flow),
            "power": (power, 0.01 * power),
            "shear_intensity": (shear, 0.1),
        },
        record={"theoretical_capacity": capacity},
    )


#: The stand-in's law over the largest parcel diameter d (m): f = F0 + C d^P, exactly.
PARCEL_LAW = {"power": (50.0, 4.0e4, 1.5), "mass_flow": (1.2, -30.0, 1.0)}


def parcel_law_point(inputs):
    """A stand-in whose responses follow `PARCEL_LAW` over the resolved parcel diameter of the
    point's fidelity (no noise; batch-means errors 1e-9 of the value)."""
    from screwdoe.studies._resolution import point_resolution

    d, _ = point_resolution(inputs, inputs["fidelity"])
    responses = {}
    for name, (f0, c, p) in PARCEL_LAW.items():
        value = f0 + c * d**p
        responses[name] = (value, 1e-9 * abs(value))
    return PointOutcome(responses=responses, record={"parcel_diameter": d})


def sleep_for(seconds: float) -> float:
    """A worker task that sleeps (s) and returns its process id."""
    import os
    import time

    time.sleep(seconds)
    return os.getpid()


def sleeping_conveyor(inputs):
    """`analytic_conveyor`, except that every call after the first (marked by the file named in
    the environment variable SCREWDOE_TEST_MARKER) sleeps 300 s first: a study whose second
    point runs long enough to be stopped."""
    marker = os.environ["SCREWDOE_TEST_MARKER"]
    if os.path.exists(marker):
        time.sleep(300.0)
    else:
        open(marker, "w").close()
    return analytic_conveyor(inputs)

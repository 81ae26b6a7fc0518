"""A two-level stand-in for the conveyor simulation with a known correction, and in-process pools.

In coded factors (speed 150..250 rpm, clearance 2..10 mm -> c1, c2 in [-1, 1]) the low level is
a quadratic and the high level is exactly ``RHO * low + DELTA[0] + DELTA[1] c1 + DELTA[2] c2``,
per response, plus a small scatter that depends on the point (settings, seed, fidelity). The
shear intensity's clearance effect changes sign between the levels.
"""

import hashlib
import time
from concurrent.futures import Future
from concurrent.futures import as_completed as _as_completed

import numpy as np

from screwdoe.studies._runner import PointOutcome

LOW, HIGH = "smoke", "quick"
NOISE = 2e-3  # standard deviation of the scatter, response units

#: response -> (low quadratic b0, b1, b2, b11, b22, b12; rho; delta d0, d1, d2)
TRUTH = {
    "mass_flow_tph": ((5.0, 0.6, -0.2, -0.25, -0.1, 0.1), 0.9, (0.8, 0.3, -0.2)),
    "shear_intensity": ((20.0, 3.0, 0.5, 1.0, 0.5, -0.3), 1.2, (-2.0, -0.5, -3.0)),
}

#: A two-factor study (speed, clearance; face-centred CCD with 3 centre points, 11 points) without
#: goals or levels; GOALS adds a target mass flow, a minimum shear intensity and a confirmation.
BASE = """
name = "two-level"
mode = "full"

[geometry]
screw_diameter = "80mm"
shaft_diameter = "27mm"
pitch = "87mm"
clearance = "6mm"
length = "348mm"

[material]
name = "alumina-abrasive"

[operating]
speed_rpm = 200

[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 150
high = 250
unit = "rpm"

[[factors]]
name = "clearance"
field = "geometry.clearance"
low = 2
high = 10
unit = "mm"

[design]
type = "ccd"
alpha = "face"
center = 3

[responses]
mass_flow_tph = { unit = "t/h" }
shear_intensity = { unit = "W/m2" }
"""
GOALS = """
[[goals]]
response = "mass_flow_tph"
goal = "target"
low = 5.0
target = 5.35
high = 5.7

[[goals]]
response = "shear_intensity"
goal = "min"
low = 15.0
high = 25.0

[confirmation]
enabled = true
"""

#: CPU seconds each level burns per point (the high level five times the low one)
CPU_SECONDS = {LOW: 0.004, HIGH: 0.02}


def coded(speed_rpm: float, clearance_m: float) -> tuple[float, float]:
    """Coded (c1, c2) of a point's natural settings."""
    return (speed_rpm - 200.0) / 50.0, (clearance_m * 1e3 - 6.0) / 4.0


def low_value(name: str, c1, c2):
    """The low level of `name`, noise-free."""
    b0, b1, b2, b11, b22, b12 = TRUTH[name][0]
    return b0 + b1 * c1 + b2 * c2 + b11 * c1**2 + b22 * c2**2 + b12 * c1 * c2


def high_value(name: str, c1, c2):
    """The high level of `name`, noise-free: rho * low + delta."""
    _, rho, (d0, d1, d2) = TRUTH[name]
    return rho * low_value(name, c1, c2) + d0 + d1 * c1 + d2 * c2


def two_level_point(inputs):
    """The stand-in: the level's value at the point plus its scatter; burns the level's CPU."""
    fidelity = inputs["fidelity"]
    speed = inputs["operating"]["speed_rpm"]
    clearance = inputs["geometry"]["clearance"]
    c1, c2 = coded(speed, clearance)
    tag = f"{fidelity}|{speed!r}|{clearance!r}|{inputs['seed']}".encode()
    rng = np.random.default_rng(int.from_bytes(hashlib.sha256(tag).digest()[:8], "little"))
    level = high_value if fidelity == HIGH else low_value
    responses = {name: (float(level(name, c1, c2) + NOISE * rng.normal()), NOISE) for name in TRUTH}
    start = time.process_time()
    while time.process_time() - start < CPU_SECONDS[fidelity]:
        pass
    return PointOutcome(responses=responses, record={"fidelity": fidelity})


class InlinePool:
    """Runs each submitted point at once, in this process; records what it ran.

    `interrupt_at` = (fidelity, n): a KeyboardInterrupt (as Ctrl-C) when the (n+1)-th point of
    that fidelity is submitted, after n of them ran.
    """

    def __init__(self, interrupt_at: tuple[str, int] | None = None):
        self.submitted: list[dict] = []
        self.interrupt_at = interrupt_at

    def capacity(self) -> int:
        return 1

    def submit(self, fn, *args):
        task = args[-1]
        if self.interrupt_at is not None:
            fidelity, n = self.interrupt_at
            ran = sum(1 for t in self.submitted if t["fidelity"] == fidelity)
            if task.inputs["fidelity"] == fidelity and ran == n:
                raise KeyboardInterrupt
        self.submitted.append(dict(task.inputs))
        future = Future()
        try:
            future.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 - a point's failure goes back as the pool's would
            future.set_exception(exc)
        return future

    def as_completed(self, futures):
        return _as_completed(futures)

    def close(self, cancel: bool = False) -> None:
        pass

    def describe(self) -> str:
        return "in-process pool"

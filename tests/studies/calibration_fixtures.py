"""An analytic stand-in for the bulk tests of a calibration, importable by worker processes.

`analytic_bulk_tests` reads the point's parameters from its material overrides (friction,
rolling friction) and returns smooth, non-polynomial laws of them with a small seeded scatter,
in the shape `screwdoe.studies._calibration_tests.bulk_test_point` returns.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from screwdoe.studies._runner import PointOutcome

#: Scatter of each quantity (one standard deviation), in its unit.
NOISE = {"angle_of_repose_deg": 0.05, "bulk_density": 0.5, "friction_angle_deg": 0.05}


def laws(friction: float, rolling: float) -> dict[str, float]:
    """The stand-in's noiseless quantities at particle friction ``friction`` and rolling
    friction ``rolling``: the angle of repose (deg) and the shear friction angle (deg) rise with
    both, the bulk density (kg/m3) falls with both."""
    return {
        "angle_of_repose_deg": 18.0 + 22.0 * (1.0 - math.exp(-2.5 * friction))
        + 20.0 * rolling / (rolling + 0.3),
        "bulk_density": 1980.0 * (0.64 - 0.06 * friction - 0.05 * rolling / (rolling + 0.2)),
        "friction_angle_deg": 15.0 + 25.0 * friction**0.7 + 8.0 * rolling,
    }  # fmt: skip


def analytic_bulk_tests(inputs):
    """The stand-in point: `laws` at the point's overrides plus seeded scatter (`NOISE`)."""
    overrides = inputs["material"]["overrides"]
    truth = laws(overrides["friction"], overrides["rolling_friction"])
    tag = repr((sorted(overrides.items()), inputs["seed"])).encode()
    rng = np.random.default_rng(int.from_bytes(hashlib.sha256(tag).digest()[:8], "little"))
    responses = {q: (truth[q] + NOISE[q] * rng.normal(), NOISE[q]) for q in inputs["quantities"]}
    return PointOutcome(responses=responses, record={"truth": truth})


class CountingPool:
    """Runs each submitted point at once, in this process, and counts them; raises
    KeyboardInterrupt (as Ctrl-C) when the (n+1)-th point is submitted if ``interrupt_after``
    is n."""

    def __init__(self, interrupt_after: int | None = None):
        from multifidelity_fixtures import InlinePool

        self._inline = InlinePool()
        self.interrupt_after = interrupt_after

    @property
    def submitted(self) -> list[dict]:
        return self._inline.submitted

    def capacity(self) -> int:
        return 1

    def submit(self, fn, *args):
        if self.interrupt_after is not None and len(self.submitted) == self.interrupt_after:
            raise KeyboardInterrupt
        return self._inline.submit(fn, *args)

    def as_completed(self, futures):
        return self._inline.as_completed(futures)

    def close(self, cancel: bool = False) -> None:
        pass

    def describe(self) -> str:
        return "in-process counting pool"


def spec_text(targets: dict, *, uncertainties=None, points: int = 16, replicates: int = 2,
              extra: str = "", parameters: str | None = None) -> str:  # fmt: skip
    """A two-parameter calibration file (friction 0.1-0.9, rolling friction of both pairs
    0.05-0.6) for the stand-in, with ``targets`` (quantity -> value)."""
    uncertainties = {**DEFAULT_UNCERTAINTIES, **(uncertainties or {})}
    blocks = "".join(
        f'[[targets]]\nquantity = "{q}"\nvalue = {v!r}\nuncertainty = {uncertainties[q]!r}\n'
        f'source = "stand-in"\n\n'
        for q, v in targets.items()
    )
    parameters = PARAMETERS if parameters is None else parameters
    return (
        f'name = "stand-in-calibration"\nfidelity = "smoke"\nseed = 0\n'
        f"replicates = {replicates}\n{extra}\n"
        '[material]\nname = "limestone-powder"\n\n'
        "[scaling]\nscale = 1.0\nyoungs_modulus = 6.5e7\n\n"
        f'{blocks}{parameters}\n[design]\ntype = "lhs"\npoints = {points}\n'
    )


DEFAULT_UNCERTAINTIES = {
    "angle_of_repose_deg": 1.0,
    "bulk_density": 15.0,
    "friction_angle_deg": 1.0,
}

PARAMETERS = """[[parameters]]
name = "friction"
low = 0.1
high = 0.9

[[parameters]]
name = "rolling_friction"
field = ["rolling_friction", "wall_rolling_friction"]
low = 0.05
high = 0.6
"""

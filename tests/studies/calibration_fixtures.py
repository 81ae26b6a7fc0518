"""An analytic stand-in for the bulk tests of a calibration, importable by worker processes.

`analytic_bulk_tests` reads the point's parameters from its material overrides (friction,
rolling friction) and returns smooth, non-polynomial laws of them with a small seeded scatter,
in the shape `studies._calibration_tests.bulk_test_point` returns.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from studies._runner import PointOutcome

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

"""Slow: the conveyor's responses do not depend on how the scenario is set up.

Seed 004's centre point (77.5 mm screw, 6 mm clearance, 200 rpm, 1 m), fed from the hopper, at
quick:

* doubling the hopper head beyond its default (two housing diameters) changes mass flow and
  torque by less than 5 %;
* the truncated run (4 pitches, the developed pitches scaled to the length) and the whole 1 m
  screw agree on power;
* the torque per pitch of the whole screw's developed pitches and of a periodic section at their
  measured fill agree within 15 % (mode consistency).

Run with ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s`` on this file; the figures go to
docs/validation.md.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from geometry import Hopper, ScrewConveyor
from solver import _fidelity
from solver.conveyor import simulate_conveyor

pytestmark = pytest.mark.slow

CENTRE = ScrewConveyor(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=1.0
)
SEEDS = (0, 1, 2)


def _run(**kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(CENTRE, "alumina-abrasive", speed_rpm=200.0, **kwargs)


def _pitch_torques(result) -> np.ndarray:
    cells = result.wall_regions
    return cells.groupby("pitch")["torque"].sum().sort_index().to_numpy()


@pytest.fixture(scope="module")
def truncated():
    return [_run(mode="full", inlet="hopper", fidelity="quick", seed=s) for s in SEEDS]


@pytest.fixture(scope="module")
def whole():
    preset = dataclasses.replace(_fidelity.get("quick"), name="quick-whole", max_pitches=None)
    return _run(mode="full", inlet="hopper", fidelity=preset, seed=0)


def test_doubling_the_hopper_head_changes_flow_and_torque_by_less_than_5_percent(truncated):
    inner = CENTRE.housing_inner_diameter
    doubled = [
        _run(
            mode="full",
            inlet="hopper",
            hopper=Hopper(head=4 * inner, ledge=None),
            fidelity="quick",
            seed=s,
        )  # fmt: skip
        for s in SEEDS
    ]
    for response in ("mass_flow", "torque"):
        base = np.mean([getattr(r, response) for r in truncated])
        high = np.mean([getattr(r, response) for r in doubled])
        print(
            f"{response}: head 2 D {base:.4g}, head 4 D {high:.4g}, change {high / base - 1:+.1%}"
        )
        assert abs(high / base - 1.0) < 0.05, response


def test_the_truncated_run_gives_the_whole_screws_power(truncated, whole):
    power = np.mean([r.power for r in truncated])
    factor = truncated[0].revolutions["length_factor"].mean()
    pitches = np.round(_pitch_torques(whole), 3).tolist()
    print(
        f"power: truncated {power:.4g} W (x{factor:.3g} from 4 pitches), whole "
        f"{whole.power:.4g} +- {whole.power_stderr:.2g} W; pitch torques {pitches} N m"
    )
    print(
        f"shear intensity: truncated {np.mean([r.shear_intensity for r in truncated]):.4g}, "
        f"whole {whole.shear_intensity:.4g} W/m2"
    )
    assert power == pytest.approx(whole.power, rel=0.15)


def test_developed_pitches_and_a_periodic_section_at_their_fill_agree(whole):
    torques = _pitch_torques(whole)
    fills = np.asarray(whole.details["pitch_fill"])
    developed = slice(3, len(torques) - 3)  # clear of the hopper's pitches and the outlet
    fill = float(fills[developed].mean())
    periodic = _run(mode="periodic", fill_level=fill, fidelity="quick", seed=0)
    per_pitch = periodic.torque / len(periodic.details["pitch_fill"])
    developed_torque = float(torques[developed].mean())
    print(f"fill of the developed pitches {fill:.3f} (periodic reached "
          f"{periodic.fill_fraction:.3f}); torque per pitch: whole screw {developed_torque:.4g}, "
          f"periodic {per_pitch:.4g} N m")  # fmt: skip
    assert per_pitch == pytest.approx(developed_torque, rel=0.15)

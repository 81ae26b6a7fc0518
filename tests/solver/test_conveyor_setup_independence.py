"""Slow: the conveyor's responses do not depend on how the scenario is set up.

Seed 004's screw (77.5 mm, 200 rpm, 1 m) fed from the hopper, at quick:

* doubling the hopper head beyond its default (two housing diameters) changes mass flow and
  the simulated torque by less than 5 %, at seed 004's 10 mm axial clearance, where quick's
  9 mm parcels fit the gap (at the centre point's 6 mm they are pinched at the opening, and
  the torque is set by those events: docs/validation.md);
* a truncated run of 8 pitches (the pitches beyond at the last conveying pitch's torque) gives
  the whole 1 m screw's power within 15 % (4 pitches do not: the inlet's stress is still
  decaying there; the figure is printed);
* the torque per pitch of the whole screw's developed pitches and of a periodic section at their
  measured fill agree within 15 % (mode consistency), at the centre point.

Run with ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s`` on this file; the figures go to
docs/validation.md.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from screwdoe.geometry import Hopper, ScrewConveyor
from screwdoe.solver import _fidelity
from screwdoe.solver.conveyor import simulate_conveyor

pytestmark = pytest.mark.slow

CENTRE = ScrewConveyor(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=1.0
)
SEEDS = (0, 1, 2)


def _run(conveyor=CENTRE, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(conveyor, "alumina-abrasive", speed_rpm=200.0, **kwargs)


def _pitch_torques(result) -> np.ndarray:
    cells = result.wall_regions
    return cells.groupby("pitch")["torque"].sum().sort_index().to_numpy()


def _truncated(pitches: int, seed: int = 0, conveyor=CENTRE, **kwargs):
    preset = dataclasses.replace(
        _fidelity.get("quick"), name=f"quick-{pitches}-pitches", max_pitches=pitches
    )
    return _run(mode="full", inlet="hopper", fidelity=preset, seed=seed, conveyor=conveyor,
                **kwargs)  # fmt: skip


@pytest.fixture(scope="module")
def whole():
    preset = dataclasses.replace(_fidelity.get("quick"), name="quick-whole", max_pitches=None)
    return _run(mode="full", inlet="hopper", fidelity=preset, seed=0)


def test_doubling_the_hopper_head_changes_flow_and_torque_by_less_than_5_percent():
    wide = dataclasses.replace(CENTRE, clearance=0.010)  # seed 004's axial point
    inner = wide.housing_inner_diameter
    runs = {
        head: [_truncated(4, s, conveyor=wide, hopper=Hopper(head=head * inner, ledge=None))
               for s in SEEDS]
        for head in (2, 4)
    }  # fmt: skip
    assert all(r.parameters["clearance_resolved"] for rs in runs.values() for r in rs)
    changes = {}
    for name, value in (
        ("mass_flow", lambda r: r.mass_flow),
        ("simulated torque", lambda r: r.wall_regions["torque"].sum()),
    ):
        base, high = (np.mean([value(r) for r in runs[h]]) for h in (2, 4))
        spread = np.std([value(r) for r in runs[2]], ddof=1)
        print(f"{name}: head 2 D {base:.4g} (seed spread {spread:.2g}), head 4 D {high:.4g}, "
              f"change {high / base - 1:+.1%}")  # fmt: skip
        changes[name] = high / base - 1.0
    for name, change in changes.items():  # both figures are printed before either is judged
        assert abs(change) < 0.05, name


def test_a_truncated_run_of_8_pitches_gives_the_whole_screws_power(whole):
    runs = {n: _truncated(n) for n in (4, 8)}
    pitches = np.round(_pitch_torques(whole), 3).tolist()
    print(f"whole: {whole.power:.4g} +- {whole.power_stderr:.2g} W, shear intensity "
          f"{whole.shear_intensity:.4g} W/m2; pitch torques {pitches} N m")  # fmt: skip
    for n, r in runs.items():
        print(f"{n} pitches: {r.power:.4g} +- {r.power_stderr:.2g} W "
              f"({r.power / whole.power - 1:+.1%}), shear intensity {r.shear_intensity:.4g} "
              f"W/m2, developing ratio {r.details['torque_developing_ratio']:.3g}, pitch "
              f"torques {np.round(_pitch_torques(r), 3).tolist()}")  # fmt: skip
    assert runs[8].power == pytest.approx(whole.power, rel=0.15)


def test_developed_pitches_and_a_periodic_section_at_their_fill_agree(whole):
    torques = _pitch_torques(whole)
    fills = np.asarray(whole.details["pitch_fill"])
    developed = slice(3, len(torques) - 3)  # clear of the hopper's pitches and the outlet
    fill = float(fills[developed].mean())
    # a 2-pitch periodic section of the same screw (a copy 2 pitches long: the pour of a
    # periodic run meshes and fills the conveyor it is given, and the whole 1 m is 12 pitches)
    section = dataclasses.replace(CENTRE, length=2 * CENTRE.pitch)
    periodic = _run(section, mode="periodic", fill_level=fill, fidelity="quick", seed=0, pitches=2)
    per_pitch = periodic.torque / len(periodic.details["pitch_fill"])
    developed_torque = float(torques[developed].mean())
    print(f"fill of the developed pitches {fill:.3f} (periodic reached "
          f"{periodic.fill_fraction:.3f}); torque per pitch: whole screw {developed_torque:.4g}, "
          f"periodic {per_pitch:.4g} N m")  # fmt: skip
    assert per_pitch == pytest.approx(developed_torque, rel=0.15)

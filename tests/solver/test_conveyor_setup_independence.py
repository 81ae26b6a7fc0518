"""Slow: the conveyor's responses do not depend on how the scenario is set up.

Seed 004's screw (77.5 mm, 200 rpm, 1 m) fed from the hopper, at quick:

* doubling the hopper head beyond its default (two housing diameters) changes mass flow and
  the simulated torque by less than 5 %, at seed 004's 10 mm axial clearance, where quick's
  9 mm parcels fit the gap (at the centre point's 6 mm they are pinched at the opening, and
  the torque is set by those events: docs/validation.md);
* a truncated run of 8 pitches (the pitches beyond at the first conveying pitch's torque) gives
  the whole 1 m screw's power within 15 % (4 pitches hold no level stretch between the inlet
  and the outlet region; the figure is printed);
* the torque per pitch of the whole screw's developed pitches and of a periodic section at their
  measured fill agree within 15 % (mode consistency), at the centre point.

The whole screw is compared over its last revolutions of a fixed-length run (see
``WHOLE_REVOLUTIONS``).

Run with ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s`` on this file; the figures go to
docs/validation.md.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from screwdoe.geometry import Hopper, ScrewConveyor
from screwdoe.solver import _fidelity, _steady_state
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


def _truncated(pitches: int, seed: int = 0, conveyor=CENTRE, **kwargs):
    preset = dataclasses.replace(
        _fidelity.get("quick"), name=f"quick-{pitches}-pitches", max_pitches=pitches
    )
    return _run(mode="full", inlet="hopper", fidelity=preset, seed=seed, conveyor=conveyor,
                **kwargs)  # fmt: skip


#: The whole 1 m screw fills from the hopper for about 32 revolutions from the default start
#: (fill 0.45; seed 1, docs/validation.md, "Session 13"); MSER looks for the steady window in
#: the first half of a run only, so the whole screw runs a fixed WHOLE_REVOLUTIONS and its last
#: STEADY_REVOLUTIONS, checked for balance, are its steady state. Seed 0 jammed at 30
#: revolutions (45 % overlap at the opening's edge).
WHOLE_REVOLUTIONS = 40
STEADY_REVOLUTIONS = 8
WHOLE_SEED = 1


def _steady_revolutions(result):
    """The last STEADY_REVOLUTIONS of a fixed-length run; fails if their hold-up still changes
    (the mass balance of the steady-state rule)."""
    last = result.revolutions.iloc[-STEADY_REVOLUTIONS:]
    conveyed = last["mass_flow"].to_numpy() * (60.0 / 200.0)
    assert not _steady_state.accumulating(last["holdup_mass"].to_numpy(), conveyed), (
        f"the hold-up of the {result.parameters.get('simulated_length')} m run still changes "
        "over its last revolutions"
    )
    return last


@pytest.fixture(scope="module")
def whole():
    """(result, its steady revolutions) of the whole screw."""
    preset = dataclasses.replace(_fidelity.get("quick"), name="quick-whole", max_pitches=None)
    result = _run(mode="full", inlet="hopper", fidelity=preset, seed=WHOLE_SEED,
                  duration=WHOLE_REVOLUTIONS * 60.0 / 200.0)  # fmt: skip
    return result, _steady_revolutions(result)


def _window_pitch_torques(revolutions) -> np.ndarray:
    cols = [c for c in revolutions if c.startswith("torque_pitch_")]
    cols.sort(key=lambda c: int(c.rsplit("_", 1)[1]))
    return revolutions[cols].mean().to_numpy()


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
    result, last = whole
    power = float(last["power"].mean())
    stderr = float(last["power"].std(ddof=1)) / np.sqrt(len(last))
    # the truncated runs the same way: the last revolutions of 40 (8 pitches fill for about 20),
    # each revolution's power already scaled to the whole length
    duration = WHOLE_REVOLUTIONS * 60.0 / 200.0
    runs = {n: _steady_revolutions(_truncated(n, seed=WHOLE_SEED, duration=duration))
            for n in (4, 8)}  # fmt: skip
    pitches = np.round(_window_pitch_torques(last), 3).tolist()
    print(f"whole, last {len(last)} revolutions: {power:.4g} +- {stderr:.2g} W, mass flow "
          f"{last['mass_flow'].mean():.4g} kg/s; pitch torques {pitches} N m")  # fmt: skip
    powers = {}
    for n, rev in runs.items():
        powers[n] = float(rev["power"].mean())
        print(f"{n} pitches: {powers[n]:.4g} W ({powers[n] / power - 1:+.1%}), mass flow "
              f"{rev['mass_flow'].mean():.4g} kg/s, pitch torques "
              f"{np.round(_window_pitch_torques(rev), 3).tolist()}")  # fmt: skip
    assert powers[8] == pytest.approx(power, rel=0.15)


def test_developed_pitches_and_a_periodic_section_at_their_fill_agree(whole):
    result, last = whole
    torques = _window_pitch_torques(last)
    holdup = last[[f"holdup_pitch_{k}" for k in range(len(torques))]].mean().to_numpy()
    developed = slice(3, len(torques) - 3)  # clear of the hopper's pitches and the outlet
    # each whole pitch's fill as the result reports it (its length's share of the free volume,
    # at bulk density; the 1 m screw is 12.12 pitches)
    pitch_volume = CENTRE.pitch / CENTRE.length * result.details["free_volume"]
    fill = float(holdup[developed].mean() / (pitch_volume * result.details["bulk_density"]))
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

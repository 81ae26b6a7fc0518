"""Slow: seed 002 and seed 004 trends with the poured periodic fill and the hopper inlet.

* Seed 002 (limestone, 160 mm screw, periodic section of two pitches as the seed ran it, quick):
  DEM drive power next to DIN 15262's estimate at the standard's design fill (15-45 %) and
  three speeds, every ratio inside the documented plausibility band; at seed 002's 95 % the
  ratio is higher than at 30 %.
* Seed 002 mode consistency: the torque per pitch of a hopper-fed whole screw's developed
  pitches (ten pitches, 0.75 m) and of a periodic section at their measured fill agree within
  15 %.
* Seed 004 clearance (alumina, the centre point's screw at 200 rpm): with parcels that fit the
  smaller gap (3.9 mm, 0.8 of 4.86 mm), a smaller clearance raises power and shear intensity.
  A periodic section at equal fill: full mode at this parcel size would need about 36,000
  particles per point.

Run with ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s`` on this file; the figures go to
docs/validation.md.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from screwdoe.geometry import POWER_PLAUSIBILITY_BAND, ScrewConveyor
from screwdoe.solver import _fidelity
from screwdoe.solver.conveyor import simulate_conveyor

pytestmark = pytest.mark.slow

SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.15
)


def _quiet(conveyor, material, speed_rpm, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(conveyor, material, speed_rpm=speed_rpm, **kwargs)


def _pitch_torques(result) -> np.ndarray:
    return result.wall_regions.groupby("pitch")["torque"].sum().sort_index().to_numpy()


#: DIN 15262 sizes conveyors at the design fill, about 15-45 % of the channel
DESIGN_FILL_CASES = ((40.0, 0.15), (40.0, 0.3), (40.0, 0.45), (20.0, 0.3), (60.0, 0.3))


def _seed_002_periodic(speed_rpm, fill):
    res = _quiet(SEED_002, "limestone-powder", speed_rpm, fill_level=fill, mode="periodic",
                 fidelity="quick", seed=0)  # fmt: skip
    print(f"seed 002 {speed_rpm:g} rpm, fill {fill:g} asked / {res.fill_fraction:.3f} reached: "
          f"mass flow {res.mass_flow:.4g} kg/s, DEM {res.power:.4g} +- {res.power_stderr:.2g} W, "
          f"DIN {res.power_standard:.4g} W, DEM / DIN material terms "
          f"{res.power_standard_ratio:.3g}")  # fmt: skip
    return res


@pytest.fixture(scope="module")
def design_fill():
    return {case: _seed_002_periodic(*case) for case in DESIGN_FILL_CASES}


def test_seed_002_dem_power_is_inside_the_din_15262_band_at_the_design_fill(design_fill):
    lo, hi = POWER_PLAUSIBILITY_BAND
    for case, res in design_fill.items():
        assert lo <= res.power_standard_ratio <= hi, case


def test_seed_002_an_overfilled_screw_takes_more_power_than_the_standard_says(design_fill):
    """Above the design fill the bed presses on the housing's top and is sheared over the
    shaft: the DEM power per DIN's estimate rises (seed 002 ran at 95 %)."""
    overfilled = _seed_002_periodic(40.0, 0.95)
    assert overfilled.power_standard_ratio > design_fill[(40.0, 0.3)].power_standard_ratio


def test_seed_002_developed_pitches_and_a_periodic_section_at_their_fill_agree():
    screw = dataclasses.replace(SEED_002, length=10 * SEED_002.pitch)
    whole_preset = dataclasses.replace(_fidelity.get("quick"), name="quick-whole", max_pitches=None)
    whole = _quiet(screw, "limestone-powder", 40.0, mode="full", inlet="hopper",
                   fidelity=whole_preset, seed=0)  # fmt: skip
    torques = _pitch_torques(whole)
    fills = np.asarray(whole.details["pitch_fill"])
    developed = slice(3, len(torques) - 3)  # clear of the hopper's pitches and the outlet
    fill = float(fills[developed].mean())
    periodic = _quiet(SEED_002, "limestone-powder", 40.0, mode="periodic", fill_level=fill,
                      fidelity="quick", seed=0)  # fmt: skip
    per_pitch = periodic.torque / len(periodic.details["pitch_fill"])
    developed_torque = float(torques[developed].mean())
    print(f"seed 002 whole screw: mass flow {whole.mass_flow:.4g} kg/s, pitch fills "
          f"{np.round(fills, 3).tolist()}, pitch torques {np.round(torques, 3).tolist()} N m; "
          f"periodic at fill {fill:.3f} (reached {periodic.fill_fraction:.3f}): "
          f"{per_pitch:.4g} N m per pitch against {developed_torque:.4g}")  # fmt: skip
    assert per_pitch == pytest.approx(developed_torque, rel=0.15)


def _seed_004(clearance: float) -> ScrewConveyor:
    return ScrewConveyor(screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825,
                         clearance=clearance, length=0.0825)  # fmt: skip


#: fine's numerics at parcels of 0.8 of seed 004's 4.86 mm factorial clearance, for both gaps
GAP_PARCELS = _fidelity.derive("fine", parcel_diameter=0.8 * 0.00486)


def test_seed_004_a_smaller_clearance_raises_power_and_shear_intensity():
    runs = {}
    for clearance in (0.00486, 0.00714):  # seed 004's factorial levels
        runs[clearance] = [
            _quiet(
                _seed_004(clearance),
                "alumina-abrasive",
                200.0,
                mode="periodic",
                fill_level=0.6,
                fidelity=GAP_PARCELS,
                seed=s,
            )  # fmt: skip
            for s in (0, 1)
        ]
    summary = {
        c: {name: np.mean([getattr(r, name) for r in rs])
            for name in ("power", "shear_intensity", "mass_flow", "fill_fraction")}
        for c, rs in runs.items()
    }  # fmt: skip
    for c, row in summary.items():
        assert all(r.parameters["clearance_resolved"] for r in runs[c])
        print(f"seed 004 clearance {1e3 * c:.2f} mm: "
              + ", ".join(f"{k} {v:.4g}" for k, v in row.items()))  # fmt: skip
    narrow, wide = summary[0.00486], summary[0.00714]
    assert narrow["power"] > wide["power"]
    assert narrow["shear_intensity"] > wide["shear_intensity"]

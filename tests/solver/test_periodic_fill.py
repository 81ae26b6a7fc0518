"""The periodic fill (solver._periodic_fill): the bed is poured with the material's friction to
the mass fill x free volume x bulk density, packs like the poured bulk at the start of
measurement, says so when the mass does not fit; slow: the set-up independence of the torque
and the power's rise with fill and speed on seed 002's screw."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import _fidelity, _periodic_fill, materials
from screwdoe.solver import conveyor as conveyor_module
from screwdoe.solver.conveyor import simulate_conveyor

SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.15
)
LIMESTONE = materials.get("limestone-powder")

#: Seed 002 Table 1's bulk density of the limestone (the library's ``bulk_density``), kg/m3.
TABLE_1_BULK_DENSITY = 1170.0

#: The library limestone poured in the pour test (tests/solver/test_limestone_calibration.py,
#: 3 mm spheres in a laterally periodic box), kg/m3 (docs/validation.md).
POUR_TEST_BULK_DENSITY = 1205.0


#: smoke's numerics with quick's parcel size in this screw (12.5 mm, 4 across the 50 mm channel;
#: the packing measure needs more than smoke's two, DENSITY_CHECK_DIAMETERS) and quick's 8 fill
#: rounds (the frictionless lattice fill needs more than smoke's 2 to reach fill 0.5).
SMOKE_4_ACROSS = dataclasses.replace(
    _fidelity.get("smoke"), name="smoke-4-across", diameters_across=4.0, fill_rounds=8
)


def free_volume(pitches=1):
    return pitches * SEED_002.free_space.volume_per_pitch


def run_quietly(**kwargs):
    kwargs = {"conveyor": SEED_002, "material": LIMESTONE, "mode": "periodic", "seed": 0, **kwargs}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_conveyor(**kwargs)
    return result, [str(w.message) for w in caught if w.category is RuntimeWarning]


@pytest.fixture(scope="module")
def poured():
    """12.5 mm parcels poured to fill 0.5, then one revolution."""
    return run_quietly(speed_rpm=120.0, fill_level=0.5, fidelity=SMOKE_4_ACROSS, duration=0.5,
                       pitches=1)  # fmt: skip


@pytest.fixture(scope="module")
def settled():
    """The same bed settled without friction (fill_procedure="frictionless")."""
    return run_quietly(speed_rpm=120.0, fill_level=0.5, fidelity=SMOKE_4_ACROSS, duration=0.5,
                       pitches=1, fill_procedure="frictionless")  # fmt: skip


def test_the_pour_puts_in_fill_x_free_volume_x_bulk_density(poured):
    res, _ = poured
    d = res.details
    assert d["fill_procedure"] == "pour"
    assert d["bulk_density"] == TABLE_1_BULK_DENSITY and d["bulk_density_source"] == "material"
    assert d["free_volume"] == pytest.approx(free_volume(), rel=1e-12)
    target = 0.5 * free_volume() * TABLE_1_BULK_DENSITY
    assert d["fill_target_mass"] == pytest.approx(target, rel=1e-12)
    parcel = LIMESTONE.scaled(res.parameters["scale"]).phases[0].particle_mass
    # whole parcels: short of the target by less than one
    assert 0.0 <= target - d["inserted_mass"] < parcel
    assert d["inserted_mass"] == pytest.approx(res.n_particles * parcel, rel=1e-9)
    assert d["fill_target"] == 0.5
    assert d["fill_reached"] == pytest.approx(d["inserted_mass"] / target * 0.5, rel=1e-12)
    assert res.fill_fraction == pytest.approx(d["fill_reached"], rel=1e-12)


def test_the_poured_bed_packs_like_the_poured_bulk(poured):
    """At the start of measurement the bed's bulk density, away from walls and surface, is
    within 3 % of the material's (Table 1's) 1170 kg/m3, and no warning. (The library limestone
    pours at 1205 kg/m3 in the pour test: this bed is within 3 % of that plus the measure's
    wall bias in a channel four parcels deep, docs/validation.md, "Periodic fill".)"""
    res, messages = poured
    d = res.details
    print("pour, fill 0.5:", d["bed_bulk_density"], d["bed_solid_fraction"], res.wall_time)
    assert d["bed_bulk_density"] == pytest.approx(TABLE_1_BULK_DENSITY, rel=0.03)
    assert d["bed_bulk_density"] < POUR_TEST_BULK_DENSITY  # not compacted beyond a pour
    assert d["bed_bulk_density"] == pytest.approx(1980.0 * d["bed_solid_fraction"], rel=1e-12)
    assert d["bed_density_ratio"] == pytest.approx(d["bed_bulk_density"] / 1170.0, rel=1e-12)
    assert d["bed_control_points"] > 20_000 and d["bed_density_checked"]
    assert d["bed_kinetic_energy"] < 1e-3  # J/kg: the bed has come to rest (v_rms < 5 cm/s)
    assert not any("bulk density" in m or "asked" in m for m in messages), messages


def test_the_pour_keeps_the_material_friction_and_the_screw_still():
    """Every settle of the pour runs with the material's own friction, the screw does not turn
    until measurement starts, and the clouds fall at the pour test's speed."""
    run = conveyor_module._ConveyorRun(
        SEED_002, LIMESTONE, 80.0, 0.5, "periodic", _fidelity.get("smoke"), 0, None, None, 2,
        None, False,
    )  # fmt: skip
    assert run.fill_procedure == "pour"
    tables, speeds = [], []
    run_segment = run._run

    def spy(duration, callback=None):
        tables.append(run.sim._prm[["mu", "mu_roll"]].copy())
        report = run_segment(duration, callback)
        speeds.append(float(np.linalg.norm(run.sim.wall_angular_velocity(run.screw))))
        return report

    run._run = spy
    before = run.sim.mesh_vertices(run.screw).copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run._fill()
    assert len(tables) >= 3
    particle, wall = LIMESTONE.phases[0].name, LIMESTONE.wall.name
    index = {name: k for k, name in enumerate(run.sim._materials)}
    pp = run.sim._prm[index[particle], index[particle]]
    pw = run.sim._prm[index[particle], index[wall]]
    assert (pp["mu"], pp["mu_roll"]) == (0.5, 0.4) and (pw["mu"], pw["mu_roll"]) == (0.44, 0.4)
    for table in tables:
        np.testing.assert_array_equal(table["mu"], run.sim._prm["mu"])
        np.testing.assert_array_equal(table["mu_roll"], run.sim._prm["mu_roll"])
    assert speeds == [0.0] * len(speeds)
    np.testing.assert_array_equal(run.sim.mesh_vertices(run.screw), before)
    d = 2.0 * run.r_max
    assert run.fill_record.release_speed == pytest.approx(math.sqrt(2 * 9.81 * 20 * d), rel=1e-3)


def test_the_pour_rate_is_the_pour_tests_and_lands_on_the_beds_surface():
    """POUR_RATE turns the pour test's batches (40 spheres of 6 mm onto 8 x 8 diameters every
    0.07 s) back into 40 and scales with the parcel as sqrt(d / g) (Froude); the surface a
    cloud lands on is the bed's: in a tube, the chord at the bed's level minus the shaft."""
    d = 0.006
    assert _periodic_fill.cloud_size(8 * d, 8 * d, d, 0.07, 9.81) == pytest.approx(40, abs=1)
    k = 4.0
    scaled = _periodic_fill.cloud_size(8 * k * d, 8 * k * d, k * d, 0.07 * math.sqrt(k), 9.81)
    assert scaled == pytest.approx(40, abs=1)
    width = _periodic_fill.surface_width
    # half the annulus is below the axis: the surface is the diameter minus the shaft
    assert width(SEED_002, 0.5) == pytest.approx(0.17 - 0.07, abs=2e-4)
    # a bed below the shaft (to z = -50 mm) is a circular segment: its chord
    segment = 0.085**2 * math.acos(0.05 / 0.085) - 0.05 * math.sqrt(0.085**2 - 0.05**2)
    fill = segment / (math.pi * (0.085**2 - 0.035**2))
    assert width(SEED_002, fill) == pytest.approx(2 * math.sqrt(0.085**2 - 0.05**2), rel=1e-3)
    trough = ScrewConveyor(screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075,
                           clearance=0.005, length=0.15, housing="u-trough")  # fmt: skip
    assert width(trough, 0.99) == pytest.approx(0.17, rel=1e-3)


def test_a_fill_the_pour_cannot_reach_warns_and_reports_the_fill_reached():
    """Smoke's 25 mm parcels, two across the 50 mm channel, cannot take fill 0.95 at Table 1's
    bulk density: the warning names the fill asked and reached, the result has the fill
    reached, and the bed is still poured (not compacted to make room)."""
    res, messages = run_quietly(speed_rpm=80.0, fill_level=0.95, fidelity="smoke", duration=0.75)
    d = res.details
    reached = d["inserted_mass"] / (free_volume(2) * TABLE_1_BULK_DENSITY)
    assert d["fill_reached"] == pytest.approx(reached, rel=1e-12)
    assert res.fill_fraction == pytest.approx(reached, rel=1e-12)
    assert reached < 0.95 - 0.05
    assert d["fill_settle_rounds"] == _fidelity.get("smoke").fill_rounds + 0  # pour stopped: full
    hits = [m for m in messages if "asked" in m]
    assert len(hits) == 1
    assert f"fill_level 0.95 asked, {reached:.3g} reached" in hits[0]
    assert "the material's friction" in hits[0]
    # two parcels across: the packing is recorded, not checked (DENSITY_CHECK_DIAMETERS)
    assert not d["bed_density_checked"] and math.isfinite(d["bed_bulk_density"])
    assert not any("bulk density at the start" in m for m in messages)


def test_the_frictionless_procedure_settles_without_friction_then_with_it():
    """fill_procedure="frictionless" (earlier versions): the fill rounds settle without sliding
    and rolling friction, the last settle with the material's."""
    run = conveyor_module._ConveyorRun(
        SEED_002, LIMESTONE, 80.0, 0.5, "periodic", _fidelity.get("smoke"), 0, None, None, 2,
        None, False,
    )  # fmt: skip
    run.fill_procedure = "frictionless"
    tables = []
    run_segment = run._run

    def spy(duration, callback=None):
        tables.append(run.sim._prm[["mu", "mu_roll"]].copy())
        return run_segment(duration, callback)

    run._run = spy
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run._fill()
    assert len(tables) >= 2
    assert all((t["mu"] == 0).all() and (t["mu_roll"] == 0).all() for t in tables[:-1])
    for field in ("mu", "mu_roll"):
        np.testing.assert_array_equal(tables[-1][field], run.sim._prm[field])
    assert run.fill_record.procedure == "frictionless"
    assert math.isnan(run.fill_record.release_speed)


def test_the_two_procedures_put_in_the_same_mass_at_the_same_poured_density(poured, settled):
    """The frictionless settle takes the same target mass into the channel when it fits, and its
    bed's bulk density is also within 3 % of the poured bulk: the precondition of the set-up
    independence check (slow test below). Without friction it packs denser than the pour (seeds
    0-3 at 1cfd3d3: +5.2, +2.0, +4.7, +0.9 %; the pour 1134-1147 kg/m3)."""
    pour, _ = poured
    other, _ = settled
    assert other.details["fill_procedure"] == "frictionless"
    assert other.details["inserted_mass"] == pytest.approx(pour.details["inserted_mass"],
                                                           rel=1e-9)  # fmt: skip
    print("frictionless, fill 0.5:", other.details["bed_bulk_density"])
    assert other.details["bed_bulk_density"] == pytest.approx(TABLE_1_BULK_DENSITY, rel=0.03)
    assert other.details["bed_bulk_density"] > pour.details["bed_bulk_density"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"fill_procedure": "rain"},
         "fill_procedure must be one of pour, frictionless, got 'rain'"),
        ({"fill_procedure": "pour", "mode": "full", "fill_level": None},
         "fill_procedure applies only to mode 'periodic', got mode 'full'"),
    ],
)  # fmt: skip
def test_bad_fill_procedures_are_refused(change, message):
    kwargs = dict(conveyor=SEED_002, material=LIMESTONE, speed_rpm=40.0, fill_level=0.5,
                  mode="periodic", fidelity="smoke", seed=0)  # fmt: skip
    kwargs.update(change)
    with pytest.raises(ValueError, match=message):
        simulate_conveyor(**kwargs)


# --------------------------------------------------------------------------- slow validations
# `NUMBA_NUM_THREADS=1 python -m pytest -m slow -s tests/solver/test_periodic_fill.py`; figures
# in docs/validation.md ("Periodic fill", "Drive power at high fill").


@pytest.mark.slow
def test_coarse_parcels_pour_at_the_density_of_the_seed_particles():
    """The pour test of test_limestone_calibration.py (solver.bulk_tests.poured_bulk_density)
    with quick's 12.5 mm parcels (its heights, times and pour speed Froude-scaled by the parcel
    size, quick's modulus in seed 002's screw at 40 rpm): the same poured bulk density as the 3 mm
    particles, so the material's bulk density stands for the parcels' too. About 100 s."""
    import numba

    from screwdoe.solver.bulk_tests import poured_bulk_density

    fid = _fidelity.resolve(_fidelity.get("quick"), SEED_002, LIMESTONE, 40.0)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = poured_bulk_density(LIMESTONE, scale=fid.scale, youngs_modulus=fid.youngs_modulus)
    finally:
        numba.set_num_threads(old)
    print(f"{2e3 * res.run.radius:.3g} mm parcels poured: {res.bulk_density:.0f} kg/m3 (solid "
          f"fraction {res.solid_fraction:.4f})")  # fmt: skip
    assert res.bulk_density == pytest.approx(POUR_TEST_BULK_DENSITY, rel=0.02)


def quick(speed, fill, procedure="pour"):
    return run_quietly(speed_rpm=speed, fill_level=fill, fidelity="quick",
                       fill_procedure=procedure)  # fmt: skip


def summary(res):
    d = res.details
    return (f"{d['fill_procedure']}: fill {d['fill_reached']:.3f}, bed {d['bed_bulk_density']:.0f}"
            f" kg/m3, torque {res.torque:.3f} +- {res.torque_stderr:.3f} N m, power "
            f"{res.power:.2f} W, flow {res.mass_flow:.4f} kg/s, {res.wall_time:.0f} s")  # fmt: skip


@pytest.fixture(scope="module")
def high_fill():
    """Seed 002 at 40 rpm, quick (12.5 mm parcels), fill 0.95 asked: the pour reaches less."""
    return quick(40.0, 0.95)


@pytest.mark.slow
def test_two_fill_procedures_at_the_same_poured_density_give_the_same_torque(high_fill):
    """The issue's set-up independence check: the pour asked for fill 0.95 and the frictionless
    settle asked for the fill the pour reached put the same mass in at bulk densities within
    3 % of each other (and of Table 1's); their drive torques agree within 15 %."""
    pour, messages = high_fill
    reached = pour.details["fill_reached"]
    assert reached < 0.95 and any("0.95 asked" in m for m in messages)
    other, _ = quick(40.0, reached, "frictionless")
    print("seed 002, 40 rpm, quick:", summary(pour), "|", summary(other))
    assert other.n_particles == pytest.approx(pour.n_particles, abs=1)
    for res in (pour, other):
        assert res.details["bed_bulk_density"] == pytest.approx(TABLE_1_BULK_DENSITY, rel=0.03)
    assert other.details["bed_bulk_density"] == pytest.approx(
        pour.details["bed_bulk_density"], rel=0.03
    )
    assert other.torque == pytest.approx(pour.torque, rel=0.15)


@pytest.mark.slow
def test_power_rises_with_fill_and_speed(high_fill):
    """Poured beds of seed 002's screw at quick: fill 0.3, 0.6 and the most the pour reaches at
    40 rpm, and fill 0.6 at 80 rpm."""
    low, mid, fast = quick(40.0, 0.3)[0], quick(40.0, 0.6)[0], quick(80.0, 0.6)[0]
    high = high_fill[0]
    for res in (low, mid, high, fast):
        print("power:", res.inputs["speed_rpm"], "rpm,", summary(res))
    assert low.power < mid.power < high.power
    assert fast.power > mid.power

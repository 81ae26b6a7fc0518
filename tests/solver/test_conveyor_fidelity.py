"""Fidelity presets: coarse graining, stiffness reduction and time step against their formulas,
and the restitution the engine actually delivers at each preset's time step."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import Simulation, _fidelity, materials

SEED_004 = ScrewConveyor(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=1.0
)
SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.15
)


def rayleigh(radius, density, shear, nu):
    """Rayleigh time pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (Li, Xu & Thornton 2005)."""
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * nu + 0.8766)


def hertz_overlap_ratio(radius, density, youngs, nu, v):
    """Peak overlap / R of two equal spheres at relative speed v (Johnson 1985, 11.4)."""
    e_star = youngs / (2.0 * (1.0 - nu**2))
    m_star = 0.5 * density * 4.0 / 3.0 * math.pi * radius**3
    return (15.0 * m_star * v**2 / (16.0 * e_star * math.sqrt(radius / 2.0))) ** 0.4 / radius


def test_quick_coarse_grains_to_the_channel_and_softens_to_the_target_overlap():
    alumina = materials.get("alumina-abrasive")
    res = _fidelity.resolve(_fidelity.get("quick"), SEED_004, alumina, 200.0)
    h = SEED_004.housing_radius - SEED_004.shaft_radius
    radius = res.radii["alumina-abrasive"]
    assert radius == pytest.approx(h / (2.0 * _fidelity.get("quick").diameters_across))
    assert res.scale == pytest.approx(radius / 1.35e-3)
    assert res.particles_per_parcel == pytest.approx(res.scale**3)
    v = max(200 * 2 * math.pi / 60 * 0.03875, math.sqrt(2 * 9.80665 * h))
    assert res.impact_velocity == pytest.approx(v)
    assert res.softened and res.youngs_modulus < 2.8e8
    ratio = hertz_overlap_ratio(radius, 3490.0, res.youngs_modulus, 0.4, v)
    assert ratio == pytest.approx(_fidelity.get("quick").overlap_ratio, rel=1e-9)
    assert res.design_overlap_ratio == pytest.approx(ratio, rel=1e-12)
    shear = res.youngs_modulus / (2 * 1.4)
    assert res.dt == pytest.approx(0.2 * rayleigh(radius, 3490.0, shear, 0.4), rel=1e-12)


def test_quick_puts_at_least_six_parcels_along_a_short_pitch():
    """Seed 002's pitch (75 mm) is short for its 50 mm channel: 2.4 across would leave 3.6
    parcels of 20.8 mm per pitch; the pitch rule makes them 75 / 6 = 12.5 mm (outside the
    entrapment band 4.5-10.5 mm of its 5 mm clearance). Seed 004's 82.5 mm pitch already holds
    6.4 of its 12.9 mm parcels, so its resolution is the channel's."""
    quick = _fidelity.get("quick")
    lime = _fidelity.resolve(quick, SEED_002, materials.get("limestone-powder"), 40.0)
    assert 2.0 * lime.radii["limestone-powder"] == pytest.approx(0.075 / 6.0)
    assert lime.scale == pytest.approx(0.075 / 6.0 / 6e-3)
    alumina = _fidelity.resolve(quick, SEED_004, materials.get("alumina-abrasive"), 200.0)
    diameter = 2.0 * alumina.radii["alumina-abrasive"]
    assert SEED_004.pitch / diameter == pytest.approx(6.39, abs=0.01)
    without_rule = dataclasses.replace(quick, name="no-pitch-rule", min_diameters_per_pitch=None)
    coarse = _fidelity.resolve(without_rule, SEED_002, materials.get("limestone-powder"), 40.0)
    assert 2.0 * coarse.radii["limestone-powder"] == pytest.approx(0.05 / 2.4)


def test_paper_keeps_seed_particles_and_follows_lommen():
    alumina = _fidelity.resolve(
        _fidelity.get("paper"), SEED_004, materials.get("alumina-abrasive"), 200.0
    )
    assert alumina.scale == 1.0
    # seed 004 already reduced alumina to E 2.8e8 Pa, nu 0.4: G = 1e8 Pa exactly -- kept
    assert alumina.youngs_modulus == 2.8e8 and not alumina.softened
    limestone = _fidelity.resolve(
        _fidelity.get("paper"), SEED_002, materials.get("limestone-powder"), 40.0
    )
    assert limestone.scale == 1.0 and limestone.softened
    # limestone (E 20 GPa) is softened to Lommen's shear modulus 1e8 Pa, E = 2 G (1 + nu)
    assert limestone.youngs_modulus == pytest.approx(2 * 1e8 * 1.25)
    ratio = hertz_overlap_ratio(3e-3, 1980.0, limestone.youngs_modulus, 0.25,
                                limestone.impact_velocity)  # fmt: skip
    assert limestone.design_overlap_ratio == pytest.approx(ratio, rel=1e-12)


def test_smoke_is_coarser_than_quick_and_unknown_presets_are_refused():
    lime = materials.get("limestone-powder")
    smoke = _fidelity.resolve(_fidelity.get("smoke"), SEED_002, lime, 40.0)
    quick = _fidelity.resolve(_fidelity.get("quick"), SEED_002, lime, 40.0)
    assert smoke.radii["limestone-powder"] > quick.radii["limestone-powder"]
    assert smoke.dt > quick.dt
    with pytest.raises(
        ValueError, match="fidelity must be one of smoke, quick, fine, paper, got 'fast'"
    ):
        _fidelity.get("fast")


def _restitution_at(dt_fraction, e_in):
    """Measured normal restitution of two equal soft spheres at dt = fraction * T_R."""
    lime = materials.get("limestone-powder").replace(restitution=e_in)
    eng = lime.to_engine(scale=2.0, youngs_modulus=5e6)
    name = eng.phase_names[0]
    r = eng.radii[name]
    t_r = rayleigh(r, 1980.0, 5e6 / 2.5, 0.25)
    sim = Simulation(eng.materials, eng.interactions, gravity=(0, 0, 0), dt=dt_fraction * t_r)
    v = 0.2
    sim.add_particles([[0, 0, 0], [2.02 * r, 0, 0]], r, name,
                      velocities=[[v / 2, 0, 0], [-v / 2, 0, 0]])  # fmt: skip
    sim.run(400 * dt_fraction * t_r / 0.1)
    vel = sim.velocities
    return (vel[1, 0] - vel[0, 0]) / v


@pytest.mark.parametrize("preset", ["paper", "quick", "smoke"])
def test_restitution_at_the_preset_time_step(preset):
    """The time step each preset picks resolves a Hertz contact: e_out within 1 % (paper) and
    5 % (quick, smoke) of e_in -- the documented accuracy of each preset."""
    fraction = _fidelity.get(preset).rayleigh_fraction
    tolerance = 0.01 if preset == "paper" else 0.05
    for e_in in (0.44, 0.8):
        e_out = _restitution_at(fraction, e_in)
        assert e_out == pytest.approx(e_in, rel=tolerance), (preset, e_in, e_out)


def test_preset_records_every_numerical_choice():
    res = _fidelity.resolve(_fidelity.get("quick"), SEED_004,
                            materials.get("alumina-abrasive"), 200.0)  # fmt: skip
    d = res.to_dict()
    for key in ("scale", "youngs_modulus", "dt", "min_revolutions", "max_revolutions",
                "window_revolutions", "samples_per_revolution", "impact_velocity"):  # fmt: skip
        assert key in d
    assert d["preset"]["name"] == "quick"
    assert np.isfinite(d["dt"]) and d["dt"] > 0


@pytest.mark.parametrize(
    ("clearance", "expected"),
    [
        # quick's 2.4 across gives d = h / 2.4; c = 6 mm: d = 12.9 mm lies above 2.1 c: kept
        (0.006, "kept"),
        # c = 6.57 mm: d = 13.2 mm in (0.9 c, 2.1 c); 2.1 c = 13.8 mm fits 2.3 times: coarser
        (0.00657, "coarser"),
        # c = 7.136 mm (seed 004 factorial level): 2.1 c = 15.0 mm fits 2.14 times: coarser
        (0.007136, "coarser"),
        # c = 10 mm: 2.1 c = 21 mm would be 1.7 across: finer, d = 0.9 c
        (0.010, "finer"),
    ],
)
def test_quick_keeps_particles_out_of_the_flight_rim_entrapment_band(clearance, expected):
    conveyor = ScrewConveyor(
        screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=clearance,
        length=1.0,
    )  # fmt: skip
    preset = _fidelity.get("quick")
    res = _fidelity.resolve(preset, conveyor, materials.get("alumina-abrasive"), 200.0)
    d = 2.0 * res.radii["alumina-abrasive"]
    h = conveyor.housing_radius - conveyor.shaft_radius
    nominal = h / preset.diameters_across
    assert not 0.9 * clearance < d < 2.1 * clearance
    if expected == "kept":
        assert d == pytest.approx(nominal)
    elif expected == "coarser":
        assert d == pytest.approx(2.1 * clearance) and h / d >= _fidelity.MIN_DIAMETERS_ACROSS
    else:
        assert d == pytest.approx(0.9 * clearance)


def test_entrapment_rule_checks_every_phase_of_a_mixture():
    concrete = materials.get("concrete")
    d_max, d_min = 2 * concrete.max_radius, 2 * concrete.min_radius
    # choose a clearance that puts the small phase (not the large one) in the band at scale 1
    clearance = d_min / 1.5
    scale = _fidelity.clear_of_entrapment(1.0, concrete, clearance, depth=100 * d_max)
    for p in concrete.phases:
        assert not 0.9 * clearance < 2 * p.radius * scale < 2.1 * clearance
    assert scale > 1.0  # the coarser way out (it fits across the deep channel)


def test_dem_mesh_segments_follow_the_particle_size():
    preset = _fidelity.get("quick")
    res = _fidelity.resolve(preset, SEED_004, materials.get("alumina-abrasive"), 200.0)
    d = 2.0 * res.radii["alumina-abrasive"]
    n = res.mesh_segments_per_turn
    chord = 2.0 * math.pi * SEED_004.screw_radius / n
    assert chord <= preset.mesh_edge_diameters * d < 2.0 * math.pi * SEED_004.screw_radius / (n - 1)
    coarse = _fidelity.mesh_conveyor(SEED_004, n)
    assert coarse.mesh_resolution.segments_per_turn == n
    assert len(coarse.screw_mesh.faces) < len(SEED_004.screw_mesh.faces) / 3
    # the coarse meshes bound the same channel: free volume within 2 %
    assert coarse.screw_mesh.volume == pytest.approx(SEED_004.screw_mesh.volume, rel=0.02)
    assert _fidelity.resolve(_fidelity.get("paper"), SEED_004, materials.get("alumina-abrasive"),
                             200.0).mesh_segments_per_turn is None  # fmt: skip


def _independent_count(conveyor, radius, pitches):
    """Spheres of ``radius`` at solid fraction 0.6 in ``pitches`` free pitches: (pi/4)
    (D_h^2 - d^2) p - pi (R^2 - r^2) t per pitch (tube), written out here."""
    d_h, d, p, t = conveyor.housing_inner_diameter, conveyor.shaft_diameter, conveyor.pitch, 0.002
    free = (
        math.pi / 4.0 * (d_h**2 - d**2) * p
        - math.pi * (conveyor.screw_radius**2 - (d / 2) ** 2) * t
    )
    return 0.6 * free * pitches / (4.0 / 3.0 * math.pi * radius**3)


def test_the_ladder_refines_monotonically_on_the_seed_004_centre_point():
    alumina = materials.get("alumina-abrasive")
    sizes = [
        _fidelity.resolve(_fidelity.get(name), SEED_004, alumina, 200.0).parcel_diameter
        for name in ("smoke", "quick", "fine", "paper")
    ]
    assert sizes == sorted(sizes, reverse=True) and len(set(sizes)) == 4
    assert sizes[-1] == pytest.approx(2.7e-3)


def test_fine_puts_parcels_into_the_gap_of_the_seed_004_centre_point():
    """d = 0.8 c = 4.8 mm (below h / 4 = 6.75 mm and p / 6 = 13.75 mm), under the 20,000
    particle cap, and therefore clearance_resolved; quick's 12.9 mm parcels are not."""
    alumina = materials.get("alumina-abrasive")
    fine = _fidelity.resolve(_fidelity.get("fine"), SEED_004, alumina, 200.0)
    assert fine.parcel_diameter == pytest.approx(0.8 * 0.006)
    assert fine.clearance_resolved
    expected = _independent_count(SEED_004, 0.5 * fine.parcel_diameter, 4)
    assert fine.estimated_particles == round(expected)
    assert fine.estimated_particles <= _fidelity.get("fine").max_particles
    assert not _fidelity.resolve(
        _fidelity.get("quick"), SEED_004, alumina, 200.0
    ).clearance_resolved


def test_fine_drops_the_clearance_rule_over_its_particle_cap():
    """At a 4.86 mm clearance the gap-resolving 3.9 mm parcels would number about 36,000: over
    the cap, so the channel rule (h / 4) sets the size and the point is flagged unresolved."""
    alumina = materials.get("alumina-abrasive")
    narrow = dataclasses.replace(SEED_004, clearance=0.00486)
    fine = _fidelity.get("fine")
    gap_count = _independent_count(narrow, 0.5 * 0.8 * 0.00486, 4)
    assert gap_count > fine.max_particles
    res = _fidelity.resolve(fine, narrow, alumina, 200.0)
    assert not res.clearance_resolved and res.parcel_diameter > narrow.clearance
    uncapped = dataclasses.replace(fine, max_particles=None)
    res = _fidelity.resolve(uncapped, narrow, alumina, 200.0)
    assert res.parcel_diameter == pytest.approx(0.8 * 0.00486) and res.clearance_resolved


def test_no_preset_resolves_a_gap_narrower_than_the_material_particles():
    alumina = materials.get("alumina-abrasive")  # 2.7 mm DEM particles
    tight = dataclasses.replace(SEED_004, clearance=0.002)
    for name in _fidelity.PRESETS:
        res = _fidelity.resolve(_fidelity.get(name), tight, alumina, 200.0)
        assert not res.clearance_resolved and res.scale >= 1.0


def test_derive_fixes_the_parcel_size_and_keeps_the_numerics():
    alumina = materials.get("alumina-abrasive")
    rung = _fidelity.derive("quick", parcel_diameter=0.008)
    assert rung.name == "quick@8mm" and rung.overlap_ratio == _fidelity.get("quick").overlap_ratio
    res = _fidelity.resolve(rung, SEED_004, alumina, 200.0)
    assert res.parcel_diameter == pytest.approx(0.008)  # in the 5.4-12.6 mm band: not moved
    for bad in (0.0, -0.004, math.nan, "8mm", True):
        with pytest.raises(ValueError, match="parcel_diameter must be a number > 0 m"):
            _fidelity.derive("quick", parcel_diameter=bad)


def test_a_fixed_parcel_size_refines_below_the_dem_particles_down_to_the_real_ones():
    def diameter(material, d):
        rung = _fidelity.derive("fine", parcel_diameter=d)
        return _fidelity.resolve(rung, SEED_004, material, 200.0).parcel_diameter

    alumina = materials.get("alumina-abrasive")  # 2.7 mm DEM particles, coarse graining 18
    assert diameter(alumina, 0.001) == pytest.approx(0.001)
    real = 2.0 * alumina.max_radius / alumina.coarse_graining  # 0.15 mm
    assert diameter(alumina, 0.05e-3) == pytest.approx(real)
    # seed 002's 6 mm spheres are no defined coarse graining of a 1-20 um powder: no floor
    limestone = materials.get("limestone-powder")
    assert limestone.coarse_graining is None
    assert diameter(limestone, 0.004) == pytest.approx(0.004)
    concrete = materials.get("concrete")  # its DEM particles are the real ones
    assert concrete.coarse_graining == 1.0
    assert diameter(concrete, 1e-4) == pytest.approx(2.0 * concrete.max_radius)

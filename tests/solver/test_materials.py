"""The material library against the seed tables, overrides, batch-time cohesion and scaling."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from screwdoe.solver import _scaling as sc
from screwdoe.solver import materials

# ----------------------------------------------------------------------------- seed tables


def test_names_and_unknown_name():
    assert materials.names() == ("limestone-powder", "concrete", "alumina-abrasive", "fine-powder")
    for name in materials.names():
        m = materials.get(name)
        assert m.name == name and m.source and "seed" in m.source
    with pytest.raises(ValueError) as err:
        materials.get("sand")
    msg = str(err.value)
    assert "'sand'" in msg and all(n in msg for n in materials.names())


def test_limestone_powder_is_seed_002_table_1_calibrated_on_its_angle_of_repose():
    m = materials.get("limestone-powder")
    (p,) = m.phases
    assert p.density == 1980.0  # DEM solid density, Table 1
    assert p.radius == 3.0e-3  # radius of a DEM particle 3 mm, Table 1
    assert m.contact(p.name, "steel").friction == 0.44  # external friction, Table 1
    # calibrated on Table 1's 36.4 deg (tests/solver/test_limestone_calibration.py), not its 0.24
    assert m.contact(p.name, p.name).friction == 0.5
    assert m.contact(p.name, p.name).rolling_friction == 0.4
    assert m.contact(p.name, "steel").rolling_friction == 0.4
    assert "0.24" in m.notes and "calibrated" in m.source
    assert m.bulk_density == 1170.0  # Table 1
    assert m.angle_of_repose_deg == 36.4  # Table 1
    assert m.cohesion_model is None and not m.is_cohesive
    assert "seed 002 Table 1" in m.source


def test_concrete_is_seed_001_table_4_and_seed_000_tables():
    m = materials.get("concrete")
    gravel, mortar = m.phase("gravel"), m.phase("mortar")
    # seed 001 Table 4 / seed 000 Table 2: size 10 / 5 mm (diameters), 2591 / 3210 kg/m3
    assert gravel.diameter == pytest.approx(10e-3) and mortar.diameter == pytest.approx(5e-3)
    assert gravel.density == 2591.0 and mortar.density == 3210.0
    assert gravel.poisson_ratio == 0.35 and mortar.poisson_ratio == 0.4
    assert gravel.shear_modulus == pytest.approx(2e10) and mortar.shear_modulus == pytest.approx(
        2e10
    )
    assert gravel.bulk_density == 1425.0 and mortar.bulk_density == 1835.0  # seed 000 Table 2
    # steel: shear modulus 7.8e10, nu 0.3, 7850 (seed 001 Table 4)
    assert m.wall.shear_modulus == pytest.approx(7.8e10)
    assert m.wall.poisson_ratio == 0.3 and m.wall.density == 7850.0
    # pair tables: restitution (seed 000 Table 3), static (Table 4), rolling (Table 5),
    # JKR cohesion (seed 001 Table 4)
    expected = {
        ("gravel", "gravel"): (0.05, 0.47, 0.10, 0.0),
        ("gravel", "mortar"): (0.04, 0.52, 0.13, 0.0),
        ("mortar", "mortar"): (0.01, 0.25, 0.08, 3.8),
        ("mortar", "steel"): (0.01, 0.18, 0.06, 2.5),
        ("gravel", "steel"): (0.10, 0.43, 0.08, 0.0),
    }
    for (a, b), (e, mu, mur, gamma) in expected.items():
        c = m.contact(b, a)  # order-insensitive lookup
        assert (c.restitution, c.friction, c.rolling_friction, c.surface_energy) == (
            e,
            mu,
            mur,
            gamma,
        )
    assert len(m.contacts) == 5
    # count ratio 8110 : 59260 (seed 001 section 3.1)
    assert gravel.count_fraction / mortar.count_fraction == pytest.approx(8110 / 59260)
    # mass fractions from the count ratio, sizes and densities (by hand)
    mg, mm = 8110 * 2591 * 10.0**3, 59260 * 3210 * 5.0**3
    assert m.mass_fractions["gravel"] == pytest.approx(mg / (mg + mm))
    assert m.cohesion_model == "jkr" and m.rolling_model == "constant-torque"


def test_alumina_abrasive_is_seed_004_table_1():
    m = materials.get("alumina-abrasive")
    (p,) = m.phases
    assert p.density == 3490.0
    assert p.diameter == pytest.approx(150e-6 * 18)  # mean diameter 150 um, coarse graining 18
    assert m.coarse_graining == 18.0
    assert p.youngs_modulus == 2.8e8 and p.poisson_ratio == 0.4
    pp, pw = m.contact(p.name, p.name), m.contact(p.name, "steel")
    assert (pp.friction, pw.friction) == (0.55, 0.6)
    assert (pp.rolling_friction, pw.rolling_friction) == (0.1, 0.1)
    assert (pp.restitution, pw.restitution) == (0.44, 0.50)
    assert m.bulk_density == 1780.0
    assert (m.wall.density, m.wall.youngs_modulus, m.wall.poisson_ratio) == (7800.0, 1e10, 0.3)
    assert m.rolling_model == "epsd"  # rolling friction model C (seed 004 section 2.1)
    assert m.cohesion_model is None
    # seed 004's reduced modulus sits exactly on Lommen's shear-modulus threshold (section 2.3)
    assert p.shear_modulus == pytest.approx(sc.LOMMEN_MIN_SHEAR_MODULUS)


def test_fine_powder_is_seed_003_table_1_with_constant_adhesion():
    m = materials.get("fine-powder")
    (p,) = m.phases
    assert p.radius == 0.000724 and p.density == 712.0
    assert p.youngs_modulus == 18e9 and p.poisson_ratio == 0.3
    assert (m.wall.density, m.wall.youngs_modulus, m.wall.poisson_ratio) == (7850.0, 210e9, 0.3)
    pp, pw = m.contact(p.name, p.name), m.contact(p.name, "steel")
    assert (pp.friction, pw.friction) == (0.7, 0.35)
    assert (pp.rolling_friction, pw.rolling_friction) == (0.7, 0.35)
    assert (pp.restitution, pw.restitution) == (0.83, 0.8)
    assert m.coarse_graining == 10.0
    assert m.cohesion_model == "adhesion"
    assert pp.adhesion_fraction > 0 and pp.adhesion_distance > 0
    assert pp.surface_energy == 0.0


def test_wall_archard_defaults_and_rayleigh_time():
    m = materials.get("limestone-powder")
    # Archard & Hirst (1956) mild steel: k 7e-3, H 186 kgf/mm2.
    assert m.wall.archard_wear_coefficient == 7e-3
    assert m.wall.hardness == pytest.approx(1.824e9, rel=1e-3)
    assert m.wall.wear_coefficient_per_hardness == pytest.approx(7e-3 / m.wall.hardness)
    c = materials.get("concrete")
    # The limiting Rayleigh time is the smaller mortar particle's.
    assert c.rayleigh_time() == pytest.approx(c.phase("mortar").rayleigh_time())
    mortar = c.phase("mortar")
    assert c.rayleigh_time() == pytest.approx(
        math.pi * 2.5e-3 * math.sqrt(3210 / 2e10) / (0.1631 * 0.4 + 0.8766)
    )
    assert mortar.particle_mass == pytest.approx(4 / 3 * math.pi * 2.5e-3**3 * 3210)


# ----------------------------------------------------------------------------- concrete batch time


def test_concrete_cohesion_equals_seed_000_at_5_min_and_rises_with_batch_time():
    at5 = materials.concrete(batch_time_min=5.0)
    # seed 000 section 4.2: r_pp = 0.25, r_pw = 0.15 at T_rest = 5 min
    assert at5.contact("mortar", "mortar").surface_energy == pytest.approx(0.25)
    assert at5.contact("mortar", "steel").surface_energy == pytest.approx(0.15)
    times = np.linspace(1.0, 55.0, 40)
    pp = np.array(
        [
            materials.concrete(batch_time_min=t).contact("mortar", "mortar").surface_energy
            for t in times
        ]
    )
    pw = np.array(
        [
            materials.concrete(batch_time_min=t).contact("mortar", "steel").surface_energy
            for t in times
        ]
    )
    assert np.all(np.diff(pp) > 0) and np.all(np.diff(pw) > 0)
    # particle-particle gradient steeper than particle-wall (seed 000 section 4.2.1)
    assert np.all(np.diff(pp) > np.diff(pw))
    # the documented power law (exponent of the seed 000 driving-power fit, 0.343)
    assert pp[-1] / 0.25 == pytest.approx((55.0 / 5.0) ** 0.343)
    assert at5.variant == "batch_time_min=5"
    # everything but the mortar cohesion is the library concrete
    base = materials.get("concrete")
    assert at5.phases == base.phases and at5.wall == base.wall
    for c in base.contacts:
        d = at5.contact(*c.key)
        assert (d.restitution, d.friction, d.rolling_friction) == (
            c.restitution,
            c.friction,
            c.rolling_friction,
        )
    assert materials.concrete() == base


@pytest.mark.parametrize("bad", [0.0, -5.0, 60.0, math.nan])
def test_concrete_batch_time_out_of_range(bad):
    with pytest.raises(ValueError, match="batch_time_min must be"):
        materials.concrete(batch_time_min=bad)


# ----------------------------------------------------------------------------- replace()


def test_replace_overrides_each_named_parameter():
    m = materials.get("limestone-powder")
    p = m.phase_names[0]
    r = m.replace(
        particle_radius=2e-3,
        density=2100.0,
        friction=0.3,
        wall_friction=0.5,
        restitution=0.6,
        wall_restitution=0.7,
        rolling_friction=0.02,
        wall_rolling_friction=0.03,
    )
    assert r is not m and m.contact(p, "steel").friction == 0.44  # original untouched
    assert r.phases[0].radius == 2e-3 and r.phases[0].density == 2100.0
    pp, pw = r.contact(p, p), r.contact(p, "steel")
    assert (pp.friction, pp.restitution, pp.rolling_friction) == (0.3, 0.6, 0.02)
    assert (pw.friction, pw.restitution, pw.rolling_friction) == (0.5, 0.7, 0.03)
    assert "wall_friction=0.5" in r.variant
    # everything not overridden is kept
    assert r.phases[0].youngs_modulus == m.phases[0].youngs_modulus
    assert r.bulk_density == m.bulk_density and r.source == m.source


def test_replace_cohesion_switches_model():
    lime = materials.get("limestone-powder")
    jkr = lime.replace(surface_energy=0.5)
    assert jkr.cohesion_model == "jkr" and all(c.surface_energy == 0.5 for c in jkr.contacts)
    assert jkr.replace(surface_energy=0.0).cohesion_model is None
    adh = lime.replace(adhesion_fraction=2.0)
    assert adh.cohesion_model == "adhesion"
    assert all(
        c.adhesion_distance == pytest.approx(materials.DEFAULT_ADHESION_DISTANCE_RATIO * 3e-3)
        for c in adh.contacts
    )
    off = materials.get("fine-powder").replace(adhesion_fraction=0.0)
    assert off.cohesion_model is None and not off.is_cohesive
    con = materials.get("concrete").replace(surface_energy={("steel", "mortar"): 1.0})
    assert con.contact("mortar", "steel").surface_energy == 1.0
    assert con.contact("mortar", "mortar").surface_energy == 3.8
    switched = materials.get("fine-powder").replace(adhesion_fraction=0.0, surface_energy=0.2)
    assert switched.cohesion_model == "jkr"


def test_replace_multi_phase_mappings():
    c = materials.get("concrete")
    r = c.replace(
        particle_radius={"mortar": 3e-3},
        density={"gravel": 2600.0},
        friction={("mortar", "gravel"): 0.6},
        wall_friction={"gravel": 0.5},
        restitution=0.2,
    )
    assert r.phase("mortar").radius == 3e-3 and r.phase("gravel").radius == 5e-3
    assert r.phase("gravel").density == 2600.0 and r.phase("mortar").density == 3210.0
    assert r.contact("gravel", "mortar").friction == 0.6
    assert r.contact("gravel", "gravel").friction == 0.47
    assert r.contact("gravel", "steel").friction == 0.5
    assert r.contact("mortar", "steel").friction == 0.18
    assert all(x.restitution == 0.2 for x in r.particle_contacts)
    assert r.contact("gravel", "steel").restitution == 0.1


@pytest.mark.parametrize(
    "overrides,message",
    [
        ({"frcition": 0.3}, r"override must be one of particle_radius, .*density, got frcition"),
        ({"youngs_modulus": 1e8}, r"override must be one of .*got youngs_modulus"),
        ({"friction": -0.1}, r"^friction must be >= 0, got -0.1$"),
        ({"wall_friction": math.inf}, r"^wall_friction must be a finite number, got inf$"),
        ({"restitution": 0.0}, r"^restitution must be in \(0, 1\], got 0$"),
        ({"wall_restitution": 1.2}, r"^wall_restitution must be in \(0, 1\], got 1.2$"),
        ({"rolling_friction": -1}, r"^rolling_friction must be >= 0, got -1$"),
        (
            {"wall_rolling_friction": "a"},
            r"^wall_rolling_friction must be a finite number, got 'a'$",
        ),
        ({"surface_energy": -2.0}, r"^surface_energy must be >= 0 J/m2, got -2$"),
        ({"adhesion_fraction": -1.0}, r"^adhesion_fraction must be >= 0, got -1$"),
        ({"density": 0.0}, r"^density must be > 0 kg/m3, got 0$"),
        ({"particle_radius": -1e-3}, r"^particle_radius must be > 0 m, got -0.001$"),
        (
            {"surface_energy": 0.1, "adhesion_fraction": 0.5},
            r"cannot both be > 0 in limestone-powder",
        ),
    ],
)
def test_replace_validation_messages(overrides, message):
    with pytest.raises(ValueError, match=message):
        materials.get("limestone-powder").replace(**overrides)


def test_replace_validation_messages_multi_phase():
    c = materials.get("concrete")
    with pytest.raises(
        ValueError,
        match=r"particle_radius for the multi-phase material concrete "
        r"must be a mapping \{phase: value\} over \['gravel', 'mortar'\], got 0.004",
    ):
        c.replace(particle_radius=0.004)
    with pytest.raises(ValueError, match=r"density keys must be phases of concrete .*got 'sand'"):
        c.replace(density={"sand": 2000.0})
    with pytest.raises(ValueError, match=r"friction keys must be pairs of concrete .*'steel'\)"):
        c.replace(friction={("gravel", "steel"): 0.3})  # a wall pair is not a friction key
    with pytest.raises(ValueError, match=r"friction\[\('gravel', 'mortar'\)\] must be >= 0"):
        c.replace(friction={("gravel", "mortar"): -0.3})
    with pytest.raises(ValueError, match=r"surface_energy \(JKR\) and adhesion_fraction"):
        c.replace(adhesion_fraction=0.5)


# ----------------------------------------------------------------------------- scaled()


@pytest.mark.parametrize("s", [0.5, 2.0, 4.0])
def test_scaled_material_preserves_bulk_invariants(s):
    c = materials.get("concrete")
    cs = c.scaled(s)
    for p, q in zip(c.phases, cs.phases, strict=True):
        assert q.radius == pytest.approx(s * p.radius)
        assert (q.density, q.youngs_modulus, q.poisson_ratio, q.count_fraction) == (
            p.density,
            p.youngs_modulus,
            p.poisson_ratio,
            p.count_fraction,
        )
    # JKR pull-off stress of the mortar pair and of mortar on the wall is unchanged.
    r, rs = c.phase("mortar").radius, cs.phase("mortar").radius
    for other, rstar, rstar_s in (("mortar", r / 2, rs / 2), ("steel", r, rs)):
        g0 = c.contact("mortar", other).surface_energy
        g1 = cs.contact("mortar", other).surface_energy
        assert sc.jkr_pull_off_force(g1, rstar_s) / rs**2 == pytest.approx(
            sc.jkr_pull_off_force(g0, rstar) / r**2
        )

    # Hertz overlap ratio of a gravel-mortar impact at 0.5 m/s is unchanged.
    def overlap_ratio(mat):
        g, m = mat.phase("gravel"), mat.phase("mortar")
        e_star = sc.effective_modulus(
            g.youngs_modulus, g.poisson_ratio, m.youngs_modulus, m.poisson_ratio
        )
        d = sc.hertz_max_overlap(
            e_star,
            sc.effective_radius(g.radius, m.radius),
            sc.effective_mass(g.particle_mass, m.particle_mass),
            0.5,
        )
        return d / m.radius

    assert overlap_ratio(cs) == pytest.approx(overlap_ratio(c), rel=1e-12)
    # friction, rolling friction and restitution kept; wall untouched
    for a, b in zip(c.contacts, cs.contacts, strict=True):
        assert (a.friction, a.rolling_friction, a.restitution) == (
            b.friction,
            b.rolling_friction,
            b.restitution,
        )
    assert cs.wall == c.wall
    assert cs.rayleigh_time() == pytest.approx(s * c.rayleigh_time())


def test_scaled_constant_adhesion_keeps_adhesion_stress():
    f = materials.get("fine-powder")
    s = 3.0
    fs = f.scaled(s)
    (p,), (q,) = f.phases, fs.phases
    c0, c1 = f.contact(p.name, p.name), fs.contact(q.name, q.name)
    f0 = sc.constant_adhesion_force(c0.adhesion_fraction, p.particle_mass, p.particle_mass)
    f1 = sc.constant_adhesion_force(c1.adhesion_fraction, q.particle_mass, q.particle_mass)
    assert f1 / q.radius**2 == pytest.approx(f0 / p.radius**2)
    assert c1.adhesion_distance == pytest.approx(s * c0.adhesion_distance)
    assert fs.coarse_graining == pytest.approx(30.0)
    assert "scale=3" in fs.variant


def test_scaled_with_reduced_stiffness_and_validation():
    a = materials.get("alumina-abrasive")
    red = sc.reduced_youngs_modulus(a.particle_radius, 3490.0, 0.4, 0.3)
    soft = a.scaled(1.0, youngs_modulus=red.youngs_modulus)
    assert soft.phases[0].youngs_modulus == red.youngs_modulus
    assert soft.wall.youngs_modulus == a.wall.youngs_modulus
    assert a.scaled(1.0) is a
    with pytest.raises(ValueError, match="scale must be > 0, got -2$"):
        a.scaled(-2.0)
    with pytest.raises(ValueError, match="youngs_modulus must be > 0 Pa, got 0"):
        a.scaled(2.0, youngs_modulus=0)


def test_records_round_trip_to_plain_data():
    c = materials.concrete(batch_time_min=15)
    d = c.to_dict()
    assert d["contacts"]["mortar/mortar"]["surface_energy"] == pytest.approx(0.25 * 3.0**0.343)
    assert d["phases"][0]["name"] == "gravel" and d["variant"] == "batch_time_min=15"
    frame = c.to_frame()
    assert len(frame) == 5 and set(frame["first"]) == {"gravel", "mortar"}
    # records survive JSON (run store) and pickling (Dask workers) unchanged
    assert json.loads(json.dumps(d)) == d
    for name in materials.names():
        m = materials.get(name)
        assert pickle.loads(pickle.dumps(m)) == m and hash(m) == hash(materials.get(name))


def test_time_step_is_fraction_of_smallest_rayleigh_time():
    c = materials.get("concrete")
    assert c.time_step(0.2) == pytest.approx(0.2 * c.phase("mortar").rayleigh_time())
    with pytest.raises(ValueError, match="fraction must be in"):
        c.time_step(0.9)


def test_stiffness_for_overlap_hits_target_for_every_phase():
    c = materials.get("concrete")
    v, target = 0.4, 0.003
    red = c.stiffness_for_overlap(v, target_overlap_ratio=target)
    ratios = []
    for p in c.phases:
        e_star = sc.effective_modulus(red.youngs_modulus, p.poisson_ratio)
        d = sc.hertz_max_overlap(e_star, p.radius / 2, p.particle_mass / 2, v)
        ratios.append(d / p.radius)
    # the stiffest requirement is met exactly by one phase, the other overlaps less
    assert max(ratios) == pytest.approx(target, rel=1e-10)
    assert min(ratios) < target
    wall = c.stiffness_for_overlap(v, partner="wall")
    p = c.phase("gravel")
    e_star = sc.effective_modulus(
        wall.youngs_modulus, wall.poisson_ratio, c.wall.youngs_modulus, c.wall.poisson_ratio
    )
    ratio = sc.hertz_max_overlap(e_star, p.radius, p.particle_mass, v) / p.radius
    assert ratio <= target * (1 + 1e-10)


def test_count_fractions_from_mass_round_trip():
    # concrete by mass -> counts gives back seed 001's 8110 : 59260
    c = materials.get("concrete")
    w = c.mass_fractions
    counts = materials.count_fractions_from_mass(
        [5e-3, 2.5e-3], [2591.0, 3210.0], [w["gravel"], w["mortar"]]
    )
    assert counts[0] / counts[1] == pytest.approx(8110 / 59260)
    # equal masses of 1 mm and 2 mm spheres of one density: 8 small per large one
    small, large = materials.count_fractions_from_mass([1e-3, 2e-3], [2500.0, 2500.0], [1, 1])
    assert small / large == pytest.approx(8.0)
    with pytest.raises(ValueError, match="same non-zero length, got 2, 2, 1"):
        materials.count_fractions_from_mass([1e-3, 2e-3], [1.0, 1.0], [1.0])
    with pytest.raises(ValueError, match=r"mass_fractions\[1\] must be > 0, got 0"):
        materials.count_fractions_from_mass([1e-3, 2e-3], [1.0, 1.0], [1.0, 0])


# ----------------------------------------------------------------------------- to_engine()


@pytest.mark.parametrize("name", materials.names())
def test_to_engine_builds_engine_objects_for_every_pair(name):
    from screwdoe.solver import Interaction, Material

    m = materials.get(name)
    s = 2.0
    built = m.to_engine(s)
    assert all(isinstance(x, Material) for x in built.materials)
    assert [x.name for x in built.materials] == [*m.phase_names, m.wall.name]
    for p, x in zip(m.phases, built.materials, strict=False):
        assert (x.density, x.youngs_modulus, x.poisson_ratio) == (
            p.density,
            p.youngs_modulus,
            p.poisson_ratio,
        )
    w = built.materials[-1]
    assert (w.density, w.youngs_modulus, w.poisson_ratio) == (
        m.wall.density,
        m.wall.youngs_modulus,
        m.wall.poisson_ratio,
    )
    # every particle pair and every particle-wall pair, no more
    n = len(m.phases)
    assert len(built.interactions) == n * (n + 1) // 2 + n
    for c in m.contacts:
        inter = built.interactions[c.key]
        assert isinstance(inter, Interaction)
        assert (inter.restitution, inter.friction, inter.rolling_friction) == (
            c.restitution,
            c.friction,
            c.rolling_friction,
        )
        # coarse graining: gamma * s, f_adh / s, d_adh * s (screwdoe.solver._scaling)
        assert inter.surface_energy == pytest.approx(s * c.surface_energy)
        assert inter.adhesion_fraction == pytest.approx(c.adhesion_fraction / s)
        assert inter.adhesion_distance == pytest.approx(s * c.adhesion_distance)
    assert built.radii == pytest.approx({p.name: s * p.radius for p in m.phases})
    assert built.cohesion_model == m.cohesion_model
    assert built.rolling_model == m.rolling_model
    assert built.to_dict()["material"]["variant"].endswith("scale=2")


def test_to_engine_reduced_stiffness_and_switched_off_adhesion():
    m = materials.get("fine-powder")
    built = m.replace(adhesion_fraction=0.0).to_engine(1.0, youngs_modulus=5e8)
    assert built.cohesion_model is None
    assert built.materials[0].youngs_modulus == 5e8
    assert built.materials[1].youngs_modulus == m.wall.youngs_modulus
    assert all(
        i.adhesion_fraction == 0 and i.adhesion_distance == 0 for i in built.interactions.values()
    )


# ----------------------------------------------------------------------------- engine check (slow)


def _engine_head_on_impact(material, scale, v_rel):
    """Two like particles of ``material.to_engine(scale)`` colliding head-on, no gravity.

    Returns the peak overlap / radius, the contact duration and the normal restitution seen.
    """
    from screwdoe.solver import Simulation

    eng = material.to_engine(scale)
    (name,) = eng.phase_names
    r = eng.radii[name]
    sim = Simulation(
        eng.materials,
        eng.interactions,
        gravity=(0.0, 0.0, 0.0),
        rolling_model=eng.rolling_model,
        cohesion_model=eng.cohesion_model,
    )
    gap = 1e-3 * r
    sim.add_particles(
        np.array([[-(r + gap / 2), 0.0, 0.0], [r + gap / 2, 0.0, 0.0]]),
        np.full(2, r),
        material=name,
        velocities=np.array([[v_rel / 2, 0.0, 0.0], [-v_rel / 2, 0.0, 0.0]]),
    )
    seen = {"peak": 0.0, "contact_time": 0.0}

    def watch(s):
        overlap = 2 * r - (s.positions[1, 0] - s.positions[0, 0])
        if overlap > 0:
            seen["peak"] = max(seen["peak"], overlap / r)
            seen["contact_time"] += s.dt

    p = material.phases[0]
    t_hertz = sc.hertz_contact_time(
        sc.effective_modulus(p.youngs_modulus, p.poisson_ratio),
        scale * p.radius / 2,
        sc.sphere_mass(scale * p.radius, p.density) / 2,
        v_rel,
    )
    sim.run(2.0 * t_hertz + gap / v_rel, callback=watch, every=1)
    v_out = sim.velocities[1, 0] - sim.velocities[0, 0]
    return seen["peak"], seen["contact_time"], v_out / v_rel


@pytest.mark.slow
def test_engine_impact_of_coarse_grained_material_keeps_overlap_ratio():
    # Elastic (e = 1) alumina: the engine's peak overlap equals Hertz theory and is the same
    # fraction of the radius at scale 1 and 2, while the contact lasts twice as long.
    # With the seed's damping (e = 0.44) the peak ratio and the restitution are scale-free too.
    v = 0.2
    elastic = materials.get("alumina-abrasive").replace(restitution=1.0)
    p = elastic.phases[0]
    hertz_ratio = (
        sc.hertz_max_overlap(
            sc.effective_modulus(p.youngs_modulus, p.poisson_ratio),
            p.radius / 2,
            p.particle_mass / 2,
            v,
        )
        / p.radius
    )
    peak1, t1, _ = _engine_head_on_impact(elastic, 1.0, v)
    peak2, t2, _ = _engine_head_on_impact(elastic, 2.0, v)
    # the peak is sampled at whole steps (~28 per contact), hence 2.5e-3
    assert peak1 == pytest.approx(hertz_ratio, rel=2.5e-3)
    assert peak2 == pytest.approx(peak1, rel=1e-6)
    assert t2 / t1 == pytest.approx(2.0, rel=0.02)
    damped = materials.get("alumina-abrasive")
    d1, _, e1 = _engine_head_on_impact(damped, 1.0, v)
    d2, _, e2 = _engine_head_on_impact(damped, 2.0, v)
    assert d2 == pytest.approx(d1, rel=1e-6)
    assert d1 < peak1
    # restitution is the engine's business (Tsuji/EDEM damping on Hertz is approximate); here
    # only that it is scale-free and near the seed's 0.44
    assert e1 == pytest.approx(0.44, abs=0.02) and e2 == pytest.approx(e1, rel=1e-6)


# ----------------------------------------------------------------------------- material files


def test_a_material_file_outside_the_catalogue_loads_by_path(tmp_path):
    """materials.get takes a path ending in .toml (materials.load): the file's own name, and
    the values as the catalogue format gives them; a [calibration] record is accepted."""
    text = (materials.CATALOGUE / "limestone-powder.toml").read_text()
    text = text.replace('name = "limestone-powder"\n', 'name = "my-limestone"\n', 1)
    path = tmp_path / "mine.toml"
    path.write_text(text.replace("friction = 0.5 ", "friction = 0.61 ", 1)
                    + '\n[calibration]\nspec = "by hand"\n')  # fmt: skip
    mine = materials.get(str(path))
    assert mine == materials.load(path)
    assert mine.name == "my-limestone"
    assert mine.contact("limestone-powder", "limestone-powder").friction == 0.61
    library = materials.get("limestone-powder")
    assert mine.phases == library.phases and mine.wall == library.wall


@pytest.mark.parametrize(("text", "message"), [
    ("name = [", "must be valid TOML"),
    ('colour = "red"\nname = "x"', "keys must be among"),
    ("source = 'x'", "name must be a non-empty string, got None"),
])  # fmt: skip
def test_a_bad_material_file_is_refused_naming_the_file(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        materials.get(str(path))
    assert str(path) in str(info.value)
    with pytest.raises(FileNotFoundError):
        materials.get(str(tmp_path / "none.toml"))

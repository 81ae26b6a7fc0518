"""Physics verification of the engine against theory and published benchmarks (Chung & Ooi 2011)."""

from __future__ import annotations

import math
from pathlib import Path

import numba
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from screwdoe.solver import Box, Interaction, Material, Simulation, SimulationError
from screwdoe.solver.bulk_tests import flank_fit, pour

REF4 = Path("/work/shared/references/chung-ooi-test4")
RIGID = Material("rigid", density=1000.0, youngs_modulus=1e30, poisson_ratio=0.3)
# contact duration constant: t_c = 2 (delta_max / v) int_0^1 dx / sqrt(1 - x^2.5)
HERTZ_TIME_CONSTANT = 2.0 * quad(lambda x: 1.0 / math.sqrt(1.0 - x**2.5), 0.0, 1.0)[0]


def hertz_theory(e_star, r_eff, m_eff, v):
    """Peak overlap (m), peak force (N), contact duration (s) of an elastic Hertz impact."""
    d_max = (15.0 * m_eff * v**2 / (16.0 * e_star * math.sqrt(r_eff))) ** 0.4
    f_max = 4.0 / 3.0 * e_star * math.sqrt(r_eff) * d_max**1.5
    return d_max, f_max, HERTZ_TIME_CONSTANT * d_max / v


class Recorder:
    """Per-step peak overlap, peak contact force and contact duration of particle 0."""

    def __init__(self, overlap_fn):
        self.overlap_fn = overlap_fn
        self.max_overlap = 0.0
        self.max_force = 0.0
        self.contact_steps = 0

    def __call__(self, sim):
        if sim.contact_count:
            self.contact_steps += 1
        self.max_overlap = max(self.max_overlap, self.overlap_fn(sim))
        self.max_force = max(self.max_force, float(np.linalg.norm(sim.forces[0])))


@pytest.mark.parametrize(
    "material",
    [
        Material("glass", density=2800.0, youngs_modulus=4.8e10, poisson_ratio=0.20),
        Material("limestone", density=2500.0, youngs_modulus=2.0e10, poisson_ratio=0.25),
    ],
    ids=lambda m: m.name,
)
def test_chung_ooi_1_two_spheres_head_on(material):
    r, v = 0.01, 10.0
    name = material.name
    inter = {(name, name): Interaction(restitution=1.0, friction=0.0)}
    e_star = material.youngs_modulus / (2 * (1 - material.poisson_ratio**2))
    m = material.density * 4 / 3 * math.pi * r**3
    d_max, f_max, t_c = hertz_theory(e_star, r / 2, m / 2, 2 * v)
    sim = Simulation([material], inter, gravity=(0, 0, 0), dt=t_c / 2000)
    gap = 1e-6
    sim.add_particles(
        [[-r - gap, 0, 0], [r + gap, 0, 0]], r, name, velocities=[[v, 0, 0], [-v, 0, 0]]
    )
    rec = Recorder(lambda s: 2 * r - float(np.linalg.norm(np.diff(s.positions, axis=0))))
    sim.run(1.3 * t_c, callback=rec)
    assert rec.max_overlap == pytest.approx(d_max, rel=0.01)
    assert rec.max_force == pytest.approx(f_max, rel=0.01)
    assert rec.contact_steps * sim.dt == pytest.approx(t_c, rel=0.01)
    # e = 1: the spheres separate with the impact speed
    np.testing.assert_allclose(sim.velocities[:, 0], [-v, v], rtol=1e-3)


@pytest.mark.parametrize(
    "material",
    [
        Material("al-alloy", density=2699.0, youngs_modulus=7.0e10, poisson_ratio=0.3),
        Material("mg-alloy", density=1800.0, youngs_modulus=4.0e10, poisson_ratio=0.35),
    ],
    ids=lambda m: m.name,
)
def test_chung_ooi_2_sphere_on_rigid_plane(material):
    r, v = 0.1, 0.2
    name = material.name
    inter = {
        (name, "rigid"): Interaction(restitution=1.0, friction=0.0),
        (name, name): Interaction(restitution=1.0, friction=0.0),
    }
    e_star = material.youngs_modulus / (1 - material.poisson_ratio**2)
    m = material.density * 4 / 3 * math.pi * r**3
    d_max, f_max, t_c = hertz_theory(e_star, r, m, v)
    sim = Simulation([material, RIGID], inter, gravity=(0, 0, 0), dt=t_c / 2000)
    sim.add_particles([[0, 0, r + 1e-7]], r, name, velocities=[[0, 0, -v]])
    wall = sim.add_plane((0, 0, 0), (0, 0, 1), "rigid")
    peak_wall = [0.0]

    def cb(s):
        rec(s)
        peak_wall[0] = max(peak_wall[0], -s.wall_force(wall)[2])

    rec = Recorder(lambda s: r - float(s.positions[0, 2]))
    sim.run(1.3 * t_c, callback=cb)
    assert rec.max_overlap == pytest.approx(d_max, rel=0.01)
    assert rec.max_force == pytest.approx(f_max, rel=0.01)
    assert peak_wall[0] == pytest.approx(f_max, rel=0.01)  # action = reaction on the wall
    assert rec.contact_steps * sim.dt == pytest.approx(t_c, rel=0.01)
    assert sim.velocities[0, 2] == pytest.approx(v, rel=1e-3)


def test_chung_ooi_3_restitution_sweep():
    mat = Material("al-alloy", density=2699.0, youngs_modulus=7.0e10, poisson_ratio=0.3)
    r, v = 0.1, 3.9
    e_in = np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    mats = [Material(f"p{k}", 2699.0, 7.0e10, 0.3) for k in range(e_in.size)]
    inter = {
        (m.name, "rigid"): Interaction(restitution=e, friction=0.0)
        for m, e in zip(mats, e_in, strict=True)
    }
    inter.update({(m.name, m.name): Interaction(restitution=1.0, friction=0.0) for m in mats})
    e_star = mat.youngs_modulus / (1 - 0.3**2)
    m = mat.density * 4 / 3 * math.pi * r**3
    _, _, t_c = hertz_theory(e_star, r, m, v)
    sim = Simulation(mats + [RIGID], inter, gravity=(0, 0, 0), dt=t_c / 1000)
    for k, mk in enumerate(mats):  # one sphere per restitution, far apart on the same plane
        sim.add_particles([[3 * r * k, 0, r + 1e-6]], r, mk.name, velocities=[[0, 0, -v]])
    sim.add_plane((0, 0, 0), (0, 0, 1), "rigid")
    sim.run(1.5 * t_c)
    e_out = sim.velocities[:, 2] / v
    np.testing.assert_allclose(e_out, e_in, rtol=0.01)


def _load_ref(name):
    data = np.loadtxt(REF4 / name)
    return data[:, 0], data[:, 1]


def test_chung_ooi_4_oblique_impacts():
    mat = Material("alumina", density=4000.0, youngs_modulus=3.8e11, poisson_ratio=0.23)
    mu, e, r, speed = 0.092, 0.98, 0.0025, 3.9
    angles = np.array([5, 10, 15, 20, 25, 30, 35, 40, 50, 60, 70, 80, 85.0])
    inter = {
        ("alumina", "rigid"): Interaction(restitution=e, friction=mu),
        ("alumina", "alumina"): Interaction(restitution=e, friction=mu),
    }
    sim = Simulation([mat, RIGID], inter, gravity=(0, 0, 0), dt=5e-9)
    th = np.radians(angles)
    pos = np.column_stack(
        [0.02 * np.arange(angles.size), np.zeros(angles.size), np.full(angles.size, r + 1e-9)]
    )
    vel = np.column_stack([speed * np.sin(th), np.zeros(angles.size), -speed * np.cos(th)])
    sim.add_particles(pos, r, "alumina", velocities=vel)
    sim.add_plane((0, 0, 0), (0, 0, 1), "rigid")
    sim.run(2e-5)
    v_after = sim.velocities
    w_after = sim.angular_velocities
    assert sim.contact_count == 0
    vt0 = speed * np.sin(th)
    vn1 = v_after[:, 2]
    np.testing.assert_allclose(vn1, e * speed * np.cos(th), rtol=2e-3)
    e_t = v_after[:, 0] / vt0
    # the reference uses the opposite sign for the spin (omega_y here is positive for +x motion)
    omega = -w_after[:, 1]
    contact_vt = v_after[:, 0] - r * w_after[:, 1]
    rebound = np.degrees(np.arctan2(contact_vt, vn1))
    # gross sliding above tan(theta) = 3.5 mu (1 + e): rigid-body impulse theory exactly
    slide = np.tan(th) > 3.5 * mu * (1 + e) * 1.15
    np.testing.assert_allclose(e_t[slide], 1 - mu * (1 + e) / np.tan(th[slide]), rtol=2e-3)
    np.testing.assert_allclose(
        omega[slide], -2.5 * mu * (1 + e) * speed * np.cos(th[slide]) / r, rtol=2e-3
    )
    # published curves (digitised): within 5 % (angles in degrees within 1.5 deg)
    ang, ref = _load_ref("tangential_restitution.dat")
    mine = np.interp(ang, angles, e_t)
    np.testing.assert_allclose(mine, ref, rtol=0.05)
    ang, ref = _load_ref("rebound_angular_velocity.dat")
    mine = np.interp(ang, angles, omega)
    np.testing.assert_allclose(mine, ref, rtol=0.05, atol=15.0)
    ang, ref = _load_ref("rebound_angle.dat")
    mine = np.interp(ang, angles, rebound)
    np.testing.assert_allclose(mine, ref, atol=1.5)
    # the tangential restitution has its minimum near 20 deg
    assert angles[np.argmin(e_t)] in (15.0, 20.0, 25.0)


def _resting_sphere_sim(
    theta_deg, mu, rotation_locked, rolling_friction=0.0, rolling_model="constant-torque"
):
    mat = Material("bead", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    floor = Material("floor", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {
        ("bead", "floor"): Interaction(0.3, mu, rolling_friction=rolling_friction),
        ("bead", "bead"): Interaction(0.3, mu),
    }
    g = 9.81
    th = math.radians(theta_deg)
    sim = Simulation(
        [mat, floor], inter, gravity=(g * math.sin(th), 0, -g * math.cos(th)), dt=2e-5,
        rolling_model=rolling_model,
    )  # fmt: skip
    r = 0.005
    m = 2500 * 4 / 3 * math.pi * r**3
    e_star = 1.0 / (2 * (1 - 0.3**2) / 1e7)
    delta0 = (m * g * math.cos(th) / (4 / 3 * e_star * math.sqrt(r))) ** (2 / 3)
    sim.add_particles([[0, 0, r - delta0]], r, "bead")
    sim.add_plane((0, 0, 0), (0, 0, 1), "floor")
    if rotation_locked:
        sim._inv_inertia[:] = 0.0  # a non-rotating particle: the Coulomb block problem
    return sim


@pytest.mark.parametrize("theta_deg,slides", [(15.0, False), (18.0, True)])
def test_incline_non_rotating_slides_iff_tan_exceeds_mu(theta_deg, slides):
    mu = 0.3  # tan(15 deg) = 0.268 < mu < tan(18 deg) = 0.325
    sim = _resting_sphere_sim(theta_deg, mu, rotation_locked=True)
    sim.run(0.05)
    x1, v1 = sim.positions[0, 0], sim.velocities[0, 0]
    sim.run(0.1)
    x2, v2 = sim.positions[0, 0], sim.velocities[0, 0]
    th = math.radians(theta_deg)
    if slides:
        a = 9.81 * (math.sin(th) - mu * math.cos(th))
        assert (v2 - v1) / 0.1 == pytest.approx(a, rel=0.02)
    else:
        assert abs(x2 - x1) < 1e-7 and abs(v2) < 1e-5


def test_set_interactions_changes_friction_mid_run_and_keeps_the_state():
    """A Coulomb block on a 15 deg incline holds at mu 0.3 (tan 15 deg = 0.268), slides at
    g (sin - 0.1 cos) once the table says mu 0.1, and is braked at g (0.3 cos - sin) once it
    says 0.3 again."""
    sim = _resting_sphere_sim(15.0, 0.3, rotation_locked=True)
    sim.run(0.05)
    v0 = sim.velocities[0, 0]
    assert abs(v0) < 1e-5
    slippery = {("bead", "floor"): Interaction(0.3, 0.1), ("bead", "bead"): Interaction(0.3, 0.1)}
    sim.set_interactions(slippery)
    sim.run(0.1)
    th = math.radians(15.0)
    a = 9.81 * (math.sin(th) - 0.1 * math.cos(th))
    assert sim.n_particles == 1 and sim.time == pytest.approx(0.15)
    assert (sim.velocities[0, 0] - v0) / 0.1 == pytest.approx(a, rel=0.02)
    rough = {("bead", "floor"): Interaction(0.3, 0.3), ("bead", "bead"): Interaction(0.3, 0.3)}
    sim.set_interactions(rough)
    v1 = sim.velocities[0, 0]
    sim.run(0.1)  # mu 0.3 brakes the sliding block at g (0.3 cos - sin) = 0.30 m/s2
    braking = 9.81 * (0.3 * math.cos(th) - math.sin(th))
    assert (v1 - sim.velocities[0, 0]) / 0.1 == pytest.approx(braking, rel=0.03)


def test_set_interactions_refuses_an_incomplete_table_and_keeps_the_old_one():
    sim = _resting_sphere_sim(15.0, 0.3, rotation_locked=True)
    before = sim._interactions, sim._prm.copy(), sim._resolved.copy()
    # the like pair resolves (with mu 0.1) before the missing bead-floor pair fails
    with pytest.raises(ValueError, match=r"interactions must contain the pair \('bead', 'floor'\)"):
        sim.set_interactions({("bead", "bead"): Interaction(0.3, 0.1)})
    assert sim._interactions is before[0]
    np.testing.assert_array_equal(sim._prm, before[1])
    np.testing.assert_array_equal(sim._resolved, before[2])
    with pytest.raises(ValueError, match=r"interactions key .* unknown material 'glass'"):
        sim.set_interactions({("bead", "glass"): Interaction(0.3, 0.1)})
    sim.run(0.05)
    assert abs(sim.velocities[0, 0]) < 1e-5  # still held at mu 0.3


@pytest.mark.parametrize("theta_deg,slips", [(40.0, False), (55.0, True)])
def test_incline_free_sphere_rolls_or_slips(theta_deg, slips):
    mu = 0.3  # a solid sphere slips iff tan(theta) > 3.5 mu = 1.05 (46.4 deg)
    sim = _resting_sphere_sim(theta_deg, mu, rotation_locked=False)
    sim.run(0.05)
    v1 = sim.velocities[0, 0]
    sim.run(0.1)
    v2 = sim.velocities[0, 0]
    slip = v2 - 0.005 * sim.angular_velocities[0, 1]
    th = math.radians(theta_deg)
    a = (v2 - v1) / 0.1
    if slips:
        assert a == pytest.approx(9.81 * (math.sin(th) - mu * math.cos(th)), rel=0.02)
        assert slip > 0.05
    else:
        assert a == pytest.approx(5 / 7 * 9.81 * math.sin(th), rel=0.02)
        assert abs(slip) < 1e-3 * v2


@pytest.mark.parametrize("rolling_model", ["constant-torque", "epsd"])
def test_rolling_resistance_stopping_distance(rolling_model):
    mu_r, v0, r = 0.05, 0.3, 0.005
    sim = _resting_sphere_sim(0.0, 0.5, False, rolling_friction=mu_r, rolling_model=rolling_model)
    # restart with a rolling state: v = omega x (R up) -> omega_y = v / R
    sim2 = Simulation(
        list(sim._materials.values()), sim._interactions, gravity=(0, 0, -9.81), dt=2e-5,
        rolling_model=rolling_model,
    )  # fmt: skip
    sim2.add_particles(
        sim.positions, r, "bead", velocities=[[v0, 0, 0]], angular_velocities=[[0, v0 / r, 0]]
    )
    sim2.add_plane((0, 0, 0), (0, 0, 1), "floor")
    expected = 7 * v0**2 / (10 * mu_r * 9.81)  # energy 7/10 m v^2 against torque mu_r R m g
    sim2.run(2 * expected / v0 * 1.3)
    assert abs(sim2.velocities[0, 0]) < 1e-3 * v0
    assert sim2.positions[0, 0] == pytest.approx(expected, rel=0.02)


def _jkr_pair(w, r1, r2, v_sep):
    mat = Material("sticky", density=1e9, youngs_modulus=1e7, poisson_ratio=0.3)
    # e = 1: no damping, so the quasi-static separation follows the elastic JKR curve
    inter = {("sticky", "sticky"): Interaction(restitution=1.0, friction=0.0, surface_energy=w)}
    sim = Simulation([mat], inter, gravity=(0, 0, 0), dt=2e-6, cohesion_model="jkr")
    d0 = 1e-6
    sim.add_particles(
        [[-r1 + d0 / 2, 0, 0], [r2 - d0 / 2, 0, 0]], [r1, r2], "sticky",
        velocities=[[-v_sep / 2, 0, 0], [v_sep / 2, 0, 0]],
    )  # fmt: skip
    return sim


def test_jkr_pull_off_force_of_two_spheres():
    w, r1, r2 = 0.05, 0.002, 0.003
    r_eff = r1 * r2 / (r1 + r2)
    sim = _jkr_pair(w, r1, r2, 2e-5)
    e_star = 1e7 / (2 * (1 - 0.3**2))
    f_min = [0.0]
    gaps = []

    def cb(s):
        fx = s.forces[1, 0]  # force on the right sphere: negative = pulled back (tension)
        f_min[0] = min(f_min[0], fx)
        if s.pair_contact_count == 0 and abs(fx) == 0.0 and not gaps:
            gaps.append(float(np.linalg.norm(np.diff(s.positions, axis=0))) - r1 - r2)

    sim.run(0.12, callback=cb)
    assert -f_min[0] == pytest.approx(1.5 * math.pi * w * r_eff, rel=0.02)
    # the contact broke at the JKR pull-off separation 3 a_min^2 / R*
    a_min = (math.pi * w * r_eff**2 / (8 * e_star)) ** (1 / 3)
    assert gaps and gaps[0] == pytest.approx(3 * a_min**2 / r_eff, rel=0.03)


def test_jkr_force_curve_matches_theory():
    w, r1, r2 = 0.05, 0.002, 0.003
    r_eff = r1 * r2 / (r1 + r2)
    e_star = 1e7 / (2 * (1 - 0.3**2))
    sim = _jkr_pair(w, r1, r2, 2e-5)
    pairs = []

    def cb(s):
        gap = float(np.linalg.norm(np.diff(s.positions, axis=0))) - r1 - r2
        if abs(s.forces[1, 0]) > 0:
            pairs.append((-gap, s.forces[1, 0]))

    sim.run(0.1, callback=cb, every=50)
    assert len(pairs) > 20
    for delta, f in pairs:
        a = brentq(
            lambda a, d=delta: a * a / r_eff - math.sqrt(2 * math.pi * w * a / e_star) - d,
            (math.pi * w * r_eff**2 / (8 * e_star)) ** (1 / 3),
            1e-2,
        )
        f_el = 4 * e_star * a**3 / (3 * r_eff) - math.sqrt(8 * math.pi * w * e_star * a**3)
        # quasi-static separation of heavy spheres: the JKR force within 0.5 % of F_pulloff
        assert f == pytest.approx(f_el, abs=0.005 * 1.5 * math.pi * w * r_eff)


def test_energy_conserved_in_elastic_frictionless_box():
    mat = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(restitution=1.0, friction=0.0)}
    sim = Simulation([mat], inter, gravity=(0, 0, 0), dt=1e-5)
    rng = np.random.default_rng(3)
    L = 0.02
    box = Box((0, 0, 0), (L, L, L))
    sim.fill(box, (0.0008, 0.0012), "m", count=150, seed=1)
    n = sim.n_particles
    vel = rng.normal(0, 0.5, (n, 3))
    sim2 = Simulation([mat], inter, gravity=(0, 0, 0), dt=1e-5)
    sim2.add_particles(sim.positions, sim.radii, "m", velocities=vel)
    for axis in range(3):
        nrm = np.eye(3)[axis]
        sim2.add_plane((0, 0, 0), nrm, "m")
        sim2.add_plane(L * nrm, -nrm, "m")

    def energy(s):
        pos, rad = s.positions, s.radii
        e_star = 1e7 / (2 * (1 - 0.3**2))
        pe = 0.0
        d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        rs = rad[:, None] + rad[None]
        iu = np.triu_indices(len(rad), 1)
        ov = (rs - d)[iu]
        reff = (rad[:, None] * rad[None] / rs)[iu]
        sel = ov > 0
        pe += np.sum(8 / 15 * e_star * np.sqrt(reff[sel]) * ov[sel] ** 2.5)
        e_wall = 1e7 / (2 * (1 - 0.3**2))
        for axis in range(3):
            for dist in (pos[:, axis], L - pos[:, axis]):
                ovw = rad - dist
                s_ = ovw > 0
                pe += np.sum(8 / 15 * e_wall * np.sqrt(rad[s_]) * ovw[s_] ** 2.5)
        return s.kinetic_energy() + pe

    sim2.run(0.0)
    e0 = energy(sim2)
    energies = []
    sim2.run(10000 * 1e-5, callback=lambda s: energies.append(energy(s)), every=500)
    assert sim2.step_count == 10000
    assert max(abs(e - e0) for e in energies) < 0.005 * e0


def test_periodic_reentry_and_collision_across_the_seam():
    mat = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(restitution=1.0, friction=0.0)}
    r = 0.001
    sim = Simulation([mat], inter, gravity=(0, 0, 0), dt=1e-5, periodic={"x": (0.0, 0.02)})
    # a lone particle crosses x = 0.02 and re-enters near x = 0
    sim.add_particles([[0.019, 0.01, 0.0]], r, "m", velocities=[[0.5, 0, 0]])
    # two particles each side of the seam collide across it (equal masses, elastic: swap)
    sim.add_particles(
        [[0.0015, 0.0, 0.0], [0.0185, 0.0, 0.0]], r, "m", velocities=[[-0.2, 0, 0], [0.2, 0, 0]]
    )
    touched = []
    sim.run(0.004, callback=lambda s: touched.append(s.pair_contact_count), every=10)
    pos, vel = sim.positions, sim.velocities
    assert pos[0, 0] == pytest.approx(0.019 + 0.5 * 0.004 - 0.02, abs=1e-9)
    assert max(touched) == 1
    np.testing.assert_allclose(vel[1:, 0], [0.2, -0.2], rtol=1e-3)


def test_outlet_deletes_particles_and_counts_their_mass():
    mat = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(restitution=0.5, friction=0.3)}
    sim = Simulation([mat], inter, gravity=(0, 0, -9.81), dt=2e-5)
    ids = sim.fill(Box((0, 0, 0.01), (0.02, 0.02, 0.04)), (0.0008, 0.0012), "m", count=80, seed=2)
    masses = dict(zip(sim.ids, sim.masses, strict=True))
    z0 = dict(zip(sim.ids, sim.positions[:, 2], strict=True))
    out = sim.add_outlet(Box((-1, -1, -1), (1, 1, 0.0)))
    t = 0.05
    sim.run(t)
    # free fall (no collisions among these sparse particles is not guaranteed, so test mass)
    gone = sorted(set(ids) - set(sim.ids))
    assert sim.outlet_count(out) == len(gone) > 0
    assert sim.outlet_mass(out) == pytest.approx(sum(masses[i] for i in gone), rel=1e-12)
    assert sim.n_particles + len(gone) == 80
    assert np.all(sim.positions[:, 2] > -0.5 * 9.81 * 2e-5**2 - 9.81 * t * 2e-5 - 1e-9)
    assert all(z0[i] < 0.5 * 9.81 * t**2 + 0.0012 for i in gone)


def _stream_into_an_outlet(outlet: bool):
    """20 separate particles (r 1 mm, 5 mm apart) moving down at 0.05 m/s without gravity; the
    centre of particle k crosses z = 0 in the middle of step 50 + 97 k + 1 (dt 1e-5 s)."""
    mat = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(restitution=0.5, friction=0.3)}
    sim = Simulation([mat], inter, gravity=(0, 0, 0), dt=1e-5)
    v, dt = 0.05, 1e-5
    entry = 50 + 97 * np.arange(20) + 1
    z0 = (entry - 0.5) * v * dt
    pos = np.column_stack([0.005 * np.arange(20), np.zeros(20), z0])
    sim.add_particles(pos, 0.001, "m", velocities=[[0.0, 0.0, -v]] * 20)
    out = sim.add_outlet(Box((-1, -1, -1), (1, 1, 0.0))) if outlet else None
    return sim, out, entry


def test_an_outlet_counts_a_particle_at_its_step_and_costs_no_rebuild_of_its_own():
    sim, out, entry = _stream_into_an_outlet(outlet=True)
    seen = []

    def record(s):
        z_min = s.positions[:, 2].min(initial=np.inf)
        seen.append((s.step_count, s.outlet_count(out), s.n_particles, z_min))

    report = sim.run(2000 * 1e-5, callback=record, every=10)
    for step, counted, present, z_min in seen:
        entered = int((entry <= step).sum())
        assert counted == entered  # counted at the step the centre entered
        assert present == 20 - entered  # the callback sees none past the outlet
        assert z_min > 0.0
    assert sim.outlet_count(out) == 20 and sim.n_particles == 0 and report.deleted == 20
    # no rebuild for an entry: the outlet adds none to the displacement-driven rebuilds
    bare, _, _ = _stream_into_an_outlet(outlet=False)
    bare_report = bare.run(2000 * 1e-5)
    sim2, out2, _ = _stream_into_an_outlet(outlet=True)
    report2 = sim2.run(2000 * 1e-5)
    assert bare_report.rebuilds >= 10  # 1 mm of travel, a rebuild per 50 um (half the skin)
    assert report2.rebuilds <= bare_report.rebuilds + 1  # + the flush at the end of the run
    assert sim2.outlet_count(out2) == 20


# ------------------------------------------------------------------------------ bad input
def _basic():
    mat = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    steel = Material("steel", density=7850.0, youngs_modulus=2.1e11, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(restitution=0.5, friction=0.3)}
    return [mat, steel], inter


def test_bad_inputs_raise_clear_errors():
    mats, inter = _basic()
    sim = Simulation(mats, inter)
    with pytest.raises(ValueError, match=r"radii must be > 0, got -0.001"):
        sim.add_particles([[0, 0, 0]], -0.001, "m")
    with pytest.raises(ValueError, match=r"material must be one of .*unknown material 'glass'"):
        sim.add_particles([[0, 0, 0]], 0.001, "glass")
    with pytest.raises(ValueError, match=r"normal must have non-zero length"):
        sim.add_plane((0, 0, 0), (0, 0, 0), "m")
    with pytest.raises(ValueError, match=r"pair \('m', 'steel'\)"):
        sim.add_particles([[0, 0, 0.01]], 0.001, "m")
        sim.add_plane((0, 0, 0), (0, 0, 1), "steel")
    sim = Simulation(mats, inter, dt=1e-3)
    with pytest.raises(ValueError, match=r"dt must be <= 40% of the Rayleigh time .* use dt <="):
        sim.add_particles([[0, 0, 0]], 0.001, "m")
    sim = Simulation(mats, inter)
    sim.add_particles([[0, 0, 0], [0.0019, 0, 0]], 0.001, "m")
    with pytest.raises(
        ValueError, match=r"initial overlap must be <= 5% .* got 0.1 between particles 0 and 1"
    ):
        sim.run(1e-4)
    with pytest.raises(ValueError, match=r"surface_energy needs cohesion_model='jkr'"):
        Simulation(mats, {("m", "m"): Interaction(0.5, 0.3, surface_energy=0.1)})
    with pytest.raises(ValueError, match=r"rolling_model must be one of"):
        Simulation(mats, inter, rolling_model="type-a")
    with pytest.raises(ValueError, match=r"restitution must be in \(0, 1\], got 0$"):
        Interaction(0.0, 0.3)
    with pytest.raises(ValueError, match=r"poisson_ratio must be in"):
        Material("x", 1000.0, 1e7, 0.5)
    with pytest.raises(ValueError, match=r"interactions key .* unknown material 'glass'"):
        Simulation(mats, {("m", "glass"): Interaction(0.5, 0.3)})
    with pytest.raises(ValueError, match=r"periodic\['x'\] must be \(lo, hi\) with hi > lo"):
        Simulation(mats, inter, periodic={"x": (1.0, 0.0)})
    for bad in (0.0, -0.1, float("nan"), "wide"):
        with pytest.raises(ValueError, match=r"skin_fraction must be a finite number > 0"):
            Simulation(mats, inter, skin_fraction=bad)


def test_overlap_limit_stops_the_run_with_advice():
    mats, inter = _basic()
    # soft particles slammed together at a dt the Rayleigh check allows but speed does not
    sim = Simulation(mats, inter, gravity=(0, 0, 0))
    sim.add_particles([[0, 0, 0], [0.0021, 0, 0]], 0.001, "m", velocities=[[30, 0, 0], [-30, 0, 0]])
    with pytest.raises(
        SimulationError, match=r"largest overlap .* passed the limit 20%.*reduce dt"
    ):
        sim.run(1e-3)


# ------------------------------------------------------------------ slow: angle of repose
R_HEAP = 0.0015


def heap_angle(rolling_friction: float, n_batches: int = 24, seed: int = 0) -> float:
    """Pour spheres from a narrow column onto a rough floor (quasi-2D: periodic in y) and
    return the heap's angle of repose (deg) from straight-line fits to both flanks."""
    mat = Material("grain", density=2500.0, youngs_modulus=5e6, poisson_ratio=0.3)
    inter = {
        ("grain", "grain"): Interaction(0.3, 0.5, rolling_friction=rolling_friction),
        ("grain", "floor"): Interaction(0.3, 0.8, rolling_friction=max(rolling_friction, 0.3)),
    }
    floor = Material("floor", density=2500.0, youngs_modulus=5e6, poisson_ratio=0.3)
    ly = 0.0105
    # a wide skin: the grains fall at up to 1.5 m/s, and the default 10 % skin rebuilt the list
    # every few steps (4-batch pour: 3,521 rebuilds at 0.1, 861 at 0.5; 4x less CPU)
    sim = Simulation(
        [mat, floor], inter, gravity=(0, 0, -9.81), periodic={"y": (0.0, ly)},
        rolling_model="constant-torque", skin_fraction=0.5,
    )  # fmt: skip
    sim.add_plane((0, 0, 0), (0, 0, 1), "floor")
    sim.add_outlet(Box((-1, -1, -1), (-0.09, 1, 1)))
    sim.add_outlet(Box((0.09, -1, -1), (1, 1, 1)))
    column = Box((-0.006, 0.0, 0.07), (0.006, ly, 0.09))
    pour(sim, column, (0.95 * R_HEAP, 1.05 * R_HEAP), "grain", batches=n_batches, count=40,
         interval=0.06, settle=0.6, first_seed=seed)  # fmt: skip
    assert sim.kinetic_energy() < 1e-6
    return flank_fit(sim.positions, 0.09, 2 * R_HEAP).angle_deg


@pytest.mark.slow
def test_angle_of_repose_rises_with_rolling_friction():
    # one thread: for ~1,000 grains two threads only add the wait for the second thread at
    # every parallel region (milliseconds each on a loaded machine)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        low = heap_angle(0.02)
        high = heap_angle(0.3)
    finally:
        numba.set_num_threads(old)
    print(f"angle of repose: mu_r 0.02 -> {low:.1f} deg, mu_r 0.3 -> {high:.1f} deg")
    assert high > low + 5.0
    assert 10.0 < low < 45.0


# ---------------------------------------------------------- changes inside a run's callback
def test_a_particle_added_in_a_callback_falls_freely_within_the_same_run():
    mats, inter = _basic()
    g, dt, z0 = 9.81, 1e-5, 0.02
    sim = Simulation(mats, inter, gravity=(0, 0, -g), dt=dt)
    sim.add_plane((0, 0, 0), (0, 0, 1), "m")
    sim.add_particles([[0.05, 0.0, 0.0011]], 0.001, "m")  # one already resting near the floor
    added = {}

    def cb(s):
        if s.step_count == 500:
            added["id"] = int(s.add_particles([[0.0, 0.0, z0]], 0.001, "m")[0])
            added["t0"] = s.time

    sim.run(0.05, callback=cb, every=100)
    t = sim.time - added["t0"]
    k = int(np.flatnonzero(sim.ids == added["id"])[0])
    # velocity Verlet is exact for a constant force: z(t) = z0 - g t^2 / 2 to round-off
    assert t > 0.04
    assert sim.positions[k, 2] == pytest.approx(z0 - 0.5 * g * t * t, abs=1e-12)
    assert sim.velocities[k, 2] == pytest.approx(-g * t, abs=1e-12)


def test_a_callback_may_not_lower_the_default_time_step():
    mats, inter = _basic()
    sim = Simulation(mats, inter, gravity=(0, 0, -9.81))
    sim.add_particles([[0.0, 0.0, 0.01]], 0.001, "m")

    def cb(s):
        s.add_particles([[0.01, 0.0, 0.01]], 0.0002, "m")

    with pytest.raises(ValueError, match="particles added in a callback must not lower the time"):
        sim.run(20 * sim.dt, callback=cb, every=10)


# ------------------------------------------------------------- deletion and the mass balance
def test_domain_and_id_deletions_balance_the_mass_inserted_per_material():
    heavy = Material("heavy", density=7000.0, youngs_modulus=1e7, poisson_ratio=0.3)
    light = Material("light", density=1200.0, youngs_modulus=1e7, poisson_ratio=0.3)
    inter = {(a, b): Interaction(0.5, 0.3) for a in ("heavy", "light") for b in ("heavy", "light")}
    # tilted: the bed slides along +x, out of the domain's end
    sim = Simulation([heavy, light], inter, gravity=(4.0, 0.0, -9.81), dt=1e-5,
                     periodic={"y": (0.0, 0.03)})  # fmt: skip
    sim.add_plane((0, 0, 0), (0, 0, 1), "heavy")
    sim.fill(Box((0.0, 0.0, 0.001), (0.018, 0.03, 0.01)), 0.001, "light", count=40, seed=1)
    src = Box((0.0, 0.0, 0.03), (0.018, 0.03, 0.04))
    sim.add_insertion(src, 0.001, "heavy", count_rate=4000.0, every=250, seed=2)
    sim.add_insertion(src, (0.0008, 0.001), "light", mass_rate=0.02, every=250, seed=3,
                      velocity=(0.4, 0.0, 0.0))  # fmt: skip
    # the domain ends at x = 0.02; along the periodic y it is unbounded
    domain = sim.set_domain(Box((-0.01, 1.0, -0.01), (0.02, 2.0, 0.05)))
    deleted = []

    def cb(s):
        lowest = s.ids[np.argsort(s.positions[:, 2])[:3]]
        deleted.append(s.delete_particles(lowest))

    report = sim.run(0.1, callback=cb, every=2000)
    book = sim.mass_balance()
    assert report.deleted == sim.outlet_count(domain) > 0
    assert book.outlet_count.sum() == sim.outlet_count(domain)
    assert book.deleted_ids_count.sum() == 15 and sum(deleted) > 0
    np.testing.assert_array_equal(
        book.added_count, book.present_count + book.outlet_count + book.deleted_ids_count
    )
    np.testing.assert_allclose(
        book.added_mass, book.present_mass + book.outlet_mass + book.deleted_ids_mass, rtol=1e-12
    )
    assert book.deleted_ids_mass.sum() == pytest.approx(sum(deleted), rel=1e-12)
    for name in ("heavy", "light"):
        assert sim.outlet_mass(domain, name) == pytest.approx(book.outlet_mass[name], rel=1e-12)
        assert book.outlet_count[name] > 0  # both phases left through the domain's end
    pos = sim.positions
    assert pos[:, 0].max() <= 0.02 + 1e-3  # within a step of the domain's end at most
    with pytest.raises(ValueError, match="ids must be present, got unknown id 999999"):
        sim.delete_particles([999999])
    with pytest.raises(ValueError, match="domain must be set once"):
        sim.set_domain(Box((0, 0, 0), (1, 1, 1)))

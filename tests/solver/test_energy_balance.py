"""Energy accounting of the contacts (`Simulation.dissipated_energy`) against references: the
restitution loss (1 - e^2) KE of a normal impact, the Coulomb sliding power mu m g v, and the
energy balance of a paddle stirring a damped, frictional bed (drive work = change of kinetic,
gravitational and elastic energy + dissipation), with the elastic energy evaluated
independently from the positions (Hertz, Mindlin and rolling spring stiffnesses) and the
spring lengths the engine carries."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy.spatial import cKDTree
from turning_plate import turning_plate

from screwdoe.solver import Interaction, Material, Simulation
from screwdoe.solver._triangles import MeshTopology, sphere_contacts
from screwdoe.solver._walls import KEY_STRIDE

SOFT = Material("soft", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
STEEL = Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3)
R = 1e-3
G = 9.81


def _moduli(a, b):
    """(E*, G*) in closed form: 1/E* = sum (1 - nu^2)/E, 1/G* = sum 2 (2 - nu)(1 + nu)/E."""
    inv_e = sum((1 - m.poisson_ratio**2) / m.youngs_modulus for m in (a, b))
    inv_g = sum(
        2 * (2 - m.poisson_ratio) * (1 + m.poisson_ratio) / m.youngs_modulus for m in (a, b)
    )
    return 1.0 / inv_e, 1.0 / inv_g


def _rayleigh_time(m, r):
    shear = m.youngs_modulus / (2 * (1 + m.poisson_ratio))
    return math.pi * r * math.sqrt(m.density / shear) / (0.1631 * m.poisson_ratio + 0.8766)


# ------------------------------------------------------------------ (b) normal impact
@pytest.mark.parametrize("e", [0.2, 0.5])
def test_normal_impact_on_a_plane_dissipates_one_minus_e_squared_of_the_kinetic_energy(e):
    """A sphere hits a plane head-on at 0.5 m/s without gravity: the contacts dissipate
    (1 - e^2) KE_in (dt = 5 % of the Rayleigh time: the damped Hertz impact is resolved by
    about 60 steps), and exactly the kinetic energy the sphere lost."""
    sim = Simulation(
        [SOFT, STEEL],
        {
            ("soft", "soft"): Interaction(restitution=0.5, friction=0.3),
            ("soft", "steel"): Interaction(restitution=e, friction=0.3, rolling_friction=0.05),
        },
        gravity=(0.0, 0.0, 0.0),
        dt=0.05 * _rayleigh_time(SOFT, R),
        track_dissipation=True,
    )
    sim.add_particles([[0.0, 0.0, 1.0005 * R]], R, "soft", velocities=[[0.0, 0.0, -0.5]])
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "steel")
    assert sim.dt == pytest.approx(0.05 * sim.rayleigh_time(), rel=1e-12)
    ke_in = sim.kinetic_energy()
    with pytest.warns(RuntimeWarning, match="overlap"):  # 1.2 % peak overlap at 0.5 m/s
        sim.run(200 * sim.dt)
    assert sim.velocities[0, 2] > 0 and sim.contact_count == 0  # bounced off
    lost = ke_in - sim.kinetic_energy()
    dissipated = sim.dissipated_energy()
    print(f"impact e={e}: dissipated {dissipated:.6e} J, (1-e^2) KE {(1 - e * e) * ke_in:.6e} J")
    assert dissipated == pytest.approx((1 - e * e) * ke_in, rel=0.01)
    assert dissipated == pytest.approx(lost, rel=0.005)
    sim.reset_dissipated_energy()
    assert sim.dissipated_energy() == 0.0


# --------------------------------------------------------------- (c) Coulomb sliding
def test_spheres_sliding_at_constant_speed_dissipate_mu_m_g_v():
    """Spheres held by a frictionless fence on a plate turning about z slide on it at
    v = omega x (rolling friction above mu keeps them from spinning up): the dissipation
    rate is sum mu m g v."""
    mu, omega = 0.4, 1.5
    sim, _ = turning_plate(mu, omega, gravity=G, track_dissipation=True)
    sim.run(0.02)  # settle against the fence
    sim.reset_dissipated_energy()
    t0 = sim.time
    sim.run(0.05)
    rate = sim.dissipated_energy() / (sim.time - t0)
    slip = omega * np.hypot(*sim.positions[:, :2].T)
    expected = mu * sim.masses[0] * G * slip.sum()
    print(f"sliding: dissipation {rate:.6e} W, mu m g v {expected:.6e} W")
    assert rate == pytest.approx(expected, rel=0.02)


# ---------------------------------------------------------- (a) paddle energy balance
def _hertz(e_star, r_eff, delta):
    return 8.0 / 15.0 * e_star * np.sqrt(r_eff) * np.clip(delta, 0.0, None) ** 2.5


class _Bed:
    """The paddle bed of tests/solver/test_mesh_walls.py, damped, frictional, rolling."""

    def __init__(self, rolling_model):
        inter_ss = Interaction(restitution=0.5, friction=0.3, rolling_friction=0.05)
        inter_sw = Interaction(restitution=0.6, friction=0.4, rolling_friction=0.02)
        self.sim = sim = Simulation(
            [SOFT, STEEL],
            {("soft", "soft"): inter_ss, ("soft", "steel"): inter_sw},
            gravity=(0.0, 0.0, -G),
            rolling_model=rolling_model,
            track_dissipation=True,
        )
        self.rolling = {"ss": 0.05, "sw": 0.02}
        box = 0.012
        xs = np.arange(-0.0105, 0.0106, 2.1 * R)
        zs = np.arange(1.2 * R, 0.009, 2.1 * R)
        lattice = np.array([[x, y, z] for x in xs for y in xs for z in zs if abs(y) > 1.6 * R])
        rng = np.random.default_rng(0)
        lattice += rng.uniform(-0.02 * R, 0.02 * R, lattice.shape)
        sim.add_particles(lattice, R, "soft")
        self.planes = [((0, 0, 0), (0, 0, 1))] + [
            (tuple(s * box * np.eye(3)[a]), tuple(-s * np.eye(3)[a]))
            for a in (0, 1)
            for s in (1, -1)
        ]
        for p, n in self.planes:
            sim.add_plane(p, n, "steel")
        pv = np.array(
            [[-0.008, 0, 0.0005], [0.008, 0, 0.0005], [0.008, 0, 0.008], [-0.008, 0, 0.008]]
        )
        self.faces = np.array([[0, 1, 2], [0, 2, 3]])
        self.paddle = sim.add_mesh((pv, self.faces), "steel", axis=(0, 0, 1), angular_velocity=4.0)
        self.epsd = rolling_model == "epsd"

    def _springs(self, delta, e_star, g_star, r_eff, mu_r, h):
        """Mindlin (and default EPSD rolling) spring energy of contacts with overlap delta and
        history rows h (tangential spring, rolling rotation)."""
        a = np.sqrt(r_eff * np.clip(delta, 0.0, None))
        u = 0.5 * 8.0 * g_star * a * np.sum(h[:, 0:3] ** 2, axis=1)
        if self.epsd:
            k_r = 2.25 * mu_r**2 * r_eff**2 * 2.0 * e_star * a
            u += 0.5 * k_r * np.sum(h[:, 3:6] ** 2, axis=1)
        return float(u.sum())

    def energy(self):
        """(kinetic + gravitational, elastic) energy, J."""
        s = self.sim
        e_ss, g_ss = _moduli(SOFT, SOFT)
        e_sw, g_sw = _moduli(SOFT, STEEL)
        x = s._pos  # engine order, matching the history arrays
        u = 0.0
        pairs = cKDTree(x).query_pairs(2 * R, output_type="ndarray")
        d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
        u += _hertz(e_ss, R / 2, 2 * R - d).sum()
        # tangential (and rolling) springs of pairs from the half neighbour list
        rows = np.repeat(np.arange(x.shape[0]), np.diff(s._start))
        dp = 2 * R - np.linalg.norm(x[rows] - x[s._nbr], axis=1)
        live = dp > 0
        u += self._springs(dp[live], e_ss, g_ss, R / 2, self.rolling["ss"], s._hist[live])
        # walls: overlap of each live history row (planes: feature 0; paddle: its features)
        wkey, whist, n_slots = s._wkey, s._whist, s._n_slots
        for w, (p, n) in enumerate(self.planes):
            delta = R - (x - np.array(p, float)) @ np.array(n, float)
            u += _hertz(e_sw, R, delta).sum()
            sel = np.nonzero(wkey == w * KEY_STRIDE)[0]
            u += self._springs(delta[sel // n_slots], e_sw, g_sw, R, self.rolling["sw"], whist[sel])
        topo = MeshTopology((s.mesh_vertices(self.paddle), self.faces))
        wp = self.paddle.index
        for i in np.nonzero(np.abs(x[:, 2]) < 0.01)[0]:
            c = sphere_contacts(topo, x[i], R)
            u += _hertz(e_sw, R, c.overlap).sum()
            for k in range(len(c)):
                key = wp * KEY_STRIDE + int(c.key_triangle[k]) * 8 + int(c.key_feature[k])
                row = np.nonzero(wkey[i * n_slots : (i + 1) * n_slots] == key)[0]
                if row.size:
                    h = whist[i * n_slots + row]
                    u += self._springs(c.overlap[k : k + 1], e_sw, g_sw, R, self.rolling["sw"], h)
        mech = s.kinetic_energy() + G * float(s._mass @ x[:, 2])
        return mech, u


def test_paddle_drive_work_equals_energy_change_plus_dissipation():
    """int P dt (P = wall_power) = change of (kinetic + gravitational + elastic) energy +
    dissipated_energy within 2 %, for a paddle stirring a damped (e = 0.5/0.6), frictional
    (mu = 0.3/0.4) bed with constant-torque rolling friction, while the lattice collapses
    (impacts, sliding, rolling). The EPSD rolling model does not close to 2 % in this bed yet
    (docs/validation.md, Mesh walls)."""
    rolling_model = "constant-torque"
    bed = _Bed(rolling_model)
    sim = bed.sim
    sim.run(0.02)  # the paddle starts stirring
    mech0, el0 = bed.energy()
    sim.reset_dissipated_energy()
    power = [sim.wall_power(bed.paddle)]
    sim.run(0.03, callback=lambda s: power.append(s.wall_power(bed.paddle)), every=1)
    work = float(np.trapezoid(power, dx=sim.dt))
    mech1, el1 = bed.energy()
    dissipated = sim.dissipated_energy()
    print(
        f"paddle {rolling_model}: work {work:.6e} J, d(KE+PE) {mech1 - mech0:.6e} J, "
        f"d(elastic) {el1 - el0:.6e} J (elastic {el0:.3e} J), dissipated {dissipated:.6e} J, "
        f"balance {(mech1 - mech0 + el1 - el0 + dissipated) / work - 1:+.4%}"
    )
    assert dissipated > 0.5 * work  # the damped bed dissipates most of the drive work
    assert mech1 - mech0 + el1 - el0 + dissipated == pytest.approx(work, rel=0.02)


def test_dissipated_energy_is_the_same_for_the_same_thread_count():
    """Per-chunk accumulation reduced in chunk order: two runs with the same thread count give
    bit-identical dissipation (no write races)."""
    threads = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    values = []
    try:
        for _ in range(2):
            bed = _Bed("constant-torque")
            bed.sim.run(0.01)
            values.append(bed.sim.dissipated_energy())
    finally:
        numba.set_num_threads(threads)
    assert values[0] > 0.0
    assert values[0] == values[1]
    assert math.isfinite(values[0])


def test_dissipated_energy_needs_tracking():
    """A simulation built without track_dissipation refuses to report a count it never made,
    and a non-boolean option is refused naming the field."""
    sim = Simulation([SOFT], {("soft", "soft"): Interaction(restitution=0.5, friction=0.3)})
    with pytest.raises(RuntimeError, match="track_dissipation=True"):
        sim.dissipated_energy()
    with pytest.raises(ValueError, match="track_dissipation must be True or False, got 1"):
        Simulation(
            [SOFT],
            {("soft", "soft"): Interaction(restitution=0.5, friction=0.3)},
            track_dissipation=1,
        )

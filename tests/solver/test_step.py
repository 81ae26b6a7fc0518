"""The force kernel against a slow numpy pair loop, and thread determinism of the step loop."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from screwdoe.solver import Interaction, Material, Simulation
from screwdoe.solver._step import spill_layout

E, NU, RHO = 1e7, 0.3, 2500.0
MU, MU_R, REST = 0.4, 0.1, 0.5


def reference_forces(pos, vel, omg, rad, mass, dt, period, gravity, rolling):
    """Slow, obviously-correct forces and torques of a first step (all histories zero)."""
    n = len(rad)
    e_star = E / (2 * (1 - NU**2))
    g = E / (2 * (1 + NU))
    g_star = g / (2 * (2 - NU))
    beta = math.log(REST) / math.sqrt(math.log(REST) ** 2 + math.pi**2)
    inertia = 0.4 * mass * rad**2
    f = mass[:, None] * np.asarray(gravity)[None, :]
    t = np.zeros((n, 3))
    for i in range(n):
        for j in range(i + 1, n):
            d = pos[i] - pos[j]
            for a in range(3):
                if period[a] > 0:
                    d[a] -= period[a] * round(d[a] / period[a])
            dist = np.linalg.norm(d)
            delta = rad[i] + rad[j] - dist
            if delta <= 0:
                continue
            nrm = d / dist
            r_eff = rad[i] * rad[j] / (rad[i] + rad[j])
            m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
            ai, aj = rad[i] - delta / 2, rad[j] - delta / 2
            v = vel[i] - vel[j] - np.cross(ai * omg[i] + aj * omg[j], nrm)
            vn = v @ nrm
            s_n = 2 * e_star * math.sqrt(r_eff * delta)
            fn = 4 / 3 * e_star * math.sqrt(r_eff) * delta**1.5
            fn += 2 * math.sqrt(5 / 6) * beta * math.sqrt(s_n * m_eff) * vn
            vt = v - vn * nrm
            s_t = 8 * g_star * math.sqrt(r_eff * delta)
            gam_t = -2 * math.sqrt(5 / 6) * beta * math.sqrt(s_t * m_eff)
            ft = -s_t * vt * dt - gam_t * vt
            if np.linalg.norm(ft) > MU * abs(fn):
                ft *= MU * abs(fn) / np.linalg.norm(ft)
            w = omg[i] - omg[j]
            wr = w - (w @ nrm) * nrm
            ii = inertia[i] + mass[i] * ai**2
            ij = inertia[j] + mass[j] * aj**2
            i_eff = ii * ij / (ii + ij)
            cap = MU_R * r_eff * abs(fn)
            if rolling == "constant-torque":
                mr = -min(cap, i_eff * np.linalg.norm(wr) / dt) * wr / np.linalg.norm(wr)
            else:
                k_r = 2.25 * MU_R**2 * r_eff**2 * s_n
                c_r = 2 * 0.3 * math.sqrt(i_eff * k_r)
                mr = -k_r * wr * dt - c_r * wr
                if np.linalg.norm(mr) > cap:
                    mr *= cap / np.linalg.norm(mr)
            force = fn * nrm + ft
            f[i] += force
            f[j] -= force
            t[i] += -ai * np.cross(nrm, force) + mr
            t[j] += -aj * np.cross(nrm, force) - mr
    return f, t


def _packing(rolling, seed=0, layers=4, periodic=True, skin=None):
    """A jittered simple-cubic packing (spacing 2 mm, radii 0.995-1.015 mm): about half of the
    neighbour pairs overlap by up to 4 %."""
    mat = Material("m", density=RHO, youngs_modulus=E, poisson_ratio=NU)
    inter = {("m", "m"): Interaction(REST, MU, rolling_friction=MU_R)}
    L = 0.002 * 4
    per = {"x": (0.0, L), "y": (0.0, L)} if periodic else None
    sim = Simulation(
        [mat],
        inter,
        gravity=(0, 0, -9.81),
        dt=2e-5,
        periodic=per,
        rolling_model=rolling,
        skin_fraction=skin,
    )
    rng = np.random.default_rng(seed)
    g = (np.arange(4) + 0.5) * 0.002
    pos = np.array([[x, y, 0.0011 + 0.002 * k] for x in g for y in g for k in range(layers)])
    pos += rng.uniform(-5e-6, 5e-6, pos.shape)
    n = len(pos)
    rad = rng.uniform(0.000995, 0.001015, n)
    vel = rng.normal(0, 0.05, (n, 3))
    omg = rng.normal(0, 20.0, (n, 3))
    sim.add_particles(pos, rad, "m", velocities=vel, angular_velocities=omg)
    return sim


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("rolling", ["constant-torque", "epsd"])
def test_forces_match_numpy_pair_loop(rolling, threads):
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("needs 2 numba threads")
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        sim = _packing(rolling)
        sim.run(0.0)  # builds the list and evaluates the forces of the current state
    finally:
        numba.set_num_threads(old)
    if threads == 2:  # pairs across the chunk boundary go through the spill rows
        assert sim._bufs.spill.shape[0] > 10
    assert sim.pair_contact_count > 20
    period = np.array([0.008, 0.008, 0.0])
    f_ref, t_ref = reference_forces(
        sim.positions, sim.velocities, sim.angular_velocities, sim.radii, sim.masses, sim.dt,
        period, (0, 0, -9.81), rolling,
    )  # fmt: skip
    scale = np.abs(f_ref).max()
    np.testing.assert_allclose(sim.forces, f_ref, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(sim.torques, t_ref, rtol=0, atol=1e-10 * np.abs(t_ref).max())


def _settle_run(threads, steps=400):
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        sim = _packing("epsd", seed=4, layers=8)
        sim.add_plane((0, 0, 0), (0, 0, 1), "m")
        sim.run(steps * sim.dt)
        return sim.positions, sim.velocities, sim.angular_velocities
    finally:
        numba.set_num_threads(old)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_same_threads_identical_and_one_vs_two_threads_agree_to_round_off():
    a = _settle_run(2)
    b = _settle_run(2)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    c = _settle_run(1)
    for x, y in zip(a, c, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-9 * np.abs(y).max())


def test_spill_layout_matches_a_direct_count():
    """Spill rows: one per half-list entry whose partner lies beyond its chunk, in list order;
    the rows aimed at each particle listed in increasing order."""
    rng = np.random.default_rng(3)
    n = 50
    rows = [np.sort(rng.choice(np.arange(i + 1, n), min(n - i - 1, rng.integers(0, 6)),
                               replace=False)) for i in range(n)]  # fmt: skip
    start = np.zeros(n + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(r) for r in rows])
    nbr = np.concatenate(rows).astype(np.int32)
    bounds = np.array([0, 17, 33, 50], dtype=np.int64)
    spill_base, in_start, in_row = spill_layout(start, nbr, bounds)
    expected_targets = []
    base = [0]
    for t in range(3):
        hi = bounds[t + 1]
        for i in range(bounds[t], hi):
            expected_targets += [int(j) for j in rows[i] if j >= hi]
        base.append(len(expected_targets))
    assert spill_base.tolist() == base
    targets = np.array(expected_targets)
    for j in range(n):
        got = in_row[in_start[j] : in_start[j + 1]]
        assert got.tolist() == np.flatnonzero(targets == j).tolist()


def test_skin_does_not_change_the_physics():
    """A wide skin (fewer rebuilds, longer list) gives the same trajectory to round-off."""
    out = []
    for skin in (0.1, 0.6):
        sim = _packing("epsd", seed=4, layers=6, skin=skin)
        sim.add_plane((0, 0, 0), (0, 0, 1), "m")
        report = sim.run(300 * sim.dt)
        out.append((sim.positions, sim.velocities, report.rebuilds))
    (pa, va, ra), (pb, vb, rb) = out
    assert rb < ra
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-9 * np.abs(pa).max())
    np.testing.assert_allclose(va, vb, rtol=0, atol=1e-8 * np.abs(va).max())

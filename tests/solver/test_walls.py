"""Plane walls: forces on particles vs a numpy reference, wall force and torque about its origin."""

from __future__ import annotations

import math

import numpy as np

from screwdoe.solver import Interaction, Material, Simulation

E, NU, RHO, MU, REST = 1e7, 0.3, 2500.0, 0.4, 0.6


def test_plane_forces_wall_force_and_torque_match_numpy_reference():
    mat = Material("m", density=RHO, youngs_modulus=E, poisson_ratio=NU)
    steel = Material("steel", density=7850.0, youngs_modulus=2e11, poisson_ratio=0.3)
    inter = {("m", "m"): Interaction(REST, MU), ("m", "steel"): Interaction(REST, MU)}
    sim = Simulation([mat, steel], inter, gravity=(0, 0, 0), dt=2e-5)
    rng = np.random.default_rng(2)
    n = 12
    normal = np.array([0.3, -0.2, 1.0])
    normal /= np.linalg.norm(normal)
    point = np.array([0.01, 0.02, -0.003])
    # particles spread along the plane, each touching it with an overlap of 0.1-4 %
    t1 = np.cross(normal, [1.0, 0, 0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    rad = rng.uniform(0.001, 0.002, n)
    ov = rng.uniform(0.001, 0.04, n) * rad
    pos = point + (np.arange(n)[:, None] * 0.005) * t1 + rng.uniform(-1, 1, (n, 1)) * 0.002 * t2
    pos += (rad - ov)[:, None] * normal
    vel = rng.normal(0, 0.1, (n, 3))
    omg = rng.normal(0, 30, (n, 3))
    sim.add_particles(pos, rad, "m", velocities=vel, angular_velocities=omg)
    wall = sim.add_plane(point, normal, "steel")
    sim.run(0.0)
    # reference
    e_star = 1 / ((1 - NU**2) / E + (1 - 0.09) / 2e11)
    g_star = 1 / ((2 - NU) / (E / (2 * (1 + NU))) + (2 - 0.3) / (2e11 / 2.6))
    beta = math.log(REST) / math.sqrt(math.log(REST) ** 2 + math.pi**2)
    m = RHO * 4 / 3 * math.pi * rad**3
    f_ref = np.zeros((n, 3))
    t_ref = np.zeros((n, 3))
    wf, wt = np.zeros(3), np.zeros(3)
    for i in range(n):
        d = (pos[i] - point) @ normal
        delta = rad[i] - d
        a = rad[i] - delta / 2
        v = vel[i] - a * np.cross(omg[i], normal)
        vn = v @ normal
        fn = 4 / 3 * e_star * math.sqrt(rad[i]) * delta**1.5
        fn += (
            2
            * math.sqrt(5 / 6)
            * beta
            * math.sqrt(2 * e_star * math.sqrt(rad[i] * delta) * m[i])
            * vn
        )
        vt = v - vn * normal
        s_t = 8 * g_star * math.sqrt(rad[i] * delta)
        ft = -s_t * vt * 2e-5 + 2 * math.sqrt(5 / 6) * beta * math.sqrt(s_t * m[i]) * vt
        if np.linalg.norm(ft) > MU * abs(fn):
            ft *= MU * abs(fn) / np.linalg.norm(ft)
        f = fn * normal + ft
        f_ref[i] = f
        t_ref[i] = -a * np.cross(normal, f)
        c = pos[i] - (d + delta / 2) * normal
        wf -= f
        wt -= np.cross(c - point, f)
    np.testing.assert_allclose(sim.forces, f_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(sim.torques, t_ref, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(sim.wall_force(wall), wf, rtol=1e-10)
    np.testing.assert_allclose(sim.wall_torque(wall), wt, rtol=1e-9, atol=1e-15)
    assert sim.wall_contact_count == n


def test_resting_bed_weight_on_floor():
    mat = Material("m", density=RHO, youngs_modulus=E, poisson_ratio=NU)
    inter = {("m", "m"): Interaction(0.3, 0.5)}
    sim = Simulation(
        [mat], inter, gravity=(0, 0, -9.81), dt=2e-5, periodic={"x": (0, 0.01), "y": (0, 0.01)}
    )
    g = (np.arange(5) + 0.5) * 0.002
    pos = np.array([[x, y, 0.00102 + 0.00205 * k] for x in g for y in g for k in range(3)])
    sim.add_particles(pos, 0.001, "m")
    floor = sim.add_plane((0, 0, 0), (0, 0, 1), "m")
    sim.run(0.3)
    assert sim.kinetic_energy() < 1e-12
    weight = sim.masses.sum() * 9.81
    np.testing.assert_allclose(
        sim.wall_force(floor), [0, 0, -weight], rtol=1e-4, atol=1e-6 * weight
    )

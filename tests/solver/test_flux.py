"""Finite flux surfaces (disk, polygon; "net" and "once") against particles on known
trajectories: straight lines through and beside them, a parabola that comes back, laps of a
periodic box, and the banked count of deleted particles."""

from __future__ import annotations

import numpy as np
import pytest

from screwdoe.solver import Box, Interaction, Material, Simulation
from screwdoe.solver._flux import FluxSurface

SOFT = Material("soft", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
R = 1e-3


def _sim(gravity=(0.0, 0.0, 0.0), **kw):
    inter = {("soft", "soft"): Interaction(restitution=0.5, friction=0.3)}
    return Simulation([SOFT], inter, gravity=gravity, dt=1e-5, **kw)


def _lines(y, z, x0=-0.01, vx=0.5):
    """Particles at (x0, y, z) moving along +x: the sim and their masses."""
    sim = _sim()
    pos = np.column_stack([np.full(len(y), x0), y, z])
    sim.add_particles(pos, R, "soft", velocities=np.column_stack([np.full(len(y), vx),
                                                                 0 * y, 0 * y]))  # fmt: skip
    return sim, sim.masses


def test_disk_counts_the_straight_lines_through_it_and_not_those_beside_it():
    # a 7 x 7 grid of lines 4 mm apart (farther than a diameter: no collisions)
    g = np.arange(-3, 4) * 0.004 + 0.0007
    y, z = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    sim, m = _lines(y, z)
    radius = 0.0093
    net = sim.add_flux_disk((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius)
    once = sim.add_flux_disk((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), radius, mode="once")
    back = sim.add_flux_disk((0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), radius)
    half = sim.add_flux_disk((0.005, 0.0, 0.0), (1.0, 0.0, 0.0), radius)  # passed at t = 0.03 s
    sim.run(0.025)  # every particle has passed x = 0, none x = 0.005 yet... run on:
    inside = np.hypot(y, z) <= radius
    assert 0 < inside.sum() < len(y)
    assert sim.flux_count(net) == inside.sum()
    assert sim.flux_mass(net) == pytest.approx(float(m[inside].sum()), rel=1e-12)
    assert sim.flux_mass(once) == pytest.approx(float(m[inside].sum()), rel=1e-12)
    assert sim.flux_mass(back) == pytest.approx(-float(m[inside].sum()), rel=1e-12)
    assert sim.flux_count(half) == 0
    sim.run(0.01)
    assert sim.flux_count(half) == inside.sum()


def test_tilted_disk_matches_the_line_plane_intersection():
    rng = np.random.default_rng(2)
    k = 30
    y, z = rng.uniform(-0.012, 0.012, k), np.linspace(-0.03, 0.03, k)  # 2.07 mm apart in z
    sim, m = _lines(y, z, x0=-0.04, vx=1.0)
    n = np.array([1.0, 0.0, 1.0]) / np.sqrt(2.0)
    c = np.array([0.0, 0.001, 0.0])
    radius = 0.01
    disk = sim.add_flux_disk(c, n, radius)
    sim.run(0.08)
    # the line (x, y, z) for all x meets the plane at x = c.n / n_x - z n_z / n_x
    x_hit = (c @ n - z * n[2]) / n[0]
    p = np.column_stack([x_hit, y, z])
    inside = np.linalg.norm(p - c, axis=1) <= radius
    assert 0 < inside.sum() < k
    assert sim.flux_mass(disk) == pytest.approx(float(m[inside].sum()), rel=1e-12)


def test_non_convex_polygon_counts_its_own_area():
    # an L in the plane x = 0: [0, 2] x [0, 1] and [0, 1] x [0, 2] (cm), corners counter-clockwise
    # seen from +x, so the normal is +x
    L = 0.01
    corners = np.array([[0, 0, 0], [0, 2, 0], [0, 2, 1], [0, 1, 1], [0, 1, 2], [0, 0, 2]]) * L
    g = (np.arange(6) - 1.5) * 0.0061 + 0.0103
    y, z = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    sim, m = _lines(y, z)
    poly = sim.add_flux_polygon(corners)
    assert isinstance(poly, FluxSurface) and poly.normal == pytest.approx((1.0, 0.0, 0.0))
    sim.run(0.03)
    in_y = (0 < y) & (y < 2 * L) & (0 < z) & (z < L)
    inside = in_y | ((0 < y) & (y < L) & (0 < z) & (z < 2 * L))
    assert 0 < inside.sum() < len(y)
    assert sim.flux_count(poly) == inside.sum()
    assert sim.flux_mass(poly) == pytest.approx(float(m[inside].sum()), rel=1e-12)


def test_net_and_once_on_a_path_that_comes_back():
    """Thrown along +x against gravity -x: x(t) = x0 + v0 t - g t^2 / 2 goes through the disk
    and back (net 0 after the return, once 1); beside the disk nothing counts."""
    g = 9.81
    sim = _sim(gravity=(-g, 0.0, 0.0))
    k = 30
    rng = np.random.default_rng(1)
    x0 = rng.uniform(-0.01, -0.002, k)
    v0 = rng.uniform(0.15, 0.6, k)
    y = 0.004 * np.arange(k) - 0.06  # lines 4 mm apart; |y| <= 0.03 is inside the disk
    sim.add_particles(np.column_stack([x0, y, 0 * y]), R, "soft",
                      velocities=np.column_stack([v0, 0 * v0, 0 * v0]))  # fmt: skip
    m = sim.masses
    net = sim.add_flux_disk((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.03)
    once = sim.add_flux_disk((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.03, mode="once")
    inside = np.abs(y) <= 0.03
    seen = []

    def check(s):
        t = s.time
        x = x0 + v0 * t - 0.5 * g * t * t
        x_max = np.where(t >= v0 / g, x0 + v0**2 / (2 * g), x)
        seen.append((s.flux_mass(net), float(m[inside & (x >= 0)].sum()),
                     s.flux_mass(once), float(m[inside & (x_max >= 0)].sum())))  # fmt: skip

    # sample away from the crossings (a sample within a step of one is ambiguous)
    sim.run(0.12, callback=check, every=50)
    got_net, want_net, got_once, want_once = np.array(seen).T
    assert want_net.max() > 0 and want_net[-1] < want_net.max()  # crossed and came back
    np.testing.assert_allclose(got_net, want_net, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got_once, want_once, rtol=0, atol=1e-15)
    assert got_once[-1] > got_net[-1]
    sim.reset_flux(once)
    assert sim.flux_mass(once) == 0.0


def test_disk_in_a_periodic_box_counts_laps_and_deleted_particles_stay_counted():
    lo, hi = 0.0, 0.02
    sim = _sim(periodic={"x": (lo, hi)})
    k = 6
    x0 = np.linspace(0.001, 0.019, k)
    v = 3.0 * np.array([0.3, -0.2, 0.5, 0.1, -0.45, 0.25])
    y = 0.004 * np.arange(k)
    sim.add_particles(np.column_stack([x0, y, 0 * y]), R, "soft",
                      velocities=np.column_stack([v, 0 * v, 0 * v]))  # fmt: skip
    disk = sim.add_flux_disk((0.0123, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0125)  # y <= 12 mm inside
    outlet_lines = y < 0.001  # the first line (through the disk) leaves at t = 0.05 s
    sim.run(0.05)
    gone = sim.add_outlet(Box((-1.0, -1.0, -1.0), (1.0, 0.001, 1.0)))
    sim.run(0.05)
    assert sim.outlet_count(gone) == outlet_lines.sum() == 1
    t = 0.05  # the deleted particle's crossings up to its deletion (first drift of the 2nd run)
    laps = np.floor((x0 + v * sim.time - 0.0123) / (hi - lo)) - np.floor((x0 - 0.0123) / (hi - lo))
    laps_gone = np.floor((x0 + v * (t + 1e-5) - 0.0123) / (hi - lo)) - np.floor(
        (x0 - 0.0123) / (hi - lo)
    )
    inside = y <= 0.0125
    want = np.where(outlet_lines, laps_gone, laps) * inside
    assert np.abs(laps).max() >= 3
    assert sim.flux_count(disk) == int(want.sum())
    m = 2500.0 * 4 / 3 * np.pi * R**3
    assert sim.flux_mass(disk) == pytest.approx(m * want.sum(), rel=1e-12)


def test_bad_flux_surfaces_name_the_field():
    sim = _sim(periodic={"y": (0.0, 0.01)})
    with pytest.raises(ValueError, match="radius must be > 0 m, got 0"):
        sim.add_flux_disk((0, 0, 0), (1, 0, 0), 0.0)
    with pytest.raises(ValueError, match="normal must have non-zero length"):
        sim.add_flux_disk((0, 0, 0), (0, 0, 0), 0.001)
    with pytest.raises(ValueError, match=r"mode must be one of \('net', 'once'\), got 'gross'"):
        sim.add_flux_disk((0, 0, 0), (1, 0, 0), 0.001, mode="gross")
    with pytest.raises(ValueError, match="less than half the period .* axis 'y', got 0.006 m"):
        sim.add_flux_disk((0, 0, 0), (1, 0, 0), 0.006)
    with pytest.raises(ValueError, match=r"vertices must have shape \(k, 3\) with k >= 3"):
        sim.add_flux_polygon([[0, 0, 0], [0, 1, 0]])
    with pytest.raises(ValueError, match="vertices must lie on one plane"):
        sim.add_flux_polygon([[0, 0, 0], [0, 0.004, 0], [0, 0.004, 0.004], [0.001, 0, 0.004]])
    with pytest.raises(ValueError, match="vertices must enclose a non-zero area"):
        sim.add_flux_polygon([[0, 0, 0], [0, 0.001, 0], [0, 0.002, 0]])
    other = _sim().add_flux_disk((0, 0, 0), (1, 0, 0), 0.001)
    with pytest.raises(ValueError, match="flux must be one of this simulation's flux surfaces"):
        sim.flux_mass(other)

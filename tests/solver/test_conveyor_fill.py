"""Particle placement in the free space of a screw conveyor, checked against the triangle meshes
with an independent brute-force point-triangle distance (Ericson, Real-Time Collision
Detection, 5.1.5) and a k-d tree pair check."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import _conveyor_fill as fill

SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.3
)


def closest_point_distance(points, triangles):
    """Distance from each point (k, 3) to the nearest of the triangles (m, 3, 3): numpy,
    one point at a time over all triangles, Voronoi regions of Ericson's algorithm."""
    out = np.empty(len(points))
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac, bc = b - a, c - a, c - b
    for i, p in enumerate(points):
        cands = [a, b, c]
        for start, edge in ((a, ab), (a, ac), (b, bc)):
            t = np.clip(np.einsum("ij,ij->i", p - start, edge) / np.einsum("ij,ij->i", edge, edge),
                        0.0, 1.0)  # fmt: skip
            cands.append(start + edge * t[:, None])
        n = np.cross(ab, ac)
        n /= np.linalg.norm(n, axis=1)[:, None]
        q = p - np.einsum("ij,ij->i", p - a, n)[:, None] * n
        # barycentric test of the projection
        v0, v1, v2 = ab, ac, q - a
        d00 = np.einsum("ij,ij->i", v0, v0)
        d01 = np.einsum("ij,ij->i", v0, v1)
        d11 = np.einsum("ij,ij->i", v1, v1)
        d20 = np.einsum("ij,ij->i", v2, v0)
        d21 = np.einsum("ij,ij->i", v2, v1)
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        inside = (v >= 0) & (w >= 0) & (v + w <= 1)
        dist = np.min([np.linalg.norm(x - p, axis=1) for x in cands], axis=0)
        face = np.abs(np.einsum("ij,ij->i", p - a, n))
        out[i] = np.min(np.where(inside, np.minimum(face, dist), dist))
    return out


def rotated_triangles(mesh, angle, period=None):
    m = mesh.copy()
    m.apply_transform(trimesh.transformations.rotation_matrix(angle, [1, 0, 0]))
    tris = m.triangles
    if period is not None:
        tris = np.concatenate([tris + [s * period, 0, 0] for s in (-1, 0, 1)])
    return tris


def test_closest_point_reference_on_a_unit_triangle():
    tri = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    pts = np.array([[0.2, 0.2, 0.5], [2.0, 0, 0], [-1.0, -1.0, 0], [1.0, 1.0, 0.0]])
    expected = [0.5, 1.0, math.sqrt(2), math.sqrt(0.5)]
    assert closest_point_distance(pts, tri) == pytest.approx(expected)


@pytest.mark.parametrize("angle", [0.0, 1.1, -2.7])
def test_periodic_placement_clears_screw_housing_and_each_other(angle):
    period = 2 * SEED_002.pitch
    radius = 0.006
    rng = np.random.default_rng(3)
    pos, phase = fill.place(SEED_002, 10**6, [radius], [1.0], angle=angle, gravity=(0, 0, -9.81),
                            rng=rng, x_range=(0, period), period_x=period)  # fmt: skip
    assert len(pos) > 500 and np.all(phase == 0)
    sample = pos[rng.choice(len(pos), 150, replace=False)]
    screw = rotated_triangles(SEED_002.periodic_screw_surface(2), angle, period)
    housing = rotated_triangles(SEED_002.periodic_housing_surface(2), 0.0, period)
    assert closest_point_distance(sample, screw).min() >= radius
    assert closest_point_distance(sample, housing).min() >= radius
    images = np.vstack([pos, pos + [period, 0, 0], pos - [period, 0, 0]])
    d, _ = cKDTree(images).query(pos, k=2)
    assert d[:, 1].min() >= 2 * radius
    # the lattice packs as a loose pour: 0.74 / LATTICE_SPACING**3 away from the walls
    solid = len(pos) * 4 / 3 * math.pi * radius**3
    clear = (math.pi * ((SEED_002.housing_radius - radius) ** 2
             - (SEED_002.shaft_radius + radius) ** 2) * period)  # fmt: skip
    assert 0.2 < solid / clear < 0.74 / fill.LATTICE_SPACING**3


def test_flight_distance_is_conservative_and_tight():
    """The analytic flight distance exceeds the mesh distance by at most the mesh's deviation
    from the true helicoid, and is within 25 % of it (or 1 mm) near the flight."""
    rng = np.random.default_rng(5)
    c = SEED_002
    n = 400
    rho = rng.uniform(c.shaft_radius + 0.002, c.screw_radius, n)
    phi = rng.uniform(-math.pi, math.pi, n)
    x = rng.uniform(0.05, 0.25, n)
    pts = np.column_stack([x, rho * np.cos(phi), rho * np.sin(phi)])
    angle = 0.7
    analytic = fill.flight_distance(pts, c, angle)
    m = c.flight_mesh.copy()
    m.apply_transform(trimesh.transformations.rotation_matrix(angle, [1, 0, 0]))
    exact = closest_point_distance(pts, m.triangles)
    inside = analytic < 0
    deviation = c.mesh_resolution.max_deviation
    assert np.all(analytic[~inside] <= exact[~inside] + deviation)
    near = ~inside & (exact < 0.02)
    assert np.all(exact[near] - analytic[near] <= np.maximum(0.25 * exact[near], 1e-3))


def test_existing_particles_are_avoided_and_sites_fill_from_the_bottom():
    period = 2 * SEED_002.pitch
    rng = np.random.default_rng(1)
    first, _ = fill.place(SEED_002, 300, [0.005], [1.0], angle=0.0, gravity=(0, 0, -9.81),
                          rng=rng, x_range=(0, period), period_x=period)  # fmt: skip
    # lowest first: the 300 placed lie below the median height of all free sites
    everything, _ = fill.place(SEED_002, 10**6, [0.005], [1.0], angle=0.0,
                               gravity=(0, 0, -9.81), rng=np.random.default_rng(1),
                               x_range=(0, period), period_x=period)  # fmt: skip
    assert first[:, 2].max() < np.median(everything[:, 2])
    second, _ = fill.place(SEED_002, 300, [0.005], [1.0], angle=0.0, gravity=(0, 0, -9.81),
                           rng=rng, x_range=(0, period), existing_positions=first,
                           existing_radii=np.full(len(first), 0.005), period_x=period)  # fmt: skip
    both = np.vstack([first, second])
    images = np.vstack([both, both + [period, 0, 0], both - [period, 0, 0]])
    d, _ = cKDTree(images).query(both, k=2)
    assert d[:, 1].min() >= 0.01


def test_two_phases_mix_by_count_and_clear_by_their_own_radii():
    rng = np.random.default_rng(2)
    pos, phase = fill.place(SEED_002, 10**6, [0.006, 0.003], [0.2, 0.8], angle=0.0,
                            gravity=(0, 0, -9.81), rng=rng, x_range=(0.0, 0.3))  # fmt: skip
    # where both sizes clear the walls, the phases keep their count fractions
    rho = np.hypot(pos[:, 1], pos[:, 2])
    interior = ((rho > SEED_002.shaft_radius + 0.0075) & (rho < SEED_002.housing_radius - 0.0075)
                & (fill.flight_distance(pos, SEED_002, 0.0, 0.006) > 0.0075)
                & (pos[:, 0] > 0.0075) & (pos[:, 0] < 0.3 - 0.0075))  # fmt: skip
    assert interior.sum() > 500
    assert np.mean(phase[interior] == 1) == pytest.approx(0.8, abs=0.03)
    # near the walls small ones fit where big ones do not
    assert np.mean(phase == 1) > 0.8
    r = np.array([0.006, 0.003])[phase]
    tree = cKDTree(pos)
    pairs = tree.query_pairs(0.0145, output_type="ndarray")
    gap = (
        np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
        - r[pairs[:, 0]]
        - r[pairs[:, 1]]
    )
    assert gap.min() >= 0.0
    assert pos[:, 0].min() >= r.min() and pos[:, 0].max() <= 0.3 - r.min()


def test_band_tags_split_the_width_evenly():
    y = np.linspace(-SEED_002.housing_radius, SEED_002.housing_radius, 4001)
    pts = np.column_stack([np.zeros_like(y), y, np.zeros_like(y)])
    tags = fill.band_tags(pts, SEED_002, 4)
    assert np.bincount(tags).tolist() == pytest.approx([1000, 1000, 1000, 1001], abs=1)
    assert np.all(np.diff(tags) >= 0)

"""Region fills (no overlaps, inside, seeded) and region membership vs numpy formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwdoe.solver import Annulus, Box, Cylinder
from screwdoe.solver.regions import contains, fill


def _min_gap(pos, rad, period=None):
    d = pos[:, None] - pos[None]
    if period is not None:
        for a, L in enumerate(period):
            if L:
                d[..., a] -= L * np.round(d[..., a] / L)
    dist = np.linalg.norm(d, axis=2) + np.eye(len(rad)) * 1e9
    return (dist - rad[:, None] - rad[None]).min()


def test_box_fill_count_no_overlap_inside_and_seeded():
    box = Box((0, 0, 0), (0.02, 0.03, 0.01))
    a = fill(box, (0.0008, 0.0012), count=300, seed=5)
    b = fill(box, (0.0008, 0.0012), count=300, seed=5)
    c = fill(box, (0.0008, 0.0012), count=300, seed=6)
    assert a.radii.size == 300
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)
    assert _min_gap(a.positions, a.radii) >= 0
    assert np.all(a.positions - a.radii[:, None] >= 0)
    assert np.all(a.positions + a.radii[:, None] <= [0.02, 0.03, 0.01])
    assert a.radii.min() >= 0.0008 and a.radii.max() <= 0.0012


def test_annulus_fill_to_solid_fraction():
    ann = Annulus((0, 0, 0), (1, 0, 0), radius=0.02, length=0.03, inner_radius=0.008)
    res = fill(ann, 0.001, solid_fraction=0.25, seed=1)
    vol = math.pi * (0.02**2 - 0.008**2) * 0.03
    assert res.solid_fraction == pytest.approx(res.radii.size * 4 / 3 * math.pi * 1e-9 / vol)
    assert 0.25 <= res.solid_fraction < 0.25 + 2 * 4 / 3 * math.pi * 1e-9 / vol
    r = np.hypot(res.positions[:, 1], res.positions[:, 2])
    assert np.all(r >= 0.008 + 0.001 - 1e-12) and np.all(r <= 0.02 - 0.001 + 1e-12)
    assert np.all((res.positions[:, 0] >= 0.001) & (res.positions[:, 0] <= 0.029))
    assert _min_gap(res.positions, res.radii) >= 0


def test_periodic_fill_has_no_overlap_across_the_seam_and_avoids_existing():
    box = Box((0, 0, 0), (0.01, 0.01, 0.01))
    first = fill(box, 0.001, count=20, seed=0, periodic={"x": (0.0, 0.01)})
    second = fill(box, 0.001, count=20, seed=1, periodic={"x": (0.0, 0.01)},
                  existing_positions=first.positions, existing_radii=first.radii)  # fmt: skip
    pos = np.vstack([first.positions, second.positions])
    rad = np.concatenate([first.radii, second.radii])
    assert _min_gap(pos, rad, period=(0.01, 0, 0)) >= 0


def test_contains_matches_numpy_formulas():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.05, 0.05, (2000, 3))
    cyl = Cylinder((0.0, -0.01, 0.0), (0, 1, 0), radius=0.03, length=0.04)
    inside = (np.hypot(pts[:, 0], pts[:, 2]) <= 0.03) & (pts[:, 1] >= -0.01) & (pts[:, 1] <= 0.03)
    np.testing.assert_array_equal(contains(cyl, pts), inside)
    ann = Annulus((0, 0, 0), (0, 0, 1), radius=0.03, length=0.02, inner_radius=0.01)
    r = np.hypot(pts[:, 0], pts[:, 1])
    inside = (r <= 0.03) & (r >= 0.01) & (pts[:, 2] >= 0) & (pts[:, 2] <= 0.02)
    np.testing.assert_array_equal(contains(ann, pts), inside)


def test_bad_fill_requests():
    box = Box((0, 0, 0), (0.005, 0.005, 0.005))
    with pytest.raises(ValueError, match="exactly one of count and solid_fraction"):
        fill(box, 0.001)
    with pytest.raises(ValueError, match=r"count 500 could not be placed"):
        fill(box, 0.001, count=500)
    with pytest.raises(ValueError, match=r"radius must be > 0"):
        fill(box, -0.001, count=1)
    with pytest.raises(ValueError, match=r"Box.hi must be > Box.lo"):
        Box((0, 0, 0), (0, 1, 1))

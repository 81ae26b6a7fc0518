"""The poured bed's packing measure against beds of known solid fraction
(screwdoe.solver.bulk_tests._bulk_density); the pour against seed 002 Table 1 is the slow test in
test_limestone_calibration.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import poured_bulk_density, slab_packing

R = 0.003
SIDE = 0.048


def cubic_bed(spacing, layers, radius=R, shift=(0.0, 0.0)):
    """A lattice on the floor, ``spacing`` apart across and touching (2 R) up, ``layers`` high,
    periodic over SIDE: the control volume's 3-diameter margins are whole vertical periods."""
    n = round(SIDE / spacing)
    assert n * spacing == pytest.approx(SIDE)
    g = np.arange(n) * spacing
    x, y, z = np.meshgrid(g + shift[0], g + shift[1], radius + np.arange(layers) * 2 * radius,
                          indexing="ij")  # fmt: skip
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def masses(n, radius=R, density=1980.0):
    return np.full(n, density * 4.0 / 3.0 * math.pi * radius**3)


@pytest.mark.parametrize("shift", [(0.0, 0.0), (-R, 0.3 * R)])
def test_a_simple_cubic_bed_has_its_exact_solid_fraction(shift):
    # spheres cut by the periodic seams (shift -R) must cover the points across them; every
    # one-diameter column holds a lattice line (a wider spacing would leave columns empty)
    spacing = 2 * R
    pos = cubic_bed(spacing, 20, shift=shift)
    pk = slab_packing(pos, np.full(len(pos), R), masses(len(pos)), SIDE)
    exact = 4.0 / 3.0 * math.pi * R**3 / (spacing**2 * 2 * R)
    # 2e5 points, about 1e5 in the control volume: binomial error ~ 0.15 % of 0.52
    assert pk.solid_fraction == pytest.approx(exact, rel=0.01)
    assert pk.bulk_density == pytest.approx(1980.0 * pk.solid_fraction, rel=1e-12)
    # the control volume: 3 diameters above the floor, 3 below the column tops
    top = pos[:, 2].max() + R
    assert pk.control_volume == pytest.approx(SIDE**2 * (top - 12 * R), rel=0.02)


def test_the_bulk_density_weights_each_sphere_by_its_own_solid_density():
    pos = cubic_bed(2 * R, 20)
    m = masses(len(pos))
    m[::2] *= 2.0  # half the spheres twice as dense
    pk = slab_packing(pos, np.full(len(pos), R), m, SIDE)
    assert pk.bulk_density == pytest.approx(1.5 * 1980.0 * pk.solid_fraction, rel=0.02)


def test_a_bed_too_shallow_for_the_margins_has_no_control_volume():
    pos = cubic_bed(2 * R, 5)
    pk = slab_packing(pos, np.full(len(pos), R), masses(len(pos)), SIDE)
    assert pk.control_points == 0 and math.isnan(pk.solid_fraction)


@pytest.mark.parametrize(("change", "message"), [
    ({"points": 10}, "points must be an integer >= 1000, got 10"),
    ({"batches": -1}, "batches must be an integer >= 1, got -1"),
    ({"youngs_modulus": 0.0}, "youngs_modulus"),
])  # fmt: skip
def test_bad_pour_arguments_are_refused(change, message):
    with pytest.raises(ValueError, match=message):
        poured_bulk_density(materials.get("limestone-powder"), **change)

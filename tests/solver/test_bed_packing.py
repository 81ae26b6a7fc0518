"""The packing measure of a periodic screw bed against beds of known solid fraction: simple
cubic lattices of spheres in seed 002's section (solid fraction (4/3) pi r^3 / a^3 exactly)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import _bed_packing
from screwdoe.solver._conveyor_fill import inside_free_space

SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.15
)
PERIOD = 2 * SEED_002.pitch
GRAVITY = (0.0, 0.0, -9.81)


def cubic_bed(spacing, radius, angle=0.0, below=math.inf):
    """Spheres on a simple cubic lattice (spacing divides the period), every one inside the free
    space, centres below ``below`` (m)."""
    n = round(PERIOD / spacing)
    assert n * spacing == pytest.approx(PERIOD)
    r_h = SEED_002.housing_radius
    axis = np.arange(-r_h, r_h, spacing) + 0.5 * spacing
    x, y, z = np.meshgrid(np.arange(n) * spacing + 0.1 * spacing, axis, axis, indexing="ij")
    centres = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    keep = inside_free_space(centres, radius, SEED_002, angle) & (centres[:, 2] < below)
    return centres[keep]


def measure(centres, radius, spacing, densities=None, angle=0.0):
    """The measure 2 r from the walls (every sphere reaching a point there is in the bed) and
    below the tops of columns two lattice spacings wide (each holds whole lattice lines, as a
    column one diameter wide holds centres in a random bed)."""
    radii = np.full(len(centres), radius)
    rho = np.full(len(centres), 1980.0) if densities is None else densities
    return _bed_packing.measure(centres, radii, rho, SEED_002, angle=angle, period=PERIOD,
                                gravity=GRAVITY, wall_margin=2 * radius,
                                surface_margin=2 * radius, column=2 * spacing)  # fmt: skip


@pytest.mark.parametrize(("radius_over_spacing", "angle"), [(0.5, 0.0), (0.4, 1.3)])
def test_a_lattice_filling_the_section_measures_its_own_solid_fraction(radius_over_spacing, angle):
    """The measure is the lattice's solid fraction, across the periodic seam too (spheres there
    cover both ends of the section), at any screw angle."""
    spacing = PERIOD / 24
    radius = radius_over_spacing * spacing
    bed = cubic_bed(spacing, radius, angle)
    exact = 4.0 / 3.0 * math.pi * radius**3 / spacing**3
    res = measure(bed, radius, spacing, angle=angle)
    assert res.control_points > 20_000
    assert res.solid_fraction == pytest.approx(exact, rel=0.01)
    assert res.bulk_density == pytest.approx(exact * 1980.0, rel=0.01)
    # the control volume is the free space 2 r from the walls below the tops, a part of V_free
    assert 0.2 * 2 * SEED_002.free_space.volume_per_pitch < res.control_volume
    assert res.control_volume < 2 * SEED_002.free_space.volume_per_pitch


def test_a_half_filled_section_is_measured_in_the_bed_not_in_the_empty_space_above_it():
    spacing = PERIOD / 24
    radius = 0.45 * spacing
    full = measure(cubic_bed(spacing, radius), radius, spacing)
    half = measure(cubic_bed(spacing, radius, below=0.0), radius, spacing)
    exact = 4.0 / 3.0 * math.pi * radius**3 / spacing**3
    assert half.solid_fraction == pytest.approx(exact, rel=0.01)
    assert 0.3 * full.control_volume < half.control_volume < 0.7 * full.control_volume


def test_bulk_density_weights_each_sphere_by_its_solid_density():
    spacing = PERIOD / 24
    radius = 0.5 * spacing
    bed = cubic_bed(spacing, radius)
    rho = np.where(np.arange(len(bed)) % 2 == 0, 1000.0, 3000.0)
    res = measure(bed, radius, spacing, densities=rho)
    assert res.bulk_density == pytest.approx(res.solid_fraction * 2000.0, rel=0.02)


def test_no_bed_is_not_a_number():
    res = measure(np.zeros((0, 3)), 0.005, 0.01)
    assert math.isnan(res.solid_fraction) and math.isnan(res.bulk_density)
    assert res.control_points == 0

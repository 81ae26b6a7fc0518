"""Analytic cross-sections and helicoid areas against independent numerical references."""

import math

import numpy as np
import pytest
from scipy import integrate

from screwdoe.geometry import HOUSINGS, free_space, helicoid_area
from screwdoe.geometry._sections import housing_area

REF = dict(
    screw_diameter=0.080,
    shaft_diameter=0.027,
    pitch=0.087,
    flight_thickness=0.002,
    housing_inner_diameter=0.080 + 2 * 0.0086,
)


def _grid_free_area(x0, housing, side_height=None, n=1200):
    """Free area in the plane x = x0 by counting cell centres outside shaft and flight.

    The flight is taken from its definition, not from the package: points at radius
    r <= rho <= R whose axial offset from the flight's centre helix x = k phi is at most t/2.
    """
    big_r, r = REF["screw_diameter"] / 2, REF["shaft_diameter"] / 2
    p, t = REF["pitch"], REF["flight_thickness"]
    rh = REF["housing_inner_diameter"] / 2
    top = rh if housing == "tube" else side_height
    y = np.linspace(-rh, rh, n + 1)
    z = np.linspace(-rh, top, n + 1)
    yc, zc = 0.5 * (y[1:] + y[:-1]), 0.5 * (z[1:] + z[:-1])
    yy, zz = np.meshgrid(yc, zc, indexing="ij")
    cell = (y[1] - y[0]) * (z[1] - z[0])
    rho = np.hypot(yy, zz)
    inside = rho <= rh if housing == "tube" else (zz >= 0) | (rho <= rh)
    phi = np.arctan2(zz, yy)
    s = (x0 - p / (2 * math.pi) * phi + p / 2) % p - p / 2
    flight = (np.abs(s) <= t / 2) & (rho >= r) & (rho <= big_r)
    free = inside & (rho > r) & ~flight
    return free.sum() * cell, (inside.sum() * cell)


@pytest.mark.parametrize("x0", [0.0, 0.0311, 0.0777])
def test_tube_free_cross_section_matches_grid_count_in_any_plane(x0):
    space = free_space(**REF)
    grid_free, grid_housing = _grid_free_area(x0, "tube")
    # grid cells of 81 um: boundary error ~ perimeter * cell / 2, about 0.3% of the area
    assert space.housing_area == pytest.approx(grid_housing, rel=3e-3)
    assert space.cross_section_area == pytest.approx(grid_free, rel=3e-3)


def test_u_trough_free_cross_section_matches_grid_count():
    h = 0.06
    space = free_space(**REF, housing="u-trough", trough_side_height=h)
    grid_free, grid_housing = _grid_free_area(0.013, "u-trough", side_height=h)
    assert space.housing_area == pytest.approx(grid_housing, rel=3e-3)
    assert space.cross_section_area == pytest.approx(grid_free, rel=3e-3)


def test_free_volume_per_pitch_is_housing_minus_shaft_minus_flight_per_pitch():
    space = free_space(**REF)
    rh, r, big_r = 0.0486, 0.0135, 0.040
    p, t = 0.087, 0.002
    hand = math.pi * rh**2 * p - math.pi * r**2 * p - math.pi * (big_r**2 - r**2) * t
    assert space.volume_per_pitch == pytest.approx(hand, rel=1e-12)
    assert space.volume_per_pitch == pytest.approx(space.cross_section_area * p, rel=1e-12)
    assert space.flight_area * p == pytest.approx(math.pi * (big_r**2 - r**2) * t, rel=1e-12)


def test_trough_area_formula():
    assert housing_area(0.1, "u-trough", 0.07) == pytest.approx(
        math.pi * 0.05**2 / 2 + 2 * 0.05 * 0.07, rel=1e-14
    )
    assert housing_area(0.1, "tube") == pytest.approx(math.pi * 0.05**2, rel=1e-14)


@pytest.mark.parametrize(
    "r, big_r, p, angle",
    [
        (0.0135, 0.04, 0.087, 8 * math.pi),
        (0.01, 0.0425, 0.075, 1.3),
        (0.0175, 0.035, 0.09, 2 * math.pi),
    ],
)
def test_helicoid_area_matches_quadrature(r, big_r, p, angle):
    k = p / (2 * math.pi)
    reference, _ = integrate.quad(lambda rho: math.sqrt(rho * rho + k * k), r, big_r)
    assert helicoid_area(r, big_r, p, angle) == pytest.approx(angle * reference, rel=1e-10)


def test_helicoid_area_tends_to_flat_annulus_for_zero_pitch():
    area = helicoid_area(0.01, 0.04, 1e-9, 2 * math.pi)
    assert area == pytest.approx(math.pi * (0.04**2 - 0.01**2), rel=1e-6)


def test_free_space_frame_has_units():
    frame = free_space(**REF).to_frame()
    assert frame.loc["volume_per_pitch", "unit"] == "m3"
    assert frame.loc["cross_section_area", "unit"] == "m2"
    assert frame.loc["volume_per_pitch", "value"] == pytest.approx(
        free_space(**REF).volume_per_pitch
    )


@pytest.mark.parametrize(
    "override, message",
    [
        ({"shaft_diameter": 0.08}, r"shaft_diameter must be < screw_diameter \(0.08 m\), got 0.08"),
        ({"flight_thickness": 0.09}, r"pitch must be > flight_thickness \(0.09 m\), got 0.087"),
        (
            {"housing_inner_diameter": 0.07},
            r"housing_inner_diameter must be >= screw_diameter \(0.08 m\), got 0.07",
        ),
        ({"housing": "box"}, r"housing must be one of 'tube', 'u-trough', got 'box'"),
        ({"trough_side_height": 0.05}, r"trough_side_height applies only to housing 'u-trough'"),
        ({"pitch": float("inf")}, r"pitch must be a finite number, got inf"),
    ],
)
def test_invalid_free_space_arguments_raise(override, message):
    with pytest.raises(ValueError, match=message):
        free_space(**{**REF, **override})


def test_u_trough_needs_side_height():
    with pytest.raises(ValueError, match=r"trough_side_height must be a finite number, got None"):
        free_space(**REF, housing="u-trough")


def test_housings_literal():
    assert HOUSINGS == ("tube", "u-trough")


@pytest.mark.parametrize("x0", [0.0, 0.05])
def test_flight_cut_matches_polar_count(x0):
    """The flight's cut by x = x0, counted in polar cells from the flight's definition."""
    big_r, r, p, t = 0.040, 0.0135, REF["pitch"], REF["flight_thickness"]
    rho_edges = np.linspace(r, big_r, 201)
    rho = 0.5 * (rho_edges[1:] + rho_edges[:-1])
    phi = (np.arange(40000) + 0.5) * 2 * math.pi / 40000
    s = (x0 - p / (2 * math.pi) * phi + p / 2) % p - p / 2
    angular_measure = np.count_nonzero(np.abs(s) <= t / 2) * 2 * math.pi / 40000
    counted = angular_measure * np.sum(rho * np.diff(rho_edges))
    assert free_space(**REF).flight_area == pytest.approx(counted, rel=2e-3)

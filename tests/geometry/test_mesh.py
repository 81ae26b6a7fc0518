"""Mesh building blocks: resolution choice, profiles and the twisted extrusion."""

import math

import numpy as np
import pytest

from screwdoe.geometry import _config
from screwdoe.geometry._mesh import (
    choose_resolution,
    disc_profile,
    flight_profile,
    helicoid_face_deviation,
    sagitta,
    screw_profile,
    segments_for_sagitta,
    trough_profile,
    tube_profile,
    twisted_prism,
)


def _signed_area(points):
    y, z = points[:, 0], points[:, 1]
    return 0.5 * np.sum(y * np.roll(z, -1) - np.roll(y, -1) * z)


def _cap_area(profile):
    tri = profile.points[profile.cap_faces]
    u, v = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    return 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])


RES = choose_resolution(
    screw_radius=0.04,
    shaft_radius=0.0135,
    pitch=0.087,
    flight_thickness=0.002,
    housing_radius=0.0486,
    tolerance=0.0004,
)


@pytest.mark.parametrize("radius, tol", [(0.04, 0.0004), (0.0135, 0.0004), (1.0, 1e-4)])
def test_segments_for_sagitta_is_the_fewest_meeting_the_tolerance(radius, tol):
    n = segments_for_sagitta(radius, tol)
    assert sagitta(radius, 2 * math.pi / n) <= tol
    assert sagitta(radius, 2 * math.pi / (n - 1)) > tol


def test_sagitta_matches_chord_midpoint_distance():
    radius, angle = 0.04, 0.3
    a = radius * np.array([1.0, 0.0])
    b = radius * np.array([math.cos(angle), math.sin(angle)])
    assert sagitta(radius, angle) == pytest.approx(radius - np.linalg.norm((a + b) / 2), rel=1e-12)


def test_resolution_meets_tolerance_and_radial_count_is_minimal():
    step = 2 * math.pi / RES.segments_per_turn
    assert RES.max_deviation <= RES.tolerance
    assert RES.segments_per_turn >= _config.MIN_SEGMENTS_PER_TURN
    assert helicoid_face_deviation(0.0135, 0.04, 0.087, step, RES.radial_segments) <= 0.0004
    # fewest radial cells that meet both the tolerance and the cell aspect-ratio bound
    arc = 0.5 * (0.0135 + 0.04) * step
    aspect = (0.04 - 0.0135) / RES.radial_segments / arc
    assert aspect <= _config.MAX_FACE_CELL_ASPECT
    coarser = RES.radial_segments - 1
    coarser_fails_tolerance = helicoid_face_deviation(0.0135, 0.04, 0.087, step, coarser) > 0.0004
    coarser_too_long = (0.04 - 0.0135) / coarser / arc > _config.MAX_FACE_CELL_ASPECT
    assert coarser == 0 or coarser_fails_tolerance or coarser_too_long


def test_face_deviation_is_second_order_in_cell_size():
    # halving both the angular step and the radial cell quarters the deviation of flat triangles
    d1 = helicoid_face_deviation(0.0135, 0.04, 0.087, 0.1, 8)
    d2 = helicoid_face_deviation(0.0135, 0.04, 0.087, 0.05, 16)
    d3 = helicoid_face_deviation(0.0135, 0.04, 0.087, 0.025, 32)
    assert d2 / d1 == pytest.approx(0.25, rel=0.1)
    assert d3 / d2 == pytest.approx(0.25, rel=0.05)


def test_face_deviation_bounds_true_distance_from_helicoid():
    """The axial-offset bound is >= the true normal distance found by brute force."""
    k = 0.087 / (2 * math.pi)
    step, cells = 0.2, 2
    bound = helicoid_face_deviation(0.0135, 0.04, 0.087, step, cells)
    # centroid of the first triangle (a, b, d) of the innermost cell, distance by dense search
    rho = np.linspace(0.0135, 0.04, cells + 1)

    def pt(radius, angle):
        return np.array([k * angle, radius * math.cos(angle), radius * math.sin(angle)])

    c = (pt(rho[0], 0) + pt(rho[1], 0) + pt(rho[0], step)) / 3
    rr, tt = np.meshgrid(np.linspace(0.0135, 0.04, 800), np.linspace(-0.1, 0.3, 800))
    surface = np.stack([k * tt, rr * np.cos(tt), rr * np.sin(tt)], axis=-1)
    true = np.min(np.linalg.norm(surface - c, axis=-1))
    assert 0 < true <= bound


def test_explicit_segments_too_coarse_raise():
    with pytest.raises(ValueError, match=r"segments_per_turn must be >= 23 .* got 12"):
        choose_resolution(
            screw_radius=0.04,
            shaft_radius=0.0135,
            pitch=0.087,
            flight_thickness=0.002,
            housing_radius=0.0486,
            tolerance=0.0004,
            segments_per_turn=12,
        )


def test_flight_profile_loop_is_ccw_and_cap_fills_it():
    alpha = math.pi * 0.002 / 0.087
    prof = flight_profile(0.0135, 0.04, alpha, RES)
    loop_area = _signed_area(prof.points[prof.loop])
    caps = _cap_area(prof)
    assert np.all(caps > 0)
    assert loop_area == pytest.approx(caps.sum(), rel=1e-12)
    # an annular sector of angle 2 alpha, up to the chord loss of its arcs
    assert loop_area == pytest.approx(alpha * (0.04**2 - 0.0135**2), rel=1e-3)


def test_screw_profile_is_disc_plus_sector():
    alpha = math.pi * 0.002 / 0.087
    prof = screw_profile(0.0135, 0.04, alpha, RES)
    loop_area = _signed_area(prof.points[prof.loop])
    caps = _cap_area(prof)
    assert np.all(caps > 0)
    assert loop_area == pytest.approx(caps.sum(), rel=1e-12)
    exact = math.pi * 0.0135**2 + alpha * (0.04**2 - 0.0135**2)
    assert loop_area == pytest.approx(exact, rel=3e-3)


def test_open_profiles_run_clockwise_around_the_material():
    tube = tube_profile(0.05, 48)
    assert _signed_area(tube.points[tube.loop]) < 0
    trough = trough_profile(0.05, 0.06, 48)
    pts = trough.points
    on_side = np.isclose(np.abs(pts[:, 0]), 0.05) & (pts[:, 1] >= -1e-15)
    on_bottom = np.isclose(np.hypot(pts[:, 0], pts[:, 1]), 0.05) & (pts[:, 1] <= 1e-15)
    assert np.all(on_side | on_bottom)
    assert pts[0, 1] == pytest.approx(0.06) and pts[-1, 1] == pytest.approx(0.06)
    assert not trough.closed


def test_untwisted_prism_volume_is_polygon_area_times_length():
    prof = disc_profile(0.02, 30)
    x = np.linspace(0.0, 0.3, 7)
    vertices, faces, regions = twisted_prism(prof, x, np.zeros_like(x), caps=True)
    assert regions.shape == (faces.shape[0],)
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    polygon = 0.5 * 30 * 0.02**2 * math.sin(2 * math.pi / 30)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(polygon * 0.3, rel=1e-12)


def test_periodic_seam_is_exact_translation():
    alpha = math.pi * 0.002 / 0.087
    prof = screw_profile(0.0135, 0.04, alpha, RES)
    n = RES.segments_per_turn
    x = np.linspace(0.0, 0.087, n + 1)
    twist = 2 * math.pi * np.arange(n + 1) / n
    vertices, _, _ = twisted_prism(prof, x, twist, caps=False, periodic_seam=True)
    m = prof.loop.size
    first, last = vertices[:m], vertices[-m:]
    assert np.array_equal(last[:, 1:], first[:, 1:])
    assert np.all(last[:, 0] == 0.087)

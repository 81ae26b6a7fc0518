"""ScrewConveyor: validation, analytics and meshes checked against geometry and hand formulas."""

import dataclasses
import json
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate
from trimesh.grouping import group_rows

from screwdoe.geometry import ScrewConveyor

SEED = dict(screw_diameter=0.080, shaft_diameter=0.027, pitch=0.087, clearance=0.0086)

# seed 004 optimum and two corners of its CCD (Table 2 ranges), with other thicknesses
CASES = [
    dict(**SEED, length=4 * 0.087),
    dict(
        screw_diameter=0.070,
        shaft_diameter=0.035,
        pitch=0.075,
        clearance=0.002,
        length=3 * 0.075,
        flight_thickness=0.003,
    ),
    dict(
        screw_diameter=0.085,
        shaft_diameter=0.020,
        pitch=0.090,
        clearance=0.010,
        length=2 * 0.090,
        flight_thickness=0.0015,
        housing="u-trough",
    ),
]
IDS = ["seed-optimum", "D70-d35-p75", "D85-d20-p90-trough"]


@pytest.fixture(scope="module", params=range(len(CASES)), ids=IDS)
def conveyor(request):
    return ScrewConveyor(**CASES[request.param])


@pytest.fixture(scope="module")
def seed():
    return ScrewConveyor(**SEED, length=4 * 0.087)


def _cyl(points):
    x, y, z = points.T
    return x, np.hypot(y, z), np.arctan2(z, y)


def _flight_sdf(c, points):
    """Approximate signed distance to the exact flight solid (definition, not the package).

    Intersection of: |axial offset from the centre helix| <= t/2, r <= rho <= R, 0 <= x <= L.
    The axial offset over-estimates the normal distance to the helicoid faces.
    """
    x, rho, phi = _cyl(points)
    k = c.pitch / (2 * math.pi)
    s = (x - k * phi + c.pitch / 2) % c.pitch - c.pitch / 2
    parts = [
        np.abs(s) - c.flight_thickness / 2,
        rho - c.screw_diameter / 2,
        c.shaft_diameter / 2 - rho,
        -x,
        x - c.length,
    ]
    return np.max(parts, axis=0)


def _screw_sdf(c, points):
    """Approximate signed distance to the exact screw (shaft union flight), unbounded in x."""
    x, rho, phi = _cyl(points)
    k = c.pitch / (2 * math.pi)
    s = (x - k * phi + c.pitch / 2) % c.pitch - c.pitch / 2
    flight = np.maximum(np.abs(s) - c.flight_thickness / 2, rho - c.screw_diameter / 2)
    return np.minimum(flight, rho - c.shaft_diameter / 2)


def _surface_samples(mesh, n=6):
    w = np.array([(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)]) / n
    return np.einsum("sv,tvc->tsc", w, mesh.triangles).reshape(-1, 3)


def _boundary_vertices(mesh):
    edges = mesh.edges_sorted
    return np.unique(edges[group_rows(edges, require_count=1)].ravel())


def _helicoid_area_by_quadrature(r, big_r, pitch, angle):
    k = pitch / (2 * math.pi)
    value, _ = integrate.quad(lambda rho: math.sqrt(rho * rho + k * k), r, big_r)
    return angle * value


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "override, message",
    [
        ({"shaft_diameter": 0.08}, r"shaft_diameter must be < screw_diameter \(0.08 m\), got 0.08"),
        ({"flight_thickness": 0.087}, r"pitch must be > flight_thickness \(0.087 m\), got 0.087"),
        (
            {"pitch": 0.001, "length": 0.1},
            r"pitch must be > flight_thickness \(0.002 m\), got 0.001",
        ),
        ({"clearance": -0.001}, r"clearance must be >= 0, got -0.001"),
        ({"length": 0.05}, r"length must be >= pitch \(0.087 m\), got 0.05"),
        ({"inclination_deg": 95.0}, r"inclination_deg must be in \[0, 90\], got 95"),
        ({"inclination_deg": -1.0}, r"inclination_deg must be in \[0, 90\], got -1"),
        ({"housing": "box"}, r"housing must be one of 'tube', 'u-trough', got 'box'"),
        ({"screw_diameter": 0.0}, r"screw_diameter must be > 0, got 0"),
        ({"shaft_diameter": -0.02}, r"shaft_diameter must be > 0, got -0.02"),
        ({"pitch": float("nan")}, r"pitch must be a finite number, got nan"),
        ({"length": float("inf")}, r"length must be a finite number, got inf"),
        ({"flight_thickness": "2mm"}, r"flight_thickness must be a finite number, got '2mm'"),
        ({"clearance": True}, r"clearance must be a finite number, got True"),
        (
            {"trough_side_height": 0.05},
            r"trough_side_height applies only to housing 'u-trough', got 0.05 with housing 'tube'",
        ),
        ({"housing": "u-trough", "trough_side_height": 0.0}, r"trough_side_height must be > 0"),
        ({"mesh_tolerance": 0.0}, r"mesh_tolerance must be in \(0, 0.05\], got 0"),
        ({"mesh_tolerance": 0.1}, r"mesh_tolerance must be in \(0, 0.05\], got 0.1"),
        ({"segments_per_turn": 10}, r"segments_per_turn must be >= 23 .* got 10"),
        ({"segments_per_turn": 2.5}, r"segments_per_turn must be an integer >= 3, got 2.5"),
    ],
)
def test_each_rule_raises_its_message(override, message):
    args = dict(**SEED, length=0.348)
    args.update(override)
    with pytest.raises(ValueError, match=message):
        ScrewConveyor(**args)


def test_frozen_hashable_and_stored_as_floats():
    a = ScrewConveyor(**SEED, length=0.348)
    b = ScrewConveyor(
        screw_diameter=0.08, shaft_diameter=0.027, pitch=0.087, clearance=0.0086, length=0.348
    )
    assert a == b and hash(a) == hash(b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.pitch = 0.1
    c = ScrewConveyor(
        screw_diameter=1, shaft_diameter=np.float32(0.5), pitch=1, clearance=0, length=2
    )
    assert all(type(getattr(c, f)) is float for f in ("screw_diameter", "shaft_diameter", "pitch"))
    assert ScrewConveyor(**a.to_dict()) == a


def test_pickle_keeps_parameters_and_drops_cached_meshes():
    import pickle

    a = ScrewConveyor(**SEED, length=0.348, housing="u-trough", trough_side_height=0.05)
    volume = a.screw_mesh.volume
    b = pickle.loads(pickle.dumps(a))
    assert b == a and "screw_mesh" not in b.__dict__
    assert b.screw_mesh.volume == pytest.approx(volume, rel=1e-15)


# ---------------------------------------------------------------------------- analytics
def test_analytics_by_hand(seed):
    assert seed.housing_inner_diameter == pytest.approx(0.080 + 2 * 0.0086, rel=1e-15)
    assert seed.swept_area == pytest.approx(math.pi / 4 * (0.08**2 - 0.027**2), rel=1e-15)
    rh, r, big_r, p, t = 0.0486, 0.0135, 0.04, 0.087, 0.002
    free = (math.pi * rh**2 - math.pi * r**2) * p - math.pi * (big_r**2 - r**2) * t
    assert seed.volume_per_pitch == pytest.approx(free, rel=1e-12)


def test_theoretical_capacity_seed_optimum(seed):
    q = seed.theoretical_capacity(167, 1780)
    hand = math.pi / 4 * (0.08**2 - 0.027**2) * 0.087 * 167 / 60 * 1780
    assert q == pytest.approx(1.92, abs=0.005)
    assert q == pytest.approx(hand, rel=1e-12)
    assert seed.theoretical_capacity(167, 1780, fill=0.45) == pytest.approx(0.45 * hand)


def test_capacity_uses_inclination_factor():
    tilted = ScrewConveyor(**SEED, length=0.348, inclination_deg=10.0)
    flat = ScrewConveyor(**SEED, length=0.348)
    assert tilted.theoretical_capacity(100, 1000) == pytest.approx(
        0.8 * flat.theoretical_capacity(100, 1000), rel=1e-12
    )
    assert tilted.theoretical_capacity(100, 1000, inclination_factor=1.0) == pytest.approx(
        flat.theoretical_capacity(100, 1000), rel=1e-12
    )
    steep = ScrewConveyor(**SEED, length=0.348, inclination_deg=45.0)
    with pytest.raises(ValueError, match=r"inclination_deg must be <= 20"):
        steep.theoretical_capacity(100, 1000)
    assert steep.theoretical_capacity(100, 1000, inclination_factor=0.3) == pytest.approx(
        0.3 * flat.theoretical_capacity(100, 1000), rel=1e-12
    )


def test_gravity_and_conveying_spin(seed):
    steep = ScrewConveyor(**SEED, length=0.348, inclination_deg=30.0)
    g = steep.gravity()
    assert np.linalg.norm(g) == pytest.approx(9.80665)
    assert g[0] == pytest.approx(-9.80665 * 0.5) and g[1] == 0.0 and g[2] < 0
    # rotating the flight by omega * dt must move its faces towards +x at pitch * n / 60
    omega = seed.conveying_angular_velocity(60.0)
    assert omega[0] == pytest.approx(-2 * math.pi) and omega[1] == omega[2] == 0.0
    dt = 1e-3
    angle = omega[0] * dt
    rot = trimesh.transformations.rotation_matrix(angle, [1, 0, 0])
    before = seed.flight_mesh.vertices
    after = trimesh.transform_points(before, rot)
    k = seed.pitch / (2 * math.pi)

    def phase(v):
        x, _, phi = _cyl(v)
        return np.angle(np.mean(np.exp(1j * 2 * math.pi * (x - k * phi) / seed.pitch)))

    advance = (phase(after) - phase(before)) / (2 * math.pi) * seed.pitch
    assert advance == pytest.approx(seed.pitch * 60.0 / 60.0 * dt, rel=1e-9)


# ---------------------------------------------------------------------------- flight
def test_flight_is_watertight_with_outward_normals(conveyor):
    mesh = conveyor.flight_mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0


def test_flight_volume_whole_turns(conveyor):
    big_r, r = conveyor.screw_diameter / 2, conveyor.shaft_diameter / 2
    turns = round(conveyor.length / conveyor.pitch)
    assert conveyor.length == pytest.approx(turns * conveyor.pitch, rel=1e-12)
    exact = math.pi * (big_r**2 - r**2) * conveyor.flight_thickness * turns
    assert conveyor.flight_mesh.volume == pytest.approx(exact, rel=0.01)
    assert conveyor.flight_volume == pytest.approx(exact, rel=1e-12)


def test_flight_area_matches_analytic_helicoid(conveyor):
    c = conveyor
    big_r, r, t, p, length = (
        c.screw_diameter / 2,
        c.shaft_diameter / 2,
        c.flight_thickness,
        c.pitch,
        c.length,
    )
    alpha = math.pi * t / p
    faces = 2 * _helicoid_area_by_quadrature(r, big_r, p, 2 * math.pi * length / p)
    bands = (big_r + r) * 2 * alpha * length  # rim and root strips, each angle 2 alpha wide
    ends = 2 * alpha * (big_r**2 - r**2)  # the two square end cuts (annular sectors)
    analytic = faces + bands + ends
    assert c.flight_mesh.area == pytest.approx(analytic, rel=0.01)
    assert c.flight_area == pytest.approx(analytic, rel=1e-9)


def test_flight_deviates_at_most_half_percent_of_d(conveyor):
    points = _surface_samples(conveyor.flight_mesh)
    deviation = np.abs(_flight_sdf(conveyor, points)).max()
    assert deviation <= 0.005 * conveyor.screw_diameter
    assert deviation <= conveyor.mesh_resolution.max_deviation * (1 + 1e-6)


def test_finer_tolerance_gives_finer_flight():
    fine = ScrewConveyor(**SEED, length=0.174, mesh_tolerance=0.001)
    points = _surface_samples(fine.flight_mesh)
    assert np.abs(_flight_sdf(fine, points)).max() <= 0.001 * fine.screw_diameter


def test_every_vertex_inside_its_radial_bounds(conveyor):
    c = conveyor
    eps = 1e-12
    big_r, r, rh = c.screw_diameter / 2, c.shaft_diameter / 2, c.housing_inner_diameter / 2
    for part, low, high in (("flight", r, big_r), ("screw", 0.0, big_r), ("shaft", 0.0, r)):
        x, rho, _ = _cyl(c.mesh(part).vertices)
        assert rho.min() >= low - eps and rho.max() <= high + eps, part
        assert x.min() >= -eps and x.max() <= c.length + eps, part
    x, rho, _ = _cyl(c.flight_mesh.vertices)
    assert rho.min() == pytest.approx(r, abs=1e-12)  # the flight reaches root and rim exactly
    assert rho.max() == pytest.approx(big_r, abs=1e-12)
    hv = c.housing_mesh.vertices
    if c.housing == "tube":
        assert np.allclose(np.hypot(hv[:, 1], hv[:, 2]), rh, rtol=0, atol=1e-12)
    else:
        side = hv[:, 2] > 1e-12
        assert np.allclose(np.abs(hv[side, 1]), rh, atol=1e-12)
        assert np.allclose(np.hypot(hv[~side, 1], hv[~side, 2]), rh, atol=1e-12)
        assert hv[:, 2].max() == pytest.approx(c.side_height)


# ---------------------------------------------------------------------------- shaft and screw
def test_shaft_is_closed_cylinder(conveyor):
    mesh = conveyor.shaft_mesh
    assert mesh.is_watertight and mesh.is_winding_consistent
    r = conveyor.shaft_diameter / 2
    assert mesh.volume == pytest.approx(math.pi * r**2 * conveyor.length, rel=0.01)
    assert np.allclose(mesh.bounds[:, 0], [0.0, conveyor.length])


def test_no_gap_between_flight_root_and_shaft(conveyor):
    c = conveyor
    r = c.shaft_diameter / 2
    # 1. the root of the standalone flight touches the standalone shaft's faceted surface
    x, rho, phi = _cyl(c.flight_mesh.vertices)
    root = np.isclose(rho, r, atol=1e-12)
    n = c.mesh_resolution.segments_per_turn
    half = math.pi / n
    local = np.mod(phi, 2 * half) - half  # angle from the middle of the shaft polygon's face
    polygon_radius = r * math.cos(half) / np.cos(local[root])  # the shaft polygon at that angle
    gap = rho[root] - polygon_radius
    assert gap.max() <= 0.005 * c.screw_diameter
    assert gap.max() <= r * (1 - math.cos(half)) * (1 + 1e-9)
    # 2. the screw is a single closed body whose volume is shaft plus flight
    screw = c.screw_mesh
    assert screw.is_watertight and screw.is_winding_consistent
    assert len(screw.split(only_watertight=False)) == 1
    exact = math.pi * r**2 * c.length + c.flight_volume
    assert screw.volume == pytest.approx(exact, rel=0.01)
    # 3. every plane x = const cuts the screw in ONE closed loop (shaft and flight joined)
    for x0 in (0.3 * c.pitch, 0.77 * c.length):
        segments = trimesh.intersections.mesh_plane(screw, [1, 0, 0], [x0, 0, 0])
        keys = np.round(segments.reshape(-1, 3) / 1e-9).astype(np.int64)
        _, inverse = np.unique(keys, axis=0, return_inverse=True)
        edges = inverse.reshape(-1, 2)
        graph = trimesh.graph.connected_components(edges, min_len=1)
        assert len(graph) == 1


def test_screw_surface_deviation(conveyor):
    points = _surface_samples(conveyor.screw_mesh, n=3)
    inside = (points[:, 0] > 1e-9) & (points[:, 0] < conveyor.length - 1e-9)
    deviation = np.abs(_screw_sdf(conveyor, points[inside])).max()
    assert deviation <= 0.005 * conveyor.screw_diameter


# ---------------------------------------------------------------------------- housing
def test_housing_normals_face_the_material_and_ends_are_open(conveyor):
    c = conveyor
    mesh = c.housing_mesh
    assert mesh.is_winding_consistent and not mesh.is_watertight
    centre, normal = mesh.triangles_center, mesh.face_normals
    radial = centre.copy()
    radial[:, 0] = 0.0
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    if c.housing == "tube":
        assert np.all(np.einsum("ij,ij->i", normal, radial) < -0.99)
    else:
        bottom = centre[:, 2] < 0
        assert np.all(np.einsum("ij,ij->i", normal[bottom], radial[bottom]) < -0.99)
        side = ~bottom
        assert np.all(normal[side, 1] * np.sign(centre[side, 1]) < -0.999)
    assert np.all(np.abs(normal[:, 0]) < 1e-12)
    boundary = mesh.vertices[_boundary_vertices(mesh)]
    at_end = np.isclose(boundary[:, 0], 0.0) | np.isclose(boundary[:, 0], c.length)
    at_top = np.isclose(boundary[:, 2], c.side_height) if c.side_height else False
    assert np.all(at_end | at_top)
    rh = c.housing_inner_diameter / 2
    if c.housing == "tube":
        assert mesh.area == pytest.approx(2 * math.pi * rh * c.length, rel=0.01)
    else:
        exact = (math.pi * rh + 2 * c.side_height) * c.length
        assert mesh.area == pytest.approx(exact, rel=0.01)


# ---------------------------------------------------------------------------- periodic
@pytest.mark.parametrize("pitches", [1, 3])
def test_periodic_surface_open_only_at_seams_and_seams_match(seed, pitches):
    surf = seed.periodic_screw_surface(pitches)
    period = pitches * seed.pitch
    assert surf.metadata["period"] == pytest.approx(period)
    assert surf.is_winding_consistent
    boundary = surf.vertices[_boundary_vertices(surf)]
    start = boundary[boundary[:, 0] == 0.0]
    end = boundary[boundary[:, 0] == period]
    assert len(start) + len(end) == len(boundary)  # no boundary edge off the seam planes
    shifted = start + np.array([period, 0.0, 0.0])
    order_a = np.lexsort(shifted.T)
    order_b = np.lexsort(end.T)
    assert np.array_equal(shifted[order_a], end[order_b])
    # each seam is one closed loop: every boundary vertex has exactly two boundary edges
    edges = surf.edges_sorted[group_rows(surf.edges_sorted, require_count=1)]
    assert np.all(np.bincount(edges.ravel())[np.unique(edges)] == 2)
    assert len(surf.split(only_watertight=False)) == 1


def test_periodic_surface_area_and_normals(seed):
    c = seed
    surf = c.periodic_screw_surface(2)
    big_r, r, t, p = c.screw_diameter / 2, c.shaft_diameter / 2, c.flight_thickness, c.pitch
    alpha = math.pi * t / p
    faces = 2 * _helicoid_area_by_quadrature(r, big_r, p, 2 * math.pi * 2)
    rim = big_r * 2 * alpha * 2 * p
    shaft = r * (2 * math.pi - 2 * alpha) * 2 * p
    assert surf.area == pytest.approx(faces + rim + shaft, rel=0.01)
    # normals point out of the screw: a step back along the normal is inside, forward outside
    step = 2.5 * c.mesh_resolution.max_deviation
    centres, normals = surf.triangles_center, surf.face_normals
    assert np.all(_screw_sdf(c, centres - step * normals) < 0)
    assert np.all(_screw_sdf(c, centres + step * normals) > 0)


def test_periodic_housing_surface(seed):
    surf = seed.periodic_housing_surface(2)
    assert np.allclose(surf.bounds[:, 0], [0.0, 2 * seed.pitch])
    assert surf.metadata["period"] == pytest.approx(2 * seed.pitch)


def test_periodic_rejects_bad_pitches(seed):
    with pytest.raises(ValueError, match=r"pitches must be an integer >= 1, got 0"):
        seed.periodic_screw_surface(0)
    with pytest.raises(ValueError, match=r"pitches must be an integer >= 1, got 1.5"):
        seed.periodic_screw_surface(1.5)


# ---------------------------------------------------------------------------- metadata, export
def test_meshes_record_their_parameters(seed):
    for part in ("flight", "shaft", "screw", "housing"):
        meta = seed.mesh(part).metadata
        assert meta["part"] == part
        assert meta["parameters"] == seed.to_dict()
        assert meta["resolution"]["segments_per_turn"] == seed.mesh_resolution.segments_per_turn
    with pytest.raises(ValueError, match=r"part must be one of .* got 'hub'"):
        seed.mesh("hub")


def test_export_writes_stl_and_json(seed, tmp_path):
    result = seed.export(tmp_path / "out", speed_rpm=167, bulk_density=1780)
    assert set(result.files) == {"flight", "shaft", "screw", "housing", "summary"}
    data = json.loads((tmp_path / "out" / "geometry.json").read_text())
    assert data["parameters"]["pitch"] == 0.087
    assert data["capacity"]["theoretical_capacity"] == pytest.approx(
        math.pi / 4 * (0.08**2 - 0.027**2) * 0.087 * 167 / 60 * 1780, rel=1e-12
    )
    assert data["capacity"]["theoretical_capacity_tph"] == pytest.approx(
        3.6 * data["capacity"]["theoretical_capacity"]
    )
    assert data["volume_per_pitch"] == pytest.approx(seed.volume_per_pitch)
    for part in ("flight", "shaft", "screw"):
        loaded = trimesh.load(result.files[part], file_type="stl")
        assert loaded.is_watertight
        assert loaded.volume == pytest.approx(seed.mesh(part).volume, rel=1e-6)
    frame = result.summary.to_frame()
    assert frame.loc["theoretical_capacity", "unit"] == "kg/s"
    assert frame.loc["free_cross_section_area", "value"] == pytest.approx(
        seed.free_space.cross_section_area
    )


def test_free_volume_matches_mesh_volumes(seed):
    one = ScrewConveyor(**SEED, length=0.087)
    rh = one.housing_inner_diameter / 2
    free_by_mesh = math.pi * rh**2 * one.pitch - one.screw_mesh.volume
    assert free_by_mesh == pytest.approx(seed.volume_per_pitch, rel=5e-3)


def test_u_trough_default_side_height_and_volume():
    c = ScrewConveyor(**SEED, length=0.174, housing="u-trough")
    rh = c.housing_inner_diameter / 2
    assert c.side_height == pytest.approx(rh)
    housing = math.pi * rh**2 / 2 + 2 * rh * rh
    r, big_r = 0.0135, 0.04
    free = (housing - math.pi * r**2) * c.pitch - math.pi * (big_r**2 - r**2) * 0.002
    assert c.volume_per_pitch == pytest.approx(free, rel=1e-12)


# ---------------------------------------------------------------------------- slow validations
# seed 004, Table 2: clearance, D_screw, D_shaft, pitch in mm of the 27 CCD runs (length 1000 mm)
SEED004_CCD_MM = [
    (6.0, 77.5, 27.5, 75.0), (4.9, 75.4, 25.4, 80.4), (7.1, 75.4, 25.4, 80.4),
    (4.9, 79.6, 25.4, 80.4), (7.1, 79.6, 25.4, 80.4), (4.9, 75.4, 29.6, 80.4),
    (7.1, 75.4, 29.6, 80.4), (4.9, 79.6, 29.6, 80.4), (7.1, 79.6, 29.6, 80.4),
    (6.0, 77.5, 20.0, 82.5), (6.0, 70.0, 27.5, 82.5), (2.0, 77.5, 27.5, 82.5),
    (6.0, 77.5, 27.5, 82.5), (6.0, 77.5, 27.5, 82.5), (6.0, 77.5, 27.5, 82.5),
    (10.0, 77.5, 27.5, 82.5), (6.0, 85.0, 27.5, 82.5), (6.0, 77.5, 35.0, 82.5),
    (4.9, 75.4, 25.4, 84.6), (7.1, 75.4, 25.4, 84.6), (4.9, 79.6, 25.4, 84.6),
    (7.1, 79.6, 25.4, 84.6), (4.9, 75.4, 29.6, 84.6), (7.1, 75.4, 29.6, 84.6),
    (4.9, 79.6, 29.6, 84.6), (7.1, 79.6, 29.6, 84.6), (6.0, 77.5, 27.5, 90.0),
]  # fmt: skip


@pytest.mark.slow
def test_seed004_design_space_meshes_meet_every_requirement():
    """All 27 CCD geometries of seed 004 at 1 m length (fractional turns, square end cuts)."""
    worst = {"volume": 0.0, "area": 0.0, "deviation_over_d": 0.0, "screw_volume": 0.0}
    for clearance, big_d, small_d, pitch in SEED004_CCD_MM:
        c = ScrewConveyor(
            screw_diameter=big_d / 1e3, shaft_diameter=small_d / 1e3, pitch=pitch / 1e3,
            clearance=clearance / 1e3, length=1.0,
        )  # fmt: skip
        big_r, r, t = c.screw_diameter / 2, c.shaft_diameter / 2, c.flight_thickness
        alpha = math.pi * t / c.pitch
        for part in ("flight", "shaft", "screw"):
            assert c.mesh(part).is_watertight and c.mesh(part).is_winding_consistent
        volume = math.pi * (big_r**2 - r**2) * t * c.length / c.pitch
        faces = 2 * _helicoid_area_by_quadrature(r, big_r, c.pitch, 2 * math.pi * c.turns)
        area = faces + (big_r + r) * 2 * alpha * c.length + 2 * alpha * (big_r**2 - r**2)
        screw_volume = math.pi * r**2 * c.length + volume
        errors = {
            "volume": abs(c.flight_mesh.volume / volume - 1),
            "area": abs(c.flight_mesh.area / area - 1),
            "deviation_over_d": np.abs(_flight_sdf(c, _surface_samples(c.flight_mesh))).max()
            / c.screw_diameter,
            "screw_volume": abs(c.screw_mesh.volume / screw_volume - 1),
        }
        assert len(c.screw_mesh.split(only_watertight=False)) == 1
        for key, value in errors.items():
            worst[key] = max(worst[key], value)
    print("seed 004 CCD worst relative errors:", worst)
    assert worst["volume"] < 0.01 and worst["area"] < 0.01 and worst["screw_volume"] < 0.01
    assert worst["deviation_over_d"] <= 0.005


@pytest.mark.slow
def test_mesh_errors_converge_at_second_order():
    """Flight volume and area errors fall ~4x per doubling of the helix sampling."""
    errors = []
    for n in (48, 96, 192):
        c = ScrewConveyor(**SEED, length=0.348, segments_per_turn=n, mesh_tolerance=0.002)
        errors.append(
            (
                abs(c.flight_mesh.volume / c.flight_volume - 1),
                abs(c.flight_mesh.area / c.flight_area - 1),
            )
        )
    print("segments 48/96/192 -> (volume, area) relative errors:", errors)
    for (v1, a1), (v2, a2) in zip(errors, errors[1:], strict=False):
        assert v2 < v1 / 2.5 and a2 < a1 / 2.5


def test_face_regions_label_the_surfaces_they_claim(conveyor):
    c = conveyor
    regions = c.screw_mesh.metadata["regions"]
    big_r, r, p = c.screw_diameter / 2, c.shaft_diameter / 2, c.pitch
    alpha = math.pi * c.flight_thickness / p
    for mesh in (c.screw_mesh, c.flight_mesh, c.periodic_screw_surface(2)):
        label = mesh.face_attributes["region"]
        assert label.shape == (len(mesh.faces),)
        normal, centre = mesh.face_normals, mesh.triangles_center
        radial = centre[:, 1:] / np.linalg.norm(centre[:, 1:], axis=1)[:, None]
        n_radial = np.einsum("ij,ij->i", normal[:, 1:], radial)
        length = mesh.bounds[1, 0] - mesh.bounds[0, 0]
        face_area = _helicoid_area_by_quadrature(r, big_r, p, 2 * math.pi * length / p)
        for name, sign in (("face_plus_x", 1), ("face_minus_x", -1)):
            sel = label == regions[name]
            assert np.all(sign * normal[sel, 0] > 0), name
            assert mesh.area_faces[sel].sum() == pytest.approx(face_area, rel=0.01), name
        rim = label == regions["rim"]
        assert np.all(n_radial[rim] > 0.99)
        assert mesh.area_faces[rim].sum() == pytest.approx(big_r * 2 * alpha * length, rel=0.01)
        shaft = label == regions["shaft"]
        assert np.all(n_radial[shaft] > 0.99)
        end = label == regions["end"]
        assert np.all(np.abs(normal[end, 0]) > 1 - 1e-12)
    assert np.all(c.housing_mesh.face_attributes["region"] == regions["housing"])


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    big_d=st.floats(0.05, 0.3),
    ratio=st.floats(0.1, 0.8),
    pitch_ratio=st.floats(0.5, 1.5),
    thickness_ratio=st.floats(0.01, 0.2),
    turns=st.floats(1.0, 3.5),
)
def test_any_valid_geometry_meshes_are_closed_and_accurate(
    big_d, ratio, pitch_ratio, thickness_ratio, turns
):
    pitch = pitch_ratio * big_d
    c = ScrewConveyor(
        screw_diameter=big_d,
        shaft_diameter=ratio * big_d,
        pitch=pitch,
        clearance=0.01 * big_d,
        flight_thickness=thickness_ratio * pitch,
        length=turns * pitch,
    )
    big_r, r = big_d / 2, ratio * big_d / 2
    volume = math.pi * (big_r**2 - r**2) * c.flight_thickness * turns
    for part in ("flight", "screw"):
        assert c.mesh(part).is_watertight and c.mesh(part).is_winding_consistent
    assert c.flight_mesh.volume == pytest.approx(volume, rel=0.01)
    assert c.screw_mesh.volume == pytest.approx(volume + math.pi * r**2 * c.length, rel=0.01)
    deviation = np.abs(_flight_sdf(c, _surface_samples(c.flight_mesh, n=3))).max()
    assert deviation <= 0.005 * big_d

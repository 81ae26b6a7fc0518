"""The feed hopper's geometry: refusals, the column volume, and meshes that meet the housing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from screwdoe.geometry import Hopper, ScrewConveyor, hopper_walls, housing_with_opening

SEED004 = dict(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=1.0
)


def _conveyor(**kw) -> ScrewConveyor:
    return ScrewConveyor(**{**SEED004, **kw})


@pytest.mark.parametrize(
    ("hopper", "message"),
    [
        (dict(head=0.0), "hopper head must be > 0, got 0"),
        (dict(head=-0.1), "hopper head must be > 0, got -0.1"),
        (dict(head=0.1, length=0.0), "hopper length must be > 0, got 0"),
        (dict(head=0.1, start=-0.01), "hopper start must be >= 0 m, got -0.01"),
        (dict(head=0.1, ledge=-0.002), "hopper ledge must be >= 0 m, got -0.002"),
    ],
)
def test_bad_hopper_fields_are_named(hopper, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        Hopper(**hopper)


@pytest.mark.parametrize(
    ("hopper", "message"),
    [
        (Hopper(head=0.1, width=0.1), r"hopper width must be <= the housing inner diameter 0.0895"),
        (Hopper(head=0.1, start=0.0825), r"hopper start must be < the pitch 0.0825 m"),
        (Hopper(head=0.1, start=0.05, length=0.96), r"conveyor length 1 m, got 1.01"),
    ],
)
def test_hoppers_that_do_not_fit_the_conveyor_are_refused(hopper, message):
    with pytest.raises(ValueError, match=message):
        hopper.resolved(_conveyor())


def test_a_trough_hopper_spans_the_trough():
    trough = _conveyor(housing="u-trough")
    with pytest.raises(ValueError, match="must equal the U-trough's inner diameter"):
        Hopper(head=0.1, width=0.05).resolved(trough)
    with pytest.raises(ValueError, match="hopper ledge applies only to housing 'tube'"):
        Hopper(head=0.1, ledge=0.01).resolved(trough)
    hop = Hopper(head=0.1).resolved(trough)
    assert hop.width == pytest.approx(trough.housing_inner_diameter)
    assert hop.base == pytest.approx(trough.side_height) and hop.top == pytest.approx(
        trough.side_height + 0.1
    )


@pytest.mark.parametrize(
    ("width", "ledge"), [(0.03, 0.0), (0.06, 0.0), (0.0895, 0.0), (0.06, 0.01)]
)
def test_column_volume_matches_a_monte_carlo_count(width, ledge):
    """Points in the box round the column, counted outside the tube (and above the ledges'
    height beside the opening) and below the top, against the analytic volume."""
    conveyor = _conveyor()
    hop = Hopper(head=0.08, width=width, ledge=ledge).resolved(conveyor)
    rng = np.random.default_rng(1)
    n = 400_000
    lo = np.array([hop.start, -hop.half_span, 0.0])
    hi = np.array([hop.end, hop.half_span, hop.top])
    p = lo + rng.random((n, 3)) * (hi - lo)
    beside = np.abs(p[:, 1]) > 0.5 * width
    over_housing = np.where(
        beside, p[:, 2] >= hop.edge_height, np.hypot(p[:, 1], p[:, 2]) > conveyor.housing_radius
    )
    assert (hop.contains(p) == over_housing).all()
    box = float(np.prod(hi - lo))
    share = over_housing.mean()
    estimate, stderr = box * share, box * math.sqrt(share * (1 - share) / n)
    assert abs(hop.column_volume() - estimate) < 4 * stderr


@pytest.mark.parametrize(
    "hopper",
    [
        Hopper(head=0.1, width=0.06),
        Hopper(head=0.1),
        Hopper(head=0.05, start=0.01, length=0.1, width=0.031),
        Hopper(head=0.1, ledge=0.011),
        Hopper(head=0.1, width=0.05, ledge=0.004),
    ],
)
def test_hopper_and_opened_housing_meet_without_gaps(hopper):
    """Merged, walls and housing form one manifold surface whose only free edges are the
    hopper's open top and the tube's two open ends (every other edge is shared by two faces)."""
    conveyor = _conveyor()
    hop = hopper.resolved(conveyor)
    merged = trimesh.util.concatenate(
        [hopper_walls(conveyor, hopper), housing_with_opening(conveyor, hopper)]
    )
    merged.merge_vertices(digits_vertex=9)
    edges, counts = np.unique(merged.edges_sorted, axis=0, return_counts=True)
    assert counts.max() == 2
    free = merged.vertices[edges[counts == 1]]  # (e, 2, 3)
    on_top = np.isclose(free[:, :, 2], hop.top).all(axis=1)
    on_ends = np.isclose(free[:, :, 0], 0.0).all(axis=1) | np.isclose(
        free[:, :, 0], conveyor.length
    ).all(axis=1)
    assert (on_top | on_ends).all()
    assert on_top.sum() > 0


def test_opening_removes_exactly_the_arc_over_the_hopper():
    """The opened housing has the closed tube's area less the polygon arc over |y| <= w/2."""
    conveyor = _conveyor()
    hopper = Hopper(head=0.1, width=0.06)
    hop = hopper.resolved(conveyor)
    opened = housing_with_opening(conveyor, hopper)
    r = conveyor.housing_radius
    n = conveyor.mesh_resolution.housing_segments
    # the polygon arc across the opening: vertices at the tube's angles inside it plus the edges
    phi = 2 * math.pi * np.arange(n) / n
    inside = np.sort(phi[np.abs(phi - math.pi / 2) < hop.edge_angle])
    arc = np.concatenate([[math.pi / 2 - hop.edge_angle], inside, [math.pi / 2 + hop.edge_angle]])
    chords = np.hypot(np.diff(r * np.cos(arc)), np.diff(r * np.sin(arc))).sum()
    # the rings elsewhere: the tube polygon with the two edge vertices added
    ring = np.sort(
        np.concatenate([phi, [math.pi / 2 - hop.edge_angle, math.pi / 2 + hop.edge_angle]])
    )
    ring = np.append(ring, ring[0] + 2 * math.pi)
    perimeter = np.hypot(np.diff(r * np.cos(ring)), np.diff(r * np.sin(ring))).sum()
    expected = perimeter * conveyor.length - chords * hop.length
    assert opened.area == pytest.approx(expected, rel=1e-9)
    assert perimeter * conveyor.length == pytest.approx(conveyor.housing_mesh.area, rel=1e-3)
    # no triangle of the opened housing lies over the opening
    centres = opened.triangles_center
    over = (centres[:, 0] > hop.start) & (centres[:, 0] < hop.end)
    over &= (np.abs(centres[:, 1]) < 0.5 * hop.width - 1e-9) & (centres[:, 2] > 0)
    assert not over.any()


@pytest.mark.parametrize("ledge", [0.0, 0.01])
def test_normals_point_into_the_material(ledge):
    conveyor = _conveyor()
    hopper = Hopper(head=0.1, width=0.06, ledge=ledge)
    hop = hopper.resolved(conveyor)
    walls = hopper_walls(conveyor, hopper)
    normals, centres = walls.face_normals, walls.triangles_center
    flat = np.isclose(normals[:, 2], 1.0)  # the ledges, facing up
    assert flat.any() == (ledge > 0)
    assert np.allclose(centres[flat, 2], hop.edge_height)
    centre = np.array([0.5 * (hop.start + hop.end), 0.0, 0.5 * (hop.base + hop.top)])
    towards = centre - centres[~flat]
    towards[:, 2] = 0.0  # the walls are vertical
    assert (np.einsum("ij,ij->i", normals[~flat], towards) > 0).all()
    opened = housing_with_opening(conveyor, hopper)
    radial = opened.triangles_center.copy()
    radial[:, 0] = 0.0
    assert (np.einsum("ij,ij->i", opened.face_normals, radial) < 0).all()


def test_feed_end_wall_can_be_left_to_another_wall():
    conveyor = _conveyor()
    hopper = Hopper(head=0.1)
    with_wall = hopper_walls(conveyor, hopper)
    without = hopper_walls(conveyor, hopper, feed_end_wall=False)
    at_start = np.isclose(with_wall.triangles_center[:, 0], 0.0)
    assert at_start.any()
    assert not np.isclose(without.triangles_center[:, 0], 0.0).any()
    assert without.faces.shape[0] == with_wall.faces.shape[0] - at_start.sum()


def test_export_writes_the_hopper(tmp_path):
    conveyor = _conveyor()
    hopper = Hopper(head=0.1, width=0.06)
    export = conveyor.export(tmp_path, hopper=hopper)
    walls = trimesh.load(export.files["hopper"])
    housing = trimesh.load(export.files["housing"])
    assert walls.area == pytest.approx(hopper_walls(conveyor, hopper).area, rel=1e-6)
    assert housing.area == pytest.approx(housing_with_opening(conveyor, hopper).area, rel=1e-6)

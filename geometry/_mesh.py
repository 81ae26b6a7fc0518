"""Triangle meshes of the flight, shaft, screw and housing (pure functions on plain numbers).

Every screw surface here is a twisted extrusion: a single-flight screw of axial flight thickness
t cuts the same profile from every plane x = const (the shaft disc plus an annular sector of
angle 2 alpha = 2 pi t / p), rotated by theta(x) = x / k with k = p / (2 pi). Rings of that
profile at axial stations, joined by triangles, give the flight, the screw and the periodic
screw surface with shared vertices wherever two surfaces meet (flight root and shaft), so those
meshes are conforming and, when capped, watertight.

Axis convention: conveyor axis along +x, screw axis through y = z = 0, angles measured from +y
towards +z. The flight is right-handed: its centre helix is (x, y, z) = (k theta, rho cos theta,
rho sin theta), starting centred on +y at x = 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from screwdoe.geometry import _config

#: Surface region of every triangle, in ``mesh.face_attributes["region"]``.
#: "face_plus_x" is the flight face whose outward normal points towards +x: under the conveying
#: spin (`ScrewConveyor.conveying_angular_velocity`) it is the face that pushes the material.
REGIONS: dict[str, int] = {
    "shaft": 0,
    "face_plus_x": 1,
    "face_minus_x": 2,
    "rim": 3,
    "root": 4,
    "end": 5,
    "housing": 6,
    "hopper": 7,
}


@dataclass(frozen=True)
class MeshResolution:
    """Discretisation of the screw meshes and the deviation bound it guarantees.

    Attributes
    ----------
    segments_per_turn : int
        Axial stations per pitch of the twisted meshes (the helix is sampled every
        2 pi / segments_per_turn) and angular segments per full circle of the shaft.
    radial_segments : int
        Segments across the flight face from the shaft radius to the screw radius.
    rim_segments : int
        Segments along the flight rim arc (angle 2 pi t / p) in each cross-section.
    shaft_arc_segments : int
        Segments along the exposed shaft arc (angle 2 pi (1 - t/p)) in each cross-section.
    housing_segments : int
        Angular segments per full circle of the housing.
    tolerance : float
        Requested maximum deviation from the true surfaces, m.
    max_deviation : float
        Computed bound on the deviation of the flight faces, rim and shaft, m (<= tolerance).
    """

    segments_per_turn: int
    radial_segments: int
    rim_segments: int
    shaft_arc_segments: int
    housing_segments: int
    tolerance: float
    max_deviation: float

    def to_dict(self) -> dict:
        """The fields as a plain dict."""
        return asdict(self)


def sagitta(radius: float, angle: float) -> float:
    """Largest distance between an arc of `radius` spanning `angle` rad and its chord, m."""
    return radius * (1.0 - math.cos(0.5 * angle))


def segments_for_sagitta(radius: float, tolerance: float) -> int:
    """Fewest segments per full circle of `radius` whose chords deviate at most `tolerance`."""
    if tolerance >= radius:
        return 3
    step = 2.0 * math.acos(1.0 - tolerance / radius)
    return max(3, math.ceil(2.0 * math.pi / step - 1e-9))


def _barycentric(samples: int) -> np.ndarray:
    """(s, 3) barycentric weights on a regular grid over a triangle, vertices included."""
    i, j = np.meshgrid(np.arange(samples + 1), np.arange(samples + 1), indexing="ij")
    keep = i + j <= samples
    i, j = i[keep], j[keep]
    return np.column_stack([i, j, samples - i - j]) / samples


def helicoid_face_deviation(
    inner_radius: float, outer_radius: float, pitch: float, step: float, radial_segments: int
) -> float:
    """Bound on the distance of the flat face triangles from the true helicoid, m.

    Builds one angular column of face triangles exactly as `twisted_prism` does (corners on the
    helicoid x = k theta at angles 0 and `step`, radii r..R in `radial_segments` equal cells,
    split along one diagonal) and returns the largest axial offset |x - k phi| of points sampled
    over the triangles. The axial offset bounds the true (normal) distance from above, since
    (x - offset, rho, phi) lies on the helicoid. The helicoid is invariant under the screw motion,
    so every column has the same deviation.
    """
    k = pitch / (2.0 * math.pi)
    rho = np.linspace(inner_radius, outer_radius, radial_segments + 1)

    def point(radius, angle):
        return np.stack(
            [np.full_like(radius, k * angle), radius * np.cos(angle), radius * np.sin(angle)],
            axis=-1,
        )

    a = point(rho[:-1], 0.0)
    b = point(rho[1:], 0.0)
    c = point(rho[1:], step)
    d = point(rho[:-1], step)
    triangles = np.concatenate([np.stack([a, b, d], axis=1), np.stack([b, c, d], axis=1)])
    weights = _barycentric(_config.DEVIATION_SAMPLES_PER_EDGE)
    samples = np.einsum("sv,tvc->tsc", weights, triangles).reshape(-1, 3)
    phi = np.arctan2(samples[:, 2], samples[:, 1])
    return float(np.max(np.abs(samples[:, 0] - k * phi)))


def choose_resolution(
    *,
    screw_radius: float,
    shaft_radius: float,
    pitch: float,
    flight_thickness: float,
    housing_radius: float,
    tolerance: float,
    segments_per_turn: int | None = None,
) -> MeshResolution:
    """Pick the coarsest discretisation whose meshes deviate at most `tolerance` (m).

    Angular sampling: chords of the screw circle (radius R) and of the helices (same sagitta,
    their axial coordinate is linear in the angle) deviate by R (1 - cos(step / 2)) <= tolerance,
    with at least `_config.MIN_SEGMENTS_PER_TURN` segments. Radial sampling of the flight faces:
    the fewest equal cells for which `helicoid_face_deviation` <= tolerance and no cell is more
    than `_config.MAX_FACE_CELL_ASPECT` times longer radially than its arc at the mean radius.

    Raises
    ------
    ValueError
        If an explicit `segments_per_turn` is too coarse for the tolerance, or no radial count up
        to `_config.MAX_RADIAL_SEGMENTS` meets it.
    """
    needed = max(segments_for_sagitta(screw_radius, tolerance), _config.MIN_SEGMENTS_PER_TURN)
    if segments_per_turn is None:
        n = needed
    else:
        n = int(segments_per_turn)
        if sagitta(screw_radius, 2.0 * math.pi / n) > tolerance:
            minimum = segments_for_sagitta(screw_radius, tolerance)
            raise ValueError(
                f"segments_per_turn must be >= {minimum} for mesh_tolerance "
                f"({tolerance:g} m), got {n}"
            )
    step = 2.0 * math.pi / n
    half_angle = math.pi * flight_thickness / pitch
    rim = max(1, math.ceil(2.0 * half_angle / step - 1e-9))
    shaft_arc = max(1, math.ceil((2.0 * math.pi - 2.0 * half_angle) / step - 1e-9))
    arc = 0.5 * (shaft_radius + screw_radius) * step
    shape_regular = math.ceil((screw_radius - shaft_radius) / (_config.MAX_FACE_CELL_ASPECT * arc))
    for radial in range(max(1, shape_regular), _config.MAX_RADIAL_SEGMENTS + 1):
        face = helicoid_face_deviation(shaft_radius, screw_radius, pitch, step, radial)
        if face <= tolerance:
            break
    else:
        raise ValueError(
            f"mesh_tolerance must allow a flight mesh with <= {_config.MAX_RADIAL_SEGMENTS} radial "
            f"segments, got {tolerance:g} m; use a larger mesh_tolerance"
        )
    housing = max(segments_for_sagitta(housing_radius, tolerance), _config.MIN_SEGMENTS_PER_TURN)
    bound = max(
        face,
        sagitta(screw_radius, step),
        sagitta(screw_radius, 2.0 * half_angle / rim),
        sagitta(shaft_radius, (2.0 * math.pi - 2.0 * half_angle) / shaft_arc),
    )
    return MeshResolution(
        segments_per_turn=n,
        radial_segments=radial,
        rim_segments=rim,
        shaft_arc_segments=shaft_arc,
        housing_segments=housing,
        tolerance=tolerance,
        max_deviation=bound,
    )


@dataclass(frozen=True)
class Profile:
    """A planar cross-section in (y, z): boundary loop plus a triangulation of its inside.

    Attributes
    ----------
    points : (q, 2) float
        All profile points, m.
    loop : (m,) int
        Indices into `points` of the boundary, counter-clockwise for a closed region (outward
        normals) or in the order that puts the wanted normal side on the right of travel for
        an open polyline (normal = tangent x e_x).
    cap_faces : (f, 3) int
        Counter-clockwise triangles over `points` filling the region; empty for open profiles.
    edge_regions : (m,) int or (m - 1,) int
        `REGIONS` code of the surface swept by each loop edge (loop[j] to loop[j + 1]).
    closed : bool
        Whether the loop closes on itself.
    """

    points: np.ndarray
    loop: np.ndarray
    cap_faces: np.ndarray
    edge_regions: np.ndarray
    closed: bool = True


def _regions(*runs: tuple[str, int]) -> np.ndarray:
    return np.concatenate([np.full(count, REGIONS[name], dtype=np.int8) for name, count in runs])


def _polar(radius, angle) -> np.ndarray:
    radius = np.broadcast_to(np.asarray(radius, dtype=float), np.shape(angle))
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


def _sector_grid(inner: float, outer: float, half_angle: float, radial: int, angular: int):
    """Points of the annular-sector grid (index j * (angular + 1) + m) and its CCW triangles."""
    rho = np.linspace(inner, outer, radial + 1)
    phi = np.linspace(-half_angle, half_angle, angular + 1)
    rr, pp = np.meshgrid(rho, phi, indexing="ij")
    points = _polar(rr.ravel(), pp.ravel())
    index = np.arange(points.shape[0]).reshape(radial + 1, angular + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return points, index, faces


def flight_profile(inner: float, outer: float, half_angle: float, res: MeshResolution) -> Profile:
    """Annular sector r..R, angles -alpha..alpha: the flight's cut by any plane x = const."""
    points, index, faces = _sector_grid(
        inner, outer, half_angle, res.radial_segments, res.rim_segments
    )
    loop = np.concatenate(
        [
            index[:, 0],  # out along the face at -alpha
            index[-1, 1:],  # along the rim, counter-clockwise
            index[-2::-1, -1],  # in along the face at +alpha
            index[0, -2:0:-1],  # back along the root arc, clockwise
        ]
    )
    nr, na = res.radial_segments, res.rim_segments
    regions = _regions(("face_plus_x", nr), ("rim", na), ("face_minus_x", nr), ("root", na))
    return Profile(points=points, loop=loop, cap_faces=faces, edge_regions=regions)


def screw_profile(inner: float, outer: float, half_angle: float, res: MeshResolution) -> Profile:
    """Shaft disc of radius r united with the flight sector: the screw's cut by x = const."""
    points, index, faces = _sector_grid(
        inner, outer, half_angle, res.radial_segments, res.rim_segments
    )
    n_arc = res.shaft_arc_segments
    arc_angles = half_angle + (2.0 * math.pi - 2.0 * half_angle) * np.arange(1, n_arc) / n_arc
    arc = _polar(inner, arc_angles)
    first_arc = points.shape[0]
    centre = first_arc + arc.shape[0]
    points = np.vstack([points, arc, np.zeros((1, 2))])
    arc_index = np.arange(first_arc, centre)
    loop = np.concatenate([index[:, 0], index[-1, 1:], index[-2::-1, -1], arc_index])
    circle = np.concatenate([index[0, :], arc_index])  # counter-clockwise around the shaft
    fan = np.column_stack([np.full(circle.size, centre), circle, np.roll(circle, -1)])
    nr, na = res.radial_segments, res.rim_segments
    regions = _regions(("face_plus_x", nr), ("rim", na), ("face_minus_x", nr), ("shaft", n_arc))
    return Profile(
        points=points, loop=loop, cap_faces=np.vstack([faces, fan]), edge_regions=regions
    )


def disc_profile(radius: float, segments: int) -> Profile:
    """Regular polygon with vertices on the circle of `radius`, fan-triangulated."""
    angles = 2.0 * math.pi * np.arange(segments) / segments
    points = np.vstack([_polar(radius, angles), np.zeros((1, 2))])
    loop = np.arange(segments)
    fan = np.column_stack([np.full(segments, segments), loop, np.roll(loop, -1)])
    return Profile(
        points=points, loop=loop, cap_faces=fan, edge_regions=_regions(("shaft", segments))
    )


def tube_profile(radius: float, segments: int) -> Profile:
    """Circle of `radius` traversed clockwise: extruded, its normals point to the axis."""
    angles = -2.0 * math.pi * np.arange(segments) / segments
    return Profile(
        points=_polar(radius, angles),
        loop=np.arange(segments),
        cap_faces=np.zeros((0, 3), dtype=int),
        edge_regions=_regions(("housing", segments)),
    )


def trough_profile(radius: float, side_height: float, segments: int) -> Profile:
    """U-trough: half circle below the axis plus vertical sides up to z = side_height.

    Traversed from the top of the +y side, down, round the bottom and up the -y side, so the
    extruded normals point into the trough (towards the axis and towards y = 0).
    """
    n_bottom = max(2, math.ceil(segments / 2))
    step = math.pi / n_bottom
    n_side = max(1, math.ceil(side_height / (radius * step) - 1e-9))
    heights = side_height * np.arange(n_side, 0, -1) / n_side  # top down, z = 0 excluded
    right = np.column_stack([np.full(n_side, radius), heights])
    bottom = _polar(radius, -math.pi * np.arange(n_bottom + 1) / n_bottom)
    left = np.column_stack([np.full(n_side, -radius), heights[::-1]])
    points = np.vstack([right, bottom, left])
    return Profile(
        points=points,
        loop=np.arange(points.shape[0]),
        cap_faces=np.zeros((0, 3), dtype=int),
        edge_regions=_regions(("housing", points.shape[0] - 1)),
        closed=False,
    )


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    y, z = points[:, 0], points[:, 1]
    return np.column_stack([c * y - s * z, s * y + c * z])


def twisted_prism(
    profile: Profile,
    x: np.ndarray,
    twist: np.ndarray,
    *,
    caps: bool,
    periodic_seam: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Extrude `profile` along +x through stations `x`, rotating it by `twist` at each station.

    Side quads (i, j), (i, j+1), (i+1, j+1), (i+1, j) are split along the diagonal chosen by
    `_diagonals` (the shorter one, or the consistent one on flight faces). Normals are
    tangent x e_x (outward for a counter-clockwise loop); caps, if asked for, face -x at the first
    station and +x at the last.

    Parameters
    ----------
    profile : Profile
        Cross-section.
    x : (n,) float
        Increasing axial stations, m.
    twist : (n,) float
        Rotation of the profile about +x at each station, rad.
    caps : bool
        Close both ends with the profile's triangulation (closed profiles only).
    periodic_seam : bool, optional
        Make the last ring an exact translate of the first (x[-1] - x[0] along +x); use when
        twist[-1] - twist[0] is a whole number of turns.

    Returns
    -------
    vertices : (v, 3) float
    faces : (f, 3) int
    regions : (f,) int8
        `REGIONS` code of each face (caps are "end").
    """
    ring = profile.points[profile.loop]
    m, n = ring.shape[0], x.size
    rings = np.empty((n, m, 3))
    for i in range(n):
        rings[i, :, 0] = x[i]
        rings[i, :, 1:] = _rotate(ring, float(twist[i]))
    if periodic_seam:
        rings[-1] = rings[0]
        rings[-1, :, 0] = x[-1]
    vertices = rings.reshape(-1, 3)
    station = np.arange(n - 1)[:, None] * m
    j = np.arange(m if profile.closed else m - 1)[None, :]
    j_next = (j + 1) % m
    along_ac = _diagonals(rings, j.ravel(), j_next.ravel())
    along_ac = np.broadcast_to(along_ac[None, :], (n - 1, along_ac.size)).ravel()
    a = (station + j).ravel()
    b = (station + j_next).ravel()
    c = (station + m + j_next).ravel()
    d = (station + m + j).ravel()
    first = np.where(along_ac[:, None], np.column_stack([a, b, c]), np.column_stack([a, b, d]))
    second = np.where(along_ac[:, None], np.column_stack([a, c, d]), np.column_stack([b, c, d]))
    faces = [first, second]
    edge_regions = np.broadcast_to(profile.edge_regions[None, :], (n - 1, j.size)).ravel()
    regions = [edge_regions, edge_regions]
    if caps:
        if not profile.closed:
            raise ValueError("caps need a closed profile")
        on_loop = np.full(profile.points.shape[0], -1)
        on_loop[profile.loop] = np.arange(m)
        interior = np.flatnonzero(on_loop < 0)
        extra = []
        for end, (position, angle) in enumerate(((0, twist[0]), (n - 1, twist[-1]))):
            lookup = np.empty(profile.points.shape[0], dtype=int)
            lookup[profile.loop] = position * m + np.arange(m)
            start = vertices.shape[0] + sum(e.shape[0] for e in extra)
            lookup[interior] = start + np.arange(interior.size)
            inner = np.empty((interior.size, 3))
            inner[:, 0] = x[position]
            inner[:, 1:] = _rotate(profile.points[interior], float(angle))
            extra.append(inner)
            cap = lookup[profile.cap_faces]
            faces.append(cap[:, ::-1] if end == 0 else cap)
            regions.append(np.full(cap.shape[0], REGIONS["end"], dtype=np.int8))
        vertices = np.vstack([vertices, *extra])
    return vertices, np.vstack(faces).astype(np.int64), np.concatenate(regions).astype(np.int8)


def _diagonals(rings: np.ndarray, j: np.ndarray, j_next: np.ndarray) -> np.ndarray:
    """Per loop edge, whether to split its quads along (i, j)-(i+1, j+1) instead of the other.

    The shorter diagonal wins (on arcs it follows the twist and stays closest to the cylinder).
    On radial edges (flight faces) both diagonals are equally long; there the diagonal runs from
    the outer corner at station i to the inner corner at station i+1 on every face, so the two
    faces of the flight are rotated copies of each other and the flat triangles change the local
    axial thickness by equal and opposite amounts that cancel over each sampling step: the mesh
    volume stays within round-off of the analytic one instead of carrying the full face
    deviation as a thickness error.
    """
    if rings.shape[0] < 2:
        return np.zeros(j.size, dtype=bool)
    p0, p1 = rings[0], rings[1]
    ac = np.linalg.norm(p1[j_next] - p0[j], axis=1)
    bd = np.linalg.norm(p1[j] - p0[j_next], axis=1)
    scale = np.maximum(ac, bd)
    tie = np.abs(ac - bd) <= 1e-9 * np.maximum(scale, np.finfo(float).tiny)
    radius = np.linalg.norm(p0[:, 1:], axis=1)
    outward = radius[j_next] > radius[j]
    # tie: b-d joins (i, j+1) to (i+1, j), i.e. outer(i) -> inner(i+1) when the edge runs outward
    return np.where(tie, ~outward, ac < bd)


def helix_stations(length: float, pitch: float, segments_per_turn: int) -> tuple[np.ndarray, ...]:
    """Uniform stations over [0, length] at most pitch / segments_per_turn apart, and the twist."""
    count = max(1, math.ceil(length / pitch * segments_per_turn - 1e-9))
    x = np.linspace(0.0, length, count + 1)
    return x, x * (2.0 * math.pi / pitch)


def straight_stations(length: float, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """Stations of the untwisted parts (`_config.AXIAL_SEGMENTS_PER_PITCH` per pitch)."""
    count = max(1, math.ceil(length / pitch * _config.AXIAL_SEGMENTS_PER_PITCH - 1e-9))
    x = np.linspace(0.0, length, count + 1)
    return x, np.zeros_like(x)

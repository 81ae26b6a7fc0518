"""A rectangular feed hopper standing on the housing over a full-mode conveyor's inlet.

The hopper is a vertical rectangular column over the axial span ``[start, start + length]``,
``width`` across the axis (y), whose walls rise ``head`` above the housing's top (z = housing
radius for a tube, z = side height for a U-trough). Under it the tube housing is cut open over
``|y| <= width / 2``; a U-trough is open at the top already, so its hopper spans the trough's
full width.

Meshes (trimesh, metres, the package's axis convention, normals into the material):

* `hopper_walls`: the two side walls (y = +-width/2) and the two end walls (x = start and
  x = start + length). A tube's end walls come down to the tube surface, following its
  polygon, so the column meets the housing without a gap.
* `housing_with_opening`: the housing surface over the conveyor's whole length with the
  opening cut out; away from the opening its vertices are those of `ScrewConveyor.housing_mesh`.

Bad parameters are refused with one message naming the field, the rule and the value: a head
or length that is not positive, an opening wider than the housing, a hopper that does not reach
the inlet pitch ``[0, pitch]`` or overruns the conveyor.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import trimesh

from screwdoe._validation import non_negative, positive
from screwdoe.geometry import _config, _mesh

#: Region code of the hopper wall triangles in ``mesh.face_attributes["region"]``.
HOPPER_REGION = _mesh.REGIONS["hopper"]


@dataclass(frozen=True)
class Hopper:
    """Rectangular hopper over the inlet (all lengths in m).

    Attributes
    ----------
    head : float
        Height of the walls above the housing's top, > 0: the bulk is kept up to it.
    length : float or None
        Axial length of the opening, > 0; None: one pitch of the conveyor.
    width : float or None
        Opening width across the axis, > 0 and at most the housing's inner diameter (a U-trough
        takes exactly its inner diameter); None: the housing's inner diameter.
    start : float
        x of the opening's feed-end edge, >= 0 and inside the inlet pitch (< pitch).
    ledge : float or None
        Tube only: horizontal ledge, >= 0, at the height of the opening's edges between each
        edge and its side wall, which then stands at ``|y| = width / 2 + ledge``. A side wall
        at the edge itself makes a gap with the turning flight rim that narrows to the clearance
        at the edge; particles larger than the clearance are wedged into it (the descending
        rim drags them down). A ledge at least one particle diameter (plus its margin) wider
        than that gap leaves no place where a particle touches both rim and wall. None: chosen
        by whoever knows the particle size (a simulation: `screwdoe.solver._conveyor_inlet.
        default_ledge`); the geometry alone takes 0.
    """

    head: float
    length: float | None = None
    width: float | None = None
    start: float = 0.0
    ledge: float | None = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "head", positive("hopper head", self.head))
        if self.length is not None:
            object.__setattr__(self, "length", positive("hopper length", self.length))
        if self.width is not None:
            object.__setattr__(self, "width", positive("hopper width", self.width))
        object.__setattr__(self, "start", non_negative("hopper start", self.start, unit="m"))
        if self.ledge is not None:
            object.__setattr__(self, "ledge", non_negative("hopper ledge", self.ledge, unit="m"))

    def to_dict(self) -> dict:
        """The fields as a plain dict."""
        return asdict(self)

    def resolved(self, conveyor) -> ResolvedHopper:
        """This hopper's numbers on ``conveyor`` (defaults filled in, checked against it)."""
        return ResolvedHopper.on(self, conveyor)


@dataclass(frozen=True)
class ResolvedHopper:
    """A `Hopper` on one conveyor: every dimension in m, checked.

    Attributes
    ----------
    start, end : float
        Axial span of the opening.
    width : float
        Opening width across the axis.
    base : float
        Height of the housing's top, where the walls begin (tube: housing radius; U-trough: side
        height).
    top : float
        Height of the walls' top, ``base + head``.
    edge_angle : float
        Tube only: half-angle of the opening seen from the axis, measured from +z, rad
        (``asin(width / (2 R_h))``); pi / 2 for a U-trough.
    ledge : float
        Width of each ledge (tube only; 0 for a U-trough).
    edge_height : float
        Height of the opening's edges, where ledges and side walls begin (tube:
        ``R_h cos(edge_angle)``; U-trough: its side height).
    housing_radius : float
    tube : bool
        Whether the housing is a tube (else a U-trough).
    """

    start: float
    end: float
    width: float
    base: float
    top: float
    edge_angle: float
    ledge: float
    edge_height: float
    housing_radius: float
    tube: bool

    @classmethod
    def on(cls, hopper: Hopper, conveyor) -> ResolvedHopper:
        """Fill in the defaults of ``hopper`` for ``conveyor`` and check it fits.

        Raises
        ------
        ValueError
            An opening wider than the housing (or narrower than a U-trough), a hopper that
            starts beyond the inlet pitch or ends beyond the conveyor.
        """
        inner = conveyor.housing_inner_diameter
        width = inner if hopper.width is None else hopper.width
        if width > inner * (1.0 + 1e-12):
            raise ValueError(
                f"hopper width must be <= the housing inner diameter {inner:g} m, got {width:g}"
            )
        if conveyor.housing == "u-trough" and not math.isclose(width, inner, rel_tol=1e-9):
            raise ValueError(
                f"hopper width must equal the U-trough's inner diameter {inner:g} m (the trough "
                f"is open across its width), got {width:g}"
            )
        if hopper.start >= conveyor.pitch:
            raise ValueError(
                f"hopper start must be < the pitch {conveyor.pitch:g} m (the hopper must reach "
                f"the inlet pitch), got {hopper.start:g}"
            )
        length = conveyor.pitch if hopper.length is None else hopper.length
        end = hopper.start + length
        if end > conveyor.length * (1.0 + 1e-12):
            raise ValueError(
                f"hopper start + length must be <= the conveyor length {conveyor.length:g} m, "
                f"got {end:g}"
            )
        r_h = conveyor.housing_radius
        tube = conveyor.housing == "tube"
        ledge = 0.0 if hopper.ledge is None else hopper.ledge
        if not tube and ledge > 0.0:
            raise ValueError(
                f"hopper ledge applies only to housing 'tube' (a U-trough's sides are its "
                f"walls), got {ledge:g} with housing {conveyor.housing!r}"
            )
        if tube:
            base, edge = r_h, math.asin(min(1.0, 0.5 * width / r_h))
            edge_height = r_h * math.cos(edge)
        else:
            base, edge, edge_height = conveyor.side_height, 0.5 * math.pi, conveyor.side_height
        return cls(
            hopper.start, end, width, base, base + hopper.head, edge, ledge, edge_height,
            r_h, tube,
        )  # fmt: skip

    @property
    def length(self) -> float:
        """Axial length of the opening, m."""
        return self.end - self.start

    @property
    def half_span(self) -> float:
        """Distance of each side wall from the axis plane y = 0, ``width / 2 + ledge``, m."""
        return 0.5 * self.width + self.ledge

    def column_volume(self) -> float:
        """Volume of the hopper above the housing's inside (tube surface or trough top) and
        over the ledges, m3."""
        if not self.tube:
            return self.width * (self.top - self.base) * self.length
        a, r = 0.5 * self.width, self.housing_radius
        under = a * math.sqrt(max(0.0, r * r - a * a)) + r * r * math.asin(min(1.0, a / r))
        ledges = 2.0 * self.ledge * (self.top - self.edge_height)
        return (self.width * self.top - under + ledges) * self.length

    def contains(self, points) -> np.ndarray:
        """Whether each (k, 3) point lies in the column `column_volume` measures, bool (k,)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        y = np.abs(p[:, 1])
        inside = (p[:, 0] >= self.start) & (p[:, 0] <= self.end) & (p[:, 2] <= self.top)
        if not self.tube:
            return inside & (y <= 0.5 * self.width) & (p[:, 2] > self.base)
        over_opening = (y <= 0.5 * self.width) & (p[:, 2] > 0.0)
        over_opening &= np.hypot(p[:, 1], p[:, 2]) > self.housing_radius
        over_ledge = (y > 0.5 * self.width) & (y <= self.half_span) & (p[:, 2] >= self.edge_height)
        return inside & (over_opening | over_ledge)


def _grid(corner, u, v, nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and CCW (about u x v) triangles of the parallelogram corner + [0,1]u + [0,1]v."""
    s = np.linspace(0.0, 1.0, nu + 1)
    t = np.linspace(0.0, 1.0, nv + 1)
    ss, tt = np.meshgrid(s, t, indexing="ij")
    vertices = corner + ss.ravel()[:, None] * u + tt.ravel()[:, None] * v
    index = np.arange(vertices.shape[0]).reshape(nu + 1, nv + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    return vertices, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def _divisions(extent: float, edge: float) -> int:
    return max(1, math.ceil(extent / edge - 1e-9))


def _tube_angles(conveyor) -> np.ndarray:
    """Vertex angles of the tube polygon (`tube_profile`: from +y, clockwise), rad."""
    n = conveyor.mesh_resolution.housing_segments
    return -2.0 * math.pi * np.arange(n) / n


def _ring_angles(conveyor, hop: ResolvedHopper) -> np.ndarray:
    """The tube polygon's vertex angles with the opening's two edges added, clockwise from the
    +y edge (the first entry) once round, rad (from +y towards +z). The -y edge is the entry
    ``2 pi - 2 edge_angle`` clockwise from the first."""
    first, span = 0.5 * math.pi - hop.edge_angle, 2.0 * math.pi - 2.0 * hop.edge_angle
    s = np.mod(first - _tube_angles(conveyor), 2.0 * math.pi)
    s = s[(s > 1e-9) & (s < 2.0 * math.pi - 1e-9) & (np.abs(s - span) > 1e-9)]
    return first - np.sort(np.concatenate([[0.0, span], s]))


def _profile(conveyor, angles: np.ndarray, closed: bool) -> _mesh.Profile:
    """Tube polygon through ``angles`` (clockwise), normals towards the axis."""
    r = conveyor.housing_radius
    count = angles.size if closed else angles.size - 1
    return _mesh.Profile(
        points=np.column_stack([r * np.cos(angles), r * np.sin(angles)]),
        loop=np.arange(angles.size),
        cap_faces=np.zeros((0, 3), dtype=int),
        edge_regions=np.full(count, _mesh.REGIONS["housing"], dtype=np.int8),
        closed=closed,
    )


def _bottom_edge(conveyor, hop: ResolvedHopper, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, z) of the end walls' bottom edge from the +y side to the -y side: the tube polygon
    across the opening (its vertices there and the two edges), or the trough's top."""
    if conveyor.housing != "tube":
        y = np.linspace(0.5 * hop.width, -0.5 * hop.width, _divisions(hop.width, edge) + 1)
        return y, np.full_like(y, hop.base)
    first, span = 0.5 * math.pi - hop.edge_angle, 2.0 * hop.edge_angle
    t = np.sort(np.mod(_tube_angles(conveyor) - first, 2.0 * math.pi))
    t = t[(t > 1e-9) & (t < span - 1e-9)]
    angle = first + np.concatenate([[0.0], t, [span]])
    r = conveyor.housing_radius
    y, z = r * np.cos(angle), r * np.sin(angle)
    if hop.ledge > 0.0:
        n = _divisions(hop.ledge, edge)
        across = 0.5 * hop.width + hop.ledge * np.linspace(1.0, 0.0, n + 1)[:-1]
        y = np.concatenate([across, y, -across[::-1]])
        z = np.concatenate([np.full(n, hop.edge_height), z, np.full(n, hop.edge_height)])
    return y, z


def _end_wall(conveyor, hop: ResolvedHopper, x: float, facing: float, edge: float):
    """End wall at ``x`` from the housing's top edge up to ``hop.top``, normal ``facing`` * e_x."""
    y, z_bottom = _bottom_edge(conveyor, hop, edge)
    levels = _divisions(hop.top - float(z_bottom.min()), edge)
    t = np.linspace(0.0, 1.0, levels + 1)
    zz = z_bottom[:, None] + t[None, :] * (hop.top - z_bottom[:, None])
    vertices = np.column_stack([np.full(zz.size, x), np.repeat(y, levels + 1), zz.ravel()])
    index = np.arange(vertices.shape[0]).reshape(y.size, levels + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    # (a -> b) runs towards -y and (a -> d) up: the normal of a, b, c is -e_y x e_z = -e_x
    return vertices, faces if facing < 0 else faces[:, ::-1]


def _assemble(parts, part: str, conveyor, hop: ResolvedHopper, regions=None) -> trimesh.Trimesh:
    vertices, faces, offset = [], [], 0
    for v, f in parts:
        vertices.append(v)
        faces.append(f + offset)
        offset += v.shape[0]
    faces = np.vstack(faces).astype(np.int64)
    if regions is None:
        regions = np.full(faces.shape[0], HOPPER_REGION, dtype=np.int8)
    mesh = trimesh.Trimesh(
        vertices=np.vstack(vertices),
        faces=faces,
        face_attributes={"region": regions},
        process=False,
        validate=False,
    )
    mesh.metadata.update(
        {
            "part": part,
            "units": "m",
            "axis": "+x from x=0; screw axis at y=z=0; +z up",
            "parameters": conveyor.to_dict(),
            "hopper": asdict(hop),
            "regions": dict(_mesh.REGIONS),
        }
    )
    return mesh


def hopper_walls(conveyor, hopper: Hopper, *, feed_end_wall: bool = True) -> trimesh.Trimesh:
    """Side and end walls of ``hopper`` on ``conveyor``, normals into the column.

    Parameters
    ----------
    conveyor : ScrewConveyor
    hopper : Hopper
    feed_end_wall : bool
        Include the end wall at x = start (leave it out where another wall, such as the feed-end
        plane at x = 0 of a simulation, already closes that side).
    """
    hop = hopper.resolved(conveyor)
    edge = conveyor.pitch / _config.AXIAL_SEGMENTS_PER_PITCH
    n_x = _divisions(hop.length, edge)
    side_base = hop.edge_height
    n_z = _divisions(hop.top - side_base, edge)
    ex, ez = np.array([hop.length, 0.0, 0.0]), np.array([0.0, 0.0, hop.top - side_base])
    half = hop.half_span
    # the +y wall: (x, z) grid; e_x x e_z = -e_y points into the column
    plus = _grid(np.array([hop.start, half, side_base]), ex, ez, n_x, n_z)
    minus_v, minus_f = _grid(np.array([hop.start, -half, side_base]), ex, ez, n_x, n_z)
    parts = [plus, (minus_v, minus_f[:, ::-1])]
    if hop.ledge > 0.0:
        # ledges from each edge out to its wall; e_x x e_y = +e_z points up into the column
        ey = np.array([0.0, hop.ledge, 0.0])
        n_y = _divisions(hop.ledge, edge)
        parts.append(_grid(np.array([hop.start, 0.5 * hop.width, side_base]), ex, ey, n_x, n_y))
        parts.append(_grid(np.array([hop.start, -half, side_base]), ex, ey, n_x, n_y))
    if feed_end_wall:
        parts.append(_end_wall(conveyor, hop, hop.start, +1.0, edge))
    parts.append(_end_wall(conveyor, hop, hop.end, -1.0, edge))
    return _assemble(parts, "hopper", conveyor, hop)


def housing_with_opening(conveyor, hopper: Hopper) -> trimesh.Trimesh:
    """The housing surface over [0, length] with the hopper's opening cut out.

    A U-trough is open at the top, so it is returned unchanged (as `housing_mesh`). A tube is
    built in up to three axial sections: closed tube before and after the opening, and over it
    the tube polygon without the arc |y| <= width / 2 at the top. Every ring has vertices
    exactly at the opening's edges (y = +-width / 2), so the sections and the hopper's walls
    share their edges.
    """
    if conveyor.housing != "tube":
        return conveyor.housing_mesh
    hop = hopper.resolved(conveyor)
    ring = _ring_angles(conveyor, hop)
    span = 2.0 * math.pi - 2.0 * hop.edge_angle
    closed = _profile(conveyor, ring, closed=True)
    open_profile = _profile(conveyor, ring[(ring[0] - ring) <= span + 1e-9], closed=False)
    spacing = conveyor.pitch / _config.AXIAL_SEGMENTS_PER_PITCH
    parts, regions = [], []
    for lo, hi, profile in (
        (0.0, hop.start, closed),
        (hop.start, hop.end, open_profile),
        (hop.end, conveyor.length, closed),
    ):
        if hi - lo <= 1e-12:
            continue
        x = np.linspace(lo, hi, _divisions(hi - lo, spacing) + 1)
        v, f, reg = _mesh.twisted_prism(profile, x, np.zeros_like(x), caps=False)
        parts.append((v, f))
        regions.append(reg)
    return _assemble(parts, "housing", conveyor, hop, regions=np.concatenate(regions))

"""Triangle bins of a rigid mesh in its own (body) frame, and body/world frame helpers.

A uniform grid covers the mesh's bounding box grown by the interaction reach. Each triangle is
registered in every cell whose box, grown by the reach, the triangle actually intersects
(separating-axis test, Akenine-Moeller 2001), so a query is one cell lookup: the triangles in
the cell holding the sphere centre are a superset of all triangles within `reach` of it.
The grid is built once; under rigid motion the engine moves the particles into the body frame
(`to_body`) instead of rebuilding it, and the wall velocity at a world point is omega x r.

Cell size: by default equal to the reach (the largest particle radius plus any skin the engine
keeps). Smaller cells shorten candidate lists but register each triangle in more cells; at one
reach per cell a sphere sees the triangles within about 2.7 reach of its centre (cell
diagonal plus reach). Measured on a 2,048-triangle floor under 2 mm spheres (reach 1.1 mm):
cells of 0.5 / 1 / 1.5 reach give 10.5 / 13.3 / 16.2 candidates and 273 / 324 / 381 ns per
sphere on the floor, for 539k / 85k / 47k registrations. The size grows if the grid would
exceed MAX_CELLS.

Queries: `screwdoe.solver._triangles.contacts_kernel(positions, radii, begin, end, grid, mesh, out,
capacity, counts)` with a `MeshGrid`, or `contacts_parallel` over prange chunks.

Periodic meshes: when the topology is periodic along an axis (period [lo, hi)), queries also
look up the images of the sphere shifted by whole periods, so no contact is missed at the seam;
the periodic axis must be the same in body and world frames (a rotation about that axis).
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit, prange

from screwdoe.solver._triangles import (
    MeshContacts,
    MeshTopology,
    contacts_kernel,
    new_contact_buffer,
)

# Largest number of grid cells; beyond it the cell size grows (memory: 8 bytes per cell for
# the CSR pointer). 4e6 cells cover a 1 m x 0.2 m x 0.2 m conveyor at 3.7 mm cells.
MAX_CELLS = 4_000_000
# Cell boxes are grown by this fraction of the cell size on top of the reach so that rounding in
# the separating-axis test can only add registrations, never lose one.
CELL_MARGIN = 1e-9

MeshGrid = namedtuple(
    "MeshGrid",
    [
        "lo",  # (3,) float: grid corner, m
        "cell_size",  # float, m
        "dims",  # (3,) int: cells per axis
        "cell_ptr",  # (ncell + 1,) int: CSR
        "cell_tri",  # (m,) int: triangle ids, ascending within a cell
        "reach",  # float: every triangle within reach of a point is in its cell, m
        "periodic_axis",  # int: -1 if not periodic
        "period_lo",  # float, m
        "period_hi",  # float, m
    ],
)


# --- building ---------------------------------------------------------------------------------


@njit(cache=True)
def _axis_test(ax, ay, az, v0, v1, v2, ex, ey, ez):
    """True if axis a separates the triangle (v relative to the box centre) from the box."""
    p0 = ax * v0[0] + ay * v0[1] + az * v0[2]
    p1 = ax * v1[0] + ay * v1[1] + az * v1[2]
    p2 = ax * v2[0] + ay * v2[1] + az * v2[2]
    r = ex * abs(ax) + ey * abs(ay) + ez * abs(az)
    return min(p0, p1, p2) > r or max(p0, p1, p2) < -r


@njit(cache=True)
def triangle_box_overlap(a, b, c, center, half):
    """Separating-axis test of triangle abc against the box center +- half (all (3,) float).

    Returns True if they intersect (touching counts). Akenine-Moeller (2001): the 3 box axes,
    the triangle normal and the 9 edge-axis cross products.
    """
    v0 = a - center
    v1 = b - center
    v2 = c - center
    ex, ey, ez = half[0], half[1], half[2]
    for d in range(3):
        lo = min(v0[d], v1[d], v2[d])
        hi = max(v0[d], v1[d], v2[d])
        if lo > half[d] or hi < -half[d]:
            return False
    f0 = v1 - v0
    f1 = v2 - v1
    f2 = v0 - v2
    for f in (f0, f1, f2):
        # e_x x f, e_y x f, e_z x f
        if _axis_test(0.0, -f[2], f[1], v0, v1, v2, ex, ey, ez):
            return False
        if _axis_test(f[2], 0.0, -f[0], v0, v1, v2, ex, ey, ez):
            return False
        if _axis_test(-f[1], f[0], 0.0, v0, v1, v2, ex, ey, ez):
            return False
    nx = f0[1] * f1[2] - f0[2] * f1[1]
    ny = f0[2] * f1[0] - f0[0] * f1[2]
    nz = f0[0] * f1[1] - f0[1] * f1[0]
    d = nx * v0[0] + ny * v0[1] + nz * v0[2]
    r = ex * abs(nx) + ey * abs(ny) + ez * abs(nz)
    return abs(d) <= r


@njit(cache=True)
def _register(vertices, faces, lo, cell_size, dims, reach, counts, cell_ptr, cell_tri, fill):
    """Count (fill=False) or store (fill=True) the cells of every triangle."""
    grow = reach + CELL_MARGIN * cell_size
    half = np.full(3, 0.5 * cell_size + grow)
    center = np.empty(3)
    for t in range(faces.shape[0]):
        a = vertices[faces[t, 0]]
        b = vertices[faces[t, 1]]
        c = vertices[faces[t, 2]]
        i0 = np.empty(3, np.int64)
        i1 = np.empty(3, np.int64)
        for d in range(3):
            tmin = min(a[d], b[d], c[d]) - grow
            tmax = max(a[d], b[d], c[d]) + grow
            i0[d] = max(0, int(np.floor((tmin - lo[d]) / cell_size)))
            i1[d] = min(dims[d] - 1, int(np.floor((tmax - lo[d]) / cell_size)))
        for ix in range(i0[0], i1[0] + 1):
            center[0] = lo[0] + (ix + 0.5) * cell_size
            for iy in range(i0[1], i1[1] + 1):
                center[1] = lo[1] + (iy + 0.5) * cell_size
                for iz in range(i0[2], i1[2] + 1):
                    center[2] = lo[2] + (iz + 0.5) * cell_size
                    if triangle_box_overlap(a, b, c, center, half):
                        cell = (ix * dims[1] + iy) * dims[2] + iz
                        if fill:
                            cell_tri[cell_ptr[cell] + counts[cell]] = t
                        counts[cell] += 1


def _build_grid(topology: MeshTopology, reach: float, cell_size: float | None) -> MeshGrid:
    vertices, faces = topology.vertices, topology.faces
    lo = vertices.min(axis=0) - reach
    hi = vertices.max(axis=0) + reach
    extent = hi - lo
    if cell_size is None:
        cell_size = reach
        if np.prod(np.ceil(extent / cell_size)) > MAX_CELLS:
            cell_size = float(np.prod(extent) / MAX_CELLS) ** (1.0 / 3.0) * 1.001
    dims = np.maximum(1, np.ceil(extent / cell_size)).astype(np.int64)
    while np.prod(dims) > MAX_CELLS:  # thin boxes: the cube-root guess may still be short
        cell_size *= 1.25
        dims = np.maximum(1, np.ceil(extent / cell_size)).astype(np.int64)
    ncell = int(np.prod(dims))
    counts = np.zeros(ncell, np.int64)
    empty = np.zeros(1, np.int64)
    _register(vertices, faces, lo, cell_size, dims, reach, counts, empty, empty, False)
    cell_ptr = np.zeros(ncell + 1, np.int64)
    np.cumsum(counts, out=cell_ptr[1:])
    cell_tri = np.empty(int(cell_ptr[-1]), np.int64)
    counts[:] = 0
    _register(vertices, faces, lo, cell_size, dims, reach, counts, cell_ptr, cell_tri, True)
    if topology.periodic is None:
        axis, plo, phi = -1, 0.0, 0.0
    else:
        axis, plo, phi = topology.periodic
    return MeshGrid(lo, float(cell_size), dims, cell_ptr, cell_tri, float(reach), axis, plo, phi)


@dataclass(frozen=True, eq=False)
class MeshBins:
    """Triangle bins of one rigid mesh in its body frame (build once, query every step).

    Parameters
    ----------
    topology : MeshTopology
        The mesh; its `periodic` setting makes queries look up periodic images.
    reach : float
        Interaction range, m: the largest sphere radius queried plus any skin (> 0).
    cell_size : float, optional
        Cell edge, m (> 0). Default: `reach`, enlarged if the grid would pass MAX_CELLS.

    Attributes
    ----------
    grid : MeshGrid
        The named tuple the @njit kernels take.
    registrations : int
        Number of (cell, triangle) entries.

    Raises
    ------
    ValueError
        reach or cell_size not > 0, or reach >= half the period of a periodic mesh.
    """

    topology: MeshTopology = field(repr=False)
    reach: float
    cell_size: float | None = None
    grid: MeshGrid = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.topology, MeshTopology):
            raise ValueError(f"topology must be a MeshTopology, got {type(self.topology).__name__}")
        if not (np.isfinite(self.reach) and self.reach > 0.0):
            raise ValueError(f"reach must be > 0, got {self.reach}")
        if self.cell_size is not None and not (
            np.isfinite(self.cell_size) and self.cell_size > 0.0
        ):
            raise ValueError(f"cell_size must be > 0, got {self.cell_size}")
        if self.topology.periodic is not None:
            _, plo, phi = self.topology.periodic
            if self.reach >= 0.5 * (phi - plo):
                raise ValueError(
                    f"reach must be < half the period ({0.5 * (phi - plo)} m), got {self.reach}"
                )
        object.__setattr__(self, "grid", _build_grid(self.topology, self.reach, self.cell_size))
        object.__setattr__(self, "cell_size", self.grid.cell_size)

    @property
    def registrations(self) -> int:
        """Number of (cell, triangle) entries in the grid."""
        return int(self.grid.cell_ptr[-1])

    def candidates(self, center) -> np.ndarray:
        """Candidate triangles of a point, (k, 2) int rows (triangle, image shift in periods)."""
        c = _check_points(np.asarray(center, dtype=np.float64).reshape(1, 3), "center")[0]
        tri = np.empty(3 * max(1, int(np.diff(self.grid.cell_ptr).max())), np.int64)
        img = np.empty_like(tri)
        n = query_candidates(self.grid, c, tri, img)
        return np.column_stack([tri[:n], img[:n]])

    def contacts(self, positions, radii, *, capacity: int = 8) -> MeshContacts:
        """Contacts of many spheres with the mesh (positions in the body frame).

        Parameters
        ----------
        positions : (n, 3) float
            Sphere centres in the mesh's body frame, m.
        radii : (n,) float
            Sphere radii, m, each in (0, reach].
        capacity : int
            Raw-contact slots per sphere; doubled automatically on overflow.

        Returns
        -------
        MeshContacts
            Rows grouped by particle in ascending order.

        Raises
        ------
        ValueError
            Bad shapes, non-finite positions, radii outside (0, reach].
        """
        pos = _check_points(np.asarray(positions, dtype=np.float64), "positions")
        rad = np.ascontiguousarray(np.asarray(radii, dtype=np.float64).reshape(-1))
        if rad.shape != (len(pos),):
            raise ValueError(f"radii must have shape ({len(pos)},), got {rad.shape}")
        if len(rad) and not (np.all(rad > 0.0) and rad.max() <= self.reach):
            raise ValueError(
                f"radii must be in (0, reach = {self.reach} m], got {rad.min()}..{rad.max()}"
            )
        while True:
            out = new_contact_buffer(max(1, len(pos) * capacity))
            counts = np.zeros(len(pos), np.int64)
            mesh = self.topology.arrays
            if len(pos) >= _PARALLEL_MIN:
                chunks = 8 * numba.get_num_threads()
                contacts_parallel(
                    pos, rad, len(pos), self.grid, mesh, out, capacity, counts, chunks
                )
            else:
                contacts_kernel(pos, rad, 0, len(pos), self.grid, mesh, out, capacity, counts)
            if np.all(counts >= 0):
                break
            capacity *= 2
        slots = (np.arange(len(pos)) * capacity)[:, None] + np.arange(capacity)[None, :]
        keep = np.arange(capacity)[None, :] < counts[:, None]
        idx = slots[keep]
        return MeshContacts(*(np.array(a[idx]) for a in out))


def _check_points(points: np.ndarray, name: str) -> np.ndarray:
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} must be finite, got a non-finite value")
    return np.ascontiguousarray(points)


# --- queries (kernels) ---------------------------------------------------------------------


@njit(cache=True)
def cell_of(grid, x, y, z):
    """Flat index of the grid cell holding (x, y, z) in the body frame, or -1 outside."""
    ix = int(np.floor((x - grid.lo[0]) / grid.cell_size))
    iy = int(np.floor((y - grid.lo[1]) / grid.cell_size))
    iz = int(np.floor((z - grid.lo[2]) / grid.cell_size))
    if ix < 0 or iy < 0 or iz < 0:
        return -1
    if ix >= grid.dims[0] or iy >= grid.dims[1] or iz >= grid.dims[2]:
        return -1
    return (ix * grid.dims[1] + iy) * grid.dims[2] + iz


@njit(cache=True)
def _image_base(grid, center):
    """(first image index, period length): images are center + (k + m) * period, m in 0..2."""
    if grid.periodic_axis < 0:
        return 0, 0.0
    period = grid.period_hi - grid.period_lo
    k = int(np.floor((center[grid.periodic_axis] - grid.period_lo) / period))
    return -k - 1, period


@njit(cache=True)
def query_candidates(grid, center, out_tri, out_image):
    """Candidate triangles of a body-frame point, including periodic images.

    Parameters
    ----------
    grid : MeshGrid
    center : (3,) float
        Point in the body frame, m.
    out_tri, out_image : (k,) int
        Output: triangle ids and the image shift in whole periods (0 if not periodic); k must
        hold 3 x the largest cell population for a periodic grid.

    Returns
    -------
    int
        Number of candidates written.
    """
    n = 0
    first, period = _image_base(grid, center)
    n_images = 1 if grid.periodic_axis < 0 else 3
    for m in range(n_images):
        shift = first + m if n_images == 3 else 0
        x, y, z = center[0], center[1], center[2]
        if grid.periodic_axis == 0:
            x += shift * period
        elif grid.periodic_axis == 1:
            y += shift * period
        elif grid.periodic_axis == 2:
            z += shift * period
        cell = cell_of(grid, x, y, z)
        if cell < 0:
            continue
        for s in range(grid.cell_ptr[cell], grid.cell_ptr[cell + 1]):
            out_tri[n] = grid.cell_tri[s]
            out_image[n] = shift
            n += 1
    return n


@njit(cache=True, parallel=True)
def contacts_parallel(positions, radii, n, grid, mesh, out, capacity, counts, n_chunks):
    """`contacts_kernel` over spheres 0 .. n-1 in `n_chunks` prange chunks (race-free: each
    sphere owns its slots). Returns the total number of contacts."""
    totals = np.zeros(n_chunks, np.int64)
    size = (n + n_chunks - 1) // n_chunks
    for c in prange(n_chunks):
        b0 = min(n, c * size)
        b1 = min(n, b0 + size)
        totals[c] = contacts_kernel(positions, radii, b0, b1, grid, mesh, out, capacity, counts)
    return totals.sum()


# below this many spheres the thread-pool start costs more than it saves
_PARALLEL_MIN = 2048


# --- body / world frames ----------------------------------------------------------------------


@njit(cache=True)
def axis_rotation(axis, angle, out):
    """Rotation matrix about a unit axis by `angle` (rad, right-handed), written to out (3, 3).

    Maps body-frame vectors to world-frame vectors: v_world = out @ v_body.
    """
    x, y, z = axis[0], axis[1], axis[2]
    c, s = np.cos(angle), np.sin(angle)
    k = 1.0 - c
    out[0, 0] = c + x * x * k
    out[0, 1] = x * y * k - z * s
    out[0, 2] = x * z * k + y * s
    out[1, 0] = y * x * k + z * s
    out[1, 1] = c + y * y * k
    out[1, 2] = y * z * k - x * s
    out[2, 0] = z * x * k - y * s
    out[2, 1] = z * y * k + x * s
    out[2, 2] = c + z * z * k


@njit(cache=True)
def to_body(point, origin, rotation, out):
    """out = origin + rotation^T (point - origin): a world point in the body frame (all m)."""
    dx, dy, dz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    for i in range(3):
        out[i] = origin[i] + rotation[0, i] * dx + rotation[1, i] * dy + rotation[2, i] * dz


@njit(cache=True)
def to_world(point, origin, rotation, out):
    """out = origin + rotation (point - origin): a body-frame point in the world frame (m)."""
    dx, dy, dz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    for i in range(3):
        out[i] = origin[i] + rotation[i, 0] * dx + rotation[i, 1] * dy + rotation[i, 2] * dz


@njit(cache=True)
def vector_to_body(vector, rotation, out):
    """out = rotation^T vector (directions, forces, velocities)."""
    vx, vy, vz = vector[0], vector[1], vector[2]
    for i in range(3):
        out[i] = rotation[0, i] * vx + rotation[1, i] * vy + rotation[2, i] * vz


@njit(cache=True)
def vector_to_world(vector, rotation, out):
    """out = rotation vector."""
    vx, vy, vz = vector[0], vector[1], vector[2]
    for i in range(3):
        out[i] = rotation[i, 0] * vx + rotation[i, 1] * vy + rotation[i, 2] * vz


@njit(cache=True)
def wall_velocity(omega, origin, point, out):
    """Velocity of the rigid wall at a world point: out = omega x (point - origin), m/s.

    omega : (3,) float, rad/s, world frame (angular speed times the unit axis).
    """
    rx, ry, rz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    out[0] = omega[1] * rz - omega[2] * ry
    out[1] = omega[2] * rx - omega[0] * rz
    out[2] = omega[0] * ry - omega[1] * rx


@njit(cache=True)
def points_to_body(points, n, origin, rotation, out):
    """out[i] = origin + rotation^T (points[i] - origin) for i < n: world points (n, 3) into the
    body frame of a wall rotated by `rotation` about `origin` (batch form of `to_body`)."""
    for i in range(n):
        dx = points[i, 0] - origin[0]
        dy = points[i, 1] - origin[1]
        dz = points[i, 2] - origin[2]
        for d in range(3):
            out[i, d] = origin[d] + rotation[0, d] * dx + rotation[1, d] * dy + rotation[2, d] * dz

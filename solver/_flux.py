"""Flux planes and finite flux surfaces of a :class:`screwdoe.solver.Simulation`.

**Flux planes** (infinite): signed mass crossing planes along exact paths.

Flux planes count signed crossings of unwrapped particle paths: the engine wraps positions only
at neighbour-list rebuilds, and :meth:`FluxPlanes.wrap` does it here, keeping each particle's
periodic image count. The crossing number of a particle is floor(d / s) (d the signed distance
of the unwrapped centre to the plane, s the spacing of the plane's periodic images along its
normal; without periodic images, the side 0/1). The signed mass since the last reset is then
exact for any back-and-forth path, and a periodic wrap is never a crossing.

**Flux surfaces** (finite: a disk or a planar polygon): a particle crosses one when the segment
its centre moves along in one drift of the time step passes through the surface, so they are
counted in the compiled step (:func:`count_crossings`, called from the drift of
``screwdoe.solver._step``): each particle keeps one counter per surface, changed only by the thread
that moves it. ``"net"`` counts +1 along the normal and -1 against it; ``"once"`` sets the
counter to 1 at the particle's first crossing along the normal and never changes it again. The
mass is the sum of mass x (counter - counter at the last reset), plus the banked counts of
deleted particles. The segment is taken relative to the surface's centre by the minimum image,
so a surface inside the periodic box also counts particles crossing it through an image.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import asdict, dataclass
from typing import Literal, get_args

import numpy as np
from numba import njit

from ._neighbors import min_image, wrap_positions

FluxMode = Literal["net", "once"]
FLUX_MODES = get_args(FluxMode)
NET = 0
ONCE = 1
DISK = 0
POLYGON = 1

FluxSurfaceSet = namedtuple(
    "FluxSurfaceSet",
    [
        "shape",  # (ns,) int64: DISK or POLYGON
        "mode",  # (ns,) int64: NET or ONCE
        "frame",  # (ns, 13) float: centre (m), unit normal, in-plane unit u, v, disk radius (m)
        "poly_ptr",  # (ns + 1,) int64: polygon k's corners are poly_uv[poly_ptr[k]:poly_ptr[k+1]]
        "poly_uv",  # (nc, 2) float: polygon corners in (u, v) about the centre, m
        "count",  # (n, ns) int64: each particle's counter per surface (engine order)
    ],
)


@dataclass(frozen=True)
class FluxPlane:
    """Handle of a flux plane: index, point (m), unit normal and image spacing (m, 0: none)."""

    index: int
    point: tuple
    normal: tuple
    spacing: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


class FluxPlanes:
    """The flux planes of one simulation and the per-particle data they count with.

    Per particle (engine order, kept in step with the host's arrays through :meth:`on_add`,
    :meth:`on_permute` and :meth:`on_delete`): the periodic image count (n, 3) int64 and the
    crossing number of each plane when it was added or last reset (n, nf) int64. Positions are
    the host's (n, 3) float arrays in m, ``period`` its (3,) periods in m (0: not periodic).
    """

    def __init__(self):
        self.planes: list[FluxPlane] = []
        self.images = np.zeros((0, 3), np.int64)
        self.base = np.zeros((0, 0), np.int64)
        self.banked: list[float] = []
        self.banked_count: list[int] = []

    def add(self, point, normal, positions, period) -> FluxPlane:
        """A new plane through ``point`` (m) along the unit ``normal``; its count starts at 0.

        Raises
        ------
        ValueError
            A normal with components along two periodic axes (the plane's images would be
            dense).
        """
        n = np.asarray(normal, float)
        periodic_axes = [a for a in range(3) if period[a] > 0 and abs(n[a]) > 1e-12]
        if len(periodic_axes) > 1:
            raise ValueError(
                "normal must have a component along at most one periodic axis, got "
                f"{tuple(normal)!r} with periodic axes {[('xyz')[a] for a in periodic_axes]}"
            )
        spacing = (
            float(period[periodic_axes[0]] * abs(n[periodic_axes[0]])) if periodic_axes else 0.0
        )
        flux = FluxPlane(len(self.planes), tuple(point), tuple(n), spacing)
        self.planes.append(flux)
        self.banked.append(0.0)
        self.banked_count.append(0)
        nf = len(self.planes)
        count = positions.shape[0]
        base = np.zeros((count, nf), np.int64)
        base[:, : nf - 1] = self.base.reshape(count, nf - 1)
        self.base = base
        self.base[:, nf - 1] = self.crossings(nf - 1, slice(None), positions, period)
        return flux

    def crossings(self, f, sel, positions, period):
        """Crossing numbers of plane f for the particles ``sel`` (index or mask), int64."""
        plane = self.planes[f]
        u = positions[sel] + self.images[sel] * period
        d = (u - np.asarray(plane.point)) @ np.asarray(plane.normal)
        if plane.spacing > 0:
            return np.floor(d / plane.spacing).astype(np.int64)
        return (d >= 0).astype(np.int64)

    def index(self, flux) -> int:
        """The plane's index; ValueError for a plane of another simulation."""
        idx = flux.index if isinstance(flux, FluxPlane) else int(flux)
        if not 0 <= idx < len(self.planes):
            raise ValueError(f"flux must be one of this simulation's flux planes, got {flux!r}")
        return idx

    def mass(self, f, positions, period, masses) -> float:
        """Signed mass (kg) through plane f since it was added or last reset."""
        cross = self.crossings(f, slice(None), positions, period) - self.base[:, f]
        return float(np.sum(masses * cross) + self.banked[f])

    def count(self, f, positions, period) -> int:
        """Signed particle crossings of plane f since it was added or last reset."""
        cross = self.crossings(f, slice(None), positions, period) - self.base[:, f]
        return int(np.sum(cross) + self.banked_count[f])

    def reset(self, f, positions, period) -> None:
        """Restart the count of plane f at zero."""
        self.base[:, f] = self.crossings(f, slice(None), positions, period)
        self.banked[f] = 0.0
        self.banked_count[f] = 0

    def wrap(self, positions, box_lo, period) -> None:
        """Wrap ``positions`` into the periodic box in place, counting the images crossed."""
        before = positions.copy()
        wrap_positions(positions, box_lo, period)
        for a in range(3):
            if period[a] > 0:
                self.images[:, a] += np.rint((before[:, a] - positions[:, a]) / period[a]).astype(
                    np.int64
                )

    def on_add(self, k, positions, period) -> None:
        """The last k of ``positions`` are new: no images, crossing baselines where they are."""
        self.images = np.concatenate([self.images, np.zeros((k, 3), np.int64)])
        nf = len(self.planes)
        n = positions.shape[0]
        base = np.zeros((k, nf), np.int64)
        if k and nf:
            sl = slice(n - k, n)
            for f in range(nf):
                base[:, f] = self.crossings(f, sl, positions, period)
        self.base = np.concatenate([self.base.reshape(n - k, nf), base])

    def on_permute(self, perm) -> None:
        """Reorder (or subset) the per-particle data: new index k is old index perm[k]."""
        self.images = np.ascontiguousarray(self.images[perm])
        self.base = np.ascontiguousarray(self.base[perm])

    def on_delete(self, gone, positions, period, masses) -> None:
        """Bank the crossings of the particles about to be deleted (mask, engine order)."""
        for f in range(len(self.planes)):
            if gone.any():
                idx = np.flatnonzero(gone)
                cross = self.crossings(f, idx, positions, period) - self.base[idx, f]
                self.banked[f] += float(np.sum(masses[idx] * cross))
                self.banked_count[f] += int(np.sum(cross))


@dataclass(frozen=True)
class FluxSurface:
    """Handle of a finite flux surface: index, shape ("disk" or "polygon"), mode ("net" or
    "once"), centre (m), unit normal, and the disk radius (m) or the polygon corners (m)."""

    index: int
    shape: str
    mode: str
    center: tuple
    normal: tuple
    radius: float | None = None
    vertices: tuple | None = None

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


@njit(cache=True, inline="always")
def _inside_polygon(uv, lo, hi, pu, pv):
    """Even-odd rule: is (pu, pv) inside the polygon of corners uv[lo:hi]?"""
    inside = False
    j = hi - 1
    for i in range(lo, hi):
        ui, vi = uv[i, 0], uv[i, 1]
        uj, vj = uv[j, 0], uv[j, 1]
        if (vi > pv) != (vj > pv):
            if pu < ui + (pv - vi) * (uj - ui) / (vj - vi):
                inside = not inside
        j = i
    return inside


@njit(cache=True, inline="always")
def surface_crossing(surf, k, x0, y0, z0, dx, dy, dz, period):
    """+1 when the segment from (x0, y0, z0) by (dx, dy, dz) (m) crosses surface k along its
    normal, -1 against it, 0 otherwise. A segment ending on the plane crosses it; one starting
    on it from the front does not (the front side is signed distance >= 0)."""
    f = surf.frame
    rx = min_image(x0 - f[k, 0], period[0])
    ry = min_image(y0 - f[k, 1], period[1])
    rz = min_image(z0 - f[k, 2], period[2])
    s0 = rx * f[k, 3] + ry * f[k, 4] + rz * f[k, 5]
    s1 = (rx + dx) * f[k, 3] + (ry + dy) * f[k, 4] + (rz + dz) * f[k, 5]
    if s0 < 0.0 <= s1:
        sign = 1
    elif s1 < 0.0 <= s0:
        sign = -1
    else:
        return 0
    t = s0 / (s0 - s1)
    px = rx + t * dx
    py = ry + t * dy
    pz = rz + t * dz
    pu = px * f[k, 6] + py * f[k, 7] + pz * f[k, 8]
    pv = px * f[k, 9] + py * f[k, 10] + pz * f[k, 11]
    if surf.shape[k] == DISK:
        if pu * pu + pv * pv <= f[k, 12] * f[k, 12]:
            return sign
        return 0
    if _inside_polygon(surf.poly_uv, surf.poly_ptr[k], surf.poly_ptr[k + 1], pu, pv):
        return sign
    return 0


@njit(cache=True, inline="always")
def count_crossings(surf, i, x0, y0, z0, x1, y1, z1, period):
    """Update particle i's counters for its drift from (x0, y0, z0) to (x1, y1, z1) (m)."""
    # the arrays through locals: inlined into a parallel loop, an in-place update written on
    # the tuple's field itself (surf.count[i, k] += c) is lost (numba 0.68)
    mode = surf.mode
    count = surf.count
    for k in range(mode.shape[0]):
        c = surface_crossing(surf, k, x0, y0, z0, x1 - x0, y1 - y0, z1 - z0, period)
        if c != 0:
            if mode[k] == ONCE:
                if c > 0:
                    count[i, k] = 1
            else:
                count[i, k] += c


def polygon_frame(vertices):
    """Centre (3,) m, unit normal (3,) and corners (k, 2) m in the (u, v) frame of a polygon.

    The normal follows the corners' order by the right-hand rule (Newell's method); the centre
    is the corners' mean.

    Raises
    ------
    ValueError
        Fewer than 3 corners, non-finite corners, zero area, or corners off one plane by more
        than 1e-9 of the polygon's size.
    """
    arr = np.asarray(vertices, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 3:
        raise ValueError(f"vertices must have shape (k, 3) with k >= 3, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("vertices must be finite, got NaN or inf")
    center = arr.mean(axis=0)
    nxt = np.roll(arr, -1, axis=0)
    normal = np.array([
        np.sum((arr[:, 1] - nxt[:, 1]) * (arr[:, 2] + nxt[:, 2])),
        np.sum((arr[:, 2] - nxt[:, 2]) * (arr[:, 0] + nxt[:, 0])),
        np.sum((arr[:, 0] - nxt[:, 0]) * (arr[:, 1] + nxt[:, 1])),
    ])  # fmt: skip
    size = float(np.ptp(arr, axis=0).max())
    norm = float(np.linalg.norm(normal))
    if not norm > 1e-12 * size * size:
        raise ValueError(f"vertices must enclose a non-zero area, got area {0.5 * norm:.3g} m2")
    normal /= norm
    rel = arr - center
    off = float(np.abs(rel @ normal).max())
    if off > 1e-9 * size:
        raise ValueError(
            f"vertices must lie on one plane (within {1e-9 * size:.3g} m), got a corner "
            f"{off:.3g} m off it"
        )
    u, v = _plane_basis(normal)
    return center, normal, np.column_stack([rel @ u, rel @ v])


def _plane_basis(normal):
    """Two unit vectors u, v with (u, v, normal) right-handed and orthonormal."""
    n = np.asarray(normal, float)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


class FluxSurfaces:
    """The finite flux surfaces of one simulation and each particle's counters.

    Per particle (engine order, kept in step with the host's arrays through :meth:`on_add`,
    :meth:`on_permute` and :meth:`on_delete`): the counters the kernels change (n, ns) int64
    and their values at each surface's last reset (n, ns) int64.
    """

    def __init__(self):
        self.surfaces: list[FluxSurface] = []
        self.count = np.zeros((0, 0), np.int64)
        self.base = np.zeros((0, 0), np.int64)
        self.banked_mass: list[float] = []
        self.banked_count: list[int] = []
        self._shape = np.zeros(0, np.int64)
        self._mode = np.zeros(0, np.int64)
        self._frame = np.zeros((0, 13))
        self._poly_ptr = np.zeros(1, np.int64)
        self._poly_uv = np.zeros((0, 2))

    def data(self) -> FluxSurfaceSet:
        """The kernels' view (the counters are this component's own array)."""
        return FluxSurfaceSet(
            self._shape, self._mode, self._frame, self._poly_ptr, self._poly_uv, self.count
        )

    def add(self, shape, mode, center, normal, radius, corners_uv, handle_fields, n):
        """Append a surface (validated by the caller); every particle's counter starts at 0.

        Parameters
        ----------
        shape : DISK or POLYGON
        mode : "net" or "once"
        center, normal : (3,) float
            m, unit.
        radius : float
            Disk radius, m (0 for a polygon).
        corners_uv : (k, 2) float
            Polygon corners in the surface's (u, v) frame about the centre, m (empty for a disk).
        handle_fields : dict
            ``radius`` or ``vertices`` of the handle.
        n : int
            Particles in the simulation.

        Returns
        -------
        FluxSurface
        """
        u, v = _plane_basis(normal)
        k = len(self.surfaces)
        handle = FluxSurface(k, "disk" if shape == DISK else "polygon", mode, tuple(center),
                             tuple(normal), **handle_fields)  # fmt: skip
        self.surfaces.append(handle)
        self.banked_mass.append(0.0)
        self.banked_count.append(0)
        row = np.concatenate([center, normal, u, v, [radius]])[None, :]
        self._frame = np.concatenate([self._frame, row])
        self._shape = np.append(self._shape, np.int64(shape))
        self._mode = np.append(self._mode, np.int64(FLUX_MODES.index(mode)))
        corners = np.asarray(corners_uv, float).reshape(-1, 2)
        self._poly_uv = np.concatenate([self._poly_uv, corners])
        self._poly_ptr = np.append(self._poly_ptr, np.int64(self._poly_uv.shape[0]))
        self.count = np.concatenate([self.count.reshape(n, k), np.zeros((n, 1), np.int64)], 1)
        self.base = np.concatenate([self.base.reshape(n, k), np.zeros((n, 1), np.int64)], 1)
        return handle

    def index(self, flux) -> int:
        """The surface's index; ValueError for a surface of another simulation."""
        idx = flux.index
        if not (0 <= idx < len(self.surfaces) and self.surfaces[idx] == flux):
            raise ValueError(f"flux must be one of this simulation's flux surfaces, got {flux!r}")
        return idx

    def mass(self, k, masses) -> float:
        """Signed mass (kg) through surface k since it was added or last reset."""
        return float(np.sum(masses * (self.count[:, k] - self.base[:, k])) + self.banked_mass[k])

    def crossings(self, k) -> int:
        """Signed particle count through surface k since it was added or last reset."""
        return int(np.sum(self.count[:, k] - self.base[:, k]) + self.banked_count[k])

    def reset(self, k) -> None:
        """Restart the count of surface k at zero (a particle counted once stays counted)."""
        self.base[:, k] = self.count[:, k]
        self.banked_mass[k] = 0.0
        self.banked_count[k] = 0

    def on_add(self, k) -> None:
        """k new particles at the end: counters 0."""
        ns = len(self.surfaces)
        self.count = np.concatenate([self.count, np.zeros((k, ns), np.int64)])
        self.base = np.concatenate([self.base, np.zeros((k, ns), np.int64)])

    def on_permute(self, perm) -> None:
        """Reorder (or subset) the per-particle data: new index k is old index perm[k]."""
        self.count = np.ascontiguousarray(self.count[perm])
        self.base = np.ascontiguousarray(self.base[perm])

    def on_delete(self, gone, masses) -> None:
        """Bank the counts of the particles about to be deleted (mask, engine order)."""
        if not gone.any():
            return
        for k in range(len(self.surfaces)):
            d = self.count[gone, k] - self.base[gone, k]
            self.banked_mass[k] += float(np.sum(masses[gone] * d))
            self.banked_count[k] += int(d.sum())

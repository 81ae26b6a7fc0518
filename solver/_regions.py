"""Jitted region tests and the random-sequential-addition fill kernel.

Region encoding (kind, data (10,) float):
BOX (0): data[0:3] lower corner, data[3:6] upper corner (m).
CYLINDER (1): data[0:3] base centre, data[3:6] unit axis, data[6] length, data[7] radius.
ANNULUS (2): as CYLINDER plus data[8] inner radius.
OUTSIDE_BOX (3): as BOX, but true for the points outside the box (a simulation domain; bounds
may be infinite along unbounded axes).

:class:`SphereGrid` is the cell grid of random sequential addition (:func:`rsa_fill`) and of
rate insertion (``solver._insertion``): spheres are added one by one and a candidate is tested
against the spheres of its own and the neighbouring cells.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

BOX = 0
CYLINDER = 1
ANNULUS = 2
OUTSIDE_BOX = 3


@njit(cache=True)
def _axial_radial(data, x, y, z):
    rx = x - data[0]
    ry = y - data[1]
    rz = z - data[2]
    s = rx * data[3] + ry * data[4] + rz * data[5]
    px = rx - s * data[3]
    py = ry - s * data[4]
    pz = rz - s * data[5]
    return s, math.sqrt(px * px + py * py + pz * pz)


@njit(cache=True)
def inside_region(kind, data, x, y, z, margin=0.0):
    """True when the point is inside the region shrunk by ``margin`` (m) on every face (for
    ``OUTSIDE_BOX``: outside the box grown by ``margin``)."""
    if kind == BOX:
        return (
            data[0] + margin <= x <= data[3] - margin
            and data[1] + margin <= y <= data[4] - margin
            and data[2] + margin <= z <= data[5] - margin
        )
    if kind == OUTSIDE_BOX:
        return not (
            data[0] - margin <= x <= data[3] + margin
            and data[1] - margin <= y <= data[4] + margin
            and data[2] - margin <= z <= data[5] + margin
        )
    s, r = _axial_radial(data, x, y, z)
    if s < margin or s > data[6] - margin:
        return False
    if r > data[7] - margin:
        return False
    if kind == ANNULUS and r < data[8] + margin:
        return False
    return True


@njit(cache=True)
def _cell_index(x, lo, size, counts, periodic):
    c = 0
    for a in range(3):
        k = int(math.floor((x[a] - lo[a]) / size[a]))
        if periodic[a]:
            k %= counts[a]
        elif k < 0:
            k = 0
        elif k >= counts[a]:
            k = counts[a] - 1
        c = c * counts[a] + k
    return c


SphereGrid = namedtuple(
    "SphereGrid",
    [
        "lo",  # (3,) float: grid origin, m
        "size",  # (3,) float: cell size per axis, m
        "counts",  # (3,) int64: cells per axis
        "periodic",  # (3,) bool: the grid wraps along this axis
        "period",  # (3,) float: period per axis, m (0: none)
        "head",  # (n_cells,) int64: first sphere of each cell, -1 when empty
        "nxt",  # (capacity,) int64: next sphere in the same cell, -1 at the end
        "pos",  # (capacity, 3) float: centres, m
        "rad",  # (capacity,) float: radii, m
        "n",  # (1,) int64: spheres held
    ],
)


@njit(cache=True)
def sphere_grid(bb_lo, bb_hi, cell, period, periodic_axes, capacity):
    """An empty :class:`SphereGrid` over the box ``bb_lo`` .. ``bb_hi`` (m) with cells of at least
    ``cell`` (m, the largest sphere diameter) for up to ``capacity`` spheres.

    Along ``periodic_axes`` the grid spans the period (at least three cells, or one); spheres
    outside the box along the other axes are kept in its edge cells.
    """
    lo = bb_lo.copy()
    size = np.empty(3)
    counts = np.empty(3, dtype=np.int64)
    periodic = np.zeros(3, dtype=np.bool_)
    for a in range(3):
        ext = bb_hi[a] - bb_lo[a]
        if periodic_axes[a]:
            nc = int(period[a] // cell)
            if nc < 3:
                nc = 1
            counts[a] = nc
            size[a] = period[a] / nc
            periodic[a] = True
        else:
            counts[a] = max(1, int(ext // cell) + 1)
            size[a] = cell
    ncell = counts[0] * counts[1] * counts[2]
    return SphereGrid(
        lo, size, counts, periodic, period.copy(), -np.ones(ncell, dtype=np.int64),
        -np.ones(capacity, dtype=np.int64), np.empty((capacity, 3)), np.empty(capacity),
        np.zeros(1, dtype=np.int64),
    )  # fmt: skip


@njit(cache=True)
def grid_add(g, x, r):
    """Add the sphere of centre ``x`` (3,) and radius ``r`` (m) to the grid ``g``."""
    m = g.n[0]
    g.pos[m] = x
    g.rad[m] = r
    c = _cell_index(x, g.lo, g.size, g.counts, g.periodic)
    g.nxt[m] = g.head[c]
    g.head[c] = m
    g.n[0] = m + 1


@njit(cache=True, inline="always")
def _grid_axis(g, a, k):
    """Cell index k along axis a wrapped (periodic) or -1 when outside the grid."""
    if g.periodic[a]:
        return k % g.counts[a]
    if k < 0 or k >= g.counts[a]:
        return -1
    return k


@njit(cache=True)
def grid_overlaps(g, x, r):
    """True when the sphere of centre ``x`` (3,) and radius ``r`` (m) overlaps a sphere of ``g``
    (minimum image along the grid's periodic axes)."""
    b0 = int(math.floor((x[0] - g.lo[0]) / g.size[0]))
    b1 = int(math.floor((x[1] - g.lo[1]) / g.size[1]))
    b2 = int(math.floor((x[2] - g.lo[2]) / g.size[2]))
    r0 = 1 if g.counts[0] > 1 else 0
    r1 = 1 if g.counts[1] > 1 else 0
    r2 = 1 if g.counts[2] > 1 else 0
    for o0 in range(-r0, r0 + 1):
        k0 = _grid_axis(g, 0, b0 + o0)
        if k0 < 0:
            continue
        for o1 in range(-r1, r1 + 1):
            k1 = _grid_axis(g, 1, b1 + o1)
            if k1 < 0:
                continue
            for o2 in range(-r2, r2 + 1):
                k2 = _grid_axis(g, 2, b2 + o2)
                if k2 < 0:
                    continue
                q = g.head[(k0 * g.counts[1] + k1) * g.counts[2] + k2]
                while q >= 0:
                    d2 = 0.0
                    for a in range(3):
                        d = x[a] - g.pos[q, a]
                        if g.periodic[a]:
                            d -= g.period[a] * math.floor(d / g.period[a] + 0.5)
                        d2 += d * d
                    lim = r + g.rad[q]
                    if d2 < lim * lim:
                        return True
                    q = g.nxt[q]
    return False


@njit(cache=True)
def rsa_fill(
    kind, data, bb_lo, bb_hi, r_min, r_max, count, target_volume, max_attempts, seed,
    ex_pos, ex_rad, period, periodic_axes,
):  # fmt: skip
    """Random sequential addition of non-overlapping spheres inside a region.

    Radii are uniform in [r_min, r_max]. Stops at ``count`` particles (count > 0) or once their
    volume reaches ``target_volume`` (m3). Existing spheres ``ex_pos``/``ex_rad`` are avoided.

    Returns
    -------
    pos : (k, 3) float
    rad : (k,) float
    attempts : int
    """
    np.random.seed(seed)  # noqa: NPY002 - numba supports the legacy seeding API only
    cell = 2.0 * max(r_max, ex_rad.max() if ex_rad.shape[0] else r_max)
    cap = count if count > 0 else int(target_volume / (4.0 / 3.0 * math.pi * r_min**3)) + 1
    n_ex = ex_pos.shape[0]
    g = sphere_grid(bb_lo, bb_hi, cell, period, periodic_axes, cap + n_ex)
    for k in range(n_ex):
        grid_add(g, ex_pos[k], ex_rad[k])
    placed = 0
    volume = 0.0
    attempts = 0
    x = np.empty(3)
    while attempts < max_attempts:
        if count > 0 and placed >= count:
            break
        if count <= 0 and volume >= target_volume:
            break
        attempts += 1
        r = r_min + (r_max - r_min) * np.random.random()  # noqa: NPY002
        for a in range(3):
            x[a] = bb_lo[a] + (bb_hi[a] - bb_lo[a]) * np.random.random()  # noqa: NPY002
        if not inside_region(kind, data, x[0], x[1], x[2], r):
            continue
        if grid_overlaps(g, x, r):
            continue
        grid_add(g, x, r)
        placed += 1
        volume += 4.0 / 3.0 * math.pi * r**3
    return g.pos[n_ex : g.n[0]].copy(), g.rad[n_ex : g.n[0]].copy(), attempts

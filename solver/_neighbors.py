"""Cell (bin) grid, spatial re-sort, Verlet half neighbour list and contact-history carry-over.

At each rebuild: positions are wrapped into the periodic box, particles are re-sorted by cell
(the permutation is returned so that every per-particle array, the stable ids and the wall
history follow), a half list (j > i in the new order, CSR layout) of all pairs within
r_i + r_j + cutoff_extra is built, and the pair history of the old list is carried into the new
one by matching (old index of i, old index of j) in either order (the history of a pair is
antisymmetric, so a pair found the other way round gets its vectors negated).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._law import H_TOUCH, HIST_WIDTH


@njit(cache=True, inline="always")
def min_image(d, period):
    """Minimum-image component: ``d`` shifted by whole ``period`` (no shift when period == 0).

    Positions are wrapped at every rebuild and move less than half a skin before the next, so
    |d| < 1.5 period and one conditional shift suffices (cheaper than floor and division); larger
    differences fall back to the general formula.
    """
    if period > 0.0:
        half = 0.5 * period
        if d > half:
            d -= period
            if d > half:
                d -= period * math.floor(d / period + 0.5)
        elif d < -half:
            d += period
            if d < -half:
                d -= period * math.floor(d / period + 0.5)
    return d


@njit(cache=True)
def wrap_positions(pos, box_lo, period):
    """Wrap positions into [lo, lo + L) along periodic axes (period > 0), in place.

    Serial: the work is a few ns per particle, less than waking the other threads.
    """
    n = pos.shape[0]
    for i in range(n):
        for a in range(3):
            if period[a] > 0.0:
                x = pos[i, a] - box_lo[a]
                x -= period[a] * math.floor(x / period[a])
                if x >= period[a]:
                    x -= period[a]
                pos[i, a] = box_lo[a] + x


def make_grid(pos, box_lo, period, cell_size, max_cells):
    """Grid origin (3,), cell size per axis (3,) and cell counts (3,) int for the current positions.

    Periodic axes span the period with at least one cell (fewer than three cells collapse to one,
    so that neighbour cells are never visited twice); other axes span the particles' extent.
    """
    lo = np.empty(3)
    size = np.empty(3)
    counts = np.empty(3, dtype=np.int64)
    extent = np.zeros(3)
    n = pos.shape[0]
    for a in range(3):
        if period[a] > 0.0:
            lo[a] = box_lo[a]
            nc = int(period[a] // cell_size)
            if nc < 3:
                nc = 1
            counts[a] = nc
            size[a] = period[a] / nc
        else:
            if n:
                pmin = float(pos[:, a].min())
                pmax = float(pos[:, a].max())
            else:
                pmin = pmax = 0.0
            lo[a] = pmin - 1e-9 - 1e-9 * abs(pmin)
            extent[a] = pmax - lo[a]
            counts[a] = max(1, int(extent[a] // cell_size) + 1)
            size[a] = cell_size
    # coarsen non-periodic axes when a few far particles would blow up the grid; the count is
    # recomputed from the extent, so it falls at every pass (c cells of size s hold extent < c s,
    # which 2 s covers in at most c // 2 + 1 < c cells for c >= 2), down to one cell per axis
    while counts.prod() > max_cells:
        free = [a for a in range(3) if period[a] <= 0.0 and counts[a] > 1]
        if not free:
            break
        a = max(free, key=lambda k: counts[k])
        size[a] *= 2.0
        counts[a] = max(1, int(extent[a] // size[a]) + 1)
    return lo, size, counts


@njit(cache=True)
def sort_by_cell(pos, grid_lo, cell_size, counts):
    """Counting sort by linear cell index.

    Returns
    -------
    perm : (n,) int64
        New order: new index k holds the particle at old index perm[k] (stable within a cell).
    cell_start : (n_cells + 1,) int64
        Particles of cell c are new indices cell_start[c] .. cell_start[c + 1] - 1.
    """
    n = pos.shape[0]
    ncell = counts[0] * counts[1] * counts[2]
    cid = np.empty(n, dtype=np.int64)
    cnt = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        c = 0
        for a in range(3):
            k = int((pos[i, a] - grid_lo[a]) / cell_size[a])
            if k < 0:
                k = 0
            elif k >= counts[a]:
                k = counts[a] - 1
            c = c * counts[a] + k
        cid[i] = c
        cnt[c + 1] += 1
    for c in range(ncell):
        cnt[c + 1] += cnt[c]
    fill = cnt[:-1].copy()
    perm = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cid[i]
        perm[fill[c]] = i
        fill[c] += 1
    return perm, cnt


@njit(cache=True, inline="always")
def _cell_of(x, grid_lo, cell_size, counts, a):
    k = int((x - grid_lo[a]) / cell_size[a])
    if k < 0:
        k = 0
    elif k >= counts[a]:
        k = counts[a] - 1
    return k


@njit(cache=True, inline="always")
def _scan_cells(i, pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start, out, base):
    """Count (out is None-like: base < 0) or write the neighbours j > i of particle i."""
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    ri = rad[i]
    c0 = _cell_of(xi, grid_lo, cell_size, counts, 0)
    c1 = _cell_of(yi, grid_lo, cell_size, counts, 1)
    c2 = _cell_of(zi, grid_lo, cell_size, counts, 2)
    k = 0
    r0 = 1 if counts[0] > 1 else 0
    r1 = 1 if counts[1] > 1 else 0
    r2 = 1 if counts[2] > 1 else 0
    for o0 in range(-r0, r0 + 1):
        a0 = c0 + o0
        if a0 < 0 or a0 >= counts[0]:
            if period[0] > 0.0:
                a0 %= counts[0]
            else:
                continue
        for o1 in range(-r1, r1 + 1):
            a1 = c1 + o1
            if a1 < 0 or a1 >= counts[1]:
                if period[1] > 0.0:
                    a1 %= counts[1]
                else:
                    continue
            for o2 in range(-r2, r2 + 1):
                a2 = c2 + o2
                if a2 < 0 or a2 >= counts[2]:
                    if period[2] > 0.0:
                        a2 %= counts[2]
                    else:
                        continue
                c = (a0 * counts[1] + a1) * counts[2] + a2
                for j in range(cell_start[c], cell_start[c + 1]):
                    if j <= i:
                        continue
                    dx = min_image(xi - pos[j, 0], period[0])
                    dy = min_image(yi - pos[j, 1], period[1])
                    dz = min_image(zi - pos[j, 2], period[2])
                    cut = ri + rad[j] + cut_extra
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        if base >= 0:
                            out[base + k] = j
                        k += 1
    return k


@njit(cache=True, parallel=True)
def build_half_list(pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start):
    """Half neighbour list in CSR form for particles already sorted by cell (threads over
    particles; :func:`build_half_list_serial` is the same list without waking threads).

    Returns
    -------
    start : (n + 1,) int64
        Row pointers; the partners of i are ``nbr[start[i]:start[i + 1]]`` (all > i).
    nbr : (m,) int32
        Partner indices.
    """
    n = pos.shape[0]
    cnt = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    for i in prange(n):
        cnt[i + 1] = _scan_cells(
            i, pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start, dummy, -1
        )
    for i in range(n):
        cnt[i + 1] += cnt[i]
    nbr = np.empty(cnt[n], dtype=np.int32)
    for i in prange(n):
        _scan_cells(
            i, pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start, nbr, cnt[i]
        )
    return cnt, nbr


@njit(cache=True)
def build_half_list_serial(pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start):
    """:func:`build_half_list` on the calling thread (small systems, one thread)."""
    n = pos.shape[0]
    cnt = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    for i in range(n):
        cnt[i + 1] = cnt[i] + _scan_cells(
            i, pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start, dummy, -1
        )
    nbr = np.empty(cnt[n], dtype=np.int32)
    for i in range(n):
        _scan_cells(
            i, pos, rad, cut_extra, period, grid_lo, cell_size, counts, cell_start, nbr, cnt[i]
        )
    return cnt, nbr


@njit(cache=True, inline="always")
def _carry_row(i, origin, start, nbr, old_start, old_nbr, old_hist, hist):
    oi = origin[i]
    if oi < 0:
        return
    for e in range(start[i], start[i + 1]):
        oj = origin[nbr[e]]
        if oj < 0:
            continue
        found = False
        for f in range(old_start[oi], old_start[oi + 1]):
            if old_nbr[f] == oj:
                for k in range(HIST_WIDTH):
                    hist[e, k] = old_hist[f, k]
                found = True
                break
        if not found:
            for f in range(old_start[oj], old_start[oj + 1]):
                if old_nbr[f] == oi:
                    for k in range(HIST_WIDTH):
                        hist[e, k] = -old_hist[f, k]
                    hist[e, H_TOUCH] = old_hist[f, H_TOUCH]
                    break


@njit(cache=True, parallel=True)
def carry_history(origin, start, nbr, old_start, old_nbr, old_hist):
    """History of the new list from the old one (threads over particles;
    :func:`carry_history_serial` is the same on the calling thread).

    Parameters
    ----------
    origin : (n,) int64
        Old-list index of each new particle (-1: new particle without history).
    start, nbr : CSR half list in the new order.
    old_start, old_nbr, old_hist : the previous list and its (m_old, HIST_WIDTH) history.

    Returns
    -------
    hist : (m, HIST_WIDTH) float
        Carried history (zeros for pairs that were not in the old list).
    """
    n = start.shape[0] - 1
    hist = np.zeros((nbr.shape[0], HIST_WIDTH))
    if old_start.shape[0] - 1 <= 0 or old_nbr.shape[0] == 0:
        return hist
    for i in prange(n):
        _carry_row(i, origin, start, nbr, old_start, old_nbr, old_hist, hist)
    return hist


@njit(cache=True)
def carry_history_serial(origin, start, nbr, old_start, old_nbr, old_hist):
    """:func:`carry_history` on the calling thread (small systems, one thread)."""
    n = start.shape[0] - 1
    hist = np.zeros((nbr.shape[0], HIST_WIDTH))
    if old_start.shape[0] - 1 <= 0 or old_nbr.shape[0] == 0:
        return hist
    for i in range(n):
        _carry_row(i, origin, start, nbr, old_start, old_nbr, old_hist, hist)
    return hist


@njit(cache=True)
def permute_rows(a, perm, done):
    """Reorder the rows of ``a`` (n, w) in place so that new row k is old row ``perm[k]``.

    Follows the permutation's cycles with one row of scratch, so no second copy of ``a`` is
    made (the rebuild's memory peak). ``done`` (n,) uint8 is scratch.
    """
    n = a.shape[0]
    w = a.shape[1]
    done[:] = 0
    tmp = np.empty(w, dtype=a.dtype)
    for k in range(n):
        if done[k] or perm[k] == k:
            continue
        for c in range(w):
            tmp[c] = a[k, c]
        j = k
        while True:
            done[j] = 1
            src = perm[j]
            if src == k:
                for c in range(w):
                    a[j, c] = tmp[c]
                break
            for c in range(w):
                a[j, c] = a[src, c]
            j = src


@njit(cache=True)
def largest_new_overlap(pos, rad, start, nbr, new, period):
    """Largest overlap / smaller radius over the listed pairs that involve a new particle.

    Returns (ratio, i, j); ratio is -inf and i = j = -1 when no such pair is listed. No
    temporaries (the check runs on the whole list when a large bed starts).
    """
    best = -np.inf
    bi = -1
    bj = -1
    n = start.shape[0] - 1
    for i in range(n):
        for e in range(start[i], start[i + 1]):
            j = nbr[e]
            if not (new[i] or new[j]):
                continue
            dx = min_image(pos[i, 0] - pos[j, 0], period[0])
            dy = min_image(pos[i, 1] - pos[j, 1], period[1])
            dz = min_image(pos[i, 2] - pos[j, 2], period[2])
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            ratio = (rad[i] + rad[j] - dist) / min(rad[i], rad[j])
            if ratio > best:
                best = ratio
                bi = i
                bj = j
    return best, bi, bj

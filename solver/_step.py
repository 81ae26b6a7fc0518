"""The time-step kernels: contact forces (pairs and walls), velocity Verlet, the multi-step loop.

Parallel layout: particles are split into ``T`` contiguous chunks (one per thread) of the
cell-sorted order; chunk t computes every pair of the half list owned by its particles and the
wall contacts of its particles. Forces and torques on chunk t's own particles go into rows
``lo_t .. hi_t - 1`` of its buffers ``fb[t]``, ``tb[t]`` (only those rows are ever zeroed or read,
so the untouched rows of the other chunks cost no memory traffic and, allocated by ``np.zeros``,
no resident pages); the reaction of a pair whose partner j lies in a later chunk (j >= hi_t) goes
into that pair's own row of the spill buffer (rows assigned at each rebuild in list order, see
:func:`spill_layout`), and wall loads into ``wfb[t]``, ``wtb[t]``. A second parallel pass gives
each particle its own-chunk row plus its incoming spill rows, in a fixed order. No two threads
write the same memory, and the same thread count always gives the same result.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import literally, njit, prange

from ._flux import count_crossings
from ._law import (
    COH_ADHESION,
    COH_JKR,
    COH_NONE,
    H_TANGENTIAL,
    H_TOUCH,
    ROLL_CONSTANT,
    ROLL_EPSD,
    capped_overlap,
    contact_law_dissipation,
    interaction_range,
)
from ._mesh_kernels import advance_meshes, mesh_lists_expired, mesh_walls_chunk
from ._neighbors import min_image
from ._regions import inside_region
from ._walls import walls_chunk

ParticleState = namedtuple(
    "ParticleState",
    [
        "pos",  # (n, 3) float: centres, m
        "vel",  # (n, 3) float: velocities, m/s
        "omg",  # (n, 3) float: angular velocities, rad/s
        "rad",  # (n,) float: radii, m
        "mass",  # (n,) float, kg
        "inertia",  # (n,) float: moments of inertia, kg m2
        "mat",  # (n,) int64: material indices
    ],
)

NeighborList = namedtuple(
    "NeighborList",
    [
        "start",  # (n + 1,) int64: CSR offsets of the half list
        "nbr",  # (m,) int32: partner j of each entry (j > i in the cell-sorted order)
        "hist",  # (m, HIST_WIDTH) float: the contact law's history of each entry
    ],
)

ForceBuffers = namedtuple(
    "ForceBuffers",
    [
        "force",  # (T, n, 3) float: particle forces of chunk t in rows bounds[t] .. , N
        "torque",  # (T, n, 3) float: particle torques, N m
        "wall_force",  # (T, nw, 3) float: wall forces per chunk, N
        "wall_torque",  # (T, nw, 3) float: wall torques about their origins per chunk, N m
        "stats",  # (T, N_STATS) float: per-chunk counters (S_* columns)
        "spill",  # (S, 6) float: reactions on partners in later chunks, N and N m
        "spill_base",  # (T + 1,) int64: first spill row of each chunk
        "in_start",  # (n + 1,) int64: CSR offsets of the spill rows aimed at each particle
        "in_row",  # (S,) int64: those rows, increasing
    ],
)

StepControls = namedtuple(
    "StepControls",
    [
        "half_skin",  # float: displacement since the last rebuild that asks for one, m
        "overlap_stop",  # float: largest overlap / radius before the loop stops (OVERLAP_LIMIT)
        "cap_ratio",  # float: the overlap the law sees is at most this x the radius (inf: uncapped)
        "stop_after",  # int: stop (INSERT_DUE) after the drift that opens step k of the call; -1
    ],
)

# stats columns per chunk
S_PAIR_CONTACTS = 0
S_WALL_CONTACTS = 1
S_MAX_OVERLAP = 2
S_OVERFLOW = 3
S_NONFINITE = 4
S_DISSIPATED = 5  # J dissipated in the chunk's contacts this step
N_STATS = 6

# advance() return codes
DONE = 0
NEED_REBUILD = 1
OUTLET_HIT = 2
OVERLAP_LIMIT = 3
NONFINITE = 4
WALL_SLOTS_FULL = 5
MESH_CAPACITY_FULL = 6
INSERT_DUE = 7


@njit(cache=True)
def _pair_forces_chunk(
    rolling, cohesion, prm, pos, vel, omg, rad, mass, inertia, mat, start, nbr, hist,
    period, fb, tb, spill, slot0, t, lo, hi, dt, g_mag, range_extra, cap_ratio,
):  # fmt: skip
    ncont = 0
    max_ovl = 0.0
    slot = slot0  # next spill row: one per list entry with j >= hi, in list order
    dis = 0.0
    for i in range(lo, hi):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = rad[i]
        mi = mass[i]
        mati = mat[i]
        fxi = 0.0
        fyi = 0.0
        fzi = 0.0
        txi = 0.0
        tyi = 0.0
        tzi = 0.0
        for e in range(start[i], start[i + 1]):
            j = nbr[e]
            srow = -1
            if j >= hi:
                srow = slot
                slot += 1
            dx = min_image(xi - pos[j, 0], period[0])
            dy = min_image(yi - pos[j, 1], period[1])
            dz = min_image(zi - pos[j, 2], period[2])
            rj = rad[j]
            rsum = ri + rj
            reach = rsum + range_extra
            d2 = dx * dx + dy * dy + dz * dz
            if d2 >= reach * reach:
                if hist[e, H_TANGENTIAL] != 0.0 or hist[e, H_TOUCH] != 0.0:
                    for k in range(hist.shape[1]):
                        hist[e, k] = 0.0
                continue
            p = prm[mati, mat[j]]
            d = math.sqrt(d2)
            delta = rsum - d
            r_eff = ri * rj / rsum
            if cohesion != 0 and delta <= -interaction_range(cohesion, p, r_eff):
                for k in range(hist.shape[1]):
                    hist[e, k] = 0.0
                continue
            inv_d = 1.0 / d
            nx = dx * inv_d
            ny = dy * inv_d
            nz = dz * inv_d
            mj = mass[j]
            m_eff = mi * mj / (mi + mj)
            a_i = ri - 0.5 * delta
            a_j = rj - 0.5 * delta
            # contact-point relative velocity: v_i - v_j - (a_i w_i + a_j w_j) x n
            sx = a_i * omg[i, 0] + a_j * omg[j, 0]
            sy = a_i * omg[i, 1] + a_j * omg[j, 1]
            sz = a_i * omg[i, 2] + a_j * omg[j, 2]
            vx = vel[i, 0] - vel[j, 0] - (sy * nz - sz * ny)
            vy = vel[i, 1] - vel[j, 1] - (sz * nx - sx * nz)
            vz = vel[i, 2] - vel[j, 2] - (sx * ny - sy * nx)
            ii = inertia[i] + mi * a_i * a_i
            ij = inertia[j] + mj * a_j * a_j
            i_eff = ii * ij / (ii + ij)
            touching, fx, fy, fz, mx, my, mz, de = contact_law_dissipation(
                rolling, cohesion, p, nx, ny, nz,
                capped_overlap(cap_ratio, delta, min(ri, rj)), r_eff, m_eff, i_eff,
                min(mi, mj),
                vx, vy, vz, omg[i, 0] - omg[j, 0], omg[i, 1] - omg[j, 1],
                omg[i, 2] - omg[j, 2], hist, e, dt, g_mag,
            )  # fmt: skip
            if not touching:
                continue
            dis += de
            if delta > 0.0:
                ncont += 1
                ovl = delta / min(ri, rj)
                if ovl > max_ovl:
                    max_ovl = ovl
            # torques: lever -a n x F on both (plus/minus the rolling torque)
            cx = ny * fz - nz * fy
            cy = nz * fx - nx * fz
            cz = nx * fy - ny * fx
            fxi += fx
            fyi += fy
            fzi += fz
            txi += -a_i * cx + mx
            tyi += -a_i * cy + my
            tzi += -a_i * cz + mz
            if srow < 0:
                fb[t, j, 0] -= fx
                fb[t, j, 1] -= fy
                fb[t, j, 2] -= fz
                tb[t, j, 0] += -a_j * cx - mx
                tb[t, j, 1] += -a_j * cy - my
                tb[t, j, 2] += -a_j * cz - mz
            else:
                spill[srow, 0] = -fx
                spill[srow, 1] = -fy
                spill[srow, 2] = -fz
                spill[srow, 3] = -a_j * cx - mx
                spill[srow, 4] = -a_j * cy - my
                spill[srow, 5] = -a_j * cz - mz
        fb[t, i, 0] += fxi
        fb[t, i, 1] += fyi
        fb[t, i, 2] += fzi
        tb[t, i, 0] += txi
        tb[t, i, 1] += tyi
        tb[t, i, 2] += tzi
    return ncont, max_ovl, dis


@njit(cache=True, parallel=True)
def compute_forces(
    rolling, cohesion, prm, state, nbl, walls, meshes, triangles, hits, fields,
    wall_hist, bufs, bounds, period, dt, g_mag, range_extra, cap_ratio,
):  # fmt: skip
    """Contact forces and torques of one step into the thread buffers (see module doc).

    Parameters
    ----------
    rolling, cohesion : int
        Law slots (compile-time constants).
    prm : (n_mat, n_mat) PAIR_DTYPE
        Pair parameters.
    state : ParticleState
    nbl : NeighborList
    walls : screwdoe.solver._walls.Walls
        Every wall (planes and meshes), with the wall loads of the last step.
    meshes, triangles, hits, fields : MeshSet, MeshArrays, ContactBuffer, WallFieldBuffers
        The four parts of ``solver._mesh_kernels.MeshWalls`` (flat: parallel regions take no
        nested tuples).
    wall_hist : screwdoe.solver._walls.WallHistory
    bufs : ForceBuffers
        Chunk t uses rows bounds[t] .. bounds[t + 1] - 1 of force[t], torque[t]; the spill
        layout is :func:`spill_layout`'s.
    bounds : (T + 1,) int64
        Chunk boundaries over particles.
    period : (3,) float
        Period per axis, m (0: not periodic).
    dt, g_mag, range_extra : float
        Time step (s), |gravity| (m/s2), largest cohesive interaction range (m).
    cap_ratio : float
        The law sees overlaps of at most ``cap_ratio`` x the (smaller) radius (``inf``: no cap;
        a run-time value, so a capped run compiles no kernels of its own).
    """
    rolling = literally(rolling)
    cohesion = literally(cohesion)
    pos, vel, omg, rad, mass, inertia, mat = state
    start, nbr, hist = nbl
    fb, tb, wfb, wtb, stats = bufs.force, bufs.torque, bufs.wall_force, bufs.wall_torque, bufs.stats
    spill, spill_base = bufs.spill, bufs.spill_base
    n_slots = wall_hist.key.shape[0] // max(pos.shape[0], 1)
    n_chunks = bounds.shape[0] - 1
    for t in prange(n_chunks):
        lo = bounds[t]
        hi = bounds[t + 1]
        fb[t, lo:hi, :] = 0.0
        tb[t, lo:hi, :] = 0.0
        spill[spill_base[t] : spill_base[t + 1], :] = 0.0  # rows of pairs not touching stay 0
        wfb[t, :, :] = 0.0
        wtb[t, :, :] = 0.0
        npair, max_ovl, dis = _pair_forces_chunk(
            rolling, cohesion, prm, pos, vel, omg, rad, mass, inertia, mat, start, nbr,
            hist, period, fb, tb, spill, spill_base[t], t, lo, hi, dt, g_mag, range_extra,
            cap_ratio,
        )  # fmt: skip
        nwall, status, wovl, wdis = walls_chunk(
            rolling, cohesion, prm, walls, state, wall_hist, n_slots, bufs, t, lo, hi,
            dt, g_mag, cap_ratio,
        )  # fmt: skip
        if wovl > max_ovl:
            max_ovl = wovl
        nmesh, mstatus, movl, mdis = mesh_walls_chunk(
            rolling, cohesion, prm, walls, meshes, triangles, hits, fields, state,
            wall_hist, n_slots, bufs, t, lo, hi, dt, g_mag, cap_ratio,
        )  # fmt: skip
        nwall += nmesh
        if movl > max_ovl:
            max_ovl = movl
        if mstatus < status:
            status = mstatus
        overflow = -status if status < 0 else 0
        stats[t, S_PAIR_CONTACTS] = npair
        stats[t, S_WALL_CONTACTS] = nwall
        stats[t, S_MAX_OVERLAP] = max_ovl
        stats[t, S_OVERFLOW] = overflow
        stats[t, S_DISSIPATED] = dis + wdis + mdis


@njit(cache=True)
def wall_overlap_max(walls, pos, rad, lo, hi):
    """Largest wall overlap ratio delta / r over particles lo .. hi - 1 (planes)."""
    kind, point, normal = walls.kind, walls.point, walls.normal
    best = 0.0
    for i in range(lo, hi):
        for w in range(kind.shape[0]):
            if kind[w] == 0:
                d = (
                    (pos[i, 0] - point[w, 0]) * normal[w, 0]
                    + (pos[i, 1] - point[w, 1]) * normal[w, 1]
                    + (pos[i, 2] - point[w, 2]) * normal[w, 2]
                )
                if d > -rad[i]:
                    ovl = (rad[i] - d) / rad[i]
                    if ovl > best:
                        best = ovl
    return best


@njit(cache=True)
def spill_layout(start, nbr, bounds):
    """Spill rows of a half list split into chunks (called at each rebuild).

    Every list entry e of chunk t whose partner j = nbr[e] lies beyond the chunk (j >= hi_t)
    gets its own spill row, numbered in list order from ``spill_base[t]``; the force kernel
    walks the entries in the same order. ``in_row[in_start[j]:in_start[j + 1]]`` are the rows
    aimed at particle j, in increasing order (the order in which they are summed).

    Returns
    -------
    spill_base : (T + 1,) int64
    in_start : (n + 1,) int64
    in_row : (S,) int64
    """
    n = start.shape[0] - 1
    n_chunks = bounds.shape[0] - 1
    spill_base = np.zeros(n_chunks + 1, dtype=np.int64)
    in_start = np.zeros(n + 1, dtype=np.int64)
    for t in range(n_chunks):
        hi = bounds[t + 1]
        c = 0
        for e in range(start[bounds[t]], start[hi]):
            j = nbr[e]
            if j >= hi:
                c += 1
                in_start[j + 1] += 1
        spill_base[t + 1] = spill_base[t] + c
    for i in range(n):
        in_start[i + 1] += in_start[i]
    fill = in_start[:-1].copy()
    in_row = np.empty(spill_base[n_chunks], dtype=np.int64)
    r = 0
    for t in range(n_chunks):
        hi = bounds[t + 1]
        for e in range(start[bounds[t]], start[hi]):
            j = nbr[e]
            if j >= hi:
                in_row[fill[j]] = r
                fill[j] += 1
                r += 1
    return spill_base, in_start, in_row


@njit(cache=True, inline="always")
def _total_load(bufs, mass, gravity, t, i):
    """Force (N) and torque (N m) on particle i of chunk t: its own chunk row, then its incoming
    spill rows in increasing order, plus gravity."""
    fb, tb = bufs.force, bufs.torque
    spill, in_start, in_row = bufs.spill, bufs.in_start, bufs.in_row
    fx = fb[t, i, 0] + mass[i] * gravity[0]
    fy = fb[t, i, 1] + mass[i] * gravity[1]
    fz = fb[t, i, 2] + mass[i] * gravity[2]
    mx = tb[t, i, 0]
    my = tb[t, i, 1]
    mz = tb[t, i, 2]
    for k in range(in_start[i], in_start[i + 1]):
        r = in_row[k]
        fx += spill[r, 0]
        fy += spill[r, 1]
        fz += spill[r, 2]
        mx += spill[r, 3]
        my += spill[r, 4]
        mz += spill[r, 5]
    return fx, fy, fz, mx, my, mz


@njit(cache=True, parallel=True)
def reduce_and_kick(state, inv_mass, inv_inertia, frc, trq, bufs, bounds, gravity, half_dt):
    """Total force and torque of each particle (:func:`_total_load`) and, when ``half_dt``
    != 0, a half kick of the velocities."""
    pos, vel, omg, rad, mass, inertia, mat = state
    stats = bufs.stats
    kick = half_dt != 0.0
    n_chunks = bounds.shape[0] - 1
    for t in prange(n_chunks):
        bad = 0
        for i in range(bounds[t], bounds[t + 1]):
            fx, fy, fz, mx, my, mz = _total_load(bufs, mass, gravity, t, i)
            frc[i, 0] = fx
            frc[i, 1] = fy
            frc[i, 2] = fz
            trq[i, 0] = mx
            trq[i, 1] = my
            trq[i, 2] = mz
            if kick:
                a = half_dt * inv_mass[i]
                b = half_dt * inv_inertia[i]
                vel[i, 0] += a * fx
                vel[i, 1] += a * fy
                vel[i, 2] += a * fz
                omg[i, 0] += b * mx
                omg[i, 1] += b * my
                omg[i, 2] += b * mz
            if not (
                math.isfinite(fx + fy + fz + mx + my + mz)
                and math.isfinite(vel[i, 0] + vel[i, 1] + vel[i, 2])
            ):
                bad = 1
        stats[t, S_NONFINITE] = bad


@njit(cache=True)
def _mark_exit(out_kind, out_data, exited, i, x, y, z):
    """1 if particle i, not yet marked, now has its centre (x, y, z) in outlet k (the first
    such k): ``exited[i]`` becomes k + 1. The caller counts it at once and removes it at the
    next rebuild (``Simulation._count_exits``), so an outlet costs no rebuild of its own."""
    if exited[i] != 0:
        return 0
    for k in range(out_kind.shape[0]):
        if inside_region(out_kind[k], out_data[k], x, y, z):
            exited[i] = k + 1
            return 1
    return 0


@njit(cache=True, parallel=True)
def kick_drift(state, inv_mass, inv_inertia, frc, trq, xref, bounds, period, dt, out_kind,
               out_data, exited, surfaces, chunk_disp2, chunk_outlet):  # fmt: skip
    """Half kick with the last forces, drift positions by a full step; per chunk the largest
    squared displacement since the last rebuild and whether a particle entered an outlet (see
    :func:`_mark_exit`); the crossings of the flux surfaces
    (``screwdoe.solver._flux.count_crossings``)."""
    pos, vel, omg, rad, mass, inertia, mat = state
    half_dt = 0.5 * dt
    n_chunks = bounds.shape[0] - 1
    for t in prange(n_chunks):
        best = 0.0
        hit = 0
        for i in range(bounds[t], bounds[t + 1]):
            x0 = pos[i, 0]
            y0 = pos[i, 1]
            z0 = pos[i, 2]
            d2 = 0.0
            for a in range(3):
                vel[i, a] += half_dt * frc[i, a] * inv_mass[i]
                omg[i, a] += half_dt * trq[i, a] * inv_inertia[i]
                pos[i, a] += dt * vel[i, a]
                d = pos[i, a] - xref[i, a]
                d2 += d * d
            if d2 > best:
                best = d2
            count_crossings(surfaces, i, x0, y0, z0, pos[i, 0], pos[i, 1], pos[i, 2], period)
            hit |= _mark_exit(out_kind, out_data, exited, i, pos[i, 0], pos[i, 1], pos[i, 2])
        chunk_disp2[t] = best
        chunk_outlet[t] = hit


@njit(cache=True, parallel=True)
def finish_and_drift(state, inv_mass, inv_inertia, frc, trq, xref, bufs, bounds, period,
                     gravity, dt, drift, out_kind, out_data, exited, surfaces, chunk_disp2,
                     chunk_outlet):  # fmt: skip
    """End of a step and, when ``drift``, the first half of the next one, in one pass.

    Per particle: total force and torque (:func:`_total_load`), the closing half kick; then,
    when ``drift``, the opening half kick of the next step with the same forces and the full
    drift, with the largest squared displacement since the last rebuild, whether a particle
    entered an outlet per chunk and the crossings of the flux surfaces (as :func:`kick_drift`).
    """
    pos, vel, omg, rad, mass, inertia, mat = state
    stats = bufs.stats
    half_dt = 0.5 * dt
    n_chunks = bounds.shape[0] - 1
    for t in prange(n_chunks):
        bad = 0
        best = 0.0
        hit = 0
        for i in range(bounds[t], bounds[t + 1]):
            fx, fy, fz, mx, my, mz = _total_load(bufs, mass, gravity, t, i)
            frc[i, 0] = fx
            frc[i, 1] = fy
            frc[i, 2] = fz
            trq[i, 0] = mx
            trq[i, 1] = my
            trq[i, 2] = mz
            a = half_dt * inv_mass[i]
            b = half_dt * inv_inertia[i]
            vx = vel[i, 0] + a * fx
            vy = vel[i, 1] + a * fy
            vz = vel[i, 2] + a * fz
            if not (math.isfinite(fx + fy + fz + mx + my + mz) and math.isfinite(vx + vy + vz)):
                bad = 1
            wx = omg[i, 0] + b * mx
            wy = omg[i, 1] + b * my
            wz = omg[i, 2] + b * mz
            if drift:
                vx += a * fx
                vy += a * fy
                vz += a * fz
                wx += b * mx
                wy += b * my
                wz += b * mz
                x0 = pos[i, 0]
                y0 = pos[i, 1]
                z0 = pos[i, 2]
                x = x0 + dt * vx
                y = y0 + dt * vy
                z = z0 + dt * vz
                pos[i, 0] = x
                pos[i, 1] = y
                pos[i, 2] = z
                count_crossings(surfaces, i, x0, y0, z0, x, y, z, period)
                dx = x - xref[i, 0]
                dy = y - xref[i, 1]
                dz = z - xref[i, 2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 > best:
                    best = d2
                hit |= _mark_exit(out_kind, out_data, exited, i, x, y, z)
            vel[i, 0] = vx
            vel[i, 1] = vy
            vel[i, 2] = vz
            omg[i, 0] = wx
            omg[i, 1] = wy
            omg[i, 2] = wz
        stats[t, S_NONFINITE] = bad
        chunk_disp2[t] = best
        chunk_outlet[t] = hit


@njit(cache=True)
def advance(
    rolling, cohesion, nsteps, resume, prm, state, inv_mass, inv_inertia, frc, trq,
    xref, nbl, walls, mesh_walls, wall_hist, bufs, bounds, period, dt, gravity, g_mag,
    range_extra, controls, out_kind, out_data, exited, surfaces, run_stats,
):  # fmt: skip
    """Advance up to ``nsteps`` velocity-Verlet steps inside one compiled loop.

    Stops early, mid-step (after the drift, before the forces), when a particle has moved more
    than half the skin since the last rebuild or the meshes' neighbour lists may miss a contact
    (``NEED_REBUILD``; ``solver._mesh_kernels.mesh_lists_expired``), or when the drift that opens
    step ``controls.stop_after`` of this call is done (``INSERT_DUE``: particles are to be
    inserted); the caller rebuilds and calls again with ``resume=True``, which completes that
    step. It also stops there when a particle entered an outlet (``OUTLET_HIT``, checked last:
    ``exited`` marks it, see :func:`_mark_exit`); the caller counts it and calls again with
    ``resume=True`` without a rebuild. Stops after a step whose largest overlap passes
    ``controls.overlap_stop`` (``OVERLAP_LIMIT``), that produced a non-finite value
    (``NONFINITE``) or ran out of wall history slots (``WALL_SLOTS_FULL``). The closing half
    kick of a step and the opening half kick and drift of the next run as one parallel pass
    (:func:`finish_and_drift`).

    Returns
    -------
    steps_done : int
        Completed steps.
    code : int
        Why it stopped (``DONE`` when all steps ran).

    Notes
    -----
    The wall loads of the last step go to ``walls.force`` and ``walls.torque``.
    ``run_stats`` (5,) float receives: pair contacts, wall contacts, largest overlap ratio of the
    last step, the running maximum overlap ratio, and adds each step's energy dissipated in the
    contacts (J, summed over chunks in chunk order; see ``_law.contact_law_dissipation``).
    """
    rolling = literally(rolling)
    cohesion = literally(cohesion)
    half_skin, overlap_stop, cap_ratio, stop_after = controls
    n_chunks = bounds.shape[0] - 1
    chunk_disp2 = np.zeros(n_chunks)
    chunk_outlet = np.zeros(n_chunks, dtype=np.int64)
    wfb, wtb, stats = bufs.wall_force, bufs.wall_torque, bufs.stats
    wall_force, wall_torque = walls.force, walls.torque
    meshes, triangles, hits, fields = mesh_walls
    half_skin2 = half_skin * half_skin
    if nsteps > 0 and not resume:
        kick_drift(state, inv_mass, inv_inertia, frc, trq, xref, bounds, period, dt, out_kind,
                   out_data, exited, surfaces, chunk_disp2, chunk_outlet)  # fmt: skip
        advance_meshes(walls, meshes, 0, dt)
        if chunk_disp2.max() > half_skin2 or mesh_lists_expired(meshes, chunk_disp2.max()):
            return 0, NEED_REBUILD
        if stop_after == 0:
            return 0, INSERT_DUE
        if chunk_outlet.max() > 0:
            return 0, OUTLET_HIT
    for s in range(nsteps):
        compute_forces(rolling, cohesion, prm, state, nbl, walls, meshes, triangles,
                       hits, fields, wall_hist, bufs, bounds, period, dt, g_mag, range_extra,
                       cap_ratio)  # fmt: skip
        npair = 0.0
        nwall = 0.0
        ovl = 0.0
        full = 0.0
        dis = 0.0
        for t in range(n_chunks):
            dis += stats[t, S_DISSIPATED]
            npair += stats[t, S_PAIR_CONTACTS]
            nwall += stats[t, S_WALL_CONTACTS]
            ovl = max(ovl, stats[t, S_MAX_OVERLAP])
            full = max(full, stats[t, S_OVERFLOW])
        stop = full > 0 or ovl > overlap_stop
        drift = s + 1 < nsteps and not stop
        finish_and_drift(state, inv_mass, inv_inertia, frc, trq, xref, bufs, bounds, period,
                         gravity, dt, drift, out_kind, out_data, exited, surfaces,
                         chunk_disp2, chunk_outlet)  # fmt: skip
        bad = 0.0
        for t in range(n_chunks):
            bad = max(bad, stats[t, S_NONFINITE])
        for w in range(wall_force.shape[0]):
            for a in range(3):
                f = 0.0
                m = 0.0
                for t in range(n_chunks):
                    f += wfb[t, w, a]
                    m += wtb[t, w, a]
                wall_force[w, a] = f
                wall_torque[w, a] = m
        run_stats[0] = npair
        run_stats[1] = nwall
        run_stats[2] = ovl
        run_stats[3] = max(run_stats[3], ovl)
        run_stats[4] += dis
        if bad > 0:
            return s + 1, NONFINITE
        if full > 1:
            return s + 1, MESH_CAPACITY_FULL
        if full > 0:
            return s + 1, WALL_SLOTS_FULL
        if ovl > overlap_stop:
            return s + 1, OVERLAP_LIMIT
        if drift:
            advance_meshes(walls, meshes, s + 1, dt)
            if chunk_disp2.max() > half_skin2 or mesh_lists_expired(meshes, chunk_disp2.max()):
                return s + 1, NEED_REBUILD
            if s + 1 == stop_after:
                return s + 1, INSERT_DUE
            if chunk_outlet.max() > 0:
                return s + 1, OUTLET_HIT
    return nsteps, DONE


@njit(cache=True)
def forces_only(
    rolling, cohesion, prm, state, frc, trq, nbl, walls, mesh_walls, wall_hist, bufs,
    bounds, period, dt, gravity, g_mag, range_extra, cap_ratio, run_stats,
):  # fmt: skip
    """Evaluate forces for the current state without moving anything (start of a run)."""
    rolling = literally(rolling)
    cohesion = literally(cohesion)
    wfb, wtb, stats = bufs.wall_force, bufs.wall_torque, bufs.stats
    wall_force, wall_torque = walls.force, walls.torque
    meshes, triangles, hits, fields = mesh_walls
    n_chunks = bounds.shape[0] - 1
    compute_forces(rolling, cohesion, prm, state, nbl, walls, meshes, triangles, hits,
                   fields, wall_hist, bufs, bounds, period, dt, g_mag, range_extra,
                   cap_ratio)  # fmt: skip
    reduce_and_kick(state, state.mass, state.mass, frc, trq, bufs, bounds, gravity, 0.0)
    npair = 0.0
    nwall = 0.0
    ovl = 0.0
    for t in range(n_chunks):
        npair += stats[t, S_PAIR_CONTACTS]
        nwall += stats[t, S_WALL_CONTACTS]
        ovl = max(ovl, stats[t, S_MAX_OVERLAP])
    for w in range(wall_force.shape[0]):
        for a in range(3):
            f = 0.0
            m = 0.0
            for t in range(n_chunks):
                f += wfb[t, w, a]
                m += wtb[t, w, a]
            wall_force[w, a] = f
            wall_torque[w, a] = m
    run_stats[0] = npair
    run_stats[1] = nwall
    run_stats[2] = ovl
    run_stats[3] = max(run_stats[3], ovl)


def _law_kernels(rolling, cohesion):
    """The compiled (advance, forces_only) entry points of one law combination.

    The slot codes are constants of the closures, so each combination
    compiles kernels specialised for its law (once, on first use, cached on disk: numba keys
    the cache entries of a closure by the values it closes over), and calls from Python
    dispatch without re-typing literal arguments.
    """

    @njit(cache=True)
    def advance_law(
        nsteps, resume, prm, state, inv_mass, inv_inertia, frc, trq, xref, nbl, walls,
        mesh_walls, wall_hist, bufs, bounds, period, dt, gravity, g_mag, range_extra, controls,
        out_kind, out_data, exited, surfaces, run_stats,
    ):  # fmt: skip
        return advance(
            rolling, cohesion, nsteps, resume, prm, state, inv_mass, inv_inertia, frc,
            trq, xref, nbl, walls, mesh_walls, wall_hist, bufs, bounds, period, dt, gravity,
            g_mag, range_extra, controls, out_kind, out_data, exited, surfaces, run_stats,
        )  # fmt: skip

    @njit(cache=True)
    def forces_law(
        prm, state, frc, trq, nbl, walls, mesh_walls, wall_hist, bufs, bounds, period, dt,
        gravity, g_mag, range_extra, cap_ratio, run_stats,
    ):  # fmt: skip
        return forces_only(
            rolling, cohesion, prm, state, frc, trq, nbl, walls, mesh_walls, wall_hist,
            bufs, bounds, period, dt, gravity, g_mag, range_extra, cap_ratio, run_stats,
        )  # fmt: skip

    return advance_law, forces_law


#: (rolling code, cohesion code) -> (advance entry point, forces entry point)
KERNELS = {
    (rolling, cohesion): _law_kernels(rolling, cohesion)
    for rolling in (ROLL_CONSTANT, ROLL_EPSD)
    for cohesion in (COH_NONE, COH_JKR, COH_ADHESION)
}

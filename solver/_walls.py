"""Walls: kinds, the plane kernel and the generic wall-contact step shared by every wall kind.

A wall kind supplies geometry only: for a particle it yields contacts as (feature key, unit
normal towards the particle, overlap, contact point, wall velocity at the contact point). The
generic :func:`wall_contact` then finds the contact's history slot (keyed by wall index and
feature, e.g. a mesh triangle), calls the same :func:`solver._law.contact_law` as particle
pairs, and accumulates the particle's force/torque and the wall's force and torque about the
wall origin into the caller's thread-private buffers.

Wall arrays (``walls`` tuple; nw walls):
kind (nw,) int64, point (nw, 3) m, normal (nw, 3), origin (nw, 3) m (torque reference),
material (nw,) int64, velocity (nw, 3) m/s, angular_velocity (nw, 3) rad/s (about origin),
then the mesh set (``solver._mesh_walls.MeshSet``: every mesh wall's triangles and bins).
Wall history: key (n * S,) int64 (-1 free), hist (n * S, HIST_WIDTH); particle i owns rows
i * S .. i * S + S - 1.
"""

from __future__ import annotations

from numba import njit

from ._law import HIST_WIDTH, contact_law_dissipation, interaction_range

PLANE = 0
MESH = 1  # triangle meshes: solver._mesh_walls

#: Feature bits of a wall-contact key: key = wall * KEY_STRIDE + feature.
KEY_STRIDE = 1 << 32


@njit(cache=True, inline="always")
def find_slot(wkey, i, n_slots, key):
    """(row, free): the history row holding ``key`` for particle i (-1 if absent) and the
    first free row of i (-1 if all its slots are taken)."""
    free = -1
    base = i * n_slots
    for s in range(n_slots):
        k = wkey[base + s]
        if k == key:
            return base + s, free
        if k < 0 and free < 0:
            free = base + s
    return -1, free


@njit(cache=True, inline="always")
def wall_contact_detail(
    rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots, origin, bufs, t,
    dt, g_mag,
):  # fmt: skip
    """:func:`wall_contact` returning the force as well (for wall measurements).

    Returns
    -------
    status : int
        0 no contact, 1 contact, -1 history slots full.
    fx, fy, fz : float
        Force on the particle, N (0 without contact).
    vx, vy, vz : float
        Velocity of the particle's contact point relative to the wall, m/s.
    new : bool
        The contact began this step (fresh history slot).
    dissipated : float
        Energy dissipated in the contact this step, J (``_law.contact_law_dissipation``).
    """
    nx, ny, nz, delta, cx, cy, cz = geo
    wvx, wvy, wvz, wwx, wwy, wwz = wmotion
    pos, vel, omg, rad, mass, inertia, mat = state
    wkey, whist = wall_hist
    fb, tb, wfb, wtb = bufs
    ri = rad[i]
    if delta <= -interaction_range(cohesion, p, ri):
        row, free = find_slot(wkey, i, n_slots, key)
        if row >= 0:
            wkey[row] = -1
            for k in range(HIST_WIDTH):
                whist[row, k] = 0.0
        return 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0.0
    row, free = find_slot(wkey, i, n_slots, key)
    new = False
    if row < 0:
        if free < 0:
            return -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0.0
        row = free
        new = True
    a_i = ri - 0.5 * delta
    # contact-point velocity of the particle relative to the wall
    vx = vel[i, 0] - a_i * (omg[i, 1] * nz - omg[i, 2] * ny) - wvx
    vy = vel[i, 1] - a_i * (omg[i, 2] * nx - omg[i, 0] * nz) - wvy
    vz = vel[i, 2] - a_i * (omg[i, 0] * ny - omg[i, 1] * nx) - wvz
    mi = mass[i]
    i_eff = inertia[i] + mi * a_i * a_i
    touching, fx, fy, fz, mx, my, mz, dis = contact_law_dissipation(
        rolling, cohesion, p, nx, ny, nz, delta, ri, mi, i_eff, mi, vx, vy, vz,
        omg[i, 0] - wwx, omg[i, 1] - wwy, omg[i, 2] - wwz, whist, row, dt, g_mag,
    )  # fmt: skip
    if not touching:
        if not new:
            wkey[row] = -1
        return 0, 0.0, 0.0, 0.0, vx, vy, vz, False, 0.0
    wkey[row] = key
    # torque on the particle: lever -a_i n
    tx = -a_i * (ny * fz - nz * fy) + mx
    ty = -a_i * (nz * fx - nx * fz) + my
    tz = -a_i * (nx * fy - ny * fx) + mz
    fb[t, i, 0] += fx
    fb[t, i, 1] += fy
    fb[t, i, 2] += fz
    tb[t, i, 0] += tx
    tb[t, i, 1] += ty
    tb[t, i, 2] += tz
    # the wall takes -F at the contact point and -M
    rx = cx - origin[w, 0]
    ry = cy - origin[w, 1]
    rz = cz - origin[w, 2]
    wfb[t, w, 0] -= fx
    wfb[t, w, 1] -= fy
    wfb[t, w, 2] -= fz
    wtb[t, w, 0] -= ry * fz - rz * fy + mx
    wtb[t, w, 1] -= rz * fx - rx * fz + my
    wtb[t, w, 2] -= rx * fy - ry * fx + mz
    return 1, fx, fy, fz, vx, vy, vz, new, dis


@njit(cache=True, inline="always")
def wall_contact(
    rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots, origin, bufs, t,
    dt, g_mag,
):  # fmt: skip
    """One particle-wall contact: history slot, contact law, accumulation (see module doc).

    ``geo`` = (nx, ny, nz, delta, cx, cy, cz): unit normal towards the particle, overlap (m),
    contact point (m); ``wmotion`` = wall velocity at the contact point (3, m/s) and wall
    angular velocity (3, rad/s); ``state`` the particle arrays; ``bufs`` = (fb, tb, wfb, wtb).

    Returns
    -------
    status : int
        0 no contact, 1 contact, -1 history slots full (the caller stops with advice).
    dissipated : float
        Energy dissipated in the contact this step, J.
    """
    status, _, _, _, _, _, _, _, dis = wall_contact_detail(
        rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots, origin, bufs,
        t, dt, g_mag,
    )  # fmt: skip
    return status, dis


@njit(cache=True, inline="always")
def plane_geometry(px, py, pz, nx, ny, nz, x, y, z, r):
    """Overlap (m) and contact point of a sphere with the plane through p with unit normal n.

    The plane bounds the half-space the normal points into; a sphere whose centre is more than
    one radius behind the plane has escaped and gets no force (returns a large negative overlap).
    """
    d = (x - px) * nx + (y - py) * ny + (z - pz) * nz
    if d <= -r:
        return -1e300, 0.0, 0.0, 0.0
    delta = r - d
    s = d + 0.5 * delta  # centre to the middle of the overlap
    return delta, x - s * nx, y - s * ny, z - s * nz


@njit(cache=True, inline="always")
def wall_velocity_at(walls, w, cx, cy, cz):
    """Velocity (m/s) of wall w at point c: v + omega x (c - origin)."""
    origin = walls[3]
    wvel = walls[5]
    womg = walls[6]
    rx = cx - origin[w, 0]
    ry = cy - origin[w, 1]
    rz = cz - origin[w, 2]
    return (
        wvel[w, 0] + womg[w, 1] * rz - womg[w, 2] * ry,
        wvel[w, 1] + womg[w, 2] * rx - womg[w, 0] * rz,
        wvel[w, 2] + womg[w, 0] * ry - womg[w, 1] * rx,
        womg[w, 0],
        womg[w, 1],
        womg[w, 2],
    )


@njit(cache=True)
def walls_chunk(
    rolling, cohesion, prm, walls, state, wall_hist, n_slots, bufs, t, lo, hi, dt, g_mag,
):  # fmt: skip
    """All wall contacts of particles lo .. hi - 1 into the buffers of chunk t.

    Returns (contacts, status, largest overlap ratio delta / r_i, energy dissipated in the
    contacts this step in J); status -1 on slot overflow.
    The loop over particles lives here (not in the caller) so that the arrays cross one call
    boundary per chunk, not one per particle.
    """
    kind, point, normal, origin, wmat = walls[0], walls[1], walls[2], walls[3], walls[4]
    pos, vel, omg, rad, mass, inertia, mat = state
    ncont = 0
    max_ovl = 0.0
    status = 0
    dis = 0.0
    for i in range(lo, hi):
        for w in range(kind.shape[0]):
            if kind[w] == PLANE:
                nx = normal[w, 0]
                ny = normal[w, 1]
                nz = normal[w, 2]
                delta, cx, cy, cz = plane_geometry(
                    point[w, 0], point[w, 1], point[w, 2], nx, ny, nz,
                    pos[i, 0], pos[i, 1], pos[i, 2], rad[i],
                )  # fmt: skip
                if delta <= -rad[i]:
                    continue
                wmotion = wall_velocity_at(walls, w, cx, cy, cz)
                st, de = wall_contact(
                    rolling, cohesion, prm[mat[i], wmat[w]], w, w * KEY_STRIDE, i,
                    (nx, ny, nz, delta, cx, cy, cz), wmotion, state, wall_hist, n_slots,
                    origin, bufs, t, dt, g_mag,
                )  # fmt: skip
                if st < 0:
                    status = -1
                    continue
                ncont += st
                dis += de
                if st > 0 and delta > max_ovl * rad[i]:
                    max_ovl = delta / rad[i]
            # kind == MESH walls are handled per chunk by solver._mesh_walls.mesh_walls_chunk
            # (contacts per (wall, feature) key through the same wall_contact as planes).
    return ncont, status, max_ovl, dis

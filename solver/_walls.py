"""Walls: kinds, the plane kernel and the generic wall-contact step shared by every wall kind.

A wall kind supplies geometry only: for a particle it yields contacts as (feature key, unit
normal towards the particle, overlap, contact point, wall velocity at the contact point). The
generic :func:`wall_contact` then finds the contact's history slot (keyed by wall index and
feature, e.g. a mesh triangle), calls the same :func:`screwdoe.solver._law.contact_law` as particle
pairs, and accumulates the particle's force/torque and the wall's force and torque about the
wall origin into the caller's thread-private buffers.

Every wall of a simulation, of any kind, is one row of :class:`Walls`; the triangles and
bins of the mesh walls come separately (``screwdoe.solver._mesh_kernels.MeshWalls``). Wall history
(:class:`WallHistory`): particle i owns rows i * S .. i * S + S - 1 (S slots per particle).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ._law import HIST_WIDTH, capped_overlap, contact_law_dissipation, interaction_range

PLANE = 0
MESH = 1  # triangle meshes: screwdoe.solver._mesh_kernels

Walls = namedtuple(
    "Walls",
    [
        "kind",  # (nw,) int64: PLANE or MESH
        "point",  # (nw, 3) float: a point on a plane (a mesh's origin), m
        "normal",  # (nw, 3) float: unit normal of a plane (zero for a mesh)
        "origin",  # (nw, 3) float: torque reference, m
        "material",  # (nw,) int64: material index
        "velocity",  # (nw, 3) float: translational velocity, m/s
        "angular_velocity",  # (nw, 3) float: about the origin, rad/s
        "force",  # (nw, 3) float: force of the particles on the wall at the last step, N
        "torque",  # (nw, 3) float: their torque about the origin, N m
    ],
)

WallHistory = namedtuple(
    "WallHistory",
    [
        "key",  # (n * S,) int64: wall * KEY_STRIDE + feature, -1 when the slot is free
        "hist",  # (n * S, HIST_WIDTH) float: the contact law's history of the slot
    ],
)


def no_walls() -> Walls:
    """An empty :class:`Walls` table."""
    z3 = np.zeros((0, 3))
    i0 = np.zeros(0, dtype=np.int64)
    return Walls(i0, z3, z3.copy(), z3.copy(), i0.copy(), z3.copy(), z3.copy(), z3.copy(),
                 z3.copy())  # fmt: skip


def append_wall(walls: Walls, kind: int, point, normal, origin, material: int) -> Walls:
    """``walls`` with one more row (at rest, no load); a new table, the old one is unchanged.

    Parameters
    ----------
    kind : int
        PLANE or MESH.
    point, normal, origin : (3,) float
        m, unit (zero for a mesh), m.
    material : int
        Material index.
    """
    row = {
        "kind": np.array([kind], dtype=np.int64),
        "point": np.asarray(point, dtype=float).reshape(1, 3),
        "normal": np.asarray(normal, dtype=float).reshape(1, 3),
        "origin": np.asarray(origin, dtype=float).reshape(1, 3),
        "material": np.array([material], dtype=np.int64),
    }
    return Walls(
        **{
            name: np.concatenate([getattr(walls, name), row.get(name, np.zeros((1, 3)))])
            for name in Walls._fields
        }
    )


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
    rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots, origin,
    bufs, t, dt, g_mag, cap_ratio,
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
    vel, omg, rad, mass, inertia = state.vel, state.omg, state.rad, state.mass, state.inertia
    wkey, whist = wall_hist.key, wall_hist.hist
    fb, tb, wfb, wtb = bufs.force, bufs.torque, bufs.wall_force, bufs.wall_torque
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
        rolling, cohesion, p, nx, ny, nz, capped_overlap(cap_ratio, delta, ri), ri, mi,
        i_eff, mi, vx, vy, vz, omg[i, 0] - wwx, omg[i, 1] - wwy, omg[i, 2] - wwz, whist, row,
        dt, g_mag,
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
    rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots, origin,
    bufs, t, dt, g_mag, cap_ratio,
):  # fmt: skip
    """One particle-wall contact: history slot, contact law, accumulation (see module doc).

    ``geo`` = (nx, ny, nz, delta, cx, cy, cz): unit normal towards the particle, overlap (m),
    contact point (m); ``wmotion`` = wall velocity at the contact point (3, m/s) and wall
    angular velocity (3, rad/s); ``state`` the ``ParticleState``; ``bufs`` the
    ``ForceBuffers`` (particle loads into rows of chunk t, wall loads into row t); the law sees
    an overlap of at most ``cap_ratio`` x r_i (``inf``: no cap).

    Returns
    -------
    status : int
        0 no contact, 1 contact, -1 history slots full (the caller stops with advice).
    dissipated : float
        Energy dissipated in the contact this step, J.
    """
    status, _, _, _, _, _, _, _, dis = wall_contact_detail(
        rolling, cohesion, p, w, key, i, geo, wmotion, state, wall_hist, n_slots,
        origin, bufs, t, dt, g_mag, cap_ratio,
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
    origin = walls.origin
    wvel = walls.velocity
    womg = walls.angular_velocity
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
    cap_ratio,
):  # fmt: skip
    """All wall contacts of particles lo .. hi - 1 into the buffers of chunk t.

    Returns (contacts, status, largest overlap ratio delta / r_i, energy dissipated in the
    contacts this step in J); status -1 on slot overflow.
    The loop over particles lives here (not in the caller) so that the arrays cross one call
    boundary per chunk, not one per particle.
    """
    kind, point, normal, origin, wmat = (
        walls.kind, walls.point, walls.normal, walls.origin, walls.material,
    )  # fmt: skip
    pos, rad, mat = state.pos, state.rad, state.mat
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
                    origin, bufs, t, dt, g_mag, cap_ratio,
                )  # fmt: skip
                if st < 0:
                    status = -1
                    continue
                ncont += st
                dis += de
                if st > 0 and delta > max_ovl * rad[i]:
                    max_ovl = delta / rad[i]
            # kind == MESH walls are handled per chunk by solver._mesh_kernels.mesh_walls_chunk
            # (contacts per (wall, feature) key through the same wall_contact as planes).
    return ncont, status, max_ovl, dis

"""Compiled kernels of the triangle-mesh walls: contacts, the meshes' rotation, overlaps.

Every mesh wall of a simulation is concatenated into one :class:`MeshWalls`: per-mesh frames,
bins and scratch rows (:class:`MeshSet`, global triangle ids, each mesh in its body frame), the
triangles of all meshes (``screwdoe.solver._triangles.MeshArrays``), a raw-contact buffer
(``screwdoe.solver._triangles.ContactBuffer``) and the per-thread triangle fields
(``solver._wall_fields.WallFieldBuffers``), so the compiled kernels have one signature whatever
the number of meshes. Parallel regions take its four flat parts as separate arguments (numba's
parfors take flat tuples only).

At every neighbour-list rebuild :func:`build_mesh_lists` lists, for each particle and mesh, the
triangles (and periodic images) within contact + ``list_skin`` of the rebuild's positions in the
mesh's body frame, found through the mesh's bins (built for that reach, never rebuilt under
rigid rotation). A list stays complete while the particle's displacement plus the mesh's rotation
times the largest axis distance stays below the margin (:func:`mesh_lists_expired`, checked
after every drift; the stepping loop then asks for a rebuild). Per step and chunk of particles,
:func:`mesh_walls_chunk` moves the centres of the particles with list entries into each mesh's
body frame (rotation about the mesh origin by its current angle), selects their contacts from
those entries with `solver._triangles.list_contacts_kernel` (one contact per touched feature; the
same contacts as the bins' cell walk of `contacts_kernel`), rotates normals back to the world
frame and feeds each contact to the same `solver._walls.wall_contact_detail` as planes (same
law, history slot keyed by (wall, triangle, feature)), with the wall velocity omega x r at the
contact point. A contact whose key changes (a sliding contact crossing a convex or shallow
concave edge) takes over the history of the vanished contact on a touching triangle.
Per-triangle work, impulse and moment (body frame) and contact counts go through
`solver._wall_fields.accumulate_wall_contact` into the thread-private rows of the field buffers
(chunk t writes row t only), reduced when the fields are read.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, prange

from ._law import HIST_WIDTH
from ._mesh_bins import MeshGrid, axis_rotation
from ._triangles import _closest_point_xyz, _touch, contacts_kernel, list_contacts_kernel
from ._wall_fields import accumulate_wall_contact
from ._walls import KEY_STRIDE, wall_contact_detail

#: key = wall * KEY_STRIDE + triangle * FEATURE_STRIDE + feature (features 0..6)
FEATURE_STRIDE = 8

MeshSet = namedtuple(
    "MeshSet",
    [
        "wall",  # (nm,) int64: wall index of mesh m
        "tri_lo",  # (nm + 1,) int64: global triangle ids of mesh m are tri_lo[m] .. tri_lo[m+1]-1
        "origin",  # (nm, 3) float: rotation centre, m
        "axis",  # (nm, 3) float: unit rotation axis
        "angle",  # (nm,) float: current rotation angle, rad
        "rot",  # (nm, 3, 3) float: body -> world rotation
        "moving",  # (nm,) int64: 1 if the mesh rotates
        "omega",  # (nm,) float: current angular speed about the axis, rad/s
        "omega_table",  # (rows, nm) float: speeds at t0 + k dt of this call (rows 0: constant)
        "grid_lo",  # (nm, 3) float, m
        "grid_h",  # (nm,) float: cell size, m
        "grid_dims",  # (nm, 3) int64
        "cell_off",  # (nm + 1,) int64: mesh m's cell_ptr is cell_ptr[cell_off[m]:cell_off[m+1]]
        "cell_ptr",  # (sum(ncell + 1),) int64: absolute offsets into cell_tri
        "cell_tri",  # (k,) int64: global triangle ids
        "reach",  # (nm,) float, m
        "paxis",  # (nm,) int64: periodic axis or -1
        "plo",  # (nm,) float, m
        "phi",  # (nm,) float, m
        "n_chunks",  # (1,) int64: thread chunks the scratch rows are split into
        "body_pos",  # (T * MESH_BLOCK, 3) float scratch: centres in a mesh's body frame, m
        "block_rad",  # (T * MESH_BLOCK,) float scratch: their radii, m
        "block_idx",  # (T * MESH_BLOCK,) int64 scratch: their particle indices
        "counts",  # (T * MESH_BLOCK,) int64 scratch
        "block_lo",  # (T * MESH_BLOCK,) int64 scratch: first list entry of each row
        "block_hi",  # (T * MESH_BLOCK,) int64 scratch: one past its last list entry
        "capacity",  # (1,) int64: raw-contact slots per particle
        "contact_range",  # (1,) float: largest cohesive interaction range (gap), m
        # neighbour lists (build_mesh_lists): the triangles within reach of each particle
        "list_ptr",  # (n * nm + 1,) int64: particle i's entries for mesh m are
        # list_ptr[i * nm + m] .. list_ptr[i * nm + m + 1] - 1
        "list_tri",  # (k,) int64: global triangle ids
        "list_shift",  # (k,) int64: periodic image of the entry, in whole periods
        "list_n",  # (1,) int64: particles the lists were built for (-1: none built)
        "list_angle",  # (nm,) float: each mesh's angle when they were built, rad
        "list_skin",  # (1,) float: the lists' distance margin beyond contact, m
        "list_rho",  # (nm,) float: largest distance from the axis of a listed centre, m
    ],
)

MeshWalls = namedtuple(
    "MeshWalls",
    [
        "meshes",  # MeshSet: frames, bins and scratch rows of every mesh
        "triangles",  # MeshArrays of all meshes, global ids
        "hits",  # ContactBuffer (T * MESH_BLOCK * capacity) scratch
        "fields",  # WallFieldBuffers (T, nt): per-thread per-triangle accumulators
    ],
)


@njit(cache=True)
def _stale_or_current(wkey, base, n_slots, w, out, s0, count):
    """Mark slots of wall w whose key is not among the current contacts (returns a bit mask)."""
    mask = 0
    lo = w * KEY_STRIDE
    hi = lo + KEY_STRIDE
    for s in range(n_slots):
        k = wkey[base + s]
        if k < lo or k >= hi:
            continue
        found = False
        for j in range(s0, s0 + count):
            if lo + out.key_triangle[j] * FEATURE_STRIDE + out.key_feature[j] == k:
                found = True
                break
        if not found:
            mask |= 1 << s
    return mask


@njit(cache=True)
def _mesh_grid(ms, m):
    c0 = ms.cell_off[m]
    c1 = ms.cell_off[m + 1]
    return MeshGrid(
        ms.grid_lo[m], ms.grid_h[m], ms.grid_dims[m], ms.cell_ptr[c0:c1], ms.cell_tri,
        ms.reach[m], ms.paxis[m], ms.plo[m], ms.phi[m],
    )  # fmt: skip


@njit(cache=True)
def _block_to_body(ms, m, pos, rad, b0, b1, s_lo):
    """Centres b0 .. b1 - 1 in mesh m's body frame that fall inside its grid box, compacted
    into scratch rows s_lo onwards (``block_idx`` maps a row to its particle). Returns the
    number of rows."""
    ox, oy, oz = ms.origin[m, 0], ms.origin[m, 1], ms.origin[m, 2]
    rot = ms.rot[m]
    body = ms.body_pos
    moving = ms.moving[m] != 0
    h = ms.grid_h[m]
    lx, ly, lz = ms.grid_lo[m, 0], ms.grid_lo[m, 1], ms.grid_lo[m, 2]
    hx = lx + h * ms.grid_dims[m, 0]
    hy = ly + h * ms.grid_dims[m, 1]
    hz = lz + h * ms.grid_dims[m, 2]
    axis = ms.paxis[m]
    r = s_lo
    for i in range(b0, b1):
        x, y, z = _to_body(ms, m, rot, moving, ox, oy, oz, pos[i, 0], pos[i, 1], pos[i, 2])
        # the grid box test; along a periodic axis the images are looked up by the kernel
        out = (axis != 0 and (x < lx or x >= hx)) or (axis != 1 and (y < ly or y >= hy))
        if out or (axis != 2 and (z < lz or z >= hz)):
            continue
        body[r, 0] = x
        body[r, 1] = y
        body[r, 2] = z
        ms.block_rad[r] = rad[i] + ms.contact_range[0]  # cohesion acts across a small gap
        ms.block_idx[r] = i
        r += 1
    return r - s_lo


@njit(cache=True, inline="always")
def _to_body(ms, m, rot, moving, ox, oy, oz, px, py, pz):
    """World point (px, py, pz) in mesh m's body frame (rot: its body -> world rotation)."""
    if not moving:
        return px, py, pz
    dx, dy, dz = px - ox, py - oy, pz - oz
    x = ox + rot[0, 0] * dx + rot[1, 0] * dy + rot[2, 0] * dz
    y = oy + rot[0, 1] * dx + rot[1, 1] * dy + rot[2, 1] * dz
    z = oz + rot[0, 2] * dx + rot[1, 2] * dy + rot[2, 2] * dz
    return x, y, z


@njit(cache=True)
def _listed_to_body(ms, m, pos, rad, b0, b1, s_lo):
    """As `_block_to_body` for the particles b0 .. b1 - 1 that have neighbour-list entries for
    mesh m; ``block_lo`` / ``block_hi`` get each row's entries. Returns the number of rows."""
    ox, oy, oz = ms.origin[m, 0], ms.origin[m, 1], ms.origin[m, 2]
    rot = ms.rot[m]
    moving = ms.moving[m] != 0
    nm = ms.wall.shape[0]
    ptr = ms.list_ptr
    body = ms.body_pos
    r = s_lo
    for i in range(b0, b1):
        e0 = ptr[i * nm + m]
        e1 = ptr[i * nm + m + 1]
        if e0 == e1:
            continue
        x, y, z = _to_body(ms, m, rot, moving, ox, oy, oz, pos[i, 0], pos[i, 1], pos[i, 2])
        body[r, 0] = x
        body[r, 1] = y
        body[r, 2] = z
        ms.block_rad[r] = rad[i] + ms.contact_range[0]  # cohesion acts across a small gap
        ms.block_idx[r] = i
        ms.block_lo[r] = e0
        ms.block_hi[r] = e1
        r += 1
    return r - s_lo


@njit(cache=True, parallel=True)
def _list_pass(ms, mesh, pos, rad, bounds, counts, buf_tri, buf_shift, buf_cap, used, wkey,
               whist, n_slots):  # fmt: skip
    """The entries of `build_mesh_lists`, one prange chunk of particles per thread: chunk t
    (particles bounds[t] .. bounds[t + 1] - 1, every mesh in turn) writes them in particle-major
    order into its own rows t * buf_cap onwards of buf_tri / buf_shift, each particle's count per
    mesh into counts[i * nm + m] and the rows it used into used[t] (-1 when buf_cap was too
    small). An entry is a triangle (and periodic image) whose closest point lies within rad +
    contact range + ``ms.list_skin`` of the centre, found by walking the centre's grid cell of
    each image in the order `contacts_kernel` walks them. A particle with no entry for a mesh
    has its wall history slots of that mesh's wall freed: it touches none of its triangles until
    the lists are built again."""
    nm = ms.wall.shape[0]
    corners = mesh.corners
    normals = mesh.normals
    bound = mesh.bound
    cell_ptr_all = ms.cell_ptr
    cell_tri = ms.cell_tri
    extra = ms.contact_range[0] + ms.list_skin[0]
    for t in prange(bounds.shape[0] - 1):
        at = t * buf_cap
        stop = at + buf_cap
        full = False
        for i in range(bounds[t], bounds[t + 1]):
            for m in range(nm):
                ox, oy, oz = ms.origin[m, 0], ms.origin[m, 1], ms.origin[m, 2]
                moving = ms.moving[m] != 0
                cx0, cy0, cz0 = _to_body(ms, m, ms.rot[m], moving, ox, oy, oz,
                                         pos[i, 0], pos[i, 1], pos[i, 2])  # fmt: skip
                radius = rad[i] + extra
                count = 0
                inv_h = 1.0 / ms.grid_h[m]
                lo = ms.grid_lo[m]
                dims = ms.grid_dims[m]
                c0 = ms.cell_off[m]
                axis = ms.paxis[m]
                period = ms.phi[m] - ms.plo[m]
                n_images = 1 if axis < 0 else 3
                first = 0
                if axis >= 0:
                    c_axis = cx0 if axis == 0 else (cy0 if axis == 1 else cz0)
                    first = -int(np.floor((c_axis - ms.plo[m]) / period)) - 1
                for k in range(n_images):
                    image = first + k if n_images == 3 else 0
                    shift = image * period if n_images == 3 else 0.0
                    px = cx0 + (shift if axis == 0 else 0.0)
                    py = cy0 + (shift if axis == 1 else 0.0)
                    pz = cz0 + (shift if axis == 2 else 0.0)
                    ix = int(np.floor((px - lo[0]) * inv_h))
                    iy = int(np.floor((py - lo[1]) * inv_h))
                    iz = int(np.floor((pz - lo[2]) * inv_h))
                    if min(ix, iy, iz) < 0 or ix >= dims[0] or iy >= dims[1] or iz >= dims[2]:
                        continue
                    cell = c0 + (ix * dims[1] + iy) * dims[2] + iz
                    for s in range(cell_ptr_all[cell], cell_ptr_all[cell + 1]):
                        tri = cell_tri[s]
                        nx, ny, nz = normals[tri, 0], normals[tri, 1], normals[tri, 2]
                        ax, ay, az = corners[tri, 0, 0], corners[tri, 0, 1], corners[tri, 0, 2]
                        if abs((px - ax) * nx + (py - ay) * ny + (pz - az) * nz) >= radius:
                            continue
                        bx, by, bz = px - bound[tri, 0], py - bound[tri, 1], pz - bound[tri, 2]
                        far = radius + bound[tri, 3]
                        if bx * bx + by * by + bz * bz >= far * far:
                            continue
                        qx, qy, qz, _ = _closest_point_xyz(
                            px, py, pz, ax, ay, az,
                            corners[tri, 1, 0], corners[tri, 1, 1], corners[tri, 1, 2],
                            corners[tri, 2, 0], corners[tri, 2, 1], corners[tri, 2, 2],
                            nx, ny, nz, 0.0,
                        )  # fmt: skip
                        dx, dy, dz = px - qx, py - qy, pz - qz
                        if dx * dx + dy * dy + dz * dz >= radius * radius:
                            continue
                        if at + count < stop:
                            buf_tri[at + count] = tri
                            buf_shift[at + count] = image
                        else:
                            full = True
                        count += 1
                counts[i * nm + m] = count
                at += count
                if count == 0:
                    base = i * n_slots
                    lo_key = ms.wall[m] * KEY_STRIDE
                    for s in range(n_slots):
                        key = wkey[base + s]
                        if key >= lo_key and key < lo_key + KEY_STRIDE:
                            wkey[base + s] = -1
                            for c in range(HIST_WIDTH):
                                whist[base + s, c] = 0.0
        used[t] = -1 if full else at - t * buf_cap


def build_mesh_lists(ms, mesh, xref, rad, wkey, whist, n_slots, capacity):
    """The meshes' neighbour lists for centres ``xref`` (n, 3) (the positions the neighbour
    list's displacement is measured from) at the meshes' current angles: (a new `MeshSet` with
    list_ptr, list_tri, list_shift, list_n and list_angle set, its number of entries). Every
    triangle a particle can touch while `mesh_lists_expired` is False is in its list. Wall
    history slots of particles with no entry for a mesh are freed. ``capacity`` is the entries
    one thread's chunk may hold at first (the last build's total is a good guess); a chunk that
    needs more is built again with room for it."""
    n = xref.shape[0]
    nm = ms.wall.shape[0]
    chunks = max(1, min(int(ms.n_chunks[0]), n))
    bounds = np.linspace(0, n, chunks + 1).round().astype(np.int64)
    counts = np.zeros(n * nm, np.int64)
    used = np.zeros(chunks, np.int64)
    cap = max(int(capacity), 1024)
    while True:
        buf_tri = np.empty(chunks * cap, np.int64)
        buf_shift = np.empty(chunks * cap, np.int64)
        _list_pass(ms, mesh, xref, rad, bounds, counts, buf_tri, buf_shift, cap, used, wkey,
                   whist, n_slots)  # fmt: skip
        if (used >= 0).all():
            break
        # the counts are complete even where the rows ran out: room for the largest chunk
        cap = max(int(counts[bounds[t] * nm : bounds[t + 1] * nm].sum()) for t in range(chunks))
    ptr = np.zeros(n * nm + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    keep = np.concatenate([np.arange(t * cap, t * cap + used[t]) for t in range(chunks)])
    out = ms._replace(list_ptr=ptr, list_tri=buf_tri[keep], list_shift=buf_shift[keep])
    out.list_n[0] = n
    out.list_angle[:] = ms.angle
    return out, int(ptr[-1])


@njit(cache=True)
def mesh_lists_expired(ms, disp2_max):
    """True when a particle may have come within contact of a triangle missing from its list:
    its body-frame displacement since the build, at most the world displacement (``disp2_max``,
    the largest squared one, m2) plus the mesh's rotation since then times ``list_rho``, may
    have reached ``list_skin``."""
    nm = ms.wall.shape[0]
    if nm == 0:
        return False
    d = np.sqrt(disp2_max)
    skin = ms.list_skin[0]
    for m in range(nm):
        turn = abs(ms.angle[m] - ms.list_angle[m]) if ms.moving[m] != 0 else 0.0
        if d + turn * ms.list_rho[m] >= skin:
            return True
    return False


@njit(cache=True)
def mesh_walls_chunk(rolling, cohesion, prm, walls, ms, mesh, out, fields, state,
                     wall_hist, n_slots, bufs, t, lo, hi, dt, g_mag, cap_ratio):  # fmt: skip
    """All mesh-wall contacts of particles lo .. hi - 1 into the buffers of chunk t.

    ``ms``, ``mesh``, ``out``, ``fields`` are the four parts of :class:`MeshWalls`; ``walls``
    the ``screwdoe.solver._walls.Walls`` table, ``state`` the ``ParticleState``, ``wall_hist`` the
    ``WallHistory`` and ``bufs`` the ``ForceBuffers`` of the engine; ``cap_ratio`` as in
    ``screwdoe.solver._walls.wall_contact``.

    Particles go through in blocks of ``config.MESH_BLOCK`` (scratch rows t * MESH_BLOCK
    onwards belong to chunk t). Returns (contacts, status, largest overlap ratio, energy
    dissipated in the contacts this step in J); status -1 when wall history slots overflow, -2
    when the raw-contact capacity per particle overflows.
    """
    wmat = walls.material
    origin_w = walls.origin
    wvel = walls.velocity
    womg = walls.angular_velocity
    pos = state.pos
    rad = state.rad
    mat = state.mat
    wkey, whist = wall_hist.key, wall_hist.hist
    nm = ms.wall.shape[0]
    counts = ms.counts
    cap = ms.capacity[0]
    block = ms.body_pos.shape[0] // max(ms.n_chunks[0], 1)
    wtb = bufs.wall_torque
    ncont = 0
    status = 0
    max_ovl = 0.0
    dis = 0.0
    s_lo = t * block
    for m in range(nm):
        w = ms.wall[m]
        grid = _mesh_grid(ms, m)
        rot = ms.rot[m]
        moving = ms.moving[m] != 0
        base_key = w * KEY_STRIDE
        wx, wy, wz = womg[w, 0], womg[w, 1], womg[w, 2]
        for b0 in range(lo, hi, block):
            b1 = min(hi, b0 + block)
            rows = _listed_to_body(ms, m, pos, rad, b0, b1, s_lo)
            list_contacts_kernel(ms.body_pos, ms.block_rad, s_lo, s_lo + rows, grid, mesh, out,
                                 cap, counts, ms.block_lo, ms.block_hi, ms.list_tri,
                                 ms.list_shift)  # fmt: skip
            for r in range(s_lo, s_lo + rows):
                i = ms.block_idx[r]
                count = counts[r]
                if count < 0:
                    status = -2
                    continue
                base = i * n_slots
                j0 = r * cap
                stale = _stale_or_current(wkey, base, n_slots, w, out, j0, count)
                if count == 0 and stale == 0:
                    continue
                ri = rad[i]
                p = prm[mat[i], wmat[w]]
                for j in range(j0, j0 + count):
                    key = base_key + out.key_triangle[j] * FEATURE_STRIDE + out.key_feature[j]
                    tri = out.triangle[j]
                    if stale != 0:
                        # a new key takes over the history of a vanished contact on a
                        # touching triangle (a sliding contact crossing an edge)
                        known = False
                        for s in range(n_slots):
                            if wkey[base + s] == key:
                                known = True
                                break
                        if not known:
                            for s in range(n_slots):
                                if stale & (1 << s):
                                    old_tri = (wkey[base + s] - base_key) // FEATURE_STRIDE
                                    if _touch(mesh.patch, mesh.vertex_canon, mesh.faces,
                                              old_tri, tri):  # fmt: skip
                                        wkey[base + s] = key
                                        stale &= ~(1 << s)
                                        break
                    ux, uy, uz = out.normal[j, 0], out.normal[j, 1], out.normal[j, 2]
                    if moving:
                        nx = rot[0, 0] * ux + rot[0, 1] * uy + rot[0, 2] * uz
                        ny = rot[1, 0] * ux + rot[1, 1] * uy + rot[1, 2] * uz
                        nz = rot[2, 0] * ux + rot[2, 1] * uy + rot[2, 2] * uz
                    else:
                        nx, ny, nz = ux, uy, uz
                    delta = out.overlap[j] - ms.contact_range[0]
                    s_c = ri - 0.5 * delta  # centre to the middle of the overlap
                    cx = pos[i, 0] - s_c * nx
                    cy = pos[i, 1] - s_c * ny
                    cz = pos[i, 2] - s_c * nz
                    rx = cx - origin_w[w, 0]
                    ry = cy - origin_w[w, 1]
                    rz = cz - origin_w[w, 2]
                    wmotion = (
                        wvel[w, 0] + wy * rz - wz * ry,
                        wvel[w, 1] + wz * rx - wx * rz,
                        wvel[w, 2] + wx * ry - wy * rx,
                        wx,
                        wy,
                        wz,
                    )
                    # the wall's torque before the contact: its increment is this contact's
                    # moment on the wall (force moment and rolling moment, about the origin)
                    m0x, m0y, m0z = wtb[t, w, 0], wtb[t, w, 1], wtb[t, w, 2]
                    st, fx, fy, fz, vx, vy, vz, new, de = wall_contact_detail(
                        rolling, cohesion, p, w, key, i, (nx, ny, nz, delta, cx, cy, cz),
                        wmotion, state, wall_hist, n_slots, origin_w, bufs, t, dt, g_mag,
                        cap_ratio,
                    )  # fmt: skip
                    if st < 0:
                        status = -1
                        continue
                    if st == 0:
                        continue
                    ncont += 1
                    dis += de
                    if delta > max_ovl * ri:
                        max_ovl = delta / ri
                    # the contact's moment on the wall: the increment of the wall's torque
                    dm = (wtb[t, w, 0] - m0x, wtb[t, w, 1] - m0y, wtb[t, w, 2] - m0z)
                    accumulate_wall_contact(fields, t, tri, (nx, ny, nz), (-fx, -fy, -fz),
                                            (vx, vy, vz), dm, rot, dt, new)  # fmt: skip
                if stale != 0:
                    for s in range(n_slots):
                        if stale & (1 << s):
                            wkey[base + s] = -1
                            for k in range(HIST_WIDTH):
                                whist[base + s, k] = 0.0
    return ncont, status, max_ovl, dis


@njit(cache=True)
def advance_meshes(walls, ms, s, dt):
    """Rotate every moving mesh of the `MeshSet` ``ms`` by one step (step s of the current
    call) and set its omega, also in the ``walls`` table."""
    womg = walls.angular_velocity
    table = ms.omega_table
    for m in range(ms.wall.shape[0]):
        if ms.moving[m] == 0:
            continue
        if table.shape[0] > 0:
            k = min(s, table.shape[0] - 2)
            w0 = table[k, m]
            w1 = table[k + 1, m]
            ms.angle[m] += 0.5 * (w0 + w1) * dt
            ms.omega[m] = w1
        else:
            ms.angle[m] += ms.omega[m] * dt
        axis_rotation(ms.axis[m], ms.angle[m], ms.rot[m])
        w = ms.wall[m]
        for a in range(3):
            womg[w, a] = ms.omega[m] * ms.axis[m, a]


@njit(cache=True)
def mesh_overlap_ratios(mesh_walls, pos, rad, best):
    """Largest mesh-wall overlap / radius of each particle into best (n,) (no forces)."""
    ms = mesh_walls.meshes
    block = ms.body_pos.shape[0] // max(ms.n_chunks[0], 1)
    cap = ms.capacity[0]
    n = pos.shape[0]
    for m in range(ms.wall.shape[0]):
        grid = _mesh_grid(ms, m)
        for b0 in range(0, n, block):
            b1 = min(n, b0 + block)
            rows = _block_to_body(ms, m, pos, rad, b0, b1, 0)
            contacts_kernel(ms.body_pos, ms.block_rad, 0, rows, grid, mesh_walls.triangles,
                            mesh_walls.hits, cap, ms.counts)  # fmt: skip
            for r in range(rows):
                i = ms.block_idx[r]
                for j in range(r * cap, r * cap + max(ms.counts[r], 0)):
                    ratio = (mesh_walls.hits.overlap[j] - ms.contact_range[0]) / rad[i]
                    if ratio > best[i]:
                        best[i] = ratio

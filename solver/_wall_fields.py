"""Per-triangle wall fields over an averaging window: work, shear intensity, wear, mean force.

The engine's mesh-contact kernel (`screwdoe.solver._mesh_kernels.mesh_walls_chunk`) calls
`accumulate_wall_contact` once per particle-triangle contact and step, into per-thread buffers
(no write races under prange: each thread owns a row); `reduce_wall_field_buffers` sums the
rows. At the end of a window `wall_fields_frame` turns the totals into the table the studies
report, and `nodal_forces` spreads each triangle's mean force over its vertices for structural
analysis (Rocky's boundary collision statistics).

Definitions (seed 004, section 2.1):
- shear_work  W_s = sum over contacts and steps of |F_t . v_rel| dt, J (the work of the
  tangential contact force, F_t, against the particle's sliding relative to the wall);
- normal_work W_n = sum of |F_n . v_rel| dt, J (same with the normal force; loading and
  unloading both count);
- shear intensity I = W_s / (A_T * window), W/m2 (seed 004 eq. 4);
- mean force F_T = sum of impulses / window, N (seed 004 eq. 5), the impulse of a step being
  (F_n + F_t) dt, the force the particle exerts on the wall;
- Archard wear volume V = k W_s / H, m3 (seed 003 eq. 12), k dimensionless, H hardness in Pa;
  defaults are the steel values of screwdoe.solver.materials (k = 7e-3 and H = 186 kgf/mm2 for mild
  steel on mild steel, Archard & Hirst 1956); they are not calibrated for any bulk material.
Forces and velocities are taken in whatever frame the engine passes; for a rotating wall pass
body-frame vectors so the mean force stays attached to the triangle it acts on.
"""

from __future__ import annotations

from collections import namedtuple
from pathlib import Path

import numpy as np
from numba import njit

from screwdoe.solver.materials import STEEL_ARCHARD_WEAR_COEFFICIENT, STEEL_HARDNESS

WallFieldBuffers = namedtuple(
    "WallFieldBuffers",
    [
        "normal_work",  # (n_threads, nt) float, J
        "shear_work",  # (n_threads, nt) float, J
        "impulse",  # (n_threads, nt, 3) float, N s (on the wall)
        "moment",  # (n_threads, nt, 3) float, N m s (on the wall, about the wall's origin)
        "contacts",  # (n_threads, nt) int: contacts that began in the window
        "contact_time",  # (n_threads, nt) float: contact-seconds in the window
    ],
)

FIELD_COLUMNS = (
    "area",
    "normal_work",
    "shear_work",
    "shear_intensity",
    "archard_wear",
    "archard_depth",
    "contacts",
    "contact_time",
    "mean_force_x",
    "mean_force_y",
    "mean_force_z",
    "mean_moment_x",
    "mean_moment_y",
    "mean_moment_z",
)


def new_wall_field_buffers(n_triangles: int, n_threads: int = 1) -> WallFieldBuffers:
    """Zeroed per-thread accumulators for a mesh of `n_triangles`.

    Parameters
    ----------
    n_triangles : int
        Triangles of the wall mesh (> 0).
    n_threads : int
        Rows, one per thread that accumulates concurrently (> 0); use
        numba.config.NUMBA_NUM_THREADS and numba.get_thread_id() in prange kernels.

    Returns
    -------
    WallFieldBuffers
    """
    if int(n_triangles) <= 0:
        raise ValueError(f"n_triangles must be > 0, got {n_triangles}")
    if int(n_threads) <= 0:
        raise ValueError(f"n_threads must be > 0, got {n_threads}")
    m, nt = int(n_threads), int(n_triangles)
    return WallFieldBuffers(
        np.zeros((m, nt)),
        np.zeros((m, nt)),
        np.zeros((m, nt, 3)),
        np.zeros((m, nt, 3)),
        np.zeros((m, nt), np.int64),
        np.zeros((m, nt)),
    )


@njit(cache=True)
def accumulate_wall_contact(buffers, thread, triangle, normal, force, relative_velocity, moment,
                            rotation, dt, is_new):  # fmt: skip
    """Add one contact's step to the fields of `triangle` in row `thread`.

    Vectors are (3,) arrays or 3-tuples in the world frame; the impulse and the moment are
    stored in the wall's body frame (``rotation`` maps body to world vectors; the identity for
    a static wall), so that they stay attached to the triangle they act on.

    Parameters
    ----------
    buffers : WallFieldBuffers
    thread : int
        Row of the caller's thread.
    triangle : int
        Triangle holding the contact point.
    normal : (3,) float
        Unit contact normal (either sense).
    force : (3,) float
        Contact force on the wall, N; its part along ``normal`` does the normal work, the rest
        the shear work.
    relative_velocity : (3,) float
        Velocity of the particle's surface at the contact point relative to the wall, m/s.
    moment : (3,) float
        Moment of the contact on the wall about the wall's origin (force moment and rolling
        moment), N m.
    rotation : (3, 3) float
        Body -> world rotation of the wall.
    dt : float
        Time step, s.
    is_new : bool
        True on the first step of this contact (counts one contact in the window).
    """
    nx, ny, nz = normal[0], normal[1], normal[2]
    fx, fy, fz = force[0], force[1], force[2]
    vx, vy, vz = relative_velocity[0], relative_velocity[1], relative_velocity[2]
    # work terms |F . v_rel| dt split into normal and tangential parts
    fn = fx * nx + fy * ny + fz * nz
    ftx, fty, ftz = fx - fn * nx, fy - fn * ny, fz - fn * nz
    pn = fn * (vx * nx + vy * ny + vz * nz)
    pt = ftx * vx + fty * vy + ftz * vz
    buffers.normal_work[thread, triangle] += abs(pn) * dt
    buffers.shear_work[thread, triangle] += abs(pt) * dt
    r = rotation
    for d in range(3):
        fb = r[0, d] * fx + r[1, d] * fy + r[2, d] * fz
        mb = r[0, d] * moment[0] + r[1, d] * moment[1] + r[2, d] * moment[2]
        buffers.impulse[thread, triangle, d] += fb * dt
        buffers.moment[thread, triangle, d] += mb * dt
    buffers.contact_time[thread, triangle] += dt
    if is_new:
        buffers.contacts[thread, triangle] += 1


@njit(cache=True)
def reduce_wall_field_buffers(buffers, totals):
    """Sum the thread rows of `buffers` into row 0 of `totals` (a one-row WallFieldBuffers)."""
    n_threads, nt = buffers.shear_work.shape
    for t in range(nt):
        wn = 0.0
        ws = 0.0
        ix = 0.0
        iy = 0.0
        iz = 0.0
        mx = 0.0
        my = 0.0
        mz = 0.0
        ct = 0.0
        nc = 0
        for k in range(n_threads):
            wn += buffers.normal_work[k, t]
            ws += buffers.shear_work[k, t]
            ix += buffers.impulse[k, t, 0]
            iy += buffers.impulse[k, t, 1]
            iz += buffers.impulse[k, t, 2]
            mx += buffers.moment[k, t, 0]
            my += buffers.moment[k, t, 1]
            mz += buffers.moment[k, t, 2]
            ct += buffers.contact_time[k, t]
            nc += buffers.contacts[k, t]
        totals.normal_work[0, t] = wn
        totals.shear_work[0, t] = ws
        totals.impulse[0, t, 0] = ix
        totals.impulse[0, t, 1] = iy
        totals.impulse[0, t, 2] = iz
        totals.moment[0, t, 0] = mx
        totals.moment[0, t, 1] = my
        totals.moment[0, t, 2] = mz
        totals.contact_time[0, t] = ct
        totals.contacts[0, t] = nc


def reset_wall_field_buffers(buffers: WallFieldBuffers) -> None:
    """Zero every accumulator (start a new averaging window)."""
    for array in buffers:
        array.fill(0)


def _reduced(buffers: WallFieldBuffers) -> WallFieldBuffers:
    if not isinstance(buffers, WallFieldBuffers):
        raise ValueError(f"buffers must be WallFieldBuffers, got {type(buffers).__name__}")
    totals = new_wall_field_buffers(buffers.shear_work.shape[1], 1)
    reduce_wall_field_buffers(buffers, totals)
    return totals


def wall_fields_frame(
    areas,
    buffers: WallFieldBuffers,
    window: float,
    *,
    wear_coefficient: float = STEEL_ARCHARD_WEAR_COEFFICIENT,
    hardness: float = STEEL_HARDNESS,
):
    """Per-triangle wall fields of one averaging window.

    Parameters
    ----------
    areas : (nt,) float
        Triangle areas, m2 (> 0).
    buffers : WallFieldBuffers
        Accumulated over the window (any number of thread rows).
    window : float
        Length of the averaging window, s (> 0).
    wear_coefficient : float
        Dimensionless Archard k of the wall material (> 0).
    hardness : float
        Wall hardness H, Pa (> 0).

    Returns
    -------
    pandas.DataFrame
        Index `triangle`; columns area (m2), normal_work (J), shear_work (J),
        shear_intensity (W/m2, seed 004 eq. 4), archard_wear (m3), archard_depth (m, volume
        over area), contacts (count of contacts begun), contact_time (s), mean_force_x/y/z
        (N, seed 004 eq. 5), mean_moment_x/y/z (N m, about the wall's origin).

    Raises
    ------
    ValueError
        Non-positive window, areas, k or H; areas not matching the buffers.
    """
    import pandas as pd

    totals = _reduced(buffers)
    nt = totals.shear_work.shape[1]
    area = np.asarray(areas, dtype=np.float64).reshape(-1)
    if area.shape != (nt,):
        raise ValueError(f"areas must have shape ({nt},) like the buffers, got {area.shape}")
    if not np.all(area > 0):
        t = int(np.flatnonzero(~(area > 0))[0])
        raise ValueError(f"areas must be > 0, got {area[t]} for triangle {t}")
    for name, value in (("window", window), ("wear_coefficient", wear_coefficient),
                        ("hardness", hardness)):  # fmt: skip
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be > 0, got {value}")
    shear = totals.shear_work[0]
    wear = wear_coefficient * shear / hardness
    mean_force = totals.impulse[0] / window
    mean_moment = totals.moment[0] / window
    return pd.DataFrame(
        {
            "area": area,
            "normal_work": totals.normal_work[0],
            "shear_work": shear,
            "shear_intensity": shear / (area * window),
            "archard_wear": wear,
            "archard_depth": wear / area,
            "contacts": totals.contacts[0],
            "contact_time": totals.contact_time[0],
            "mean_force_x": mean_force[:, 0],
            "mean_force_y": mean_force[:, 1],
            "mean_force_z": mean_force[:, 2],
            "mean_moment_x": mean_moment[:, 0],
            "mean_moment_y": mean_moment[:, 1],
            "mean_moment_z": mean_moment[:, 2],
        }
    ).rename_axis("triangle")


def nodal_forces(vertices, faces, mean_force):
    """Each triangle's mean force split evenly over its three vertices, summed per vertex.

    Parameters
    ----------
    vertices : (nv, 3) float
        Mesh vertices, m (the frame the forces were accumulated in).
    faces : (nt, 3) int
    mean_force : (nt, 3) float
        Mean force per triangle, N (columns mean_force_x/y/z of `wall_fields_frame`).

    Returns
    -------
    pandas.DataFrame
        Index `vertex`; columns x, y, z (m) and fx, fy, fz (N). Column sums equal the total
        mean force on the mesh.

    Raises
    ------
    ValueError
        Shapes that do not match or face indices out of range.
    """
    import pandas as pd

    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    force = np.asarray(mean_force, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if force.shape != (len(f), 3):
        raise ValueError(f"mean_force must have shape ({len(f)}, 3), got {force.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"faces must index vertices 0..{len(v) - 1}, got {f.min()}..{f.max()}")
    nodal = np.zeros((len(v), 3))
    for k in range(3):
        np.add.at(nodal, f[:, k], force / 3.0)
    return pd.DataFrame(
        {
            "x": v[:, 0],
            "y": v[:, 1],
            "z": v[:, 2],
            "fx": nodal[:, 0],
            "fy": nodal[:, 1],
            "fz": nodal[:, 2],
        }
    ).rename_axis("vertex")


def write_nodal_forces_csv(path, vertices, faces, mean_force) -> Path:
    """Write `nodal_forces(...)` to a CSV file (header: vertex,x,y,z,fx,fy,fz); return the path."""
    path = Path(path)
    nodal_forces(vertices, faces, mean_force).to_csv(path, float_format="%.17g")
    return path

"""Triangle-mesh walls of a :class:`solver.Simulation`: the meshes and their per-triangle fields.

:class:`Meshes` is the component the simulation owns: one record per mesh wall (topology,
rotation axis and speed, wear parameters, bins in the body frame, current angle), the kernel
data it assembles from them (``solver._mesh_kernels.MeshWalls``: reassembled only when meshes,
the thread count or the particle reach change), the meshes' neighbour lists (built at every
neighbour-list rebuild), the per-thread field buffers with their averaging windows, and the mesh
files of the VTK output. The simulation hands it what it needs
at each hook (particle radii, time, thread count, the wall table whose angular velocities it
sets); it reads nothing of the simulation itself. The compiled kernels are in
``screwdoe.solver._mesh_kernels``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from . import config
from ._mesh_bins import MeshBins, axis_rotation
from ._mesh_kernels import MeshSet, MeshWalls, build_mesh_lists, mesh_overlap_ratios
from ._triangles import MeshArrays, MeshTopology, new_contact_buffer
from ._wall_fields import WallFieldBuffers, new_wall_field_buffers, wall_fields_frame


def _empty_mesh_arrays() -> MeshArrays:
    i1 = np.zeros(0, np.int64)
    return MeshArrays(
        np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3, 3)), np.zeros((0, 3)),
        np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros(1, np.int64),
        i1, i1.copy(), np.zeros(0, np.bool_), np.zeros((0, 2), np.int64), i1.copy(),
        np.zeros(1, np.int64), np.zeros((0, 3)), np.zeros(0, np.bool_),
        np.zeros((0, 2), np.int64), i1.copy(), np.zeros((0, 4)),
    )  # fmt: skip


def concatenate_mesh_arrays(topologies) -> MeshArrays:
    """One `MeshArrays` for several meshes: triangle, vertex and edge ids offset per mesh.

    Parameters
    ----------
    topologies : sequence of MeshTopology

    Returns
    -------
    MeshArrays
        Contact selection on the result equals selection on each mesh alone (no topology is
        shared between meshes); triangle t of mesh k has global id t + sum of earlier counts.
    """
    if not topologies:
        return _empty_mesh_arrays()
    parts = {name: [] for name in MeshArrays._fields}
    toff = voff = eoff = etoff = vdoff = 0
    for k, topo in enumerate(topologies):
        a = topo.arrays
        nt, nv, ne = len(a.faces), len(a.vertices), len(a.edge_flat)
        parts["vertices"].append(a.vertices)
        parts["faces"].append(a.faces + voff)
        parts["corners"].append(a.corners)
        parts["normals"].append(a.normals)
        parts["edge_perp"].append(a.edge_perp)
        parts["edge_length"].append(a.edge_length)
        parts["tri_edge"].append(a.tri_edge + eoff)
        ptr = a.edge_tri_ptr + etoff
        parts["edge_tri_ptr"].append(ptr if k == len(topologies) - 1 else ptr[:-1])
        parts["edge_tri"].append(a.edge_tri + toff)
        parts["edge_tri_local"].append(a.edge_tri_local)
        parts["edge_flat"].append(a.edge_flat)
        parts["edge_owner"].append(a.edge_owner + np.array([toff, 0]))
        parts["vertex_canon"].append(a.vertex_canon + voff)
        vptr = a.vertex_dir_ptr + vdoff
        parts["vertex_dir_ptr"].append(vptr if k == len(topologies) - 1 else vptr[:-1])
        parts["vertex_dir"].append(a.vertex_dir)
        parts["vertex_flat"].append(a.vertex_flat)
        owner = a.vertex_owner.copy()
        owner[owner[:, 0] >= 0, 0] += toff
        parts["vertex_owner"].append(owner)
        parts["patch"].append(a.patch + toff)
        parts["bound"].append(a.bound)
        toff += nt
        voff += nv
        eoff += ne
        etoff += len(a.edge_tri)
        vdoff += len(a.vertex_dir)
    out = {}
    for name, arrs in parts.items():
        arr = np.concatenate(arrs)
        out[name] = np.ascontiguousarray(arr)
    return MeshArrays(**out)


@dataclass
class _MeshSpec:
    """One mesh wall's Python-side record."""

    wall: int
    topology: MeshTopology
    origin: np.ndarray
    axis: np.ndarray
    omega: object  # float or callable(t)
    moving: bool
    wear_coefficient: float
    hardness: float
    bins: MeshBins | None = None
    angle: float = 0.0


def _axis_distance(spec) -> float:
    """Largest distance from the rotation axis of a point within the bins' reach of the mesh,
    m (0 for a static mesh): how far a rotation of one radian can move such a point."""
    if not spec.moving:
        return 0.0
    rel = spec.topology.vertices - spec.origin
    along = rel @ spec.axis
    radial = np.sqrt(np.maximum(np.einsum("ij,ij->i", rel, rel) - along * along, 0.0))
    return float(radial.max(initial=0.0)) + spec.bins.reach


def _omega_of(spec, t):
    if callable(spec.omega):
        value = float(spec.omega(t))
        if not math.isfinite(value):
            raise ValueError(f"angular_velocity(t) must be finite, got {value!r} at t = {t} s")
        return value
    return float(spec.omega)


class Meshes:
    """The mesh walls of one simulation (see the module doc).

    Attributes
    ----------
    specs : list of _MeshSpec
        One record per mesh wall, in the order they were added (mesh index m).
    fields : WallFieldBuffers or None
        Per-thread per-triangle accumulators of all meshes (global triangle ids).
    field_t0 : list of float
        Start of each mesh's averaging window, s.
    """

    def __init__(self):
        self.specs: list[_MeshSpec] = []
        self._data: MeshWalls | None = None
        self.fields: WallFieldBuffers | None = None
        self.field_t0: list[float] = []
        self.list_skin = 0.0  # m: the neighbour lists' margin beyond contact
        self._list_entries = 0  # entries of the last lists built (the next build's first guess)

    # ---------------------------------------------------------- kernel data
    def data(self, walls, radii, range_extra, time) -> MeshWalls:
        """The kernel data, assembled first if there is none for the current thread count."""
        ms = None if self._data is None else self._data.meshes
        if ms is None or ms.n_chunks[0] != numba.get_num_threads():
            self.assemble(walls, radii, range_extra, time)
        return self._data

    def on_rebuild(self, n_threads, walls, radii, range_extra, time, skin, lists):
        """At a neighbour-list rebuild: reassemble only if meshes, threads, the particle reach
        or the skin changed, then build the neighbour lists.

        ``skin`` (m) is the neighbour list's; the meshes' lists reach
        ``config.MESH_LIST_SKIN_FACTOR`` times it beyond contact. ``lists`` is
        (xref, rad, wall_history): the positions the displacement is measured from (n, 3), the
        particle radii (n,) and the engine's ``WallHistory`` (slots of particles that can touch
        no triangle of a mesh are freed).
        """
        self.alloc_fields(n_threads)
        ms = None if self._data is None else self._data.meshes
        list_skin = config.MESH_LIST_SKIN_FACTOR * skin
        r_max = float(radii.max()) if radii.size else 0.0
        r_max += range_extra + list_skin
        stale = ms is None or ms.n_chunks[0] != n_threads or ms.contact_range[0] != range_extra
        stale = stale or ms.list_skin[0] != list_skin
        self.list_skin = list_skin
        if stale or (ms.reach.size and ms.reach.min() < r_max):
            self.assemble(walls, radii, range_extra, time)
        self.build_lists(*lists)

    def build_lists(self, xref, rad, wall_history):
        """The neighbour lists of every mesh for centres ``xref`` (see `on_rebuild`)."""
        if self._data is None or not self.specs:
            return
        n_slots = wall_history.key.shape[0] // max(xref.shape[0], 1)
        ms, entries = build_mesh_lists(
            self._data.meshes, self._data.triangles, xref, rad, wall_history.key,
            wall_history.hist, n_slots, 1.5 * self._list_entries,
        )  # fmt: skip
        self._list_entries = entries
        self._data = self._data._replace(meshes=ms)

    def lists_built_for(self, n) -> bool:
        """Whether the neighbour lists in the kernel data are those of ``n`` particles."""
        return self._data is None or not self.specs or self._data.meshes.list_n[0] == n

    def before_advance(self, nsteps, dt, time, walls):
        """Speed tables of callable angular velocities for the next ``nsteps`` steps."""
        if self._data is None or not self.specs:
            return
        if any(callable(s.omega) for s in self.specs):
            rows = nsteps + 2
            times = time + dt * np.arange(rows)
            table = np.zeros((rows, len(self.specs)))
            for m, spec in enumerate(self.specs):
                if callable(spec.omega):
                    table[:, m] = [_omega_of(spec, t) for t in times]
                else:
                    table[:, m] = float(spec.omega)
            ms = self._data.meshes._replace(omega_table=table)
            self._data = self._data._replace(meshes=ms)
        self.sync_omega(time, walls)

    def sync_omega(self, time, walls):
        """Each mesh's angular speed at ``time`` (s) into the kernel data and the wall table."""
        ms = self._data.meshes
        for m, spec in enumerate(self.specs):
            w = _omega_of(spec, time) if spec.moving else 0.0
            ms.omega[m] = w
            walls.angular_velocity[spec.wall] = w * spec.axis

    def after_advance(self):
        """Keep the angles the kernels reached."""
        if self._data is None:
            return
        for m, spec in enumerate(self.specs):
            spec.angle = float(self._data.meshes.angle[m])

    def alloc_fields(self, n_threads):
        """Field buffers with one row per thread, keeping what was accumulated."""
        nt = sum(s.topology.n_triangles for s in self.specs)
        old = self.fields
        if old is not None and old.shear_work.shape == (n_threads, max(nt, 1)):
            return
        new = new_wall_field_buffers(max(nt, 1), n_threads)
        if old is not None and old.shear_work.shape[1] == new.shear_work.shape[1]:
            for a, b in zip(old, new, strict=True):
                b[0] += a.sum(axis=0)
        self.fields = new
        self._data = None

    def assemble(self, walls, radii, range_extra, time):
        """(Re)build the kernel data: bins only when the particle reach outgrew them.

        Parameters
        ----------
        walls : screwdoe.solver._walls.Walls
            The simulation's wall table (its mesh rows get their angular velocities).
        radii : (n,) float
            Particle radii, m.
        range_extra : float
            Largest cohesive interaction range, m.
        time : float
            Simulated time, s (the speed of callable angular velocities).
        """
        r_max = float(radii.max()) if radii.shape[0] else 0.0
        r_max += float(range_extra)
        reach_needed = r_max * (1.0 + config.MESH_REACH_MARGIN) + self.list_skin
        specs = self.specs
        for spec in specs:
            if spec.bins is None or spec.bins.reach < r_max + self.list_skin:
                spec.bins = MeshBins(spec.topology, max(reach_needed, 1e-12))
        nm = len(specs)
        tri_lo = np.zeros(nm + 1, np.int64)
        for m, spec in enumerate(specs):
            tri_lo[m + 1] = tri_lo[m] + spec.topology.n_triangles
        cell_ptrs, cell_tris, cell_off = [], [], [0]
        tri_base = 0
        off = 0
        for spec in specs:
            g = spec.bins.grid
            cell_ptrs.append(g.cell_ptr + off)
            cell_tris.append(g.cell_tri + tri_base)
            off += len(g.cell_tri)
            tri_base += spec.topology.n_triangles
            cell_off.append(cell_off[-1] + len(g.cell_ptr))
        n_threads = numba.get_num_threads()
        self.alloc_fields(n_threads)
        cap = config.MESH_CONTACT_CAPACITY
        rows = n_threads * config.MESH_BLOCK
        rot = np.zeros((nm, 3, 3))
        for m, spec in enumerate(specs):
            axis_rotation(spec.axis, spec.angle, rot[m])
        omega = np.array([_omega_of(s, time) if s.moving else 0.0 for s in specs], float)
        grids = [s.bins.grid for s in specs]
        meshes = MeshSet(
            wall=np.array([s.wall for s in specs], np.int64),
            tri_lo=tri_lo,
            origin=np.array([s.origin for s in specs], float).reshape(nm, 3),
            axis=np.array([s.axis for s in specs], float).reshape(nm, 3),
            angle=np.array([s.angle for s in specs], float),
            rot=rot,
            moving=np.array([1 if s.moving else 0 for s in specs], np.int64),
            omega=omega,
            omega_table=np.zeros((0, nm)),
            grid_lo=np.array([g.lo for g in grids], float).reshape(nm, 3),
            grid_h=np.array([g.cell_size for g in grids], float),
            grid_dims=np.array([g.dims for g in grids], np.int64).reshape(nm, 3),
            cell_off=np.array(cell_off, np.int64),
            cell_ptr=np.concatenate(cell_ptrs).astype(np.int64) if nm else np.zeros(1, np.int64),
            cell_tri=np.concatenate(cell_tris).astype(np.int64) if nm else np.zeros(0, np.int64),
            reach=np.array([g.reach for g in grids], float),
            paxis=np.array([g.periodic_axis for g in grids], np.int64),
            plo=np.array([g.period_lo for g in grids], float),
            phi=np.array([g.period_hi for g in grids], float),
            n_chunks=np.array([n_threads], np.int64),
            body_pos=np.zeros((rows, 3)),
            block_rad=np.zeros(rows),
            block_idx=np.zeros(rows, np.int64),
            counts=np.zeros(rows, np.int64),
            block_lo=np.zeros(rows, np.int64),
            block_hi=np.zeros(rows, np.int64),
            capacity=np.array([cap], np.int64),
            contact_range=np.array([float(range_extra)]),
            list_ptr=np.zeros(1, np.int64),
            list_tri=np.zeros(0, np.int64),
            list_shift=np.zeros(0, np.int64),
            list_n=np.array([-1], np.int64),
            list_angle=np.zeros(nm),
            list_skin=np.array([self.list_skin]),
            list_rho=np.array([_axis_distance(s) for s in specs], float),
        )
        self._data = MeshWalls(
            meshes=meshes,
            triangles=concatenate_mesh_arrays([s.topology for s in specs]),
            hits=new_contact_buffer(rows * cap),
            fields=self.fields,
        )
        for m, spec in enumerate(specs):
            walls.angular_velocity[spec.wall] = omega[m] * spec.axis

    def initial_overlaps(self, new_mask, positions, walls, radii, range_extra, time):
        """Largest initial overlap ratio with any mesh over new particles: (ratio, index)."""
        if not self.specs or not new_mask.any():
            return 0.0, -1
        data = self.data(walls, radii, range_extra, time)
        best = np.zeros(positions.shape[0])
        mesh_overlap_ratios(data, positions, radii, best)
        best[~new_mask] = 0.0
        k = int(np.argmax(best))
        return float(best[k]), k

    # ---------------------------------------------------------------- meshes
    def add(self, wall, topology, origin, axis, angular_velocity, wear_coefficient, hardness,
            time):  # fmt: skip
        """Record a new mesh wall (validated by the caller); a new field window for all.

        Parameters
        ----------
        wall : int
            Its index in the wall table.
        topology : MeshTopology
        origin, axis : (3,) float
            A point on the rotation axis (m) and the unit axis.
        angular_velocity : float, callable or None
            rad/s, ``f(t) -> rad/s``, or None for a static mesh.
        wear_coefficient, hardness : float
            Archard k and hardness H (Pa).
        time : float
            Simulated time, s (the start of its field window).
        """
        moving = angular_velocity is not None
        self.specs.append(
            _MeshSpec(wall, topology, origin, axis, angular_velocity if moving else 0.0, moving,
                      wear_coefficient, hardness)
        )  # fmt: skip
        self.field_t0.append(time)
        if self.fields is not None:
            self.fields = None  # triangle count changed: new window for every mesh
            self.field_t0 = [time] * len(self.specs)
        self._data = None

    def find(self, wall):
        """(m, spec) of the mesh on wall index ``wall``, or None."""
        for m, spec in enumerate(self.specs):
            if spec.wall == wall:
                return m, spec
        return None

    def _triangle_range(self, m):
        lo = sum(s.topology.n_triangles for s in self.specs[:m])
        return lo, lo + self.specs[m].topology.n_triangles

    def fields_frame(self, m, time):
        """Per-triangle fields of mesh m over its window up to ``time`` (see ``Simulation``)."""
        spec = self.specs[m]
        window = time - self.field_t0[m]
        if not window > 0:
            raise ValueError(f"window must be > 0 s (run after reset_wall_fields), got {window}")
        lo, hi = self._triangle_range(m)
        if self.fields is None:
            self.alloc_fields(numba.get_num_threads())
        buf = WallFieldBuffers(*(a[:, lo:hi] for a in self.fields))
        return wall_fields_frame(
            spec.topology.areas, buf, window, wear_coefficient=spec.wear_coefficient,
            hardness=spec.hardness,
        )  # fmt: skip

    def reset_fields(self, targets, time):
        """Start a new averaging window at ``time`` (s) for the meshes ``targets``."""
        if self.fields is None:
            self.alloc_fields(numba.get_num_threads())
        for m in targets:
            lo, hi = self._triangle_range(m)
            for arr in self.fields:
                arr[:, lo:hi] = 0
            self.field_t0[m] = time

    def vertices(self, m) -> np.ndarray:
        """(nv, 3) float, m: mesh m's vertices in the world frame at its current angle."""
        spec = self.specs[m]
        rot = np.zeros((3, 3))
        axis_rotation(spec.axis, spec.angle, rot)
        return spec.origin + (spec.topology.vertices - spec.origin) @ rot.T

    def write_vtk(self, directory, names, step, time, binary):
        """One .vtu file per mesh (``<name>_<step>.vtu``) with its fields when its window is
        open; ``names`` are the wall names by wall index. Returns the paths."""
        from .vtk import write_mesh

        files = []
        for m, spec in enumerate(self.specs):
            cell_data = {"area": spec.topology.areas}
            if time - self.field_t0[m] > 0:
                frame = self.fields_frame(m, time)
                for col in frame.columns:
                    if col != "area":
                        cell_data[col] = frame[col].to_numpy()
            files.append(
                write_mesh(
                    directory / f"{names[spec.wall]}_{step:08d}.vtu", self.vertices(m),
                    spec.topology.faces, cell_data=cell_data, binary=binary,
                )
            )  # fmt: skip
        return files

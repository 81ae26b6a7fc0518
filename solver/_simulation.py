"""The general DEM engine: :class:`Simulation` (particles, planes, periodic box, regions, run)."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass

import numba
import numpy as np
import pandas as pd

from . import _law, _neighbors, _regions, _step, config
from ._flux import FluxPlane, FluxPlanes
from ._mesh_walls import Meshes
from ._properties import (
    COHESION_MODELS,
    PAIR_DTYPE,
    ROLLING_MODELS,
    Interaction,
    Material,
    check_interaction_for_models,
    pair_record,
    rayleigh_time,
    resolve_interaction,
)
from ._triangles import MeshTopology, _as_mesh_arrays
from ._walls import MESH, PLANE, WallHistory, append_wall, no_walls

_ROLLING_CODES = {"constant-torque": _law.ROLL_CONSTANT, "epsd": _law.ROLL_EPSD}
_COHESION_CODES = {None: _law.COH_NONE, "jkr": _law.COH_JKR, "adhesion": _law.COH_ADHESION}
_AXES = {"x": 0, "y": 1, "z": 2}

#: first-call compile (or cache-load) seconds per law combination in this process
COMPILE_SECONDS: dict = {}


class SimulationError(RuntimeError):
    """A numerical failure of a run (overlap limit, NaN, history overflow), with advice."""


@dataclass(frozen=True)
class Wall:
    """Handle of a wall: its index in the simulation, kind ("plane" or "mesh"), material, name."""

    index: int
    kind: str
    material: str
    name: str

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True)
class Outlet:
    """Handle of an outlet region: particles whose centre enters it are deleted."""

    index: int
    region: object

    def to_dict(self) -> dict:
        """Index and region type."""
        return {"index": self.index, "region": type(self.region).__name__}


@dataclass(frozen=True)
class RunReport:
    """What one call of :meth:`Simulation.run` did.

    Attributes
    ----------
    steps : int
    simulated_time : float
        s.
    wall_seconds : float
        Wall-clock time of the stepping, s (compile time excluded).
    compile_seconds : float
        First-call compile or cache-load time of the kernels spent in this call, s.
    rebuilds : int
        Neighbour-list rebuilds.
    deleted : int
        Particles removed by outlets.
    threads : int
    particle_steps_per_s : float
    """

    steps: int
    simulated_time: float
    wall_seconds: float
    compile_seconds: float
    rebuilds: int
    deleted: int
    threads: int
    particle_steps_per_s: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)

    def to_frame(self) -> pd.DataFrame:
        """One-row DataFrame of :meth:`to_dict`."""
        return pd.DataFrame([self.to_dict()])


def _vec3(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return arr


class Simulation:
    """A DEM simulation of spheres with plane and triangle-mesh walls and periodic boundaries.

    Mesh walls and their per-triangle fields are kept by a :class:`solver._mesh_walls.Meshes`
    component, flux planes by a :class:`solver._flux.FluxPlanes` component; the methods here
    (``add_mesh``, ``wall_power``, ``wall_fields``, ``reset_wall_fields``, ``add_flux_plane``,
    ``flux_mass``, ``write_vtk``) validate and delegate to them.

    Parameters
    ----------
    materials : sequence of Material
        Every material of particles and walls (unique names).
    interactions : dict
        ``{(name_a, name_b): Interaction}``; keys in either order. A missing unlike pair uses the
        mixing rule (geometric mean of the two like pairs, see
        :func:`solver._properties.mixed_interaction`); a pair that is needed and cannot be
        resolved raises ValueError naming the pair when particles or walls are added.
    gravity : (3,) float
        m/s2 (a vector: an inclined conveyor turns it).
    dt : float or None
        Time step, s. None: ``config.DT_RAYLEIGH_FRACTION`` of the Rayleigh time of the
        softest/smallest particle, recomputed when particles are added. A value above
        ``config.DT_RAYLEIGH_FRACTION_MAX`` of that Rayleigh time is refused.
    periodic : dict, optional
        ``{"x": (lo, hi), ...}``: periodic axes with their bounds, m.
    rolling_model : {"constant-torque", "epsd"}
    cohesion_model : {None, "jkr", "adhesion"}
    skin_fraction : float, optional
        Verlet skin as a fraction of the largest radius (> 0; default
        ``config.SKIN_RADIUS_FRACTION``). The neighbour list is rebuilt when a particle has moved
        more than half the skin: a larger skin means fewer rebuilds (fast, dilute flows) and a
        longer list (dense, slow beds).
    overlap_stop : float, optional
        Largest overlap / radius before a run stops with SimulationError, in (0, 1) (default
        ``config.OVERLAP_STOP_RATIO``). Scenarios with kinematic walls that can wedge
        coarse-grained particles transiently (screw conveyors) raise it and report the largest
        overlap instead.
    track_dissipation : bool
        Count the energy dissipated in the contacts (:meth:`dissipated_energy`). Off by
        default: the accounting adds about a tenth to the contact time.
    wall_history_slots : int, optional
        Wall contacts (plane or mesh features) one particle may have at once, >= 1 (default
        ``config.WALL_HISTORY_SLOTS``); corners where several meshes meet need more.

    Raises
    ------
    ValueError
        Unknown or duplicate materials, bad interaction keys, parameters the chosen models
        would ignore, bad gravity, dt, periodic bounds, skin_fraction, overlap_stop,
        track_dissipation or wall_history_slots.
    """

    def __init__(
        self,
        materials,
        interactions,
        gravity=(0.0, 0.0, -9.81),
        dt=None,
        periodic=None,
        rolling_model="constant-torque",
        cohesion_model=None,
        skin_fraction=None,
        overlap_stop=None,
        track_dissipation=False,
        wall_history_slots=None,
    ):
        if overlap_stop is None:
            overlap_stop = config.OVERLAP_STOP_RATIO
        if not (isinstance(overlap_stop, int | float) and 0.0 < overlap_stop < 1.0):
            raise ValueError(
                f"overlap_stop must be in (0, 1) (of the radius), got {overlap_stop!r}"
            )
        self.overlap_stop = float(overlap_stop)
        if not isinstance(track_dissipation, bool):
            raise ValueError(f"track_dissipation must be True or False, got {track_dissipation!r}")
        self.track_dissipation = track_dissipation
        mats = list(materials)
        if not mats:
            raise ValueError("materials must contain at least one Material, got none")
        self._materials: dict[str, Material] = {}
        for m in mats:
            if not isinstance(m, Material):
                raise ValueError(f"materials must contain Material objects, got {m!r}")
            if m.name in self._materials:
                raise ValueError(f"materials must have unique names, got {m.name!r} twice")
            self._materials[m.name] = m
        self._mat_index = {name: k for k, name in enumerate(self._materials)}
        if rolling_model not in ROLLING_MODELS:
            raise ValueError(
                f"rolling_model must be one of {ROLLING_MODELS}, got {rolling_model!r}"
            )
        if cohesion_model not in COHESION_MODELS:
            raise ValueError(
                f"cohesion_model must be one of {COHESION_MODELS}, got {cohesion_model!r}"
            )
        self.rolling_model = rolling_model
        self.cohesion_model = cohesion_model
        self._codes = (_ROLLING_CODES[rolling_model], _COHESION_CODES[cohesion_model])
        self._kernels = _step.KERNELS[self._codes]  # the law's kernels, picked once
        self._interactions = self._checked_interactions(interactions)
        nm = len(self._materials)
        self._prm = np.zeros((nm, nm), dtype=PAIR_DTYPE)
        self._resolved = np.zeros((nm, nm), dtype=bool)
        self.gravity = _vec3("gravity", gravity)
        if dt is not None and not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be > 0 s or None, got {dt!r}")
        self._dt_user = None if dt is None else float(dt)
        if skin_fraction is None:
            skin_fraction = config.SKIN_RADIUS_FRACTION
        try:
            skin = float(skin_fraction)
        except (TypeError, ValueError):
            skin = math.nan
        if not (math.isfinite(skin) and skin > 0):
            raise ValueError(
                f"skin_fraction must be a finite number > 0 (Verlet skin / largest radius), got "
                f"{skin_fraction!r}"
            )
        self.skin_fraction = skin
        self._box_lo = np.zeros(3)
        self._period = np.zeros(3)
        for axis, bounds in dict(periodic or {}).items():
            if axis not in _AXES:
                raise ValueError(f"periodic axes must be 'x', 'y' or 'z', got {axis!r}")
            lo, hi = (float(b) for b in bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise ValueError(
                    f"periodic[{axis!r}] must be (lo, hi) with hi > lo, got {bounds!r}"
                )
            self._box_lo[_AXES[axis]] = lo
            self._period[_AXES[axis]] = hi - lo
        self.periodic = {a: tuple(b) for a, b in dict(periodic or {}).items()}
        # particles (internal, cell-sorted order)
        z3 = np.zeros((0, 3))
        self._pos, self._vel, self._omg = z3.copy(), z3.copy(), z3.copy()
        self._frc, self._trq = z3.copy(), z3.copy()
        self._rad = np.zeros(0)
        self._mass = np.zeros(0)
        self._inv_mass = np.zeros(0)
        self._inertia = np.zeros(0)
        self._inv_inertia = np.zeros(0)
        self._mat = np.zeros(0, dtype=np.int64)
        self._pid = np.zeros(0, dtype=np.int64)
        self._origin = np.zeros(0, dtype=np.int64)
        self._is_new = np.zeros(0, dtype=bool)
        self._next_id = 0
        self._particle_mats: set[int] = set()
        # neighbour list and history
        self._start = np.zeros(1, dtype=np.int64)
        self._nbr = np.zeros(0, dtype=np.int32)
        self._hist = np.zeros((0, _law.HIST_WIDTH))
        self._xref = z3.copy()
        slots = config.WALL_HISTORY_SLOTS if wall_history_slots is None else wall_history_slots
        if isinstance(slots, bool) or not isinstance(slots, int | np.integer) or slots < 1:
            raise ValueError(f"wall_history_slots must be an integer >= 1, got {slots!r}")
        self._n_slots = int(slots)
        self._wkey = np.zeros(0, dtype=np.int64)
        self._whist = np.zeros((0, _law.HIST_WIDTH))
        # walls: handles, the kernels' table (solver._walls.Walls), the mesh walls
        self._walls: list[Wall] = []
        self._wall_table = no_walls()
        self._meshes = Meshes()
        self._flux = FluxPlanes()
        # outlets
        self._outlets: list[Outlet] = []
        self._out_kind = np.zeros(0, dtype=np.int64)
        self._out_data = np.zeros((0, 10))
        self._out_mass: list[float] = []
        self._out_count: list[int] = []
        # run state
        self.time = 0.0
        self.step_count = 0
        self._stale = True
        self._run_stats = np.zeros(5)  # see _step.advance; [4]: dissipated energy, J
        self._bufs = None
        self._bounds = None
        self._skin = 0.0
        self._range_extra = 0.0
        self.rebuild_count = 0

    # ------------------------------------------------------------------ setup
    def _material_index(self, name, field="material"):
        if name not in self._mat_index:
            raise ValueError(
                f"{field} must be one of {sorted(self._mat_index)}, got unknown material {name!r}"
            )
        return self._mat_index[name]

    def _checked_interactions(self, interactions) -> dict:
        """The interaction table as a dict, every key and value checked against the materials
        and the contact models (ValueError naming the key otherwise)."""
        checked: dict = {}
        for key, inter in dict(interactions).items():
            if not (isinstance(key, tuple) and len(key) == 2):
                raise ValueError(
                    f"interactions keys must be (material, material) pairs, got {key!r}"
                )
            for name in key:
                if name not in self._materials:
                    raise ValueError(
                        f"interactions key {key!r} names unknown material {name!r}; known: "
                        f"{sorted(self._materials)}"
                    )
            if not isinstance(inter, Interaction):
                raise ValueError(f"interactions[{key!r}] must be an Interaction, got {inter!r}")
            check_interaction_for_models(key, inter, self.rolling_model, self.cohesion_model)
            checked[key] = inter
        return checked

    def set_interactions(self, interactions) -> None:
        """Replace the pair interactions from the next step on (same form as the constructor's).

        Particles, walls and contact histories are kept; every pair resolved so far (including
        materials whose particles have all left) is re-resolved from the new table at once (a
        pair the table cannot resolve raises ValueError and leaves the old table in place).
        Used to settle a bed without friction and then restore the material's own coefficients.
        With the ``epsd`` rolling model a rolling spring of a contact that persists through a
        spell at rolling friction 0 stays frozen and acts again when the friction returns.
        """
        table = self._checked_interactions(interactions)
        saved = self._interactions, self._prm.copy(), self._resolved.copy()
        used = np.argwhere(np.triu(self._resolved))
        self._interactions = table
        self._resolved[:] = False
        try:
            for a, b in used:
                self._resolve(int(a), int(b))
        except ValueError:
            self._interactions, self._prm, self._resolved = saved
            raise
        self._stale = True  # a cohesion range may have changed: the next run rebuilds the list

    def _resolve(self, a: int, b: int):
        if self._resolved[a, b]:
            return
        names = list(self._materials)
        na, nb = names[a], names[b]
        inter = resolve_interaction(self._interactions, na, nb)
        check_interaction_for_models((na, nb), inter, self.rolling_model, self.cohesion_model)
        rec = pair_record(self._materials[na], self._materials[nb], inter)
        rec["track_dissipation"] = 1.0 if self.track_dissipation else 0.0
        self._prm[a, b] = rec
        self._prm[b, a] = rec
        self._resolved[a, b] = self._resolved[b, a] = True

    def add_particles(self, positions, radii, material, velocities=None, angular_velocities=None):
        """Add spheres.

        Parameters
        ----------
        positions : (k, 3) float
            Centres, m (wrapped into the periodic box along periodic axes).
        radii : float or (k,) float
            Radii, m (> 0).
        material : str
            Material name.
        velocities, angular_velocities : (k, 3) float, optional
            m/s and rad/s; zero by default.

        Returns
        -------
        ids : (k,) int64
            Stable ids of the new particles (never reused, survive re-sorting and deletions).

        Raises
        ------
        ValueError
            Bad shapes, non-finite values, a radius <= 0, an unknown material, a material
            pair that cannot be resolved, or a given dt above the safe limit for these particles.
            (Initial overlaps beyond ``config.INITIAL_OVERLAP_LIMIT`` are refused when the run
            starts.)
        """
        pos = np.asarray(positions, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must have shape (k, 3), got {pos.shape}")
        k = pos.shape[0]
        if not np.all(np.isfinite(pos)):
            raise ValueError("positions must be finite, got NaN or inf")
        rad = np.broadcast_to(np.asarray(radii, dtype=float), (k,)).copy()
        bad = ~(np.isfinite(rad) & (rad > 0))
        if bad.any():
            raise ValueError(
                f"radii must be > 0, got {float(rad[bad][0])!r} at index {int(np.argmax(bad))}"
            )

        def vec(name, v):
            if v is None:
                return np.zeros((k, 3))
            arr = np.asarray(v, dtype=float)
            arr = np.broadcast_to(arr, (k, 3)).copy() if arr.shape in ((3,), (k, 3)) else arr
            if arr.shape != (k, 3) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite with shape (k, 3), got shape {arr.shape}")
            return arr

        vel = vec("velocities", velocities)
        omg = vec("angular_velocities", angular_velocities)
        mi = self._material_index(material)
        for other in self._particle_mats | {mi}:
            self._resolve(mi, other)
        for w in self._walls:
            self._resolve(mi, self._mat_index[w.material])
        if self._dt_user is not None:
            self._check_dt(self._dt_user, extra=(mi, float(rad.min())) if k else None)
        _neighbors.wrap_positions(pos, self._box_lo, self._period)
        rho = self._materials[material].density
        mass = rho * 4.0 / 3.0 * math.pi * rad**3
        inertia = 0.4 * mass * rad**2
        ids = np.arange(self._next_id, self._next_id + k, dtype=np.int64)
        self._next_id += k
        self._pos = np.concatenate([self._pos, pos])
        self._vel = np.concatenate([self._vel, vel])
        self._omg = np.concatenate([self._omg, omg])
        self._frc = np.concatenate([self._frc, np.zeros((k, 3))])
        self._trq = np.concatenate([self._trq, np.zeros((k, 3))])
        self._rad = np.concatenate([self._rad, rad])
        self._mass = np.concatenate([self._mass, mass])
        self._inv_mass = np.concatenate([self._inv_mass, 1.0 / mass])
        self._inertia = np.concatenate([self._inertia, inertia])
        self._inv_inertia = np.concatenate([self._inv_inertia, 1.0 / inertia])
        self._mat = np.concatenate([self._mat, np.full(k, mi, dtype=np.int64)])
        self._pid = np.concatenate([self._pid, ids])
        self._origin = np.concatenate([self._origin, np.full(k, -1, dtype=np.int64)])
        self._is_new = np.concatenate([self._is_new, np.ones(k, dtype=bool)])
        self._xref = np.concatenate([self._xref, pos])
        self._wkey = np.concatenate([self._wkey, np.full(k * self._n_slots, -1, dtype=np.int64)])
        self._whist = np.concatenate([self._whist, np.zeros((k * self._n_slots, _law.HIST_WIDTH))])
        if k:
            self._particle_mats.add(mi)
        self._flux.on_add(k, self._pos, self._period)
        self._stale = True
        return ids

    def add_plane(self, point, normal, material, name=None) -> Wall:
        """Add an infinite plane wall through ``point`` (m) facing along ``normal``.

        Particles live on the side the normal points to; the plane's torque reference (origin)
        is ``point``.

        Returns
        -------
        Wall
            Handle for :meth:`wall_force` and :meth:`wall_torque`.

        Raises
        ------
        ValueError
            Non-finite point, zero-length normal, unknown or unresolvable material.
        """
        p = _vec3("point", point)
        n = _vec3("normal", normal)
        norm = float(np.linalg.norm(n))
        if norm == 0.0:
            raise ValueError(f"normal must have non-zero length, got {tuple(normal)!r}")
        mi = self._material_index(material)
        for other in self._particle_mats:
            self._resolve(other, mi)
        idx = len(self._walls)
        wall = Wall(index=idx, kind="plane", material=material, name=name or f"plane{idx}")
        self._walls.append(wall)
        self._wall_table = append_wall(self._wall_table, PLANE, p, n / norm, p, mi)
        self._stale = True
        return wall

    def fill(self, region, radius, material, *, count=None, solid_fraction=None, seed=0,
             velocities=None):  # fmt: skip
        """Fill ``region`` with non-overlapping spheres (also clear of existing particles).

        See :func:`solver.regions.fill` for ``radius``, ``count``, ``solid_fraction`` and
        ``seed``. Returns the new ids (k,) int64.
        """
        from .regions import fill as _fill

        self._material_index(material)
        res = _fill(
            region, radius, count=count, solid_fraction=solid_fraction, seed=seed,
            existing_positions=self._pos, existing_radii=self._rad, periodic=self.periodic,
        )  # fmt: skip
        vel = None
        if velocities is not None:
            vel = np.broadcast_to(np.asarray(velocities, float), res.positions.shape)
        return self.add_particles(res.positions, res.radii, material, velocities=vel)

    def add_outlet(self, region) -> Outlet:
        """Delete every particle whose centre enters ``region``; its mass is counted.

        Returns
        -------
        Outlet
            Handle for :meth:`outlet_mass` and :meth:`outlet_count`.
        """
        kind, data = region.encode()
        out = Outlet(index=len(self._outlets), region=region)
        self._outlets.append(out)
        self._out_kind = np.append(self._out_kind, kind)
        self._out_data = np.vstack([self._out_data, data])
        self._out_mass.append(0.0)
        self._out_count.append(0)
        return out

    def outlet_mass(self, outlet) -> float:
        """Mass (kg) deleted by ``outlet`` so far."""
        return self._out_mass[self._outlet_index(outlet)]

    def outlet_count(self, outlet) -> int:
        """Number of particles deleted by ``outlet`` so far."""
        return self._out_count[self._outlet_index(outlet)]

    def _outlet_index(self, outlet):
        idx = outlet.index if isinstance(outlet, Outlet) else int(outlet)
        if not 0 <= idx < len(self._outlets):
            raise ValueError(f"outlet must be one of this simulation's outlets, got {outlet!r}")
        return idx

    # --------------------------------------------------------------- numerics
    def rayleigh_time(self) -> float:
        """Smallest Rayleigh time over the particles, s (inf without particles)."""
        best = math.inf
        names = list(self._materials)
        for mi in self._particle_mats:
            sel = self._mat == mi
            if sel.any():
                best = min(
                    best, rayleigh_time(self._materials[names[mi]], float(self._rad[sel].min()))
                )
        return best

    def _check_dt(self, dt, extra=None):
        t_r = self.rayleigh_time()
        if extra is not None:
            t_r = min(t_r, rayleigh_time(list(self._materials.values())[extra[0]], extra[1]))
        limit = config.DT_RAYLEIGH_FRACTION_MAX * t_r
        if dt > limit:
            raise ValueError(
                f"dt must be <= {config.DT_RAYLEIGH_FRACTION_MAX:.0%} of the Rayleigh time "
                f"{t_r:.3g} s of the smallest/softest particle, got {dt:.3g} s; use dt <= "
                f"{limit:.3g} s (or dt=None for {config.DT_RAYLEIGH_FRACTION:.0%})"
            )

    @property
    def dt(self) -> float:
        """Time step, s (the given one, or the Rayleigh-time default for the current particles)."""
        if self._dt_user is not None:
            return self._dt_user
        t_r = self.rayleigh_time()
        return config.DT_RAYLEIGH_FRACTION * t_r if math.isfinite(t_r) else math.nan

    def _cut_extra(self):
        r_max = float(self._rad.max()) if self._rad.size else 0.0
        self._skin = self.skin_fraction * r_max
        extra = 0.0
        if self.cohesion_model is not None:
            for a in range(self._prm.shape[0]):
                for b in range(self._prm.shape[1]):
                    if self._resolved[a, b]:
                        p = self._prm[a, b]
                        if self.cohesion_model == "adhesion" and p["f_adh"] > 0:
                            extra = max(extra, float(p["d_adh"]))
                        if self.cohesion_model == "jkr" and p["w_adh"] > 0:
                            extra = max(
                                extra,
                                _law.jkr_pulloff_separation(
                                    float(p["e_star"]), r_max, float(p["w_adh"])
                                ),
                            )
        self._range_extra = extra
        return self._skin + extra

    # ---------------------------------------------------------------- rebuild
    _PER_PARTICLE = (
        "_pos", "_vel", "_omg", "_frc", "_trq", "_rad", "_mass", "_inv_mass", "_inertia",
        "_inv_inertia", "_mat", "_pid", "_origin", "_is_new",
    )  # fmt: skip

    def _permute(self, perm):
        """Reorder every per-particle array: new index k is old index perm[k].

        A full permutation (a rebuild's re-sort) is applied in place, one array at a time, so
        the rebuild makes no second copy of the state or the wall history; a subset (outlet
        deletions) is gathered into new arrays.
        """
        n = self._pos.shape[0]
        s = self._n_slots
        if perm.shape[0] == n and n > 0:
            done = np.empty(n, dtype=np.uint8)
            for name in (*self._PER_PARTICLE, "_wkey", "_whist"):
                a = getattr(self, name)
                if not a.flags.c_contiguous:
                    a = np.ascontiguousarray(a)
                    setattr(self, name, a)
                _neighbors.permute_rows(a.reshape(n, -1), perm, done)
        else:
            for name in self._PER_PARTICLE:
                setattr(self, name, np.ascontiguousarray(getattr(self, name)[perm]))
            k = perm.shape[0]
            self._wkey = np.ascontiguousarray(self._wkey.reshape(n, s)[perm].reshape(k * s))
            self._whist = np.ascontiguousarray(
                self._whist.reshape(n, -1)[perm].reshape(k * s, self._whist.shape[1])
            )
        self._flux.on_permute(perm)

    def _rebuild(self):
        cut_extra = self._cut_extra()
        self._flux.wrap(self._pos, self._box_lo, self._period)  # counting periodic images
        n = self._pos.shape[0]
        r_max = float(self._rad.max()) if n else 0.0
        cell = 2.0 * r_max + cut_extra
        for a in range(3):
            if self._period[a] > 0 and self._period[a] < 2.0 * cell:
                raise ValueError(
                    f"periodic[{'xyz'[a]!r}] length must be >= 2 x (2 r_max + skin + range) = "
                    f"{2 * cell:.4g} m for the minimum image, got {self._period[a]:.4g} m"
                )
        grid_lo, size, counts = _neighbors.make_grid(
            self._pos, self._box_lo, self._period, max(cell, 1e-12),
            config.MAX_CELLS_PER_PARTICLE * max(n, 1) + 64,
        )  # fmt: skip
        perm, cell_start = _neighbors.sort_by_cell(self._pos, grid_lo, size, counts)
        self._permute(perm)
        # threads pay off only for large systems: waking them costs more than a small rebuild
        threaded = numba.get_num_threads() > 1 and n >= config.THREADED_REBUILD_MIN_PARTICLES
        build = _neighbors.build_half_list if threaded else _neighbors.build_half_list_serial
        carry = _neighbors.carry_history if threaded else _neighbors.carry_history_serial
        start, nbr = build(
            self._pos, self._rad, cut_extra, self._period, grid_lo, size, counts, cell_start
        )
        hist = carry(self._origin, start, nbr, self._start, self._nbr, self._hist)
        self._start, self._nbr, self._hist = start, nbr, hist
        self._origin = np.arange(n, dtype=np.int64)
        self._xref = self._pos.copy()
        self._alloc_buffers()
        self.rebuild_count += 1

    def _alloc_buffers(self):
        n = self._pos.shape[0]
        t = numba.get_num_threads()
        nw = len(self._walls)
        self._bounds = np.linspace(0, n, t + 1).round().astype(np.int64)
        # chunk t reads and writes only rows bounds[t] .. bounds[t + 1] - 1 of fb[t], tb[t]:
        # np.zeros leaves the other rows as untouched (non-resident) pages
        old = self._bufs
        if old is None or old.force.shape[:2] != (t, n) or old.wall_force.shape[1] != nw:
            fb, tb = np.zeros((t, n, 3)), np.zeros((t, n, 3))
            wb = (np.zeros((t, nw, 3)), np.zeros((t, nw, 3)), np.zeros((t, _step.N_STATS)))
        else:
            fb, tb, wb = old.force, old.torque, (old.wall_force, old.wall_torque, old.stats)
        self._bufs = old = None  # free the old spill layout before the new one is made
        spill_base, in_start, in_row = _step.spill_layout(self._start, self._nbr, self._bounds)
        spill = np.zeros((in_row.shape[0], 6))
        self._bufs = _step.ForceBuffers(fb, tb, *wb, spill, spill_base, in_start, in_row)
        self._meshes.on_rebuild(t, self._wall_table, self._rad, self._range_extra, self.time)

    def _check_initial_overlaps(self):
        new = self._is_new
        if not new.any():
            return
        ratio, i, j = _neighbors.largest_new_overlap(
            self._pos, self._rad, self._start, self._nbr, new, self._period
        )
        if ratio > config.INITIAL_OVERLAP_LIMIT:
            raise ValueError(
                f"initial overlap must be <= {config.INITIAL_OVERLAP_LIMIT:.0%} of the smaller "
                f"radius, got {ratio:.3g} between particles {int(self._pid[i])} and "
                f"{int(self._pid[j])}; place them further apart (e.g. with Simulation.fill)"
            )
        ratio, k = self._meshes.initial_overlaps(
            new, self._pos, self._wall_table, self._rad, self._range_extra, self.time
        )
        if ratio > config.INITIAL_OVERLAP_LIMIT:
            raise ValueError(
                f"initial overlap must be <= {config.INITIAL_OVERLAP_LIMIT:.0%} of the radius, "
                f"got {ratio:.3g} between particle {int(self._pid[k])} and a mesh wall"
            )
        table = self._wall_table
        for w, wall in enumerate(self._walls):
            if table.kind[w] != PLANE:
                continue
            d = (self._pos[new] - table.point[w]) @ table.normal[w]
            r = self._rad[new]
            ratio = np.where(d > -r, (r - d) / r, 0.0)
            if ratio.size and ratio.max() > config.INITIAL_OVERLAP_LIMIT:
                k = int(np.argmax(ratio))
                raise ValueError(
                    f"initial overlap must be <= {config.INITIAL_OVERLAP_LIMIT:.0%} of the radius, "
                    f"got {ratio[k]:.3g} between particle {int(self._pid[new][k])} and wall "
                    f"{wall.name!r}"
                )
        self._is_new[:] = False

    # -------------------------------------------------------------------- run
    def _mesh_data(self):
        return self._meshes.data(self._wall_table, self._rad, self._range_extra, self.time)

    def _args_common(self):
        """The kernels' named groups: particle state, neighbour list, walls, mesh walls and
        wall history."""
        state = _step.ParticleState(
            self._pos, self._vel, self._omg, self._rad, self._mass, self._inertia, self._mat
        )
        nbl = _step.NeighborList(self._start, self._nbr, self._hist)
        mesh_walls = self._mesh_data()
        return state, nbl, self._wall_table, mesh_walls, WallHistory(self._wkey, self._whist)

    def _forces_only(self, dt):
        state, nbl, walls, mesh_walls, wh = self._args_common()
        self._meshes.sync_omega(self.time, walls)
        self._kernels[1](
            self._prm, state, self._frc, self._trq, nbl, walls, mesh_walls, wh, self._bufs,
            self._bounds, self._period, dt, self.gravity, float(np.linalg.norm(self.gravity)),
            self._range_extra, self._run_stats,
        )  # fmt: skip

    def _advance(self, nsteps, resume, dt):
        self._mesh_data()
        self._meshes.before_advance(nsteps, dt, self.time, self._wall_table)
        state, nbl, walls, mesh_walls, wh = self._args_common()
        result = self._kernels[0](
            int(nsteps), bool(resume), self._prm, state,
            self._inv_mass, self._inv_inertia, self._frc, self._trq, self._xref, nbl, walls,
            mesh_walls, wh, self._bufs, self._bounds, self._period, dt, self.gravity,
            float(np.linalg.norm(self.gravity)), self._range_extra, 0.5 * self._skin,
            self.overlap_stop, self._out_kind, self._out_data, self._run_stats,
        )  # fmt: skip
        self._meshes.after_advance()
        return result

    def _warm_up(self) -> float:
        """Compile (or load from the disk cache) this law's kernels once per process."""
        key = self._codes
        if key in COMPILE_SECONDS:
            return 0.0
        t0 = time.perf_counter()
        m = Material("warm-up", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
        tiny = Simulation(
            [m],
            {(m.name, m.name): Interaction(restitution=0.5, friction=0.3, rolling_friction=0.1)},
            gravity=(0.0, 0.0, -9.81),
            rolling_model=self.rolling_model,
            cohesion_model=self.cohesion_model,
        )
        COMPILE_SECONDS[key] = math.nan  # no recursion
        tiny.add_particles([[0, 0, 1.5e-3], [0, 0, 3.6e-3]], 1e-3, m.name)
        tiny.add_plane((0, 0, 0), (0, 0, 1), m.name)
        tiny.add_outlet(_regions_box_far())
        tiny.run(3 * tiny.dt)
        seconds = time.perf_counter() - t0
        COMPILE_SECONDS[key] = seconds
        return seconds

    def run(self, duration, callback=None, every=1) -> RunReport:
        """Advance the simulation by ``duration`` seconds (rounded to whole steps).

        Parameters
        ----------
        duration : float
            s (>= 0).
        callback : callable, optional
            ``callback(sim)`` after every ``every`` steps.
        every : int
            Steps between callbacks (>= 1).

        Returns
        -------
        RunReport

        Raises
        ------
        ValueError
            Bad duration/every, dt above the safe limit, initial overlaps beyond the limit.
        SimulationError
            Overlap beyond ``overlap_stop``, a non-finite value, or full wall
            history slots (with advice).
        """
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(f"duration must be >= 0 s, got {duration!r}")
        if int(every) != every or every < 1:
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        every = int(every)
        compile_s = self._warm_up()
        n = self._pos.shape[0]
        dt = self.dt
        if self._dt_user is not None:
            self._check_dt(dt)
        nsteps = int(round(duration / dt)) if n else 0
        if n == 0:
            self.time += duration
            return RunReport(0, duration, 0.0, compile_s, 0, 0, numba.get_num_threads(), 0.0)
        t0 = time.perf_counter()
        rebuilds0 = self.rebuild_count
        deleted = 0
        if (
            self._stale
            or self._bufs is None
            or self._bufs.force.shape[0] != numba.get_num_threads()
        ):
            self._rebuild()
            self._check_initial_overlaps()
            self._forces_only(dt)
            self._stale = False
        self._run_stats[3] = 0.0
        warned = False
        done = 0
        resume = False
        free_run = max(1, config.PARTICLE_STEPS_PER_CALL // n)
        while done < nsteps:
            if callback is None:
                chunk = min(nsteps - done, free_run)
            else:
                chunk = min(nsteps - done, every - (self.step_count % every))
            steps, code = self._advance(chunk, resume, dt)
            resume = False
            done += steps
            self.step_count += steps
            self.time += steps * dt
            if not warned and self._run_stats[3] > config.OVERLAP_WARN_RATIO:
                warnings.warn(
                    f"largest overlap {self._run_stats[3]:.2%} of the radius exceeds "
                    f"{config.OVERLAP_WARN_RATIO:.0%}; check dt, impact speeds and stiffness",
                    RuntimeWarning,
                    stacklevel=2,
                )
                warned = True
            if code == _step.NEED_REBUILD:
                self._rebuild()
                resume = True
                continue
            if code == _step.OUTLET_HIT:
                deleted += self._apply_outlets()
                if self._pos.shape[0] == 0:
                    self.time += (nsteps - done) * dt
                    self.step_count += nsteps - done
                    done = nsteps
                    break
                self._rebuild()
                resume = True
                continue
            if code == _step.OVERLAP_LIMIT:
                raise SimulationError(
                    f"largest overlap {self._run_stats[2]:.2%} of the radius passed the limit "
                    f"{self.overlap_stop:.0%} at t = {self.time:.6g} s; reduce dt "
                    f"(now {dt:.3g} s), the impact speeds, or soften less"
                )
            if code == _step.NONFINITE:
                raise SimulationError(
                    f"non-finite force or velocity at t = {self.time:.6g} s; reduce dt "
                    f"(now {dt:.3g} s) and check the inputs for NaN"
                )
            if code == _step.WALL_SLOTS_FULL:
                raise SimulationError(
                    f"a particle touches more than {self._n_slots} wall features at "
                    f"t = {self.time:.6g} s; raise config.WALL_HISTORY_SLOTS"
                )
            if code == _step.MESH_CAPACITY_FULL:
                raise SimulationError(
                    f"a particle has more than {config.MESH_CONTACT_CAPACITY} raw contacts with "
                    f"one mesh at t = {self.time:.6g} s; raise config.MESH_CONTACT_CAPACITY or "
                    "check the mesh for duplicated triangles"
                )
            if callback is not None and self.step_count % every == 0:
                callback(self)
        wall = time.perf_counter() - t0
        rate = n * done / wall if wall > 0 else 0.0
        return RunReport(
            steps=done,
            simulated_time=done * dt,
            wall_seconds=wall,
            compile_seconds=compile_s,
            rebuilds=self.rebuild_count - rebuilds0,
            deleted=deleted,
            threads=numba.get_num_threads(),
            particle_steps_per_s=rate,
        )

    def _apply_outlets(self) -> int:
        inside = np.full(self._pos.shape[0], -1, dtype=np.int64)
        for k in range(len(self._outlets) - 1, -1, -1):
            hit = _mask_inside(self._out_kind[k], self._out_data[k], self._pos)
            inside[hit] = k
        gone = inside >= 0
        self._flux.on_delete(gone, self._pos, self._period, self._mass)
        for k in range(len(self._outlets)):
            sel = inside == k
            self._out_mass[k] += float(self._mass[sel].sum())
            self._out_count[k] += int(sel.sum())
        keep = np.nonzero(~gone)[0]
        self._permute(keep)
        self._xref = self._xref[keep]
        return int(gone.sum())

    # ------------------------------------------------------------------ state
    def _order(self):
        return np.argsort(self._pid, kind="stable")

    @property
    def ids(self) -> np.ndarray:
        """(n,) int64 stable ids, increasing; every state array below is in this order."""
        return self._pid[self._order()]

    @property
    def positions(self) -> np.ndarray:
        """(n, 3) float, m (a copy, wrapped into the periodic box)."""
        pos = self._pos[self._order()].copy()
        _neighbors.wrap_positions(pos, self._box_lo, self._period)
        return pos

    @property
    def velocities(self) -> np.ndarray:
        """(n, 3) float, m/s (a copy)."""
        return self._vel[self._order()].copy()

    @property
    def angular_velocities(self) -> np.ndarray:
        """(n, 3) float, rad/s (a copy)."""
        return self._omg[self._order()].copy()

    @property
    def radii(self) -> np.ndarray:
        """(n,) float, m."""
        return self._rad[self._order()].copy()

    @property
    def masses(self) -> np.ndarray:
        """(n,) float, kg."""
        return self._mass[self._order()].copy()

    @property
    def forces(self) -> np.ndarray:
        """(n, 3) float, N: total force (contacts + gravity) of the last step."""
        return self._frc[self._order()].copy()

    @property
    def torques(self) -> np.ndarray:
        """(n, 3) float, N m: total contact torque of the last step."""
        return self._trq[self._order()].copy()

    @property
    def n_particles(self) -> int:
        """Number of particles."""
        return int(self._pos.shape[0])

    @property
    def pair_contact_count(self) -> int:
        """Particle-particle contacts (overlap > 0) at the last step."""
        return int(self._run_stats[0])

    @property
    def wall_contact_count(self) -> int:
        """Particle-wall contacts at the last step."""
        return int(self._run_stats[1])

    @property
    def contact_count(self) -> int:
        """All contacts (particle-particle plus particle-wall) at the last step."""
        return self.pair_contact_count + self.wall_contact_count

    @property
    def contacts_per_particle(self) -> float:
        """2 x particle-particle contacts / particles (as LAMMPS' compute contact/atom)."""
        n = self.n_particles
        return 2.0 * self.pair_contact_count / n if n else 0.0

    @property
    def max_overlap_ratio(self) -> float:
        """Largest overlap / smaller radius at the last step."""
        return float(self._run_stats[2])

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy, J."""
        return float(
            0.5 * np.sum(self._mass * np.sum(self._vel**2, axis=1))
            + 0.5 * np.sum(self._inertia * np.sum(self._omg**2, axis=1))
        )

    def dissipated_energy(self) -> float:
        """Energy dissipated in the contacts since the start or :meth:`reset_dissipated_energy`, J.

        Summed over every particle-particle, plane and mesh contact and step (per thread chunk,
        reduced in chunk order: the same thread count gives the same value). Counted directly
        from the dissipative terms of the contact law (``solver._law.contact_law_dissipation``):
        the normal and tangential dashpots, Coulomb sliding including the truncation of the
        tangential spring, rolling resistance (the constant torque, or the EPSD dashpot and
        capped spring), and the energy the tangential (and default rolling) springs lose or
        gain when their stiffness changes with the overlap. The elastic Hertz/JKR normal force
        and the springs below their caps store energy and are not counted; neither is the JKR
        hysteresis at pull-off. Over a run, drive work = change of kinetic + gravitational +
        stored elastic energy + this, up to the time-integration error.

        Counted only by a simulation built with ``track_dissipation=True`` (the accounting
        costs about a tenth of the contact time, see benchmarks/README.md).
        """
        if not self.track_dissipation:
            raise RuntimeError(
                "dissipated_energy needs Simulation(track_dissipation=True); this simulation "
                "was built with track_dissipation=False"
            )
        return float(self._run_stats[4])

    def reset_dissipated_energy(self) -> None:
        """Restart the count of :meth:`dissipated_energy` at zero."""
        self._run_stats[4] = 0.0

    def _wall_index(self, wall):
        idx = wall.index if isinstance(wall, Wall) else int(wall)
        if not 0 <= idx < len(self._walls):
            raise ValueError(f"wall must be one of this simulation's walls, got {wall!r}")
        return idx

    def wall_force(self, wall) -> np.ndarray:
        """(3,) float, N: total force the particles exert on ``wall`` at the last step."""
        return self._wall_table.force[self._wall_index(wall)].copy()

    def wall_torque(self, wall) -> np.ndarray:
        """(3,) float, N m: torque of the particles on ``wall`` about its origin, last step."""
        return self._wall_table.torque[self._wall_index(wall)].copy()

    @property
    def walls(self) -> list:
        """The wall handles."""
        return list(self._walls)

    # ------------------------------------------------------------ mesh walls
    def add_mesh(self, mesh, material, name=None, axis=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0),
                 angular_velocity=None, *, wear_coefficient=None, hardness=None):  # fmt: skip
        """Add a rigid triangle-mesh wall, static or rotating about a fixed axis.

        Parameters
        ----------
        mesh : trimesh.Trimesh or tuple of ((nv, 3) float, (nt, 3) int)
            The surface at t = 0, m (world frame). Triangles are two-sided.
        material : str
            Wall material name (its pairs come from the interaction table).
        name : str, optional
            Wall name (default ``mesh<k>``).
        axis : (3,) float
            Rotation axis direction (normalised).
        origin : (3,) float
            A point on the rotation axis, m; also the torque reference of :meth:`wall_torque`.
        angular_velocity : float or callable, optional
            rad/s about ``axis`` (right-handed), or ``f(t) -> rad/s``; static when omitted.
        wear_coefficient, hardness : float, optional
            Archard k (dimensionless) and hardness H (Pa) of the wall for
            :meth:`wall_fields`; default the mild-steel values of ``solver.materials``
            (k = 7e-3, H = 186 kgf/mm2).

        Returns
        -------
        Wall
            Handle for :meth:`wall_force`, :meth:`wall_torque`, :meth:`wall_power`,
            :meth:`wall_fields`.

        Raises
        ------
        ValueError
            Bad mesh arrays, zero-length axis, non-finite origin, unknown material, a rotating
            mesh in a simulation periodic along an axis other than its rotation axis.

        Notes
        -----
        A mesh that lies within the period of a periodic axis (and rotates, if at all, about
        that axis) is treated as periodic: its vertices on the two seam faces are identified
        and contacts see its periodic images, so a flight spanning whole pitches has no seam.
        """
        from .materials import STEEL_ARCHARD_WEAR_COEFFICIENT, STEEL_HARDNESS

        ax = _vec3("axis", axis)
        norm = float(np.linalg.norm(ax))
        if norm == 0.0:
            raise ValueError(f"axis must have non-zero length, got {tuple(axis)!r}")
        ax = ax / norm
        org = _vec3("origin", origin)
        moving = angular_velocity is not None
        if moving and not callable(angular_velocity):
            value = float(angular_velocity)
            if not math.isfinite(value):
                raise ValueError(f"angular_velocity must be finite rad/s, got {angular_velocity!r}")
        k_w = STEEL_ARCHARD_WEAR_COEFFICIENT if wear_coefficient is None else wear_coefficient
        h_w = STEEL_HARDNESS if hardness is None else hardness
        for fname, value in (("wear_coefficient", k_w), ("hardness", h_w)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{fname} must be > 0, got {value!r}")
        mi = self._material_index(material)
        vertices, faces = _as_mesh_arrays(mesh)
        periodic = None
        for a, key in enumerate("xyz"):
            if self._period[a] <= 0:
                continue
            lo, hi = self._box_lo[a], self._box_lo[a] + self._period[a]
            tol = 1e-9 * max(self._period[a], float(np.ptp(vertices, axis=0).max()))
            inside = vertices[:, a].min() >= lo - tol and vertices[:, a].max() <= hi + tol
            along = abs(abs(ax[a]) - 1.0) < 1e-12
            if moving and not along:
                raise ValueError(
                    f"axis of a rotating mesh must be the periodic axis {key!r} of this "
                    f"simulation, got {tuple(axis)!r}"
                )
            if inside and periodic is None:
                periodic = (a, lo, hi)
        topo = MeshTopology((vertices, faces), periodic=periodic)
        for other in self._particle_mats:
            self._resolve(other, mi)
        idx = len(self._walls)
        wall = Wall(index=idx, kind="mesh", material=material, name=name or f"mesh{idx}")
        self._walls.append(wall)
        self._wall_table = append_wall(self._wall_table, MESH, org, np.zeros(3), org, mi)
        self._meshes.add(idx, topo, org, ax, angular_velocity, k_w, h_w, self.time)
        self._stale = True
        return wall

    def _mesh_index(self, wall) -> int:
        idx = self._wall_index(wall)
        found = self._meshes.find(idx)
        if found is None:
            raise ValueError(f"wall must be a mesh wall (add_mesh), got {self._walls[idx].name!r}")
        return found[0]

    def wall_angular_velocity(self, wall) -> np.ndarray:
        """(3,) float, rad/s: the wall's angular velocity vector at the last step."""
        return self._wall_table.angular_velocity[self._wall_index(wall)].copy()

    def wall_power(self, wall) -> float:
        """Instantaneous power delivered by the wall to the particles, W.

        The torque the particles exert on the wall (about its origin) dotted with the wall's
        angular velocity, with the sign flipped so that a wall driving the bulk gives a
        positive power: P = -M_wall . omega (the drive supplies +P).
        """
        idx = self._wall_index(wall)
        table = self._wall_table
        return float(-table.torque[idx] @ table.angular_velocity[idx])

    def wall_fields(self, wall):
        """Per-triangle fields of a mesh wall since the last :meth:`reset_wall_fields`.

        Returns
        -------
        pandas.DataFrame
            Index ``triangle``; columns area (m2), normal_work (J), shear_work (J),
            shear_intensity (W/m2, seed 004 eq. 4), archard_wear (m3), archard_depth (m),
            contacts, contact_time (s), mean_force_x/y/z (N, body frame: the mesh as given at
            t = 0; seed 004 eq. 5).

        Raises
        ------
        ValueError
            Not a mesh wall, or an empty window (no time since the reset).
        """
        return self._meshes.fields_frame(self._mesh_index(wall), self.time)

    def reset_wall_fields(self, wall=None):
        """Start a new averaging window for ``wall`` (every mesh wall when None)."""
        if wall is None:
            targets = range(len(self._meshes.specs))
        else:
            targets = [self._mesh_index(wall)]
        self._meshes.reset_fields(targets, self.time)

    def nodal_forces(self, wall):
        """Mean force of each triangle split over its vertices (see `solver._wall_fields`)."""
        from ._wall_fields import nodal_forces

        spec = self._meshes.specs[self._mesh_index(wall)]
        f = self.wall_fields(wall)
        return nodal_forces(
            spec.topology.vertices, spec.topology.faces,
            f[["mean_force_x", "mean_force_y", "mean_force_z"]].to_numpy(),
        )  # fmt: skip

    def mesh_vertices(self, wall) -> np.ndarray:
        """(nv, 3) float, m: the mesh's vertices in the world frame at the current time."""
        return self._meshes.vertices(self._mesh_index(wall))

    # ------------------------------------------------------------------- flux
    def add_flux_plane(self, point, normal) -> FluxPlane:
        """Count the signed mass crossing the plane through ``point`` (m) along ``normal``.

        Crossings along the normal count positive, back-flow negative; a particle that goes
        back and forth counts only its net crossings. With a periodic axis along which the
        normal has a component, the plane's periodic images count too (a particle circulating
        through the period crosses once per lap); a periodic wrap is never a crossing.

        Returns
        -------
        FluxPlane
            Handle for :meth:`flux_mass` and :meth:`reset_flux`.

        Raises
        ------
        ValueError
            Non-finite point, zero normal, or a normal with components along two periodic
            axes (the plane's images would be dense).
        """
        p = _vec3("point", point)
        n = _vec3("normal", normal)
        norm = float(np.linalg.norm(n))
        if norm == 0.0:
            raise ValueError(f"normal must have non-zero length, got {tuple(normal)!r}")
        return self._flux.add(p, n / norm, self._pos, self._period)

    def flux_mass(self, flux) -> float:
        """Signed mass (kg) through the flux plane since it was added or last reset."""
        return self._flux.mass(self._flux.index(flux), self._pos, self._period, self._mass)

    def reset_flux(self, flux) -> None:
        """Restart the count of :meth:`flux_mass` at zero."""
        self._flux.reset(self._flux.index(flux), self._pos, self._period)

    # -------------------------------------------------------------------- VTK
    def write_vtk(self, directory, *, step=None, binary=True):
        """Write particles (.vtp) and every mesh wall with its per-triangle fields (.vtu).

        Parameters
        ----------
        directory : str or Path
            Created if missing.
        step : int, optional
            Suffix of the file names (default: the current step count).
        binary : bool
            Appended raw binary (default) or ASCII data.

        Returns
        -------
        list of Path
            The files written: particles first, then one per mesh wall.
        """
        from pathlib import Path

        from .vtk import write_particles

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        k = self.step_count if step is None else int(step)
        files = [
            write_particles(
                d / f"particles_{k:08d}.vtp", self.positions, self.radii,
                velocity=self.velocities, angular_velocity=self.angular_velocities,
                ids=self.ids, point_data={"mass": self.masses}, binary=binary,
            )
        ]  # fmt: skip
        names = [w.name for w in self._walls]
        return files + self._meshes.write_vtk(d, names, k, self.time, binary)


def _regions_box_far():
    from .regions import Box

    return Box((1e6, 1e6, 1e6), (1e6 + 1, 1e6 + 1, 1e6 + 1))


@numba.njit(cache=True)
def _mask_inside(kind, data, pos):
    out = np.zeros(pos.shape[0], dtype=np.bool_)
    for i in range(pos.shape[0]):
        out[i] = _regions.inside_region(kind, data, pos[i, 0], pos[i, 1], pos[i, 2])
    return out

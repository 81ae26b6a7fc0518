"""The general DEM engine: :class:`Simulation` (particles, planes, periodic box, regions, run)."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Literal, get_args

import numba
import numba.core.event
import numpy as np
import pandas as pd

import screwdoe._validation as validate

from . import _law, _neighbors, _regions, _step, config
from ._flux import (
    DISK,
    FLUX_MODES,
    POLYGON,
    FluxPlane,
    FluxPlanes,
    FluxSurface,
    FluxSurfaces,
    polygon_frame,
)
from ._insertion import Inserter, Insertion, InsertionStats, place_batch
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

OverlapPolicy = Literal["stop", "warn", "cap"]
OVERLAP_POLICIES = get_args(OverlapPolicy)


class _CompileClock(numba.core.event.Listener):
    """Seconds numba holds its compiler lock (compiling, or loading kernels from its disk cache)
    while installed: the outermost acquisition of the re-entrant lock is timed, nested ones are
    part of it. Calls of kernels that are already loaded never take the lock."""

    def __init__(self):
        self.seconds = 0.0
        self._depth = 0
        self._t0 = 0.0

    def on_start(self, event):
        if self._depth == 0:
            self._t0 = time.perf_counter()
        self._depth += 1

    def on_end(self, event):
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._t0

    def installed(self):
        """Context manager: count while inside."""
        return numba.core.event.install_listener("numba:compiler_lock", self)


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
    """Handle of an outlet region: particles whose centre enters it are deleted (for the domain,
    ``outside=True``: particles whose centre leaves it)."""

    index: int
    region: object
    outside: bool = False

    def to_dict(self) -> dict:
        """Index, region type and whether it deletes outside the region (the domain)."""
        return {"index": self.index, "region": type(self.region).__name__,
                "outside": self.outside}  # fmt: skip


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
        Time numba spent compiling kernels or loading them from its disk cache in this call,
        s: the engine's kernels (their first call in the process), the mesh walls' kernels at
        their first load, and any compiled code a callback calls for the first time.
    rebuilds : int
        Neighbour-list rebuilds.
    deleted : int
        Particles removed by outlets and the domain.
    threads : int
    particle_steps_per_s : float
        Particle-steps (the particles present at each step) per second of ``wall_seconds``.
    inserted : int
        Particles placed by rate insertions.
    insertion_shortfall : int
        Particles rate insertions were due to place and found no room for (dropped).
    max_overlap_ratio : float
        Largest overlap / (smaller) radius at any step of the call.
    """

    steps: int
    simulated_time: float
    wall_seconds: float
    compile_seconds: float
    rebuilds: int
    deleted: int
    threads: int
    particle_steps_per_s: float
    inserted: int = 0
    insertion_shortfall: int = 0
    max_overlap_ratio: float = 0.0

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
        :func:`screwdoe.solver._properties.mixed_interaction`); a pair that is needed and cannot be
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
        Largest overlap / radius the run accepts, in (0, 1) (default
        ``config.OVERLAP_STOP_RATIO``); ``overlap_policy`` says what happens beyond it.
        Scenarios with kinematic walls that can wedge coarse-grained particles transiently
        (screw conveyors) raise it and report the largest overlap instead.
    overlap_policy : {"stop", "warn", "cap"}
        Beyond ``overlap_stop``: ``"stop"`` (default) raises SimulationError after the step
        that passed it; ``"warn"`` warns once per run (the particle ids and the overlap) and
        goes on; ``"cap"`` evaluates every contact law at an overlap of at most
        ``overlap_stop`` x the (smaller) radius (the force stops growing; the positions are not
        changed) and warns once per run when a contact passes it. After a stop the state is
        consistent: the step that passed the limit is complete (time, step count, forces),
        and ``run`` may be called again, e.g. after raising ``overlap_stop`` or changing
        ``overlap_policy`` (both are settable attributes).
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
        overlap_policy, track_dissipation or wall_history_slots.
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
        overlap_policy="stop",
    ):
        self.overlap_stop = config.OVERLAP_STOP_RATIO if overlap_stop is None else overlap_stop
        self.overlap_policy = overlap_policy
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
        # 0, or k + 1 once the centre entered outlet k (counted; the next rebuild removes it)
        self._exit = np.zeros(0, dtype=np.int64)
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
        # walls: handles, the kernels' table (screwdoe.solver._walls.Walls), the mesh walls
        self._walls: list[Wall] = []
        self._wall_table = no_walls()
        self._meshes = Meshes()
        self._flux = FluxPlanes()
        self._surfaces = FluxSurfaces()
        # outlets (the domain is one), rate insertions, the mass balance per material
        self._outlets: list[Outlet] = []
        self._out_kind = np.zeros(0, dtype=np.int64)
        self._out_data = np.zeros((0, 10))
        self._out_mass: list[float] = []
        self._out_count: list[int] = []
        self._out_by_material = np.zeros((0, nm, 2))  # outlet, material: count, mass (kg)
        self._domain: Outlet | None = None
        self._inserters: list[Inserter] = []
        self._added = np.zeros((nm, 2))  # per material: count, mass (kg)
        self._deleted_ids = np.zeros((nm, 2))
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
    @property
    def overlap_stop(self) -> float:
        """Largest overlap / radius the run accepts, in (0, 1); see ``overlap_policy``."""
        return self._overlap_stop

    @overlap_stop.setter
    def overlap_stop(self, value):
        if isinstance(value, bool) or not (isinstance(value, int | float) and 0.0 < value < 1.0):
            raise ValueError(f"overlap_stop must be in (0, 1) (of the radius), got {value!r}")
        self._overlap_stop = float(value)

    @property
    def overlap_policy(self) -> str:
        """What a run does beyond ``overlap_stop``: "stop", "warn" or "cap" (class doc)."""
        return self._overlap_policy

    @overlap_policy.setter
    def overlap_policy(self, value):
        if value not in OVERLAP_POLICIES:
            raise ValueError(f"overlap_policy must be one of {OVERLAP_POLICIES}, got {value!r}")
        self._overlap_policy = value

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
        self._admit(mi, float(rad.min()) if k else None)
        return self._append_particles(pos, rad, mi, vel, omg)

    def _admit(self, mi, r_min):
        """Resolve the pairs of particle material ``mi`` with every particle and wall material
        and check a given dt against its smallest radius ``r_min`` (m; None: no particles)."""
        for other in self._particle_mats | {mi}:
            self._resolve(mi, other)
        for w in self._walls:
            self._resolve(mi, self._mat_index[w.material])
        if self._dt_user is not None:
            self._check_dt(self._dt_user, extra=None if r_min is None else (mi, r_min))

    def _append_particles(self, pos, rad, mi, vel, omg, checked=False):
        """Append k validated particles of material index ``mi`` (arrays as in
        :meth:`add_particles`; ``checked``: placed clear of overlaps, no initial check).
        Returns their ids."""
        k = pos.shape[0]
        _neighbors.wrap_positions(pos, self._box_lo, self._period)
        rho = list(self._materials.values())[mi].density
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
        self._is_new = np.concatenate([self._is_new, np.full(k, not checked, dtype=bool)])
        self._exit = np.concatenate([self._exit, np.zeros(k, dtype=np.int64)])
        self._xref = np.concatenate([self._xref, pos])
        self._wkey = np.concatenate([self._wkey, np.full(k * self._n_slots, -1, dtype=np.int64)])
        self._whist = np.concatenate([self._whist, np.zeros((k * self._n_slots, _law.HIST_WIDTH))])
        if k:
            self._particle_mats.add(mi)
        self._added[mi] += (k, float(mass.sum()))
        self._flux.on_add(k, self._pos, self._period)
        self._surfaces.on_add(k)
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

        See :func:`screwdoe.solver.regions.fill` for ``radius``, ``count``, ``solid_fraction`` and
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

        A particle is counted at the step its centre enters and removed at the next
        neighbour-list rebuild, before the next callback, or at the end of the run, whichever
        comes first; until then it moves on and interacts (at most half the Verlet skin), so
        an outlet forces no rebuild of its own.

        Returns
        -------
        Outlet
            Handle for :meth:`outlet_mass` and :meth:`outlet_count`.
        """
        kind, data = region.encode()
        return self._new_outlet(region, kind, data, outside=False)

    def _new_outlet(self, region, kind, data, outside) -> Outlet:
        out = Outlet(index=len(self._outlets), region=region, outside=outside)
        self._outlets.append(out)
        self._out_kind = np.append(self._out_kind, kind)
        self._out_data = np.vstack([self._out_data, data])
        self._out_mass.append(0.0)
        self._out_count.append(0)
        nm = len(self._materials)
        self._out_by_material = np.concatenate([self._out_by_material, np.zeros((1, nm, 2))])
        return out

    def set_domain(self, region) -> Outlet:
        """Delete every particle whose centre leaves the box ``region``; its mass is counted.

        Along periodic axes the domain is unbounded (the box's bounds there are ignored).
        Particles outside the box when it is set are counted at the next step. Deletion
        follows :meth:`add_outlet`'s rule.

        Parameters
        ----------
        region : screwdoe.solver.Box
            The domain, m.

        Returns
        -------
        Outlet
            Handle (``outside=True``) for :meth:`outlet_mass` and :meth:`outlet_count`.

        Raises
        ------
        ValueError
            A region that is not a Box, or a domain already set.
        """
        from .regions import Box

        if not isinstance(region, Box):
            raise ValueError(f"region must be a screwdoe.solver.Box, got {type(region).__name__}")
        if self._domain is not None:
            raise ValueError(f"domain must be set once, got a second one ({region!r})")
        _, data = region.encode()
        for a in range(3):
            if self._period[a] > 0:
                data[a], data[a + 3] = -math.inf, math.inf
        self._domain = self._new_outlet(region, _regions.OUTSIDE_BOX, data, outside=True)
        return self._domain

    def outlet_mass(self, outlet, material=None) -> float:
        """Mass (kg) deleted by ``outlet`` (or the domain) so far; of ``material`` only if given."""
        idx = self._outlet_index(outlet)
        if material is None:
            return self._out_mass[idx]
        return float(self._out_by_material[idx, self._material_index(material), 1])

    def outlet_count(self, outlet, material=None) -> int:
        """Particles deleted by ``outlet`` (or the domain) so far, of ``material`` only if given."""
        idx = self._outlet_index(outlet)
        if material is None:
            return self._out_count[idx]
        return int(self._out_by_material[idx, self._material_index(material), 0])

    def _outlet_index(self, outlet):
        idx = outlet.index if isinstance(outlet, Outlet) else int(outlet)
        if not 0 <= idx < len(self._outlets):
            raise ValueError(f"outlet must be one of this simulation's outlets, got {outlet!r}")
        return idx

    def delete_particles(self, ids) -> float:
        """Delete the particles with these ids (also from a :meth:`run` callback).

        Parameters
        ----------
        ids : (k,) int
            Stable ids (:attr:`ids`), each present once.

        Returns
        -------
        float
            Their mass, kg (also counted per material in :meth:`mass_balance`).

        Raises
        ------
        ValueError
            An id that is not present, or one given twice.
        """
        want = np.asarray(ids, dtype=np.int64).reshape(-1)
        uniq, counts = np.unique(want, return_counts=True)
        if (counts > 1).any():
            raise ValueError(f"ids must be unique, got {int(uniq[counts > 1][0])} twice")
        gone = np.isin(self._pid, want)
        if int(gone.sum()) != want.size:
            missing = np.setdiff1d(want, self._pid)
            raise ValueError(f"ids must be present, got unknown id {int(missing[0])}")
        mass = float(self._mass[gone].sum())
        nm = len(self._materials)
        self._deleted_ids[:, 0] += np.bincount(self._mat[gone], minlength=nm)
        self._deleted_ids[:, 1] += np.bincount(
            self._mat[gone], weights=self._mass[gone], minlength=nm
        )
        self._delete(gone)
        self._stale = True
        return mass

    def _delete(self, gone):
        """Remove the particles of the mask ``gone`` (engine order), banking their flux
        crossings. The kept particles past the new count move into the holes, so a deletion
        moves as many rows as it deletes; the rebuild that follows every deletion re-sorts."""
        self._flux.on_delete(gone, self._pos, self._period, self._mass)
        self._surfaces.on_delete(gone, self._mass)
        n = gone.shape[0]
        m = n - int(np.count_nonzero(gone))
        holes = np.flatnonzero(gone[:m])
        tail = m + np.flatnonzero(~gone[m:])
        s = self._n_slots
        for name in (*self._PER_PARTICLE, "_xref"):
            a = getattr(self, name)
            a[holes] = a[tail]
            setattr(self, name, a[:m])
        for name in ("_wkey", "_whist"):
            a = getattr(self, name)
            rows = a.reshape(n, s, *a.shape[1:])
            rows[holes] = rows[tail]
            setattr(self, name, a[: m * s])
        perm = np.arange(m)
        perm[holes] = tail
        self._flux.on_permute(perm)
        self._surfaces.on_permute(perm)

    def mass_balance(self) -> pd.DataFrame:
        """Particles and mass per material: added, present and deleted.

        Returns
        -------
        pandas.DataFrame
            Index ``material``; columns added_count, added_mass (kg; :meth:`add_particles`,
            :meth:`fill` and rate insertions), present_count, present_mass, outlet_count,
            outlet_mass (outlets and the domain), deleted_ids_count, deleted_ids_mass
            (:meth:`delete_particles`). Added = present + outlet + deleted_ids, exactly in
            counts and to round-off in mass.
        """
        nm = len(self._materials)
        present = np.zeros((nm, 2))
        present[:, 0] = np.bincount(self._mat, minlength=nm)
        present[:, 1] = np.bincount(self._mat, weights=self._mass, minlength=nm)
        outlets = self._out_by_material.sum(axis=0) if self._outlets else np.zeros((nm, 2))
        cols = {}
        for name, table in (("added", self._added), ("present", present), ("outlet", outlets),
                            ("deleted_ids", self._deleted_ids)):  # fmt: skip
            cols[f"{name}_count"] = table[:, 0].astype(np.int64)
            cols[f"{name}_mass"] = table[:, 1]
        return pd.DataFrame(cols, index=pd.Index(list(self._materials), name="material"))

    # -------------------------------------------------------------- insertion
    def add_insertion(self, region, radius, material, *, count_rate=None, mass_rate=None,
                      every, velocity=(0.0, 0.0, 0.0), seed=0, start=None,
                      stop=None) -> Insertion:  # fmt: skip
        """Insert particles into ``region`` at a rate, inside the step loop (as LIGGGHTS'
        ``fix insert/rate/region``; see ``screwdoe.solver._insertion``).

        Every ``every`` steps a batch worth rate x every x dt is placed where it fits: fully
        inside the region, clear of the particles and of every plane and mesh wall. Particles
        that find no room within ``config.INSERT_ATTEMPTS_PER_PARTICLE`` random positions are
        dropped and counted as shortfall (:meth:`insertion_stats`, ``RunReport``).

        Parameters
        ----------
        region : Box, Cylinder or Annulus
            Where the particles go, m.
        radius : float or (float, float)
            One radius or the bounds of a uniform distribution, m.
        material : str
            Material name.
        count_rate : float, optional
            Particles per second (> 0). Exactly one of ``count_rate`` and ``mass_rate``.
        mass_rate : float, optional
            kg/s (> 0).
        every : int
            Steps between batches (>= 1).
        velocity : (3,) float
            Initial velocity, m/s.
        seed : int
            The same seed gives the same particles.
        start : float, optional
            Simulated time of the first batch, s (default: the next step).
        stop : float, optional
            No batch from this simulated time on, s (default: never).

        Returns
        -------
        Insertion
            Handle for :meth:`insertion_stats`.

        Raises
        ------
        ValueError
            Bad radius, rates, every, velocity, seed, start or stop, an unknown or unresolvable
            material, or a given dt above the safe limit for these particles.
        """
        from .regions import Annulus, Box, Cylinder, radius_bounds

        if not isinstance(region, Box | Cylinder | Annulus):
            raise ValueError(
                "region must be a screwdoe.solver.Box, Cylinder or Annulus, "
                f"got {type(region).__name__}"
            )
        r_min, r_max = radius_bounds(radius)
        if (count_rate is None) == (mass_rate is None):
            raise ValueError(
                f"add_insertion needs exactly one of count_rate and mass_rate, got "
                f"count_rate={count_rate!r}, mass_rate={mass_rate!r}"
            )
        if count_rate is not None:
            rate = validate.positive("count_rate", count_rate, unit="particles/s")
        else:
            rate = validate.positive("mass_rate", mass_rate, unit="kg/s")
        every = validate.positive_int("every", every)
        vel = _vec3("velocity", velocity)
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        t0 = self.time if start is None else validate.finite("start", start)
        if stop is not None and not validate.finite("stop", stop) > t0:
            raise ValueError(f"stop must be > start ({t0:g} s), got {stop!r}")
        mi = self._material_index(material)
        lo, hi = region.bounds()
        if np.any(hi - lo < 2.0 * r_max):
            raise ValueError(
                f"region must be wider than a particle (2 r_max = {2 * r_max:g} m) on every "
                f"axis, got extents {tuple(np.round(hi - lo, 12))}"
            )
        self._admit(mi, r_min)
        self._particle_mats.add(mi)
        self._stale = True  # the next run's rebuild sizes the mesh bins for these particles
        handle = Insertion(index=len(self._inserters), region=region, material=material)
        self._inserters.append(
            Inserter(handle, region, r_min, r_max, mi, self._materials[material].density, rate,
                     mass_rate is not None, every, vel, int(seed), start, stop, self._period,
                     self._box_lo)
        )  # fmt: skip
        return handle

    def insertion_stats(self, insertion) -> InsertionStats:
        """What ``insertion`` has inserted and failed to insert so far."""
        idx = insertion.index if isinstance(insertion, Insertion) else -1
        if not 0 <= idx < len(self._inserters):
            raise ValueError(
                f"insertion must be one of this simulation's insertions, got {insertion!r}"
            )
        return self._inserters[idx].stats()

    # --------------------------------------------------------------- numerics
    def rayleigh_time(self) -> float:
        """Smallest Rayleigh time over the particles and the particles rate insertions will
        add, s (inf without either)."""
        best = math.inf
        mats = list(self._materials.values())
        for mi in self._particle_mats:
            sel = self._mat == mi
            if sel.any():
                best = min(best, rayleigh_time(mats[mi], float(self._rad[sel].min())))
        for ins in self._inserters:
            best = min(best, rayleigh_time(mats[ins.material], ins.r_min))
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
        "_inv_inertia", "_mat", "_pid", "_origin", "_is_new", "_exit",
    )  # fmt: skip

    def _permute(self, perm):
        """Reorder every per-particle array by the permutation ``perm`` (a rebuild's re-sort):
        new index k is old index perm[k]. Applied in place, one array at a time, so the rebuild
        makes no second copy of the state or the wall history."""
        n = self._pos.shape[0]
        if n == 0:
            return
        done = np.empty(n, dtype=np.uint8)
        for name in (*self._PER_PARTICLE, "_wkey", "_whist"):
            a = getattr(self, name)
            if not a.flags.c_contiguous:
                a = np.ascontiguousarray(a)
                setattr(self, name, a)
            _neighbors.permute_rows(a.reshape(n, -1), perm, done)
        self._flux.on_permute(perm)
        self._surfaces.on_permute(perm)

    def _reach_radii(self):
        """The radii the mesh bins must reach: the particles', and the largest a rate insertion
        will add (the bins serve its overlap check before the particle exists)."""
        if not self._inserters:
            return self._rad
        return np.append(self._rad, max(ins.r_max for ins in self._inserters))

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
        lists = (self._xref, self._rad, WallHistory(self._wkey, self._whist))
        self._meshes.on_rebuild(t, self._wall_table, self._reach_radii(), self._range_extra,
                                self.time, self._skin, lists)  # fmt: skip

    def _overlaps(self, mask):
        """The largest overlaps of the particles in ``mask`` (engine order): a list of
        (ratio, reference, where) for the particle pairs, the mesh walls and each plane, in
        that order; ratio is overlap / the smaller radius ("of the smaller radius") for pairs,
        overlap / the radius ("of the radius") for walls."""
        out = []
        ratio, i, j = _neighbors.largest_new_overlap(
            self._pos, self._rad, self._start, self._nbr, mask, self._period
        )
        if i >= 0:
            where = f"between particles {int(self._pid[i])} and {int(self._pid[j])}"
            out.append((ratio, "of the smaller radius", where))
        ratio, k = self._meshes.initial_overlaps(
            mask, self._pos, self._wall_table, self._rad, self._range_extra, self.time
        )
        if k >= 0:
            where = f"between particle {int(self._pid[k])} and a mesh wall"
            out.append((ratio, "of the radius", where))
        table = self._wall_table
        for w, wall in enumerate(self._walls):
            if table.kind[w] != PLANE:
                continue
            d = (self._pos[mask] - table.point[w]) @ table.normal[w]
            r = self._rad[mask]
            ratio = np.where(d > -r, (r - d) / r, 0.0)
            if ratio.size:
                k = int(np.argmax(ratio))
                where = f"between particle {int(self._pid[mask][k])} and wall {wall.name!r}"
                out.append((float(ratio[k]), "of the radius", where))
        return out

    def _check_initial_overlaps(self):
        new = self._is_new
        if not new.any():
            return
        limit = config.INITIAL_OVERLAP_LIMIT
        for ratio, reference, where in self._overlaps(new):
            if ratio > limit:
                advice = (
                    "; place them further apart (e.g. with Simulation.fill)"
                    if where.startswith("between particles")
                    else ""
                )
                raise ValueError(
                    f"initial overlap must be <= {limit:.0%} {reference}, got {ratio:.3g} {where}"
                    f"{advice}"
                )
        self._is_new[:] = False

    def _prepare(self, dt):
        """Neighbour list, initial-overlap check and forces of the current state (the start of
        a run, or after a callback changed particles, walls or interactions)."""
        self._rebuild()
        self._check_initial_overlaps()
        self._forces_only(dt)
        self._stale = False

    # -------------------------------------------------------------------- run
    def _mesh_data(self):
        return self._meshes.data(self._wall_table, self._reach_radii(), self._range_extra,
                                 self.time)  # fmt: skip

    def _stepping_mesh_data(self):
        """The mesh kernel data with neighbour lists of the current particles (built from the
        rebuild's positions if the data were reassembled since, e.g. for a new thread count)."""
        data = self._mesh_data()
        if not self._meshes.lists_built_for(self._pos.shape[0]):
            self._meshes.build_lists(self._xref, self._rad, WallHistory(self._wkey, self._whist))
            data = self._mesh_data()
        return data

    def _law_kernels(self):
        """(advance, forces) entry points of this law."""
        return _step.KERNELS[self._codes]

    def _cap_ratio(self) -> float:
        """The overlap / radius the contact law sees at most: ``overlap_stop`` with the "cap"
        policy, else no cap (inf)."""
        return self.overlap_stop if self.overlap_policy == "cap" else math.inf

    def _args_common(self):
        """The kernels' named groups: particle state, neighbour list, walls, mesh walls and
        wall history."""
        state = _step.ParticleState(
            self._pos, self._vel, self._omg, self._rad, self._mass, self._inertia, self._mat
        )
        nbl = _step.NeighborList(self._start, self._nbr, self._hist)
        mesh_walls = self._stepping_mesh_data()
        return state, nbl, self._wall_table, mesh_walls, WallHistory(self._wkey, self._whist)

    def _forces_only(self, dt):
        state, nbl, walls, mesh_walls, wh = self._args_common()
        self._meshes.sync_omega(self.time, walls)
        self._law_kernels()[1](
            self._prm, state, self._frc, self._trq, nbl, walls, mesh_walls, wh, self._bufs,
            self._bounds, self._period, dt, self.gravity, float(np.linalg.norm(self.gravity)),
            self._range_extra, self._cap_ratio(), self._run_stats,
        )  # fmt: skip

    def _advance(self, nsteps, resume, dt, stop_ratio, stop_after):
        """Up to ``nsteps`` steps in one compiled call; ``stop_ratio`` the overlap ratio that
        stops it, ``stop_after`` the step of the call that opens with an insertion (-1: none)."""
        self._mesh_data()
        self._meshes.before_advance(nsteps, dt, self.time, self._wall_table)
        state, nbl, walls, mesh_walls, wh = self._args_common()
        controls = _step.StepControls(
            0.5 * self._skin, float(stop_ratio), self._cap_ratio(), int(stop_after)
        )
        result = self._law_kernels()[0](
            int(nsteps), bool(resume), self._prm, state,
            self._inv_mass, self._inv_inertia, self._frc, self._trq, self._xref, nbl, walls,
            mesh_walls, wh, self._bufs, self._bounds, self._period, dt, self.gravity,
            float(np.linalg.norm(self.gravity)), self._range_extra, controls, self._out_kind,
            self._out_data, self._exit, self._surfaces.data(), self._run_stats,
        )  # fmt: skip
        self._meshes.after_advance()
        if self._outlets:
            self._count_exits()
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
            ``callback(sim)`` after every ``every`` steps. It may add particles, walls,
            outlets, flux surfaces or rate insertions, delete particles or change the
            interactions: the next step sees them (the neighbour list is rebuilt and the forces
            of the current state evaluated, as at the start of a run). With ``dt=None`` a
            callback may not add particles that would lower the time step.
        every : int
            Steps between callbacks (>= 1).

        Returns
        -------
        RunReport

        Raises
        ------
        ValueError
            Bad duration/every, dt above the safe limit, initial overlaps beyond the limit,
            particles added in a callback that lower the default time step.
        SimulationError
            Overlap beyond ``overlap_stop`` (with ``overlap_policy="stop"``; the state stays
            consistent and ``run`` may be called again), a non-finite value, or full wall
            history slots (with advice).
        """
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError(f"duration must be >= 0 s, got {duration!r}")
        if int(every) != every or every < 1:
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        clock = _CompileClock()
        try:
            with clock.installed():
                return self._run(duration, callback, int(every), clock)
        except BaseException:
            self._flush_exits()  # after a stop too (_run flushes on its own way out)
            raise

    def _needs_prepare(self) -> bool:
        bufs = self._bufs
        return self._stale or bufs is None or bufs.force.shape[0] != numba.get_num_threads()

    def _run(self, duration, callback, every, clock) -> RunReport:
        compile_s = self._warm_up()
        c_warm = clock.seconds
        n = self._pos.shape[0]
        dt = self.dt
        if self._dt_user is not None:
            self._check_dt(dt)
        if n == 0 and not (self._inserters and self._insertion_pending(dt)):
            self.time += duration
            return RunReport(0, duration, 0.0, compile_s, 0, 0, numba.get_num_threads(), 0.0)
        nsteps = int(round(duration / dt))
        c0 = clock.seconds  # compile time from here on is taken out of the stepping time
        t0 = time.perf_counter()
        rebuilds0 = self.rebuild_count
        deleted = inserted = shortfall = 0
        particle_steps = 0
        if self._needs_prepare():
            self._prepare(dt)
        self._run_stats[3] = 0.0
        warned = policy_warned = False
        stop_ratio = self.overlap_stop
        done = 0
        resume = False
        free_run = max(1, config.PARTICLE_STEPS_PER_CALL // max(n, 1))
        while done < nsteps:
            if callback is None:
                chunk = min(nsteps - done, free_run)
            else:
                chunk = min(nsteps - done, every - (self.step_count % every))
            stop_after = self._insertion_offset(chunk, dt) if self._inserters else -1
            n_now = self._pos.shape[0]
            steps, code = self._advance(chunk, resume, dt, stop_ratio, stop_after)
            resume = False
            done += steps
            self.step_count += steps
            self.time += steps * dt
            particle_steps += n_now * steps
            if not warned and self._run_stats[3] > config.OVERLAP_WARN_RATIO:
                warnings.warn(
                    f"largest overlap {self._run_stats[3]:.2%} of the radius exceeds "
                    f"{config.OVERLAP_WARN_RATIO:.0%}; check dt, impact speeds and stiffness",
                    RuntimeWarning,
                    stacklevel=3,
                )
                warned = True
            if code == _step.OUTLET_HIT:
                resume = True  # counted in _advance; removed at the next rebuild
                continue
            if code in (_step.NEED_REBUILD, _step.INSERT_DUE):
                # mid-step: the drift of step `step_count` is done, its forces are not
                deleted += self._remove_exits()
                added, short = self._insert_due(dt) if self._inserters else (0, 0)
                inserted += added
                shortfall += short
                if added:
                    free_run = min(free_run, self._free_run())
                if self._pos.shape[0] == 0 and not self._insertion_pending(dt):
                    self.time += (nsteps - done) * dt
                    self.step_count += nsteps - done
                    done = nsteps
                    break
                self._rebuild()
                self._stale = False  # the particles just inserted are in the new list
                resume = True
                continue
            if code == _step.OVERLAP_LIMIT:
                if self.overlap_policy == "stop":
                    raise SimulationError(
                        f"largest overlap {self._run_stats[2]:.2%} of the radius "
                        f"({self._worst_overlap()[2]}) passed the limit {self.overlap_stop:.0%} "
                        f"at t = {self.time:.6g} s; reduce dt (now {dt:.3g} s), the impact "
                        "speeds, or soften less. The state is consistent at the end of that "
                        "step: run() may go on, e.g. with a larger overlap_stop or "
                        "overlap_policy='warn' or 'cap'"
                    )
                if not policy_warned:
                    self._warn_overlap(dt)
                    policy_warned = True
                stop_ratio = math.inf  # warned once: the loop no longer stops for it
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
                deleted += self._flush_exits()  # the callback sees no particle past an outlet
                callback(self)
                if self._needs_prepare():
                    self._after_callback(dt)
                    free_run = min(free_run, self._free_run())
        deleted += self._flush_exits()
        wall = time.perf_counter() - t0 - (clock.seconds - c0)
        return RunReport(
            steps=done,
            simulated_time=done * dt,
            wall_seconds=wall,
            compile_seconds=compile_s + clock.seconds - c_warm,
            rebuilds=self.rebuild_count - rebuilds0,
            deleted=deleted,
            threads=numba.get_num_threads(),
            particle_steps_per_s=particle_steps / wall if wall > 0 else 0.0,
            inserted=inserted,
            insertion_shortfall=shortfall,
            max_overlap_ratio=float(self._run_stats[3]),
        )

    def _free_run(self) -> int:
        return max(1, config.PARTICLE_STEPS_PER_CALL // max(self._pos.shape[0], 1))

    def _after_callback(self, dt):
        """A callback changed particles, walls or interactions: prepare the next step as a run
        starts (the same time step: a lower default is refused)."""
        if self._dt_user is None and self.dt < dt * (1.0 - 1e-12):
            raise ValueError(
                f"particles added in a callback must not lower the time step, got the default "
                f"dt {self.dt:.3g} s below this run's {dt:.3g} s; give Simulation(dt=...) or "
                "add them before run()"
            )
        self._prepare(dt)

    def _worst_overlap(self):
        """(ratio, reference, where) of the largest overlap of any particle (see _overlaps)."""
        found = self._overlaps(np.ones(self._pos.shape[0], dtype=bool))
        return max(found, key=lambda item: item[0]) if found else (0.0, "", "no contact")

    def _warn_overlap(self, dt):
        ratio, reference, where = self._worst_overlap()
        effect = (
            "the run goes on (overlap_policy='warn')"
            if self.overlap_policy == "warn"
            else "contact forces are evaluated at no more than that overlap (overlap_policy='cap')"
        )
        warnings.warn(
            f"overlap {ratio:.2%} {reference} {where} passed overlap_stop "
            f"{self.overlap_stop:.0%} at t = {self.time:.6g} s; {effect}. Check dt (now "
            f"{dt:.3g} s), the impact speeds and the stiffness",
            RuntimeWarning,
            stacklevel=4,
        )

    def _insertion_offset(self, chunk, dt) -> int:
        """The step of the next call (0 .. chunk - 1; 0 only when it does not resume a step)
        whose opening drift is followed by an insertion, or -1."""
        due = [e for e in (ins.schedule(self.step_count, self.time, dt) for ins in self._inserters)
               if e >= 0]  # fmt: skip
        if not due:
            return -1
        k = max(0, min(due) - self.step_count)
        return k if k < chunk else -1

    def _insertion_pending(self, dt) -> bool:
        return any(ins.schedule(self.step_count, self.time, dt) >= 0 for ins in self._inserters)

    def _insert_due(self, dt):
        """Place the batches due at the step in progress (mid-step). Returns (inserted,
        shortfall) particle counts."""
        added = short = 0
        for ins in self._inserters:
            step = ins.schedule(self.step_count, self.time, dt)
            if step < 0 or step > self.step_count:
                continue
            pos, rad, budget, pending, s_count, s_mass = place_batch(
                ins.batch(dt), self._pos, self._rad, self._period, self._wall_table,
                self._mesh_data(),
            )  # fmt: skip
            k = rad.shape[0]
            self._append_particles(pos, rad, ins.material, np.tile(ins.velocity, (k, 1)),
                                   np.zeros((k, 3)), checked=True)  # fmt: skip
            ins.done(budget, pending, self._mass[self._mass.shape[0] - k :], s_count, s_mass)
            added += k
            short += s_count
        return added, short

    def _count_exits(self):
        """Count the particles the last compiled call marked in an outlet (``_exit`` k + 1) at
        that outlet, and mark them counted (-(k + 1)); they stay in the state until
        :meth:`_remove_exits`, at the next rebuild."""
        new = self._exit > 0
        if not new.any():
            return
        outlet = self._exit[new] - 1
        mat, mass = self._mat[new], self._mass[new]
        nm = len(self._materials)
        for k in np.unique(outlet):
            sel = outlet == k
            self._out_mass[k] += float(mass[sel].sum())
            self._out_count[k] += int(sel.sum())
            self._out_by_material[k, :, 0] += np.bincount(mat[sel], minlength=nm)
            self._out_by_material[k, :, 1] += np.bincount(mat[sel], weights=mass[sel], minlength=nm)
        self._exit[new] = -self._exit[new]

    def _remove_exits(self) -> int:
        """Delete the particles counted at an outlet (the caller rebuilds); how many."""
        gone = self._exit != 0
        count = int(gone.sum())
        if count:
            self._delete(gone)
        return count

    def _flush_exits(self) -> int:
        """:meth:`_remove_exits` and the rebuild it needs, at the end of a step."""
        count = self._remove_exits()
        if count:
            self._rebuild()
        return count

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
            :meth:`wall_fields`; default the mild-steel values of ``screwdoe.solver.materials``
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

    def add_flux_disk(self, center, normal, radius, *, mode="net") -> FluxSurface:
        """Count the mass crossing the disk of ``radius`` (m) about ``center`` (m) facing
        ``normal``.

        Parameters
        ----------
        center, normal : (3,) float
            m; the positive direction (normalised).
        radius : float
            m (> 0).
        mode : {"net", "once"}
            ``"net"``: crossings along the normal count +1, against it -1; ``"once"``: each
            particle counts once, the first time it crosses along the normal.

        Returns
        -------
        FluxSurface
            Handle for :meth:`flux_mass`, :meth:`flux_count` and :meth:`reset_flux`.

        Raises
        ------
        ValueError
            Non-finite center, zero normal, radius <= 0, an unknown mode, or a disk reaching
            half a period or more from its centre along a periodic axis.

        Notes
        -----
        A particle crosses when its centre's path over one step passes through the disk
        (the boundary included), counted in the compiled step loop. Along periodic axes the
        disk's periodic images count too.
        """
        c = _vec3("center", center)
        n = self._unit_normal(normal)
        r = validate.positive("radius", radius, unit="m")
        extent = r * np.sqrt(np.clip(1.0 - n**2, 0.0, 1.0))
        return self._add_surface(DISK, mode, c, n, r, np.zeros((0, 2)), extent, {"radius": r})

    def add_flux_polygon(self, vertices, *, mode="net") -> FluxSurface:
        """Count the mass crossing a planar polygon (convex or not).

        Parameters
        ----------
        vertices : (k, 3) float
            Corners in order, m (k >= 3, on one plane); the positive direction is the normal
            by the right-hand rule of that order.
        mode : {"net", "once"}
            As :meth:`add_flux_disk`.

        Returns
        -------
        FluxSurface

        Raises
        ------
        ValueError
            Fewer than 3 or non-finite corners, zero area, corners off one plane, an unknown
            mode, or a polygon reaching half a period from its centre along a periodic axis.
        """
        center, normal, corners = polygon_frame(vertices)
        arr = np.asarray(vertices, dtype=float)
        extent = np.abs(arr - center).max(axis=0)
        fields = {"vertices": tuple(map(tuple, arr))}
        return self._add_surface(POLYGON, mode, center, normal, 0.0, corners, extent, fields)

    def _unit_normal(self, normal):
        n = _vec3("normal", normal)
        norm = float(np.linalg.norm(n))
        if norm == 0.0:
            raise ValueError(f"normal must have non-zero length, got {tuple(normal)!r}")
        return n / norm

    def _add_surface(self, shape, mode, center, normal, radius, corners, extent, fields):
        if mode not in FLUX_MODES:
            raise ValueError(f"mode must be one of {FLUX_MODES}, got {mode!r}")
        for a in range(3):
            if self._period[a] > 0 and extent[a] >= 0.5 * self._period[a]:
                raise ValueError(
                    f"flux surface must reach less than half the period "
                    f"({0.5 * self._period[a]:g} m) from its centre along periodic axis "
                    f"{'xyz'[a]!r}, got {extent[a]:g} m"
                )
        return self._surfaces.add(shape, mode, center, normal, radius, corners, fields,
                                  self._pos.shape[0])  # fmt: skip

    def flux_mass(self, flux) -> float:
        """Signed mass (kg) through the flux plane or surface since it was added or last reset
        (for a ``"once"`` surface: the mass of the particles counted)."""
        if isinstance(flux, FluxSurface):
            return self._surfaces.mass(self._surfaces.index(flux), self._mass)
        return self._flux.mass(self._flux.index(flux), self._pos, self._period, self._mass)

    def flux_count(self, flux) -> int:
        """Signed number of particle crossings of the flux plane or surface since it was added
        or last reset (for a ``"once"`` surface: the particles counted)."""
        if isinstance(flux, FluxSurface):
            return self._surfaces.crossings(self._surfaces.index(flux))
        return self._flux.count(self._flux.index(flux), self._pos, self._period)

    def reset_flux(self, flux) -> None:
        """Restart the count of :meth:`flux_mass` at zero (a ``"once"`` surface still never
        counts a particle twice)."""
        if isinstance(flux, FluxSurface):
            self._surfaces.reset(self._surfaces.index(flux))
            return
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

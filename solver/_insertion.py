"""Rate insertion of a :class:`solver.Simulation` (as LIGGGHTS' ``fix insert/rate/region``).

An insertion puts particles into a region at a rate (particles/s or kg/s), one batch every
``every`` steps, each particle where it fits: fully inside the region, clear of every particle
and of every plane and mesh wall. What does not fit within ``config.INSERT_ATTEMPTS_PER_PARTICLE``
random positions is counted as shortfall and dropped (not carried over to the next batch).

Schedule: the step loop stops itself (``solver._step.INSERT_DUE``) right after the drift that
opens the step of a batch; :func:`place_batch` places the batch there, the host appends the
particles and rebuilds the neighbour list (a rebuild the new particles need anyway), and the
step is completed with them. The batch of event j is worth ``rate x every x dt`` (particles or
kg) plus what earlier batches left unspent (less than one particle): over any window the
particles inserted plus the shortfall equal rate x time to within one particle. In mass mode
the radius drawn last, which did not fit the budget, is kept for the next batch, so the radii
inserted are the uniform draws in order. Each batch is seeded from (seed, event index): the
same seed gives the same particles.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from . import config
from ._mesh_kernels import mesh_overlap_ratios
from ._neighbors import min_image
from ._regions import grid_add, grid_overlaps, inside_region, sphere_grid
from ._walls import PLANE

Batch = namedtuple(
    "Batch",
    [
        "kind",  # int: region kind (screwdoe.solver._regions)
        "data",  # (10,) float: region data
        "lo",  # (3,) float: region bounding box, m
        "hi",  # (3,) float, m
        "center",  # (3,) float: centre of the bounding box, m (nearest periodic image)
        "periodic_grid",  # (3,) bool: the region spans the period along this axis
        "r_min",  # float: radii are uniform in [r_min, r_max], m
        "r_max",  # float, m
        "density",  # float: kg/m3
        "by_mass",  # bool: the budget is in kg (else in particles)
        "budget",  # float: what this batch may insert, kg or particles
        "pending_radius",  # float: the radius to place first (m), or <= 0 to draw one
        "attempts",  # int: random positions tried per particle
        "seed",  # int: seed of this batch
    ],
)


@njit(cache=True)
def _touches_walls(walls, mesh_walls, x, r, cand_pos, cand_rad, best):
    """True when the sphere (x (3,) m, r m) touches a plane (or lies behind it) or a mesh."""
    for w in range(walls.kind.shape[0]):
        if walls.kind[w] == PLANE:
            d = (
                (x[0] - walls.point[w, 0]) * walls.normal[w, 0]
                + (x[1] - walls.point[w, 1]) * walls.normal[w, 1]
                + (x[2] - walls.point[w, 2]) * walls.normal[w, 2]
            )
            if d < r:
                return True
    if mesh_walls.meshes.wall.shape[0] == 0:
        return False
    for a in range(3):
        cand_pos[0, a] = x[a]
    cand_rad[0] = r
    best[0] = 0.0
    mesh_overlap_ratios(mesh_walls, cand_pos, cand_rad, best)
    return best[0] > 0.0


@njit(cache=True)
def place_batch(batch, pos, rad, period, walls, mesh_walls):
    """Place one insertion batch (see the module doc).

    Parameters
    ----------
    batch : Batch
    pos : (n, 3) float
        Centres of the particles in the simulation, m.
    rad : (n,) float
        Their radii, m.
    period : (3,) float
        Period per axis, m (0: not periodic).
    walls : screwdoe.solver._walls.Walls
    mesh_walls : screwdoe.solver._mesh_kernels.MeshWalls
        Bins for spheres up to ``batch.r_max`` at least.

    Returns
    -------
    new_pos : (k, 3) float
        m.
    new_rad : (k,) float
        m.
    budget : float
        What is left of the budget (kg or particles).
    pending_radius : float
        The radius drawn that did not fit the budget, m.
    short_count : int
        Particles that found no place.
    short_mass : float
        Their mass, kg.
    """
    np.random.seed(batch.seed)  # noqa: NPY002 - numba supports the legacy seeding API only
    lo, hi, center, pgrid = batch.lo, batch.hi, batch.center, batch.periodic_grid
    n = pos.shape[0]
    r_ex = 0.0
    for i in range(n):
        r_ex = max(r_ex, rad[i])
    reach = batch.r_max + r_ex
    near_pos = np.empty((n, 3))
    near_rad = np.empty(n)
    m = 0
    for i in range(n):
        keep = True
        for a in range(3):
            x = pos[i, a]
            if period[a] > 0.0 and not pgrid[a]:
                x = center[a] + min_image(x - center[a], period[a])
            if not pgrid[a] and (x < lo[a] - reach or x > hi[a] + reach):
                keep = False
            near_pos[m, a] = x
        if keep:
            near_rad[m] = rad[i]
            m += 1
    unit = 4.0 / 3.0 * math.pi * batch.density
    cheapest = unit * batch.r_min**3 if batch.by_mass else 1.0
    max_new = int(batch.budget / cheapest * (1.0 + 1e-9)) + 1
    grid = sphere_grid(lo, hi, 2.0 * max(batch.r_max, r_ex), period, pgrid, m + max_new)
    for k in range(m):
        grid_add(grid, near_pos[k], near_rad[k])
    new_pos = np.empty((max_new, 3))
    new_rad = np.empty(max_new)
    cand_pos = np.zeros((1, 3))
    cand_rad = np.zeros(1)
    best = np.zeros(1)
    x = np.empty(3)
    budget = batch.budget
    pending = batch.pending_radius
    placed = 0
    short_count = 0
    short_mass = 0.0
    while placed < max_new:
        if pending > 0.0:
            r = pending
        else:
            r = batch.r_min + (batch.r_max - batch.r_min) * np.random.random()  # noqa: NPY002
        mass = unit * r**3
        cost = mass if batch.by_mass else 1.0
        if cost > budget + 1e-9 * cost:
            pending = r
            break
        budget -= cost
        pending = 0.0
        found = False
        for _ in range(batch.attempts):
            for a in range(3):
                x[a] = lo[a] + (hi[a] - lo[a]) * np.random.random()  # noqa: NPY002
            if not inside_region(batch.kind, batch.data, x[0], x[1], x[2], r):
                continue
            if grid_overlaps(grid, x, r):
                continue
            if _touches_walls(walls, mesh_walls, x, r, cand_pos, cand_rad, best):
                continue
            found = True
            break
        if found:
            grid_add(grid, x, r)
            new_pos[placed] = x
            new_rad[placed] = r
            placed += 1
        else:
            short_count += 1
            short_mass += mass
    return (
        new_pos[:placed].copy(), new_rad[:placed].copy(), budget, pending, short_count,
        short_mass,
    )  # fmt: skip


@dataclass(frozen=True)
class Insertion:
    """Handle of a rate insertion: its index, region and material name."""

    index: int
    region: object
    material: str

    def to_dict(self) -> dict:
        """Index, region type and material."""
        return {"index": self.index, "region": type(self.region).__name__,
                "material": self.material}  # fmt: skip


@dataclass(frozen=True)
class InsertionStats:
    """What a rate insertion has done so far.

    Attributes
    ----------
    batches : int
        Insertion events.
    inserted_count : int
    inserted_mass : float
        kg.
    shortfall_count : int
        Particles due that found no place (dropped).
    shortfall_mass : float
        Their mass, kg.
    """

    batches: int
    inserted_count: int
    inserted_mass: float
    shortfall_count: int
    shortfall_mass: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


class Inserter:
    """One rate insertion's parameters, schedule and counters (validated by the caller).

    Parameters
    ----------
    handle : Insertion
    region : Box, Cylinder or Annulus
    r_min, r_max : float
        Radii uniform in [r_min, r_max], m.
    material : int
        Material index.
    density : float
        kg/m3.
    rate : float
        Particles/s, or kg/s when ``by_mass``.
    by_mass : bool
    every : int
        Steps between batches.
    velocity : (3,) float
        Initial velocity of the particles, m/s.
    seed : int
    start, stop : float or None
        Simulated time of the first batch (s; None: the next step), and the time from which no
        batch is inserted (s; None: never).
    period, box_lo : (3,) float
        The simulation's periods (0: not periodic) and periodic box origin, m.
    """

    def __init__(self, handle, region, r_min, r_max, material, density, rate, by_mass, every,
                 velocity, seed, start, stop, period, box_lo):  # fmt: skip
        self.handle = handle
        kind, data = region.encode()
        lo, hi = region.bounds()
        span = np.array([period[a] > 0 and hi[a] - lo[a] >= period[a] * (1 - 1e-12)
                         for a in range(3)])  # fmt: skip
        lo = np.where(span, box_lo, lo)
        hi = np.where(span, box_lo + period, hi)
        self.region = (int(kind), np.asarray(data, float), lo, hi, 0.5 * (lo + hi), span)
        self.r_min, self.r_max = float(r_min), float(r_max)
        self.material = int(material)
        self.density = float(density)
        self.rate = float(rate)
        self.by_mass = bool(by_mass)
        self.every = int(every)
        self.velocity = np.asarray(velocity, float)
        self.seed = int(seed)
        self.start, self.stop = start, stop
        self.next_step = None  # global step index of the next batch, set by schedule()
        self.budget = 0.0
        self.pending = 0.0
        self.batches = 0
        self.inserted_count = 0
        self.inserted_mass = 0.0
        self.short_count = 0
        self.short_mass = 0.0

    def schedule(self, step, time, dt) -> int:
        """The global step index of the next batch (-1: no more), given the current step count
        and time (s) and the time step (s)."""
        if self.next_step is None:
            wait = 0 if self.start is None else math.ceil((self.start - time) / dt - 1e-9)
            self.next_step = step + max(0, wait)
        if self.stop is not None and time + (self.next_step - step) * dt >= self.stop - 1e-12 * dt:
            return -1
        return self.next_step

    def batch(self, dt) -> Batch:
        """The next batch's request: this interval's budget added to what is left over."""
        kind, data, lo, hi, center, span = self.region
        budget = self.budget + self.rate * self.every * dt
        seed = int(np.random.SeedSequence([self.seed, self.batches]).generate_state(1)[0])
        return Batch(kind, data, lo, hi, center, span, self.r_min, self.r_max, self.density,
                     self.by_mass, budget, self.pending, config.INSERT_ATTEMPTS_PER_PARTICLE,
                     seed)  # fmt: skip

    def done(self, budget, pending, masses, short_count, short_mass) -> None:
        """Book a placed batch (``masses`` (k,) kg of the particles added) and move the schedule
        on by ``every`` steps."""
        self.budget = budget
        self.pending = pending
        self.batches += 1
        self.inserted_count += int(masses.shape[0])
        self.inserted_mass += float(np.sum(masses))
        self.short_count += int(short_count)
        self.short_mass += float(short_mass)
        self.next_step += self.every

    def stats(self) -> InsertionStats:
        """The counters as an :class:`InsertionStats`."""
        return InsertionStats(self.batches, self.inserted_count, self.inserted_mass,
                              self.short_count, self.short_mass)  # fmt: skip

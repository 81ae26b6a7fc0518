"""Poured bulk density: the solid fraction of a poured bed clear of the floor and the surface.

Spheres are poured from a region above into a box 8 diameters square that is periodic in x and
y, onto a floor of the material's wall, and left to settle. The bed is measured as a conveyor's
bed is (:func:`solver._bed_packing.measure_points`): random points at least ``3`` diameters above
the floor (clear of the ordered layer on it) and ``3`` diameters below the top of their
one-diameter column (clear of the loose surface), each weighted by the solid density of the
sphere covering it. The pour is the library limestone's calibration pour (3 mm spheres: 30
batches of 40 from 0.14-0.2 m every 0.07 s, a 0.8 s settle), scaled with the particle size
(:mod:`screwdoe.solver.bulk_tests._pour`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from screwdoe.solver import Box, _bed_packing

from . import _pour

#: Margins of the control volume above the floor and below the surface, in particle diameters.
FLOOR_MARGIN_DIAMETERS = 3.0
SURFACE_MARGIN_DIAMETERS = 3.0

#: Random points over the box: about 0.2 % sampling error on the solid fraction (the control
#: volume holds about half of them).
POINTS = 200_000

# the calibration pour for REFERENCE_RADIUS spheres (module docstring), m and s
_SIDE_DIAMETERS = 8.0
_POUR_Z = (0.14, 0.2)
_INTERVAL = 0.07
_SETTLE = 0.8


@dataclass(frozen=True)
class BulkDensityResult:
    """A poured bed's packing (:func:`poured_bulk_density`).

    Attributes
    ----------
    bulk_density : float
        Solid mass / control volume, kg/m3.
    solid_fraction : float
        Sphere volume / control volume.
    control_volume : float
        m3.
    control_points : int
        Random points in the control volume.
    run : RunRecord
        Particles, scale, modulus, the final kinetic energy and the cost.
    """

    bulk_density: float
    solid_fraction: float
    control_volume: float
    control_points: int
    run: _pour.RunRecord

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def poured_bulk_density(material, *, scale: float = 1.0, youngs_modulus: float | None = None,
                        batches: int = 30, count: int = 40, seed: int = 100,
                        points: int = POINTS) -> BulkDensityResult:  # fmt: skip
    """Pour a bed of ``material`` into a laterally periodic box and measure its bulk density.

    Parameters
    ----------
    material : screwdoe.solver.materials.BulkMaterial
    scale : float
        Coarse-graining factor on the material's DEM radii (1: its own particles).
    youngs_modulus : float, optional
        Particle Young's modulus, Pa (default the material's own).
    batches, count : int
        Batches poured and spheres per batch (> 0).
    seed : int
        First batch's placement seed (the measuring points use it too).
    points : int
        Random points over the box (>= 1000).

    Returns
    -------
    BulkDensityResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus, counts or points.
    """
    for name, value, least in (("batches", batches, 1), ("count", count, 1),
                               ("points", points, 1000)):  # fmt: skip
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
    tm = _pour.scaled_material(material, scale, youngs_modulus)
    k, kt, r = tm.length_factor, tm.time_factor, tm.radius
    side = _SIDE_DIAMETERS * 2.0 * r
    sim = _pour.simulation(tm, periodic={"x": (0.0, side), "y": (0.0, side)})
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tm.engine.wall_name)
    start = time.perf_counter()
    region = Box((0.0, 0.0, _POUR_Z[0] * k), (side, side, _POUR_Z[1] * k))
    _pour.pour(sim, region, None, _pour.phases_of(tm), batches=batches, count=count,
               interval=_INTERVAL * kt, settle=_SETTLE * kt, first_seed=seed,
               speed=_pour.POUR_SPEED * kt)  # fmt: skip
    packing = slab_packing(sim.positions, sim.radii, sim.masses, side, seed=seed,
                           points=points)  # fmt: skip
    return BulkDensityResult(
        bulk_density=packing.bulk_density,
        solid_fraction=packing.solid_fraction,
        control_volume=packing.control_volume,
        control_points=packing.control_points,
        run=_pour.run_record(sim, tm, start, seed),
    )


def slab_packing(positions, radii, masses, side: float, *, seed: int = 0,
                 points: int = POINTS) -> _bed_packing.BedPacking:  # fmt: skip
    """The packing of a bed on the floor z = 0 of a box periodic in x and y over [0, side).

    The control volume is ``FLOOR_MARGIN_DIAMETERS`` above the floor and
    ``SURFACE_MARGIN_DIAMETERS`` below the top of each one-diameter column (diameters of the
    largest sphere).

    Parameters
    ----------
    positions : (n, 3) float
        Sphere centres, m (x and y wrapped into [0, side) here).
    radii, masses : (n,) float
        m and kg (each sphere's solid density is its mass over its volume).
    side : float
        Period in x and y, m.
    seed : int
        Seed of the random points.
    points : int
        Random points over the box up to the highest sphere top.

    Returns
    -------
    screwdoe.solver._bed_packing.BedPacking
    """
    pos = np.array(positions, dtype=float).reshape(-1, 3)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    densities = np.asarray(masses, dtype=float).reshape(-1) / (4.0 / 3.0 * np.pi * rad**3)
    pos[:, :2] = np.mod(pos[:, :2], side)
    r = float(rad.max()) if rad.size else 0.0
    top = float((pos[:, 2] + rad).max()) if rad.size else 0.0
    lo, hi = np.zeros(3), np.array([side, side, max(top, 2.0 * r, 1e-12)])
    sample = np.random.default_rng(seed).uniform(lo, hi, size=(int(points), 3))
    floor_margin = FLOOR_MARGIN_DIAMETERS * 2.0 * r
    return _bed_packing.measure_points(
        sample, sample[:, 2] >= floor_margin, float(np.prod(hi - lo)), pos, rad, densities,
        gravity=(0.0, 0.0, -1.0), periodic={0: (0.0, side), 1: (0.0, side)},
        columns=((0.0, side, True), (0.0, side, True)), wall_margin=floor_margin,
        surface_margin=SURFACE_MARGIN_DIAMETERS * 2.0 * r, column=2.0 * r,
    )  # fmt: skip

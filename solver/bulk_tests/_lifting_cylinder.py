"""Lifting cylinder: the angle of repose of the cone a slowly lifted cylinder of material leaves.

An open vertical tube of the material's wall (a ``_bin.SEGMENTS``-sided mesh circumscribed about a
circle ``cylinder_diameters`` largest particle diameters across) stands on a floor of the wall
(the plane z = 0). ``count`` spheres are poured into it in ``batches`` from a region inside the
tube above the bed (:mod:`screwdoe.solver.bulk_tests._bin`) and settle; the tube then rises at
``lift_speed`` (default ``LIFT_SPEED``) until its rim is ``CLEARANCE_DIAMETERS`` above the
highest sphere, and the cone it leaves settles for ``SETTLE`` s. Both of the cone's profiles
through its axis, along x and along y, are fitted as the poured heap's flanks are
(:func:`solver.bulk_tests.flank_fit`: in each bin across the cone the highest centre lies on the
profile through the axis); the angle of repose is the mean of the four flanks.

Lengths are in particle diameters, so the test keeps its shape and particle count at every
parcel size; the lift speed and the times are written for REFERENCE_RADIUS spheres and
Froude-scaled (:mod:`solver.bulk_tests._pour`). The engine moves walls only by rotation: the
tube rises by turning about an axis 1 km away (:mod:`solver.bulk_tests._box`), tilting it by
its travel over 1 km (below 2e-4 rad here).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

import screwdoe._validation as validate
from screwdoe.solver import Box

from . import _bin, _box, _pour
from ._heap import flank_fit

#: Lift speed for REFERENCE_RADIUS spheres, m/s (Froude-scaled): a lift Froude number
#: v^2 / (g d) of 0.04, slow against the flow the cone's collapse sets off.
LIFT_SPEED = 0.05
#: The lift ends when the tube's rim is this many diameters above the highest sphere.
CLEARANCE_DIAMETERS = 2.0
#: Settling of the cone for REFERENCE_RADIUS spheres, s (Froude-scaled).
SETTLE = 1.0
#: The floor extends this many tube radii from the axis (particles beyond are deleted).
_FLOOR_RADII = 5.0


@dataclass(frozen=True)
class LiftingCylinderResult:
    """The cone of a lifted cylinder (:func:`lifting_cylinder`).

    Attributes
    ----------
    angle_of_repose_deg : float
        Mean of the four flank angles, deg.
    flanks_deg : tuple of float
        The flanks on -x, +x, -y, +y, deg.
    height : float
        Cone height (highest centre), m.
    fill_height : float
        Top of the settled bed in the tube before the lift (highest sphere top), m.
    cylinder_diameter : float
        Inner diameter of the tube, m.
    lift_speed : float
        m/s.
    lift_distance : float
        m.
    run : RunRecord
        Particles, scale, modulus, the final kinetic energy (a standing cone has next to none)
        and the cost.
    """

    angle_of_repose_deg: float
    flanks_deg: tuple
    height: float
    fill_height: float
    cylinder_diameter: float
    lift_speed: float
    lift_distance: float
    run: _pour.RunRecord

    def to_dict(self) -> dict:
        """All fields as plain data."""
        d = asdict(self)
        d["flanks_deg"] = list(self.flanks_deg)
        return d


def lifting_cylinder(material, *, scale: float = 1.0, youngs_modulus: float | None = None,
                     cylinder_diameters: float = 12.0, count: int = 2000, batches: int = 5,
                     lift_speed: float | None = None,
                     seed: int = 0) -> LiftingCylinderResult:  # fmt: skip
    """Fill a cylinder with ``material``, lift it slowly and fit the cone's flanks (module doc).

    Parameters
    ----------
    material : screwdoe.solver.materials.BulkMaterial or str
        A material or a name :func:`screwdoe.solver.materials.get` knows.
    scale : float
        Coarse-graining factor on the material's DEM radii (1: its own particles).
    youngs_modulus : float, optional
        Particle Young's modulus, Pa (default the material's own).
    cylinder_diameters : float
        Inner diameter of the tube in largest particle diameters (>= 4).
    count : int
        Spheres to pour (>= 50; rounded up to a multiple of ``batches``).
    batches : int
        Batches they are poured in (>= 1).
    lift_speed : float, optional
        m/s (> 0; default ``LIFT_SPEED`` Froude-scaled to the particles).
    seed : int
        First batch's placement seed.

    Returns
    -------
    LiftingCylinderResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus, diameter or counts; a cone too flat or too small to fit.
    """
    mat = _pour.material_of(material)
    diameters = validate.in_range("cylinder_diameters", cylinder_diameters, 4.0, math.inf)
    count = validate.positive_int("count", count, minimum=50)
    batches = validate.positive_int("batches", batches)
    if lift_speed is not None:
        lift_speed = validate.positive("lift_speed", lift_speed, unit="m/s")
    tm = _pour.scaled_material(mat, scale, youngs_modulus)
    kt, r = tm.time_factor, tm.radius
    speed = LIFT_SPEED * kt if lift_speed is None else lift_speed
    d = 2.0 * r
    radius = 0.5 * diameters * d
    plan = _bin.tube_pour(tm, radius, count, batches)
    sim = _pour.simulation(tm)
    wall = tm.engine.wall_name
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), wall)
    # the floor: _FLOOR_RADII times the tube's radius or the base of a 45 deg cone of the bed
    floor = _FLOOR_RADII * max(radius, (3.0 * plan.bed_height * radius**2) ** (1.0 / 3.0))
    far = 10.0 * (floor + plan.top)
    for lo, hi in (
        ((-far, -far), (-floor, far)),
        ((floor, -far), (far, far)),
        ((-floor, -far), (floor, -floor)),
        ((-floor, floor), (floor, far)),
    ):
        sim.add_outlet(Box((lo[0], lo[1], -far), (hi[0], hi[1], far)))  # fmt: skip
    drive = _box.Drive()
    tube = _box.quads(_box.tube(radius, (0.0, plan.top), _bin.SEGMENTS))
    _box.translating_mesh(sim, tube, wall, "z", drive, "cylinder")
    start = time.perf_counter()
    fill_height = _bin.pour_into_tube(sim, tm, plan, batches, seed)
    lift = fill_height + CLEARANCE_DIAMETERS * d
    drive.speed = speed
    sim.run(lift / speed)
    drive.speed = 0.0
    sim.run(SETTLE * kt)
    pos = sim.positions
    along_x = flank_fit(pos, floor, d)
    along_y = flank_fit(pos[:, [1, 0, 2]], floor, d)
    flanks = (along_x.left_deg, along_x.right_deg, along_y.left_deg, along_y.right_deg)
    return LiftingCylinderResult(
        angle_of_repose_deg=float(np.mean(flanks)),
        flanks_deg=tuple(float(f) for f in flanks),
        height=max(along_x.height, along_y.height),
        fill_height=fill_height,
        cylinder_diameter=2.0 * radius,
        lift_speed=speed,
        lift_distance=lift,
        run=_pour.run_record(sim, tm, start, seed),
    )

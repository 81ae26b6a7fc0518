"""A vertical tube of the wall on a floor, filled by pouring: the lifting cylinder's and the
discharge bin's set-up.

:func:`tube_pour` sizes the pour: the settled bed's height for ``count`` spheres at solid
fraction ``BED_FRACTION``, the region inside the tube above it that holds one batch at
``BATCH_FRACTION`` (random sequential addition jams near 0.38), and the tube's height that
holds the region. :func:`pour_into_tube` pours it (:func:`screwdoe.solver.bulk_tests.pour`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from screwdoe.solver import Cylinder

from . import _pour

#: Solid fraction the fill height is estimated with (a poured bed settles near 0.6).
BED_FRACTION = 0.6
#: Solid fraction of the region each batch is placed in.
BATCH_FRACTION = 0.2
#: Faces of a tube or an orifice (the circumscribed polygon is 0.2 % wider than the circle at a
#: corner, 0.14 % larger in area).
SEGMENTS = 48
#: Batch interval and the settling of the filled tube for REFERENCE_RADIUS spheres, s
#: (Froude-scaled).
_INTERVAL = 0.08
_SETTLE = 0.5


@dataclass(frozen=True)
class TubePour:
    """How a tube is filled (:func:`tube_pour`).

    Attributes
    ----------
    region : screwdoe.solver.Cylinder
        Where each batch is placed, m.
    per_batch : int
        Spheres per batch.
    bed_height : float
        Estimated height of the settled bed, m.
    top : float
        Height the tube needs to hold the region, m.
    """

    region: Cylinder
    per_batch: int
    bed_height: float
    top: float


def tube_pour(tm, radius: float, count: int, batches: int) -> TubePour:
    """The pour of ``count`` spheres of ``tm`` in ``batches`` into a tube of ``radius`` (m)."""
    r, d = tm.radius, 2.0 * tm.radius
    volume = sum(f * 4.0 / 3.0 * math.pi * rp**3 for rp, f in _pour.phases_of(tm).values())
    bed_height = count * volume / (BED_FRACTION * math.pi * radius**2)
    per_batch = math.ceil(count / batches)
    length = per_batch * volume / (BATCH_FRACTION * math.pi * (radius - r) ** 2)
    z = bed_height + d
    region = Cylinder((0.0, 0.0, z), (0.0, 0.0, 1.0), radius - r, length)
    return TubePour(region, per_batch, bed_height, z + length + 2.0 * d)


def pour_into_tube(sim, tm, plan: TubePour, batches: int, seed: int) -> float:
    """Pour ``plan`` into ``sim`` and let it settle; returns the highest sphere top, m."""
    kt = tm.time_factor
    _pour.pour(sim, plan.region, None, _pour.phases_of(tm), batches=batches,
               count=plan.per_batch, interval=_INTERVAL * kt, settle=_SETTLE * kt,
               first_seed=seed, speed=_pour.POUR_SPEED * kt)  # fmt: skip
    return float((sim.positions[:, 2] + sim.radii).max())

"""Poured heap: the angle of repose from straight-line fits to a heap's two flanks.

The heap is quasi-2D: spheres poured from a narrow slot onto a floor of the material's wall, in
a slice 3.5 diameters thick that is periodic across (y), with outlets far out on both sides.
Its top surface is the highest particle centre in each x bin one diameter wide; each flank is
fitted by a straight line between 20 % and 80 % of the heap's height, clear of the rounded crest
and of the toe. The geometry and times are those of the library limestone's calibration (3 mm
spheres: a 24 mm slot 0.16-0.22 m above the floor, 40 batches of 30 spheres every 0.08 s, a 1 s
settle, outlets 0.25 m out), scaled with the particle size (:mod:`solver.bulk_tests._pour`).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from screwdoe.solver import Box

from . import _pour

#: The flank is fitted between these fractions of the heap's height (clear of crest and toe).
FLANK_BAND = (0.2, 0.8)

# the calibration heap for REFERENCE_RADIUS spheres (module docstring), m and s
_SLICE_DIAMETERS = 3.5
_SLOT_HALF_WIDTH = 0.012
_SLOT_Z = (0.16, 0.22)
_OUTLET_X = 0.25
_INTERVAL = 0.08
_SETTLE = 1.0


@dataclass(frozen=True)
class FlankFit:
    """Slopes of a heap's two flanks.

    Attributes
    ----------
    angle_deg : float
        Mean of the two flank angles, deg.
    left_deg, right_deg : float
        Flank angles on x < 0 and x > 0, deg.
    height : float
        Highest particle centre above z = 0, m.
    """

    angle_deg: float
    left_deg: float
    right_deg: float
    height: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def flank_fit(positions, half_width: float, bin_width: float) -> FlankFit:
    """Straight-line fits to the two flanks of a heap centred on x = 0 (module docstring).

    Parameters
    ----------
    positions : (n, 3) float
        Particle centres, m (the floor at z = 0).
    half_width : float
        The surface is binned over (-half_width, half_width), m.
    bin_width : float
        m.

    Returns
    -------
    FlankFit

    Raises
    ------
    ValueError
        A flank has fewer than two bins inside the fitted band of heights.
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 3)
    edges = np.arange(-half_width, half_width + 1e-9 * half_width, bin_width)
    which = np.digitize(pos[:, 0], edges) - 1
    ok = (which >= 0) & (which < edges.size - 1)
    tops = np.full(edges.size - 1, -np.inf)
    np.maximum.at(tops, which[ok], pos[ok, 2])
    filled = np.isfinite(tops)
    centres = 0.5 * (edges[:-1] + edges[1:])[filled]
    tops = tops[filled]
    h = float(tops.max()) if tops.size else math.nan
    angles = []
    for side, label in ((centres < 0, "left"), (centres > 0, "right")):
        band = side & (tops > FLANK_BAND[0] * h) & (tops < FLANK_BAND[1] * h)
        if band.sum() < 2:
            raise ValueError(
                f"positions must form a heap with a {label} flank of at least 2 bins between "
                f"{FLANK_BAND[0]:.0%} and {FLANK_BAND[1]:.0%} of its height, got {int(band.sum())}"
            )
        slope = np.polyfit(centres[band], tops[band], 1)[0]
        angles.append(math.degrees(math.atan(abs(slope))))
    return FlankFit(float(np.mean(angles)), angles[0], angles[1], h)


@dataclass(frozen=True)
class HeapResult:
    """A poured heap's angle of repose (:func:`poured_heap`).

    Attributes
    ----------
    angle_of_repose_deg : float
        Mean flank angle, deg.
    left_deg, right_deg : float
        The two flanks, deg.
    height : float
        Heap height (highest centre), m.
    run : RunRecord
        Particles, scale, modulus, the final kinetic energy (a standing heap has next to none)
        and the cost.
    """

    angle_of_repose_deg: float
    left_deg: float
    right_deg: float
    height: float
    run: _pour.RunRecord

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def poured_heap(material, *, scale: float = 1.0, youngs_modulus: float | None = None,
                batches: int = 40, count: int = 30, seed: int = 0) -> HeapResult:  # fmt: skip
    """Pour a quasi-2D heap of ``material`` and fit its flanks (module docstring).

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
        First batch's placement seed.

    Returns
    -------
    HeapResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus or counts; a heap too flat or too small to fit.
    """
    for name, value in (("batches", batches), ("count", count)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    tm = _pour.scaled_material(material, scale, youngs_modulus)
    k, kt, r = tm.length_factor, tm.time_factor, tm.radius
    ly = _SLICE_DIAMETERS * 2.0 * r
    sim = _pour.simulation(tm, periodic={"y": (0.0, ly)})
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tm.engine.wall_name)
    out = _OUTLET_X * k
    sim.add_outlet(Box((-10 * out, -1.0, -1.0), (-out, 1.0, 10 * out)))
    sim.add_outlet(Box((out, -1.0, -1.0), (10 * out, 1.0, 10 * out)))
    w = _SLOT_HALF_WIDTH * k
    slot = Box((-w, 0.0, _SLOT_Z[0] * k), (w, ly, _SLOT_Z[1] * k))
    start = time.perf_counter()
    _pour.pour(sim, slot, None, _pour.phases_of(tm), batches=batches, count=count,
               interval=_INTERVAL * kt, settle=_SETTLE * kt, first_seed=seed,
               speed=_pour.POUR_SPEED * kt)  # fmt: skip
    fit = flank_fit(sim.positions, out, 2.0 * r)
    return HeapResult(
        angle_of_repose_deg=fit.angle_deg,
        left_deg=fit.left_deg,
        right_deg=fit.right_deg,
        height=fit.height,
        run=_pour.run_record(sim, tm, start, seed),
    )

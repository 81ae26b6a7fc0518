"""Angle of repose and bulk solid fraction of a settled bed (shared by the heap tests)."""

import math

import numpy as np


def pour(sim, region, radius, material, *, batches, count, interval, settle, first_seed=0):
    """Pour ``batches`` batches of ``count`` spheres into ``region``, falling at 0.5 m/s.

    Each batch is placed by ``Simulation.fill`` (seed ``first_seed + batch``) and falls for
    ``interval`` s; the bed then settles for ``settle`` s. ``radius`` is a radius or a
    (min, max) range, m.
    """
    for batch in range(batches):
        sim.fill(region, radius, material, count=count, seed=first_seed + batch,
                 velocities=(0.0, 0.0, -0.5))  # fmt: skip
        sim.run(interval)
    sim.run(settle)


def flank_angle(positions, half_width: float, bin_width: float) -> float:
    """Mean slope angle of a heap's two flanks, deg.

    The heap's top surface is the highest particle centre in each x bin of ``bin_width``
    across ``(-half_width, half_width)``; each flank (x < 0, x > 0) is fitted by a straight
    line between 20 % and 80 % of the heap height, away from the rounded crest and the toe.
    """
    pos = np.asarray(positions, dtype=float)
    edges = np.arange(-half_width, half_width + 1e-9, bin_width)
    centres, tops = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (pos[:, 0] >= lo) & (pos[:, 0] < hi)
        if sel.any():
            centres.append(0.5 * (lo + hi))
            tops.append(pos[sel, 2].max())
    centres, tops = np.array(centres), np.array(tops)
    h = tops.max()
    angles = []
    for side in (centres < 0, centres > 0):
        band = side & (tops > 0.2 * h) & (tops < 0.8 * h)
        slope = np.polyfit(centres[band], tops[band], 1)[0]
        angles.append(math.degrees(math.atan(abs(slope))))
    return float(np.mean(angles))


def slab_solid_fraction(positions, radius: float, area: float, z_lo: float, z_hi: float) -> float:
    """Solid fraction of equal spheres (radius, m) in the slab z_lo < z < z_hi of a laterally
    periodic box of cross-section ``area`` (m2), counting spheres by their centres."""
    z = np.asarray(positions, dtype=float)[:, 2]
    n = int(((z > z_lo) & (z < z_hi)).sum())
    return n * 4.0 / 3.0 * math.pi * radius**3 / (area * (z_hi - z_lo))

"""Packing of a settled bed in a periodic screw section, measured as the pour test measures a
poured bed.

The pour test (:func:`screwdoe.solver.bulk_tests.poured_bulk_density`) takes the solid fraction of a
slab in a laterally periodic box, away from the floor and from the free surface, where neither
the ordered layer at a wall nor the loose top layer biases it. A screw channel a few parcels
deep has no region several diameters from every wall, so the control volume here is the free
space (between shaft, housing and flight at the screw's angle):

* at least ``wall_margin`` from every wall (:func:`solver._conveyor_fill.inside_free_space`;
  one largest-parcel radius in the conveyor, the surface on which the wall layer's centres lie),
* and at least ``surface_margin`` below the bed's local top (one diameter in the conveyor): the
  top of the highest sphere in each vertical column of ``column`` x ``column`` over (x, y).

The solid fraction is the share of uniform random points of the control volume that lie inside
a sphere: exact volumes, where a count of centres would be biased in a control volume only a
few diameters across. The bulk density weights each covered point by its sphere's solid density.
Checked against the pour test's slab in a periodic box, and between flat walls four diameters
apart (docs/validation.md, "Periodic fill").

:func:`measure` builds the screw's control volume; :func:`measure_points` is the measure of any
control volume given as random points with a wall test (the pour test's slab uses it too).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import cKDTree

from screwdoe.solver import _conveyor_fill

#: Random points drawn over the section's bounding box. 2e5 points leave a sampling error of
#: about 0.2 % on the solid fraction of a quick seed 002 bed (about 60,000 in the control
#: volume), under the bed's own structural scatter, at about 0.2 s per measurement.
DEFAULT_POINTS = 200_000

#: Nearest centres tested for each point: a point lies in at most a few spheres.
_NEIGHBOURS = 16


@dataclass(frozen=True)
class BedPacking:
    """Solid fraction and bulk density of a bed in its control volume (module docstring).

    Attributes
    ----------
    solid_fraction : float
        Sphere volume / control volume; NaN when the control volume is empty.
    bulk_density : float
        Solid mass / control volume, kg/m3; NaN when the control volume is empty.
    control_volume : float
        m3.
    control_points : int
        Random points inside the control volume.
    wall_margin, surface_margin, column : float
        The control volume's definition, m.
    """

    solid_fraction: float
    bulk_density: float
    control_volume: float
    control_points: int
    wall_margin: float
    surface_margin: float
    column: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def measure(positions, radii, densities, conveyor, *, angle: float, period: float, gravity,
            wall_margin: float, surface_margin: float, column: float,
            points: int = DEFAULT_POINTS, seed: int = 0) -> BedPacking:  # fmt: skip
    """The bed's packing in its control volume (module docstring).

    Parameters
    ----------
    positions : (n, 3) float
        Sphere centres, m (x wrapped into [0, period)).
    radii, densities : (n,) float
        m and kg/m3 (solid density of each sphere).
    conveyor : screwdoe.geometry.ScrewConveyor
    angle : float
        Rotation of the screw about +x, rad.
    period : float
        Length of the periodic section along x, m.
    gravity : (3,) float
        m/s2: the columns' heights are taken against it.
    wall_margin, surface_margin, column : float
        m (module docstring).
    points : int
        Random points over the section's bounding box.
    seed : int
        Seed of the points.

    Returns
    -------
    BedPacking
    """
    big_r = conveyor.housing_radius
    top = big_r if conveyor.housing == "tube" else conveyor.side_height
    lo = np.array([0.0, -big_r, -big_r])
    hi = np.array([period, big_r, top])
    rng = np.random.default_rng(seed)
    sample = rng.uniform(lo, hi, size=(int(points), 3))
    inside = _conveyor_fill.inside_free_space(sample, wall_margin, conveyor, angle)
    return measure_points(
        sample, inside, float(np.prod(hi - lo)), positions, radii, densities, gravity=gravity,
        periodic={0: (0.0, period)}, columns=((0.0, period, True), (-big_r, big_r, False)),
        wall_margin=wall_margin, surface_margin=surface_margin, column=column,
    )  # fmt: skip


def measure_points(sample, inside, box_volume: float, positions, radii, densities, *, gravity,
                   periodic: dict, columns, wall_margin: float, surface_margin: float,
                   column: float) -> BedPacking:  # fmt: skip
    """The packing of spheres in a control volume given by uniform random points.

    The control volume is the points ``sample[inside]`` that also lie at least
    ``surface_margin`` below the top of their vertical column (module docstring).

    Parameters
    ----------
    sample : (p, 3) float
        Uniform random points over a box of volume ``box_volume`` (m3), m.
    inside : (p,) bool
        The points clear of every wall (the caller's wall test at ``wall_margin``).
    box_volume : float
        m3.
    positions : (n, 3) float
        Sphere centres, m (periodic coordinates wrapped into their periods).
    radii, densities : (n,) float
        m and kg/m3.
    gravity : (3,) float
        m/s2 (the columns' heights are taken against it).
    periodic : dict
        ``{axis index: (lo, hi)}`` of the periodic axes, m: spheres within one radius of a seam
        also cover the points across it.
    columns : ((lo, hi, periodic), (lo, hi, periodic))
        The two horizontal coordinates (x, then y) spanned by the columns, m: ``column``-wide
        columns over [lo, hi), wrapped if periodic, clipped otherwise.
    wall_margin, surface_margin, column : float
        m (recorded; ``surface_margin`` and ``column`` define the surface cut).

    Returns
    -------
    BedPacking
    """
    pos = np.asarray(positions, dtype=float).reshape(-1, 3)
    rad = np.asarray(radii, dtype=float).reshape(-1)
    rho = np.asarray(densities, dtype=float).reshape(-1)
    up = -np.asarray(gravity, dtype=float) / np.linalg.norm(gravity)
    counts = []
    for c_lo, c_hi, wrap in columns:
        span = c_hi - c_lo
        counts.append(max(1, int(round(span / column))) if wrap else
                      max(1, int(math.ceil(span / column))))  # fmt: skip

    def column_of(p):
        index = np.zeros(p.shape[0], dtype=np.int64)
        for axis, ((c_lo, c_hi, wrap), n) in enumerate(zip(columns, counts, strict=True)):
            if wrap:
                span = c_hi - c_lo
                i = np.floor(np.mod(p[:, axis] - c_lo, span) * n / span).astype(np.int64) % n
            else:
                i = np.clip(np.floor((p[:, axis] - c_lo) / column).astype(np.int64), 0, n - 1)
            index = index * n + i
        return index

    tops = np.full(counts[0] * counts[1], -np.inf)
    if pos.shape[0]:
        np.maximum.at(tops, column_of(pos), pos @ up + rad)
    inside = inside & (sample @ up <= tops[column_of(sample)] - surface_margin)
    control = sample[inside]
    n_control = int(control.shape[0])
    volume = box_volume * n_control / sample.shape[0]
    if n_control == 0 or pos.shape[0] == 0:
        return BedPacking(math.nan, math.nan, volume, n_control, wall_margin, surface_margin,
                          column)  # fmt: skip
    # periodic images of the spheres within one radius of a seam (axis by axis: corners too)
    reach = float(rad.max())
    centres, every_r, every_rho = pos, rad, rho
    for axis, (p_lo, p_hi) in periodic.items():
        shift = np.zeros(3)
        shift[axis] = p_hi - p_lo
        near_lo = centres[:, axis] < p_lo + reach
        near_hi = centres[:, axis] > p_hi - reach
        centres = np.vstack([centres, centres[near_lo] + shift, centres[near_hi] - shift])
        every_r = np.concatenate([every_r, every_r[near_lo], every_r[near_hi]])
        every_rho = np.concatenate([every_rho, every_rho[near_lo], every_rho[near_hi]])
    k = min(_NEIGHBOURS, centres.shape[0])
    dist, idx = cKDTree(centres).query(control, k=k, distance_upper_bound=reach)
    dist, idx = dist.reshape(n_control, k), idx.reshape(n_control, k)
    found = np.isfinite(dist)
    safe = np.minimum(idx, centres.shape[0] - 1)
    in_sphere = found & (dist < every_r[safe])
    covered = in_sphere.any(axis=1)
    first = np.argmax(in_sphere, axis=1)
    density = np.where(covered, every_rho[safe[np.arange(n_control), first]], 0.0)
    return BedPacking(
        solid_fraction=float(covered.mean()),
        bulk_density=float(density.mean()),
        control_volume=volume,
        control_points=n_control,
        wall_margin=float(wall_margin),
        surface_margin=float(surface_margin),
        column=float(column),
    )

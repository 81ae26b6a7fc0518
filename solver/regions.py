"""Regions for filling (seeded, overlap-free random sequential addition) and for outlets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import _regions, config


def _vec3(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return arr


def _unit(name, value):
    arr = _vec3(name, value)
    norm = float(np.linalg.norm(arr))
    if norm == 0.0:
        raise ValueError(f"{name} must have non-zero length, got {value!r}")
    return arr / norm


@dataclass(frozen=True)
class Box:
    """Axis-aligned box between corners ``lo`` and ``hi`` (m)."""

    lo: tuple
    hi: tuple

    def __post_init__(self):
        lo, hi = _vec3("Box.lo", self.lo), _vec3("Box.hi", self.hi)
        if np.any(hi <= lo):
            raise ValueError(
                f"Box.hi must be > Box.lo on every axis, got lo={self.lo}, hi={self.hi}"
            )

    @property
    def volume(self) -> float:
        """m3."""
        return float(np.prod(np.subtract(self.hi, self.lo)))

    def encode(self):
        """(kind, data (10,)) for the kernels."""
        data = np.zeros(10)
        data[0:3] = self.lo
        data[3:6] = self.hi
        return _regions.BOX, data

    def bounds(self):
        """Bounding box (lo (3,), hi (3,)), m."""
        return np.asarray(self.lo, float), np.asarray(self.hi, float)


@dataclass(frozen=True)
class Cylinder:
    """Solid cylinder: base centre ``point``, direction ``axis``, ``radius`` and ``length`` (m)."""

    point: tuple
    axis: tuple
    radius: float
    length: float

    def __post_init__(self):
        _vec3("Cylinder.point", self.point)
        _unit("Cylinder.axis", self.axis)
        if not self.radius > 0:
            raise ValueError(f"Cylinder.radius must be > 0, got {self.radius!r}")
        if not self.length > 0:
            raise ValueError(f"Cylinder.length must be > 0, got {self.length!r}")

    inner_radius = 0.0

    @property
    def volume(self) -> float:
        """m3."""
        return math.pi * (self.radius**2 - self.inner_radius**2) * self.length

    def encode(self):
        """(kind, data (10,)) for the kernels."""
        data = np.zeros(10)
        data[0:3] = self.point
        data[3:6] = _unit("axis", self.axis)
        data[6] = self.length
        data[7] = self.radius
        data[8] = self.inner_radius
        return (_regions.CYLINDER if self.inner_radius == 0.0 else _regions.ANNULUS), data

    def bounds(self):
        """Bounding box (lo (3,), hi (3,)), m."""
        p = np.asarray(self.point, float)
        ax = _unit("axis", self.axis)
        q = p + ax * self.length
        ext = self.radius * np.sqrt(np.clip(1.0 - ax**2, 0.0, 1.0))
        return np.minimum(p, q) - ext, np.maximum(p, q) + ext


@dataclass(frozen=True)
class Annulus(Cylinder):
    """Hollow cylinder between ``inner_radius`` and ``radius`` (e.g. the gap around a shaft)."""

    inner_radius: float = field(default=0.0)

    def __post_init__(self):
        super().__post_init__()
        if not (0.0 < self.inner_radius < self.radius):
            raise ValueError(
                f"Annulus.inner_radius must be in (0, radius={self.radius}), "
                f"got {self.inner_radius!r}"
            )


def contains(region, points) -> np.ndarray:
    """(k,) bool: which of ``points`` (k, 3) lie inside ``region``."""
    kind, data = region.encode()
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.array([_regions.inside_region(kind, data, *p) for p in pts], dtype=bool)


@dataclass(frozen=True)
class Fill:
    """Result of :func:`fill`: positions (k, 3) m, radii (k,) m, solid fraction, attempts."""

    positions: np.ndarray
    radii: np.ndarray
    solid_fraction: float
    attempts: int

    def to_dict(self) -> dict:
        """Scalars and the particle count."""
        return {
            "count": int(self.radii.size),
            "solid_fraction": self.solid_fraction,
            "attempts": self.attempts,
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per particle: x, y, z, radius."""
        return pd.DataFrame(
            {
                "x": self.positions[:, 0],
                "y": self.positions[:, 1],
                "z": self.positions[:, 2],
                "radius": self.radii,
            }
        )


def radius_bounds(radius):
    """(r_min, r_max) in m of one radius or of the bounds of a uniform radius distribution.

    Raises
    ------
    ValueError
        Not one number or two, a radius <= 0 or not finite, or r_min > r_max.
    """
    r = np.atleast_1d(np.asarray(radius, dtype=float))
    if r.size == 1:
        r_min = r_max = float(r[0])
    elif r.size == 2:
        r_min, r_max = float(r[0]), float(r[1])
    else:
        raise ValueError(f"radius must be a number or (r_min, r_max), got {radius!r}")
    if not (r_min > 0 and r_max >= r_min and math.isfinite(r_max)):
        raise ValueError(f"radius must be > 0 with r_min <= r_max, got {radius!r}")
    return r_min, r_max


def fill(
    region,
    radius,
    *,
    count: int | None = None,
    solid_fraction: float | None = None,
    seed: int = 0,
    existing_positions=None,
    existing_radii=None,
    periodic: dict | None = None,
) -> Fill:
    """Place non-overlapping spheres fully inside ``region`` by random sequential addition.

    Parameters
    ----------
    region : Box, Cylinder or Annulus
    radius : float or (float, float)
        One radius (m) or the bounds of a uniform radius distribution.
    count : int, optional
        Number of spheres. Exactly one of ``count`` and ``solid_fraction``.
    solid_fraction : float, optional
        Target sphere volume over region volume (random sequential addition jams near 0.38
        for equal spheres; aim at or below 0.3).
    seed : int
        Seed of the placement; the same seed gives the same particles.
    existing_positions, existing_radii : (m, 3), (m,) float, optional
        Spheres to avoid (e.g. those already in the simulation).
    periodic : dict, optional
        ``{"x": (lo, hi), ...}``; overlaps are tested with the minimum image along these axes.

    Returns
    -------
    Fill

    Raises
    ------
    ValueError
        Bad radius, count or fraction, or the target not reached within the attempt budget.
    """
    if (count is None) == (solid_fraction is None):
        raise ValueError(
            f"fill needs exactly one of count and solid_fraction, got count={count!r}, "
            f"solid_fraction={solid_fraction!r}"
        )
    r_min, r_max = radius_bounds(radius)
    if count is not None and (int(count) != count or count <= 0):
        raise ValueError(f"count must be a positive integer, got {count!r}")
    if solid_fraction is not None and not (0.0 < solid_fraction < 0.74):
        raise ValueError(f"solid_fraction must be in (0, 0.74), got {solid_fraction!r}")
    kind, data = region.encode()
    lo, hi = region.bounds()
    period = np.zeros(3)
    periodic_axes = np.zeros(3, dtype=np.bool_)
    for name, bounds in (periodic or {}).items():
        a = "xyz".index(name)
        plo, phi = float(bounds[0]), float(bounds[1])
        if hi[a] - lo[a] >= (phi - plo) * (1 - 1e-12):
            # the region spans the period: fill the whole period, overlaps across the seam count
            period[a] = phi - plo
            periodic_axes[a] = True
            lo[a], hi[a] = plo, phi
    if existing_positions is None:
        ex_pos = np.zeros((0, 3))
        ex_rad = np.zeros(0)
    else:
        ex_pos = np.ascontiguousarray(existing_positions, dtype=float).reshape(-1, 3)
        ex_rad = np.ascontiguousarray(existing_radii, dtype=float).reshape(-1)
        reach = r_max + (ex_rad.max() if ex_rad.size else 0.0)
        near = np.all((ex_pos >= lo - reach) | periodic_axes, axis=1) & np.all(
            (ex_pos <= hi + reach) | periodic_axes, axis=1
        )
        ex_pos, ex_rad = ex_pos[near].copy(), ex_rad[near].copy()
    volume = region.volume
    n_target = int(count) if count is not None else 0
    target_volume = 0.0 if count is not None else float(solid_fraction) * volume
    expected = n_target if count is not None else target_volume / (4 / 3 * math.pi * r_min**3)
    max_attempts = int(config.FILL_MAX_ATTEMPTS_PER_PARTICLE * max(expected, 1) + 1000)
    pos, rad, attempts = _regions.rsa_fill(
        kind, data, lo, hi, r_min, r_max, n_target, target_volume, max_attempts, int(seed),
        ex_pos, ex_rad, period, periodic_axes,
    )  # fmt: skip
    achieved = float(np.sum(4 / 3 * math.pi * rad**3) / volume)
    if count is not None and rad.size < count:
        raise ValueError(
            f"count {count} could not be placed without overlaps in {type(region).__name__} "
            f"(placed {rad.size} in {attempts} attempts, solid fraction {achieved:.3f}); use a "
            f"larger region or fill in layers and let them settle"
        )
    if solid_fraction is not None and achieved < solid_fraction * (1 - 1e-9):
        raise ValueError(
            f"solid_fraction {solid_fraction} could not be reached without overlaps "
            f"(reached {achieved:.3f} in {attempts} attempts); random sequential addition jams "
            f"near 0.3-0.38: use a lower fraction or fill in layers and let them settle"
        )
    return Fill(positions=pos, radii=rad, solid_fraction=achieved, attempts=int(attempts))

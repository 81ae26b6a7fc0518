"""The Mohr-Coulomb yield locus ``tau = c + sigma tan(phi)`` fitted to shear-test points."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class YieldLocus:
    """A straight yield locus fitted by ordinary least squares.

    Attributes
    ----------
    friction_angle_deg : float
        phi, deg: ``atan`` of the slope.
    friction_angle_stderr_deg : float
        Standard error of phi, deg (the slope's, through d(atan b)/db = 1 / (1 + b^2)); NaN with
        two points.
    cohesion : float
        c, the intercept at sigma = 0, Pa.
    cohesion_stderr : float
        Pa; NaN with two points.
    slope : float
        tan(phi).
    r_squared : float
        Share of the variance of tau the line explains (1 for two points).
    n_points : int
    """

    friction_angle_deg: float
    friction_angle_stderr_deg: float
    cohesion: float
    cohesion_stderr: float
    slope: float
    r_squared: float
    n_points: int

    def shear_stress(self, normal_stress):
        """tau on the locus at ``normal_stress`` (Pa), Pa."""
        return self.cohesion + self.slope * np.asarray(normal_stress, dtype=float)

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def fit_yield_locus(normal_stress, shear_stress) -> YieldLocus:
    """Fit ``tau = c + sigma tan(phi)`` to the points by ordinary least squares.

    Parameters
    ----------
    normal_stress, shear_stress : (n,) float
        Pa, n >= 2, at least two distinct normal stresses.

    Returns
    -------
    YieldLocus

    Raises
    ------
    ValueError
        Fewer than two points, unequal lengths, non-finite values, or one normal stress only.
    """
    s = np.asarray(normal_stress, dtype=float).reshape(-1)
    t = np.asarray(shear_stress, dtype=float).reshape(-1)
    if s.shape != t.shape:
        raise ValueError(
            f"shear_stress must have one value per normal stress ({s.size}), got {t.size}"
        )
    if s.size < 2 or not (np.all(np.isfinite(s)) and np.all(np.isfinite(t))):
        raise ValueError(f"normal_stress must hold >= 2 finite points, got {s.tolist()!r}")
    if np.ptp(s) == 0.0:
        raise ValueError(f"normal_stress must hold >= 2 distinct values, got {s.tolist()!r}")
    x = np.column_stack([np.ones_like(s), s])
    beta, *_ = np.linalg.lstsq(x, t, rcond=None)
    residual = t - x @ beta
    dof = s.size - 2
    total = float(((t - t.mean()) ** 2).sum())
    r2 = 1.0 - float(residual @ residual) / total if total > 0 else 1.0
    if dof > 0:
        cov = float(residual @ residual) / dof * np.linalg.inv(x.T @ x)
        se_c, se_b = (math.sqrt(max(v, 0.0)) for v in np.diag(cov))
    else:
        se_c = se_b = math.nan
    c, b = float(beta[0]), float(beta[1])
    return YieldLocus(
        friction_angle_deg=math.degrees(math.atan(b)),
        friction_angle_stderr_deg=math.degrees(se_b / (1.0 + b * b)),
        cohesion=c,
        cohesion_stderr=se_c,
        slope=b,
        r_squared=r2,
        n_points=int(s.size),
    )

"""The Mohr-Coulomb yield locus ``tau = c + sigma tan(phi)`` fitted to shear-test points."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class YieldLocus:
    """A straight yield locus fitted by least squares (:func:`fit_yield_locus`).

    Attributes
    ----------
    friction_angle_deg : float
        phi, deg: ``atan`` of the slope.
    friction_angle_stderr_deg : float
        Standard error of phi, deg (the slope's, through d(atan b)/db = 1 / (1 + b^2)); NaN with
        two points and no point errors.
    cohesion : float
        c, the intercept at sigma = 0, Pa.
    cohesion_stderr : float
        Pa; NaN with two points and no point errors.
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


def fit_yield_locus(normal_stress, shear_stress, shear_stress_stderr=None) -> YieldLocus:
    """Fit ``tau = c + sigma tan(phi)`` to the points by least squares.

    Without ``shear_stress_stderr``: ordinary least squares, the standard errors from the
    residuals alone (NaN with two points). With it: weighted least squares (weights
    1 / stderr^2), the covariance ``(X^T W X)^-1`` of the points' own errors scaled by the
    reduced chi-square when the points scatter more than their errors say (the Birge ratio,
    ``max(1, chi2 / (n - 2))``): three points leave one degree of freedom, and residuals that
    happen to fall on a line do not make the intercept known better than its points.

    Parameters
    ----------
    normal_stress, shear_stress : (n,) float
        Pa, n >= 2, at least two distinct normal stresses.
    shear_stress_stderr : (n,) float, optional
        Standard error of each shear stress, Pa (finite, > 0).

    Returns
    -------
    YieldLocus

    Raises
    ------
    ValueError
        Fewer than two points, unequal lengths, non-finite values, one normal stress only, or
        a standard error that is not finite and > 0.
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
    dof = s.size - 2
    if shear_stress_stderr is None:
        beta, *_ = np.linalg.lstsq(x, t, rcond=None)
        residual = t - x @ beta
        cov = float(residual @ residual) / dof * np.linalg.inv(x.T @ x) if dof > 0 else None
    else:
        e = np.asarray(shear_stress_stderr, dtype=float).reshape(-1)
        if e.shape != s.shape or not np.all(np.isfinite(e) & (e > 0)):
            raise ValueError(
                f"shear_stress_stderr must hold one finite value > 0 per point, got {e.tolist()!r}"
            )
        w = 1.0 / e**2
        inv = np.linalg.inv(x.T @ (w[:, None] * x))
        beta = inv @ (x.T @ (w * t))
        residual = t - x @ beta
        chi2 = float(w @ residual**2)
        cov = inv * (max(1.0, chi2 / dof) if dof > 0 else 1.0)
    total = float(((t - t.mean()) ** 2).sum())
    r2 = 1.0 - float(residual @ residual) / total if total > 0 else 1.0
    if cov is not None:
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

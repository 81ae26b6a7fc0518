"""Response transforms for positive responses: none, natural log, Box-Cox (Minitab's options).

Minitab fits W = Y ** lambda (W = ln Y for lambda = 0) and back-transforms the fitted value and
the interval end points with Y = W ** (1 / lambda); lambda is chosen by maximum likelihood
(Box & Cox 1964) over the model's residual sum of squares and rounded to the nearest 0.5. The
likelihood is profiled with the geometric-mean-normalised transform

    z(lambda) = (y ** lambda - 1) / (lambda * g ** (lambda - 1)),   z(0) = g * ln y

(g the geometric mean of y), whose residual sum of squares SSE(lambda) is comparable across
lambda: the log-likelihood is -n/2 ln(SSE(lambda) / n) up to a constant. The back-transform of a
transformed value outside the range of W (W <= 0 with lambda > 0: no real root) is 0, the
physical bound of a positive response; W <= 0 with lambda < 0 maps to +inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

import screwdoe._validation as _validate

TRANSFORMS = ("none", "log", "boxcox")

# Box-Cox search range and rounding: Minitab's rounded lambda (nearest 0.5) within [-2, 2], the
# range covering the usual transforms (1/y^2 ... y^2); a lambda beyond it says the model, not
# the scale, is wrong.
LAMBDA_RANGE = (-2.0, 2.0)
LAMBDA_STEP = 0.5


@dataclass(frozen=True)
class ResponseTransform:
    """A fitted response transform.

    Attributes
    ----------
    kind : {"none", "log", "boxcox"}
    lam : float or None
        The lambda used (None for "none"; 0 for "log" and for Box-Cox lambda 0).
    lam_optimal : float or None
        The maximum-likelihood lambda before rounding (Box-Cox only).
    lam_ci : tuple of float or None
        95% likelihood-ratio interval of lambda (Box-Cox only), clipped to the search range.
    """

    kind: str = "none"
    lam: float | None = None
    lam_optimal: float | None = None
    lam_ci: tuple | None = None

    @property
    def active(self) -> bool:
        return self.kind != "none"

    def forward(self, y):
        """W from Y (response units in, transformed units out)."""
        y = np.asarray(y, dtype=float)
        if not self.active:
            return y
        return np.log(y) if self.lam == 0.0 else y**self.lam

    def inverse(self, w):
        """Y from W; W outside the transform's range maps to 0 (lambda > 0) or inf."""
        w = np.asarray(w, dtype=float)
        if not self.active:
            return w
        if self.lam == 0.0:
            return np.exp(w)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(w > 0.0, np.abs(w) ** (1.0 / self.lam), np.nan)
        return np.where(w > 0.0, out, 0.0 if self.lam > 0 else np.inf)

    def label(self, name: str) -> str:
        """The transformed response as written in an equation: ``ln(y)``, ``y^0.5``."""
        if not self.active:
            return name
        if self.lam == 0.0:
            return f"ln({name})"
        return f"{name}^{self.lam:g}"

    def describe(self) -> str:
        """The transform in words."""
        if not self.active:
            return "no transform"
        if self.kind == "log":
            return "natural log (fitted to ln y; predictions and intervals back-transformed)"
        lo, hi = self.lam_ci
        return (
            f"Box-Cox, lambda = {self.lam:g} (maximum likelihood {self.lam_optimal:.3f}, 95% "
            f"interval [{lo:.2f}, {hi:.2f}], rounded to the nearest {LAMBDA_STEP:g}); fitted to "
            f"{self.label('y')}, predictions and intervals back-transformed"
        )

    def to_dict(self) -> dict:
        """Plain dict."""
        return {
            "kind": self.kind,
            "lambda": self.lam,
            "lambda_optimal": self.lam_optimal,
            "lambda_ci": None if self.lam_ci is None else list(self.lam_ci),
        }


def boxcox_profile(y: np.ndarray, X: np.ndarray, lam: float) -> float:
    """Box-Cox profile log-likelihood -n/2 ln(SSE(lambda) / n) of the model matrix X.

    Parameters
    ----------
    y : (n,) float
        Positive response.
    X : (n, p) float
        Model matrix (constant included).
    lam : float
    """
    n = len(y)
    logy = np.log(y)
    g = math.exp(float(logy.mean()))
    if abs(lam) < 1e-12:
        z = g * logy
    else:
        z = (y**lam - 1.0) / (lam * g ** (lam - 1.0))
    coef, *_ = np.linalg.lstsq(X, z, rcond=None)
    sse = float(np.sum((z - X @ coef) ** 2))
    return -0.5 * n * math.log(max(sse, 1e-300) / n)


def _boxcox_lambda(y: np.ndarray, X: np.ndarray) -> tuple[float, tuple[float, float]]:
    lo, hi = LAMBDA_RANGE
    grid = np.linspace(lo, hi, 401)
    values = np.array([boxcox_profile(y, X, lam) for lam in grid])
    i = int(np.argmax(values))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = optimize.minimize_scalar(
        lambda lam: -boxcox_profile(y, X, lam), bounds=(a, b), method="bounded",
        options={"xatol": 1e-8},
    )  # fmt: skip
    best = float(res.x) if -res.fun >= values[i] else float(grid[i])
    top = boxcox_profile(y, X, best)
    cut = top - 0.5 * float(stats.chi2.ppf(0.95, 1))

    def end(edge: float) -> float:
        """Where the profile falls to `cut` between `best` and the range edge (or the edge)."""
        if boxcox_profile(y, X, edge) >= cut:
            return float(edge)
        return float(
            optimize.brentq(lambda lam: boxcox_profile(y, X, lam) - cut, edge, best, xtol=1e-8)
            if edge < best
            else optimize.brentq(lambda lam: boxcox_profile(y, X, lam) - cut, best, edge, xtol=1e-8)
        )

    ci = (end(lo), end(hi))
    return best, ci


def fit_transform(
    kind: str, y: np.ndarray, X: np.ndarray, *, response: str, fixed_lambda: float | None = None
) -> ResponseTransform:
    """Choose the transform of a response for the model matrix X.

    Raises
    ------
    ValueError
        When kind is unknown, or a log / Box-Cox transform meets a response value <= 0.
    """
    if kind not in TRANSFORMS:
        raise ValueError(f"transform must be one of {TRANSFORMS}, got {kind!r}")
    if kind == "none":
        return ResponseTransform()
    y = np.asarray(y, dtype=float)
    if np.any(y <= 0.0):
        raise ValueError(
            f"response {response} must be > 0 for transform {kind!r}, got minimum "
            f"{float(y.min()):.6g} (row {int(np.argmin(y))})"
        )
    if kind == "log":
        return ResponseTransform("log", 0.0)
    optimal, ci = _boxcox_lambda(y, X)
    if fixed_lambda is not None:
        lam = _validate.finite("boxcox_lambda", float(fixed_lambda))
    else:
        lam = float(np.clip(round(optimal / LAMBDA_STEP) * LAMBDA_STEP, *LAMBDA_RANGE))
    return ResponseTransform("boxcox", lam + 0.0, optimal, ci)

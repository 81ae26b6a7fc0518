"""Two-level correction models, ``high(x) = rho * low(x) + delta(x)``, and high-point selection.

The model follows the autoregressive structure of Kennedy & O'Hagan (2000) and co-kriging:
the expensive (high) level is a scaled copy of the cheap (low) one plus a discrepancy. Here the
low level is a fitted surrogate (a `ResponseSurface` or anything with ``predict``) evaluated at
the high points; the discrepancy ``delta`` is one of

* ``"constant"``: ``delta(x) = b0``, with ``rho`` and ``b0`` estimated jointly by ordinary least
  squares on ``[low(x), 1]``; intervals are Student-t from the OLS covariance. Two coefficients
  whatever the number of factors: the model for few high points, when the levels correlate
  and differ by a scale and an offset;
* ``"linear"``: ``delta(x) = b0 + sum_j b_j x_j`` in coded factors, with ``rho`` and ``b``
  estimated jointly by ordinary least squares on ``[low(x), 1, x]``; intervals as for the
  constant delta (the two are one least-squares class, with or without the factor columns); or
* ``"gp"``: ``delta(x) = b0 + GP(0, k)`` with ``k = C * Matern(l) + white noise`` (a
  scikit-learn GaussianProcessRegressor, one length scale over the unit-scaled factors).
  ``rho`` and ``b0`` are estimated jointly with the kernel: for each kernel, they are the
  generalised least-squares estimates, and the kernel maximises the resulting profile
  likelihood. Intervals are normal, from the universal-kriging variance, which includes the
  uncertainty of ``rho`` and ``b0`` but not that of the kernel hyperparameters.

``"auto"`` fits every candidate the high points allow -- the constant delta, the linear delta
(``n >= k + 3``, which "auto" itself requires, so that it always has a choice) and the GP
(``n >= k + 5``) -- and keeps the one with the smallest leave-one-out root-mean-square error.
A candidate with a point it cannot leave out (leverage 1, an undefined residual) ranks behind
every candidate that leaves out all points, as its RMSE is then over fewer points; among
equal RMSEs the simpler delta (constant, linear, GP in that order) is kept. The low model is
taken as given: intervals do not include the low model's own uncertainty, except the constant
delta's main effects, which are the low model's scaled by rho and carry its uncertainty
(`MultiFidelity.main_effects`).

The high points must be points of the low design (nested designs, as co-kriging needs): the
correction is learnt where both levels ran.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from scipy import linalg, stats

import screwdoe._validation as _validate

from ._coding import FactorCoding
from ._response_surface import (
    INTERVALS,
    ResponseSurface,
    _as_frame,
    _numeric_column,
    _prediction_inputs,
)
from ._results import Prediction, _plain

Delta = Literal["constant", "linear", "gp", "auto"]
DELTAS = ("constant", "linear", "gp", "auto")
#: The least-squares deltas: whether each has the coded factor columns (`_LeastSquaresDelta`).
OLS_SLOPES = {"constant": False, "linear": True}
#: The candidates "auto" considers, simplest first (the order that breaks ties).
AUTO_CANDIDATES = ("constant", "linear", "gp")
KERNELS = ("matern", "rbf")

# A high point is a low design point when every coded coordinate agrees within this. Designs are
# written to a few significant digits in natural units, i.e. ~1e-9 of a half-range; 1e-6 leaves
# room for unit conversion round-off and is far below any real spacing of design points (>= 0.1).
SHARED_POINT_ATOL = 1e-6

# The least-squares deltas need one residual degree of freedom beyond their coefficients for a
# Student-t interval: the constant delta's 2 (rho, b0) + 1 = 3 points, the linear delta's k + 2
# + 1 = k + 3. The GP delta estimates a signal variance, a length scale and a noise variance on
# top of rho and the constant: it needs two points more than the linear delta's minimum before
# its likelihood says anything.
RESIDUAL_DF_MIN = 1
GP_EXTRA_POINTS = 2

# The columns [low, 1, x] or [low, 1] (each scaled to unit norm) are collinear when their
# smallest singular value is below this fraction of the largest: rho is then not identifiable
# (a low model that is itself linear in the factors, for the linear delta; a low model constant
# over the high points, for the constant delta). 1e-8 is far above round-off (~1e-15) and far
# below any genuine separation of a curved low model.
COLLINEARITY_RTOL = 1e-8

# A leverage within this of 1 makes the point's leave-one-out residual undefined (NaN).
LEVERAGE_ATOL = 1e-10

# Kernel hyperparameter bounds, on unit-scaled factors and a response scaled by the standard
# deviation of the initial (OLS) residual: a signal variance 1e-3..1e3 and noise 1e-8..10 of that
# scale, length scales from 1/100 to 100 of the design's extent (as in GaussianProcess).
GP_CONSTANT_BOUNDS = (1e-3, 1e3)
GP_LENGTH_BOUNDS = (1e-2, 1e2)
GP_NOISE_BOUNDS = (1e-8, 1e1)
# Jitter on the kernel diagonal for a stable Cholesky factor (scaled units).
GP_JITTER = 1e-10

# D-optimal high-point selection: random starts of the exchange algorithm. 20 starts found the
# exhaustive optimum on every small design tried (CCDs and Box-Behnken designs of 2-3 factors).
D_OPTIMAL_STARTS = 20


def min_high_points(delta: Delta, n_factors: int) -> int:
    """Fewest high points a correction model accepts.

    Parameters
    ----------
    delta : {"constant", "linear", "gp", "auto"}
        ``"constant"``: 3 (the two coefficients ``rho, b0`` plus one residual degree of freedom
        for the intervals), whatever the number of factors. ``"linear"`` and ``"auto"``:
        ``n_factors + 3`` (the ``n_factors + 2`` coefficients of ``[rho, b0, b]`` plus one
        residual degree of freedom); "auto" asks for the linear delta's minimum so that it
        always chooses between at least the constant and the linear delta. ``"gp"``: two more
        than the linear delta (the kernel's variance, length scale and noise).
    n_factors : int
        Number of factors.
    """
    if delta not in DELTAS:
        raise ValueError(f"delta must be one of {DELTAS}, got {delta!r}")
    if delta == "constant":
        return 2 + RESIDUAL_DF_MIN
    linear = int(n_factors) + 2 + RESIDUAL_DF_MIN
    return linear + GP_EXTRA_POINTS if delta == "gp" else linear


@dataclass(frozen=True)
class Estimate:
    """A scalar estimate with its standard error and interval.

    Attributes
    ----------
    name : str
        What is estimated (e.g. ``"rho"``).
    value, std : float
        Estimate and standard error.
    lower, upper : float
        Interval bounds at `level`.
    level : float
        Coverage probability.
    df : int or None
        Degrees of freedom of the Student-t quantile; None for a normal quantile.
    """

    name: str
    value: float
    std: float
    lower: float
    upper: float
    level: float
    df: int | None

    def to_dict(self) -> dict:
        """Plain dict, JSON-ready."""
        return {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}

    def to_frame(self) -> pd.DataFrame:
        """One row indexed by `name`."""
        row = self.to_dict()
        return pd.DataFrame([row]).set_index("name")


@dataclass(frozen=True, eq=False)
class LeaveOneOut:
    """Leave-one-out residuals of a correction model at the high points.

    Attributes
    ----------
    delta : {"constant", "linear", "gp"}
        Which correction model.
    observed, predicted : (n,) float, response units
        High observations and their prediction with that point left out.
    residuals : (n,) float, response units
        ``observed - predicted``; NaN where the point cannot be left out (leverage 1).
    rmse : float
        Root mean square of the finite residuals.
    """

    delta: str
    observed: np.ndarray
    predicted: np.ndarray
    residuals: np.ndarray
    rmse: float

    def to_dict(self) -> dict:
        """Plain dict, JSON-ready (NaN kept as float('nan'))."""
        return {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}

    def to_frame(self) -> pd.DataFrame:
        """One row per high point: observed, predicted, residual."""
        return pd.DataFrame(
            {"observed": self.observed, "predicted": self.predicted, "residual": self.residuals}
        )


@dataclass(frozen=True, eq=False)
class MultiFidelitySummary:
    """Low against high at the shared points, and the fitted correction.

    Attributes
    ----------
    response : str
    delta : {"constant", "linear", "gp"}
        The correction model used.
    delta_requested : {"constant", "linear", "gp", "auto"}
    n_high, n_low : int
        High points and low design points.
    rho : Estimate
    loo_rmse : dict of str -> float
        Leave-one-out RMSE of every candidate fitted (response units).
    low_basis : {"observed", "predicted"}
        Whether `ratio` and `correlation` use the low observations at the shared points (when
        the low model records its data) or the low model's predictions there.
    ratio : float
        ``mean(high) / mean(low)`` over the high points.
    correlation : float
        Pearson correlation of low and high over the high points (NaN if either is constant).
    noise_std : float
        Residual standard deviation of the correction model (response units).
    """

    response: str
    delta: str
    delta_requested: str
    n_high: int
    n_low: int
    rho: Estimate
    loo_rmse: dict
    low_basis: str
    ratio: float
    correlation: float
    noise_std: float

    def to_dict(self) -> dict:
        """Plain dict, JSON-ready."""
        out = {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}
        out["rho"] = self.rho.to_dict()
        return out

    def to_frame(self) -> pd.DataFrame:
        """One row (indexed by response) of the scalar fields, rho flattened."""
        row = {k: v for k, v in self.to_dict().items() if k not in ("rho", "loo_rmse")}
        for k in ("value", "std", "lower", "upper", "level"):
            row[f"rho_{k}"] = getattr(self.rho, k)
        for k, v in self.loo_rmse.items():
            row[f"loo_rmse_{k}"] = v
        return pd.DataFrame([row]).set_index("response")


@dataclass(frozen=True, eq=False)
class HighPointSelection:
    """Design points chosen to run at the high level.

    Attributes
    ----------
    indices : (m,) int
        Rows of the candidate design, ascending.
    centre_index : int
        The centre point's row (always selected).
    log_det : float
        ``log det(X'X)`` of the correction-model matrix (``X = [low, 1, x]`` for the linear
        delta, ``[low, 1]`` for the constant one) on the selected rows, with the low column
        standardised over all candidates.
    d_efficiency : float
        ``det(X'X)^(1/p) / m`` on the same matrix (p = k + 2 or 2 columns).
    n_candidates : int
        Rows of the candidate design.
    delta : {"linear", "constant"}
        The correction model whose matrix the criterion used.
    """

    indices: np.ndarray
    centre_index: int
    log_det: float
    d_efficiency: float
    n_candidates: int
    delta: str = "linear"

    def to_dict(self) -> dict:
        """Plain dict, JSON-ready."""
        return {k: _plain(getattr(self, k)) for k in self.__dataclass_fields__}

    def to_frame(self) -> pd.DataFrame:
        """One row per selected point: its candidate row and whether it is the centre."""
        return pd.DataFrame({"index": self.indices, "centre": self.indices == self.centre_index})


# ---------------------------------------------------------------------------------- deltas
class _LeastSquaresDelta:
    """OLS on [low, 1, coded] (``slopes``: the linear delta) or [low, 1] (the constant delta);
    coefficient order rho, b0, then b_1..b_k for the linear delta."""

    def __init__(self, low: np.ndarray, coded: np.ndarray, y: np.ndarray, names, *, slopes: bool):
        self.slopes = slopes
        self.kind = "linear" if slopes else "constant"
        # a delta with the factor slopes learns a main effect from the high points whatever
        # the low model's slope (`MultiFidelity.main_effects`); the constant delta inherits it
        self.absorbs_low_slopes = slopes
        X = self.matrix(low, coded)
        n, p = X.shape
        norms = np.linalg.norm(X, axis=0)
        sv = np.linalg.svd(X / np.where(norms > 0, norms, 1.0), compute_uv=False)
        if sv[-1] < COLLINEARITY_RTOL * sv[0]:
            ratio = sv[-1] / sv[0]
            if slopes:
                raise ValueError(
                    "low predictions must not be a linear function of the factors at the high "
                    f"points (columns [low, 1, {', '.join(names)}] are collinear, smallest "
                    f"singular value ratio {ratio:.2g}): rho is then not identifiable from a "
                    "linear delta; use a low model with curvature (e.g. 'quadratic'), "
                    "delta='constant' or delta='gp'"
                )
            raise ValueError(
                "low predictions must vary over the high points (columns [low, 1] are "
                f"collinear, smallest singular value ratio {ratio:.2g}): rho is then not "
                "identifiable from a constant delta"
            )
        xtx_inv = np.linalg.inv(X.T @ X)
        beta = xtx_inv @ X.T @ y
        resid = y - X @ beta
        self.df = n - p
        self.s2 = float(resid @ resid) / self.df
        self.beta = beta
        self.cov = self.s2 * xtx_inv
        self.xtx_inv = xtx_inv
        self.leverage = np.einsum("ij,jk,ik->i", X, xtx_inv, X)
        self.resid = resid
        self.y = y

    @property
    def rho(self) -> float:
        return float(self.beta[0])

    @property
    def rho_std(self) -> float:
        return math.sqrt(max(self.cov[0, 0], 0.0))

    def quantile(self, level: float) -> float:
        return float(stats.t.ppf(0.5 + level / 2.0, self.df))

    def matrix(self, low: np.ndarray, coded: np.ndarray) -> np.ndarray:
        return _delta_matrix(low, coded, slopes=self.slopes)

    def mean_cov(self, low: np.ndarray, coded: np.ndarray, full: bool):
        """Mean (m,) and covariance of the mean, (m, m) when `full` else its diagonal (m,)."""
        R = self.matrix(low, coded)
        mean = R @ self.beta
        if full:
            return mean, R @ self.cov @ R.T
        return mean, np.einsum("ij,jk,ik->i", R, self.cov, R)

    def delta(self, low, coded):
        return self.matrix(low, coded)[:, 1:] @ self.beta[1:]

    def loo(self) -> np.ndarray:
        """Closed-form deleted residuals e_i / (1 - h_ii)."""
        out = np.full(len(self.y), np.nan)
        ok = self.leverage < 1.0 - LEVERAGE_ATOL
        out[ok] = self.resid[ok] / (1.0 - self.leverage[ok])
        return out


def _delta_matrix(low: np.ndarray, coded: np.ndarray, *, slopes: bool) -> np.ndarray:
    """[low, 1, coded] for the linear delta, [low, 1] for the constant one."""
    columns = [low, np.ones(len(low))]
    return np.column_stack([*columns, coded] if slopes else columns)


def _profile_regressor(trend: np.ndarray, **options):
    """A scikit-learn GaussianProcessRegressor whose marginal likelihood profiles out a trend.

    For kernel parameters theta, the trend coefficients are their generalised least-squares
    estimate ``beta(theta) = (F' K^-1 F)^-1 F' K^-1 y`` and the likelihood is that of
    ``y - F beta(theta)``; its gradient is the usual one with ``alpha = K^-1 (y - F beta)``
    (beta maximises the likelihood at fixed theta, so its own derivative drops out). The
    regressor's optimiser, bounds and restarts then maximise the joint likelihood of theta and
    beta. `trend` (n, q) must be aligned with the rows later passed to ``fit``.
    """
    from sklearn.gaussian_process import GaussianProcessRegressor

    class _ProfileGPR(GaussianProcessRegressor):
        def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
            if theta is None:
                return self.log_marginal_likelihood_value_
            if clone_kernel:
                kernel = self.kernel_.clone_with_theta(theta)
            else:
                kernel = self.kernel_
                kernel.theta = theta
            X, y = self.X_train_, np.asarray(self.y_train_, dtype=float).reshape(-1)
            if eval_gradient:
                K, K_grad = kernel(X, eval_gradient=True)
            else:
                K = kernel(X)
            K[np.diag_indices_from(K)] += self.alpha
            try:
                c = linalg.cho_factor(K, lower=True)
            except np.linalg.LinAlgError:
                return (-np.inf, np.zeros_like(theta)) if eval_gradient else -np.inf
            KiF = linalg.cho_solve(c, trend)
            beta = np.linalg.solve(trend.T @ KiF, KiF.T @ y)
            alpha = linalg.cho_solve(c, y - trend @ beta)
            n = len(y)
            lml = float(
                -0.5 * (y - trend @ beta) @ alpha
                - np.log(np.diag(c[0])).sum()
                - 0.5 * n * math.log(2.0 * math.pi)
            )
            if not eval_gradient:
                return lml
            inner = np.outer(alpha, alpha) - linalg.cho_solve(c, np.eye(n))
            return lml, 0.5 * np.einsum("ij,jik->k", inner, K_grad)

    return _ProfileGPR(**options)


class _GPDelta:
    """Universal kriging of y on F = [low, 1] with a stationary GP residual (scaled units)."""

    kind = "gp"
    # its residual process follows a smooth error of the low model's slopes, as the linear
    # delta's slopes do; its kriging variance stays conditional on the low model
    absorbs_low_slopes = True

    def __init__(self, low, coded, y, *, kernel: str, nu: float, n_restarts: int, seed: int):
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

        u = (coded + 1.0) / 2.0
        F0 = np.column_stack([low, np.ones(len(low))])
        beta0, *_ = np.linalg.lstsq(F0, y, rcond=None)
        # a fixed response scale (the OLS residual's spread) keeps the kernel bounds meaningful
        # whatever the response's units; rho does not depend on it
        scale = float(np.std(y - F0 @ beta0))
        if not scale > 0:
            scale = float(np.std(y)) or 1.0
        self.scale = scale
        ys, F = y / scale, np.column_stack([low / scale, np.ones(len(low))])
        if kernel == "rbf":
            corr = RBF(length_scale=1.0, length_scale_bounds=GP_LENGTH_BOUNDS)
        else:
            corr = Matern(length_scale=1.0, length_scale_bounds=GP_LENGTH_BOUNDS, nu=nu)
        kern = ConstantKernel(1.0, GP_CONSTANT_BOUNDS) * corr + WhiteKernel(1e-2, GP_NOISE_BOUNDS)
        gp = _profile_regressor(
            F,
            kernel=kern,
            alpha=GP_JITTER,
            normalize_y=False,
            n_restarts_optimizer=n_restarts,
            random_state=seed,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(u, ys)
        self.log_likelihood = float(gp.log_marginal_likelihood_value_)
        self._set_kernel(gp.kernel_, u, F, ys)
        self.y = y
        self.low = low

    def _set_kernel(self, kern, u, F, ys):
        self.kernel_ = kern
        self.signal = kern.k1
        self.noise = float(kern.k2.noise_level)
        K = self.signal(u) + (self.noise + GP_JITTER) * np.eye(len(u))
        self.chol = linalg.cho_factor(K, lower=True)
        KiF = linalg.cho_solve(self.chol, F)
        self.A_inv = np.linalg.inv(F.T @ KiF)
        self.beta = self.A_inv @ (KiF.T @ ys)
        self.alpha = linalg.cho_solve(self.chol, ys - F @ self.beta)
        self.u, self.F, self.ys, self.K = u, F, ys, K

    @property
    def rho(self) -> float:
        return float(self.beta[0])

    @property
    def rho_std(self) -> float:
        return math.sqrt(max(self.A_inv[0, 0], 0.0))

    @property
    def s2(self) -> float:
        return self.noise * self.scale**2

    df = None

    def quantile(self, level: float) -> float:
        return float(stats.norm.ppf(0.5 + level / 2.0))

    def mean_cov(self, low: np.ndarray, coded: np.ndarray, full: bool):
        u = (coded + 1.0) / 2.0
        f = np.column_stack([low / self.scale, np.ones(len(low))])
        k = self.signal(u, self.u)  # (m, n)
        mean = f @ self.beta + k @ self.alpha
        V = linalg.cho_solve(self.chol, k.T)  # (n, m)
        w = f - V.T @ self.F  # (m, 2)
        if full:
            cov = self.signal(u) - k @ V + w @ self.A_inv @ w.T
        else:
            cov = self.signal.diag(u) - np.einsum("ij,ji->i", k, V)
            cov = cov + np.einsum("ij,jk,ik->i", w, self.A_inv, w)
        return mean * self.scale, cov * self.scale**2

    def delta(self, low, coded):
        u = (coded + 1.0) / 2.0
        return (self.beta[1] + self.signal(u, self.u) @ self.alpha) * self.scale

    def loo(self) -> np.ndarray:
        """Leave-one-out residuals with the kernel held, rho and b0 re-estimated by GLS."""
        n = len(self.ys)
        out = np.empty(n)
        for i in range(n):
            keep = np.arange(n) != i
            K = self.K[np.ix_(keep, keep)]
            F, ys = self.F[keep], self.ys[keep]
            c = linalg.cho_factor(K, lower=True)
            KiF = linalg.cho_solve(c, F)
            beta = np.linalg.solve(F.T @ KiF, KiF.T @ ys)
            alpha = linalg.cho_solve(c, ys - F @ beta)
            pred = self.F[i] @ beta + self.K[i, keep] @ alpha
            out[i] = (self.ys[i] - pred) * self.scale
        return out


# ---------------------------------------------------------------------------------- model
def _low_values(low, frame: pd.DataFrame, what: str) -> np.ndarray:
    out = low.predict(frame)
    arr = np.asarray(out.mean if hasattr(out, "mean") and not callable(out.mean) else out)
    arr = np.asarray(arr, dtype=float).reshape(-1)
    if arr.shape != (len(frame),):
        raise ValueError(
            f"low model must return one prediction per row ({len(frame)}) at the {what}, "
            f"got shape {np.shape(arr)}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"low model predictions at the {what} must be finite, got {arr}")
    return arr


def _loo_rank(loo: LeaveOneOut) -> tuple[int, float]:
    """Sort key of the "auto" choice: points not left out (fewest first), then the RMSE
    (undefined last); `min` keeps the first candidate, the simplest, among equal keys."""
    undefined = int(np.sum(~np.isfinite(loo.residuals)))
    return undefined, loo.rmse if math.isfinite(loo.rmse) else math.inf


def _rmse(residuals: np.ndarray) -> float:
    finite = residuals[np.isfinite(residuals)]
    return float(np.sqrt(np.mean(finite**2))) if len(finite) else float("nan")


def _quantile(level: float, df: float | None) -> float:
    """Two-sided quantile at `level`: Student-t on `df`, normal for None or infinite df."""
    if df is None or not math.isfinite(df):
        return float(stats.norm.ppf(0.5 + level / 2.0))
    return float(stats.t.ppf(0.5 + level / 2.0, df))


def _satterthwaite(parts) -> float | None:
    """Welch-Satterthwaite degrees of freedom of a sum of variances, `parts` of (variance,
    df or None for a known variance); None when every part with weight is known."""
    den = sum(v**2 / df for v, df in parts if df is not None and v > 0)
    total = sum(v for v, _ in parts)
    return total**2 / den if den > 0 else None


def _sign(lower: float, upper: float, value: float) -> str:
    if not (math.isfinite(lower) and math.isfinite(upper)):
        return "+" if value > 0 else "-" if value < 0 else "0"
    return "+" if lower > 0 else "-" if upper < 0 else "0"


class MultiFidelity:
    """Two-level correction model ``high(x) = rho * low(x) + delta(x)``.

    Parameters
    ----------
    delta : {"auto", "constant", "linear", "gp"}
        Discrepancy model: a constant, linear in the coded factors, a Gaussian process, or
        ("auto") whichever candidate has the smallest leave-one-out RMSE: the constant and the
        linear delta, and the GP with at least ``min_high_points("gp", k)`` high points (the
        rule in the module docstring).
    kernel : {"matern", "rbf"}
        GP correlation family.
    nu : float
        Matern smoothness (0.5, 1.5, 2.5 or inf); ignored for "rbf".
    n_restarts : int
        GP optimiser restarts from random hyperparameters (first round only).
    seed : int
        Seed of the restarts.

    Attributes
    ----------
    delta_ : {"constant", "linear", "gp"}
        The correction model used.
    rho_, rho_std_ : float
        Scale factor on the low model and its standard error.
    factors_ : list of FactorCoding
    factor_names_ : list of str
    response_ : str
    low_ : object
        The low model.
    data_ : pandas.DataFrame
        High points (factor columns and the response), natural units.
    low_at_high_ : (n,) float
        Low model predictions at the high points.
    loo_ : LeaveOneOut
        Leave-one-out residuals of the chosen model.
    candidates_ : dict of str -> LeaveOneOut
        Every correction model fitted, by kind.
    data_min_, data_max_ : (k,) float
        Range of the low design (natural units), the region the corrected model covers.

    Examples
    --------
    >>> low = ResponseSurface("quadratic").fit(quick, "mass_flow", factors)   # doctest: +SKIP
    >>> mf = MultiFidelity("auto").fit(low, fine)                            # doctest: +SKIP
    >>> mf.predict(new_points).lower                                          # doctest: +SKIP
    """

    def __init__(
        self,
        delta: Delta = "auto",
        *,
        kernel: str = "matern",
        nu: float = 2.5,
        n_restarts: int = 5,
        seed: int = 0,
    ):
        self.delta = delta
        self.kernel = kernel
        self.nu = nu
        self.n_restarts = n_restarts
        self.seed = seed

    def fit(self, low, high, response: str | None = None, factors=None, *, low_points=None):
        """Fit rho and delta on the high points.

        Parameters
        ----------
        low : ResponseSurface or object with ``predict(DataFrame)``
            Fitted low-fidelity model (natural units in, response units out; ``predict`` may
            return an array or an object with ``.mean``).
        high : pandas.DataFrame or mapping of columns
            High-fidelity runs: factor columns in natural units and the response.
        response : str, optional
            Response column of `high`; default the low model's ``response_``.
        factors : sequence of screwdoe.doe.Factor, FactorCoding or str, optional
            Factor coding; default the low model's ``factors_``.
        low_points : pandas.DataFrame, optional
            The low design (factor columns, natural units); default the low model's ``data_``.
            With the low responses in it (column `response`), `summary` compares observations.

        Returns
        -------
        MultiFidelity
            self, fitted.

        Raises
        ------
        ValueError
            Unknown options; missing or non-finite columns; high points that are not low
            design points; fewer high points than ``min_high_points(delta, k)``; a low model
            that is linear in the factors at the high points (for the linear delta) or constant
            over them (for the constant delta).
        """
        if self.delta not in DELTAS:
            raise ValueError(f"delta must be one of {DELTAS}, got {self.delta!r}")
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}, got {self.kernel!r}")
        if not hasattr(low, "predict"):
            raise ValueError(f"low must be a fitted model with predict, got {type(low).__name__}")
        frame = _as_frame(high)
        if response is None:
            response = getattr(low, "response_", None)
            if response is None:
                raise ValueError(
                    "response must be given when the low model records no response_, got None"
                )
        if factors is None:
            factors = getattr(low, "factors_", None)
            if factors is None:
                raise ValueError(
                    "factors must be given when the low model records no factors_, got None"
                )
        codings = FactorCoding.list_from_any(factors)
        names = [c.name for c in codings]
        k = len(names)
        if low_points is None:
            low_points = getattr(low, "data_", None)
            if low_points is None:
                raise ValueError(
                    "low_points must be given (the low design, natural units) when the low "
                    "model records no data_, got None"
                )
        low_frame = _as_frame(low_points)
        y = _numeric_column(frame, response, "response")
        natural = np.column_stack([_numeric_column(frame, nm, "factor") for nm in names])
        low_natural = np.column_stack([_numeric_column(low_frame, nm, "factor") for nm in names])
        coded = np.column_stack([c.code(natural[:, i]) for i, c in enumerate(codings)])
        low_coded = np.column_stack([c.code(low_natural[:, i]) for i, c in enumerate(codings)])
        n = len(y)

        # nested designs: every high point must be a low design point
        dist = np.abs(coded[:, None, :] - low_coded[None, :, :]).max(axis=2)  # (n, n_low)
        match = dist.min(axis=1) <= SHARED_POINT_ATOL
        if not match.all():
            first = int(np.argmax(~match))
            at = ", ".join(f"{nm}={natural[first, i]:.6g}" for i, nm in enumerate(names))
            raise ValueError(
                f"high points must be low design points (the levels must share points): "
                f"{int((~match).sum())} of {n} are not, first at high row {first} ({at})"
            )
        need = min_high_points(self.delta, k)
        if n < need:
            raise ValueError(
                f"high_points must be >= {need} for delta={self.delta!r} with {k} factors, got {n}"
            )

        low_at_high = _low_values(low, pd.DataFrame(natural, columns=names), "high points")
        if self.delta == "auto":
            kinds = [d for d in AUTO_CANDIDATES if n >= min_high_points(d, k)]
        else:
            kinds = [self.delta]
        fits: dict[str, object] = {}
        for kind in kinds:
            if kind == "gp":
                fits[kind] = _GPDelta(
                    low_at_high,
                    coded,
                    y,
                    kernel=self.kernel,
                    nu=self.nu,
                    n_restarts=self.n_restarts,
                    seed=self.seed,
                )
            else:
                fits[kind] = _LeastSquaresDelta(
                    low_at_high, coded, y, names, slopes=OLS_SLOPES[kind]
                )
        candidates = {}
        for kind, fit in fits.items():
            res = fit.loo()
            candidates[kind] = LeaveOneOut(
                delta=kind, observed=y, predicted=y - res, residuals=res, rmse=_rmse(res)
            )
        chosen = min(candidates, key=lambda kind: _loo_rank(candidates[kind]))

        # low observations at the high points, for the low-vs-high comparison
        low_obs = None
        if response in low_frame.columns:
            vals = _numeric_column(low_frame, response, "low response")
            low_obs = np.array(
                [vals[dist[i] <= SHARED_POINT_ATOL].mean() for i in range(n)], dtype=float
            )

        self._fit = fits[chosen]
        self.delta_ = chosen
        self.rho_ = self._fit.rho
        self.rho_std_ = self._fit.rho_std
        self.factors_ = codings
        self.factor_names_ = names
        self.response_ = response
        self.low_ = low
        self.data_ = frame[[*names, response]].reset_index(drop=True).copy()
        self.coded_ = coded
        self.y_ = y
        self.low_at_high_ = low_at_high
        self.low_observed_ = low_obs
        self.n_low_ = len(low_frame)
        self.loo_ = candidates[chosen]
        self.candidates_ = candidates
        self.data_min_ = low_natural.min(axis=0)
        self.data_max_ = low_natural.max(axis=0)
        return self

    # ------------------------------------------------------------------ results
    def _check_fitted(self):
        if not hasattr(self, "rho_"):
            raise ValueError("model must be fitted first: call fit(low, high)")

    def _inputs(self, X) -> tuple[np.ndarray, np.ndarray, pd.DataFrame]:
        natural, _ = _prediction_inputs(X, self.factor_names_)
        frame = pd.DataFrame(natural, columns=self.factor_names_)
        coded = np.column_stack([c.code(natural[:, i]) for i, c in enumerate(self.factors_)])
        return coded, _low_values(self.low_, frame, "prediction points"), frame

    def predict(self, X, interval: str | None = "prediction", level: float = 0.95) -> Prediction:
        """Corrected (high-level) prediction with a prediction or confidence interval.

        Parameters
        ----------
        X : pandas.DataFrame, mapping or (m, k) array
            Factor settings in natural units (columns named by factor, or in factor order).
        interval : {"prediction", "confidence", None}
            Interval for a new high-level observation (default), for the mean, or none.
        level : float
            Coverage probability, 0 < level < 1.

        Returns
        -------
        Prediction
            ``mean`` (m,) in response units; ``std``, ``lower``, ``upper`` (m,) for the
            interval asked for (Student-t for the constant and linear deltas, normal for the
            GP).
        """
        self._check_fitted()
        if interval not in INTERVALS:
            raise ValueError(
                f"interval must be None, 'confidence' or 'prediction', got {interval!r}"
            )
        coded, low, _ = self._inputs(X)
        mean, var = self._fit.mean_cov(low, coded, full=False)
        if interval is None:
            return Prediction(mean=mean)
        level = _validate.probability("level", level)
        if interval == "prediction":
            var = var + self._fit.s2
        std = np.sqrt(np.clip(var, 0.0, None))
        return Prediction.symmetric(mean, std, self._fit.quantile(level), interval, level)

    def decompose(self, X) -> pd.DataFrame:
        """The parts of the corrected prediction.

        Returns
        -------
        pandas.DataFrame
            One row per point: ``low`` (low model), ``scaled_low`` (rho * low), ``delta`` and
            ``mean`` (their sum), response units.
        """
        self._check_fitted()
        coded, low, _ = self._inputs(X)
        delta = self._fit.delta(low, coded)
        return pd.DataFrame(
            {"low": low, "scaled_low": self.rho_ * low, "delta": delta,
             "mean": self.rho_ * low + delta}
        )  # fmt: skip

    def rho(self, level: float = 0.95) -> Estimate:
        """rho with its interval (Student-t on the OLS residual df for the constant and linear
        deltas; normal for the GP)."""
        self._check_fitted()
        level = _validate.probability("level", level)
        q = self._fit.quantile(level)
        return Estimate(
            name="rho",
            value=self.rho_,
            std=self.rho_std_,
            lower=self.rho_ - q * self.rho_std_,
            upper=self.rho_ + q * self.rho_std_,
            level=float(level),
            df=self._fit.df,
        )

    def loo(self) -> LeaveOneOut:
        """Leave-one-out residuals of the correction model used."""
        self._check_fitted()
        return self.loo_

    def coefficients(self, level: float = 0.95) -> pd.DataFrame:
        """Coefficients of a least-squares (constant or linear) delta with standard errors and
        intervals.

        Returns
        -------
        pandas.DataFrame
            Indexed by ``rho``, ``Constant`` and (linear delta) the factor names; columns
            ``coef``, ``se``, ``lower``, ``upper`` (Student-t, residual df). Coded units.

        Raises
        ------
        ValueError
            If the model uses the GP delta (its delta has no coefficients).
        """
        self._check_fitted()
        if self.delta_ not in OLS_SLOPES:
            raise ValueError(
                f"coefficients need delta_ in {tuple(OLS_SLOPES)}, got {self.delta_!r}"
            )
        se = np.sqrt(np.diag(self._fit.cov))
        q = self._fit.quantile(level)
        b = self._fit.beta
        slopes = self.factor_names_ if self._fit.slopes else []
        return pd.DataFrame(
            {"coef": b, "se": se, "lower": b - q * se, "upper": b + q * se},
            index=["rho", "Constant", *slopes],
        )

    def main_effects(self, level: float = 0.95) -> pd.DataFrame:
        """Main effects at the high level, with intervals, beside the low model's.

        A factor's main effect is the change in the response from its coded -1 to +1 with the
        other factors at their centre.

        With the linear delta (and the GP) the corrected effect ``rho E_low + 2 b_j`` is learnt
        from the high points: an error in the low model's effect ``E_low`` is taken up by the
        delta's slope ``b_j``, so the interval of the correction's fit is the interval of the
        effect. The constant delta has no slope: its effect is ``rho E_low``, and it carries the
        low model's error, partly offset by rho (a low model too steep along a factor spreads
        its predictions at the high points, and rho shrinks). For a low `ResponseSurface`
        (untransformed) with coefficients ``beta_L`` and covariance ``Sigma_L``, the variance
        is then ``var_fit + g' Sigma_L g`` (first-order delta method, low and high runs
        independent): ``var_fit = E_low^2 var(rho)`` of the correction given the low model,
        and ``g = rho c + E_low d(rho)/d(beta_L)``, with ``c`` the effect's contrast of the low
        model's terms and ``d(rho)/d(beta_L)`` the OLS derivative of rho with respect to the
        low column (see `_inherited_variance`). The degrees of freedom are Welch-Satterthwaite
        from the two parts. The high residuals hold part of the low model's error as well, so
        the interval errs on the safe side where that error dominates (on the synthetic tests,
        standard errors 1.1-1.3 times the spread of the estimates). Any other low model gives
        no ``Sigma_L``, and the interval is the correction's alone (conditional on the low
        model).

        Returns
        -------
        pandas.DataFrame
            Indexed by factor. ``effect``, ``std``, ``df``, ``lower``, ``upper``, ``sign`` of
            the corrected model (sign "+" or "-" when the interval excludes 0, else "0"; df
            NaN for a normal quantile); ``low_effect``, ``low_std``, ``low_lower``,
            ``low_upper``, ``low_sign`` of the low model (intervals only for a
            `ResponseSurface`; otherwise NaN and the sign of the estimate); ``signs_agree``.
        """
        self._check_fitted()
        level = _validate.probability("level", level)
        k = len(self.factor_names_)
        rows = []
        for j, name in enumerate(self.factor_names_):
            coded = np.zeros((2, k))
            coded[:, j] = (-1.0, 1.0)
            natural = np.column_stack([c.decode(coded[:, i]) for i, c in enumerate(self.factors_)])
            frame = pd.DataFrame(natural, columns=self.factor_names_)
            low = _low_values(self.low_, frame, "main-effect points")
            mean, cov = self._fit.mean_cov(low, coded, full=True)
            effect = float(mean[1] - mean[0])
            var = max(cov[0, 0] + cov[1, 1] - 2.0 * cov[0, 1], 0.0)
            df = self._fit.df
            low_effect = float(low[1] - low[0])
            low_std, low_df = self._low_effect_std(frame)
            if not self._fit.absorbs_low_slopes and self._low_is_linear_in_coefficients():
                inherited = self._inherited_variance(frame, low_effect)
                df = _satterthwaite([(var, df), (inherited, low_df)])
                var += inherited
            std = math.sqrt(var)
            q = _quantile(level, df)
            lo, hi = effect - q * std, effect + q * std
            low_q = _quantile(level, low_df) if math.isfinite(low_std) else math.nan
            llo, lhi = low_effect - low_q * low_std, low_effect + low_q * low_std
            sign, low_sign = _sign(lo, hi, effect), _sign(llo, lhi, low_effect)
            rows.append({
                "factor": name, "effect": effect, "std": std,
                "df": math.nan if df is None else float(df), "lower": lo, "upper": hi,
                "sign": sign, "low_effect": low_effect, "low_std": low_std, "low_lower": llo,
                "low_upper": lhi, "low_sign": low_sign, "signs_agree": sign == low_sign,
            })  # fmt: skip
        return pd.DataFrame(rows).set_index("factor")

    def _low_is_linear_in_coefficients(self) -> bool:
        """Whether the low model's predictions are its term rows times its coefficients (a
        `ResponseSurface` on the untransformed response), as `_inherited_variance` needs."""
        low = self.low_
        return isinstance(low, ResponseSurface) and not low.transform_.active

    def _inherited_variance(self, frame: pd.DataFrame, low_effect: float) -> float:
        """Variance the constant delta's effect ``rho E_low`` takes from the low model's
        coefficients (first-order delta method; `main_effects`).

        With ``X = [low, 1]`` at the high points, ``A = (X'X)^-1``, residuals ``r`` and ``D``
        the low model's term rows there (``low = D beta_L``), the OLS estimate moves with the
        low column as ``d(beta) = A (dX' r - X' dX beta)``, so ``d(rho)/d(beta_L) = A_00 r'D
        - rho (A X'D)_0``.
        """
        low, fit = self.low_, self._fit
        rows, _ = low._design_rows(frame, warn=False)
        c = rows[1] - rows[0]
        D, _ = low._design_rows(self.data_[self.factor_names_], warn=False)
        X = fit.matrix(self.low_at_high_, self.coded_)
        A = fit.xtx_inv
        drho = A[0, 0] * (fit.resid @ D) - self.rho_ * (A @ X.T @ D)[0]
        g = self.rho_ * c + low_effect * drho
        return max(float(g @ low.xtx_inv_ @ g) * low.s_**2, 0.0)

    def _low_effect_std(self, frame: pd.DataFrame) -> tuple[float, float | None]:
        """Standard error of the low model's effect and its residual DF (NaN, None if
        unknown)."""
        low = self.low_
        if not isinstance(low, ResponseSurface):
            return float("nan"), None
        rows, _ = low._design_rows(frame, warn=False)
        d = rows[1] - rows[0]
        std = math.sqrt(max(float(d @ low.xtx_inv_ @ d), 0.0)) * low.s_
        return std, float(low.df_resid_)

    def shared_points(self) -> pd.DataFrame:
        """Low against high at the high points.

        Returns
        -------
        pandas.DataFrame
            One row per high point: the factors (natural units), ``high``, ``low_predicted``,
            ``low_observed`` (mean of the low runs at that point; NaN when the low design has no
            responses) and ``ratio`` (high / low_observed, or high / low_predicted without
            observations).
        """
        self._check_fitted()
        out = self.data_[self.factor_names_].copy()
        out["high"] = self.y_
        out["low_predicted"] = self.low_at_high_
        obs = self.low_observed_
        out["low_observed"] = np.nan if obs is None else obs
        base = self.low_at_high_ if obs is None else obs
        with np.errstate(divide="ignore", invalid="ignore"):
            out["ratio"] = self.y_ / base
        return out

    def summary(self, level: float = 0.95) -> MultiFidelitySummary:
        """Low vs high at the shared points and the fitted correction (see the result type)."""
        self._check_fitted()
        obs = self.low_observed_
        base = self.low_at_high_ if obs is None else obs
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = float(np.mean(self.y_) / np.mean(base))
            corr = (
                float(np.corrcoef(base, self.y_)[0, 1])
                if np.std(base) > 0 and np.std(self.y_) > 0
                else float("nan")
            )
        return MultiFidelitySummary(
            response=self.response_,
            delta=self.delta_,
            delta_requested=self.delta,
            n_high=len(self.y_),
            n_low=self.n_low_,
            rho=self.rho(level),
            loo_rmse={k: v.rmse for k, v in self.candidates_.items()},
            low_basis="predicted" if obs is None else "observed",
            ratio=ratio,
            correlation=corr,
            noise_std=math.sqrt(self._fit.s2),
        )

    def __repr__(self) -> str:
        if not hasattr(self, "rho_"):
            return f"MultiFidelity(delta={self.delta!r}) (unfitted)"
        return (
            f"MultiFidelity({self.response_}: rho={self.rho_:.4g}, delta={self.delta_!r}, "
            f"{len(self.y_)} high points)"
        )


# ---------------------------------------------------------------------------------- selection
def select_high_points(
    coded,
    low,
    n_points: int,
    *,
    delta: str = "linear",
    seed: int = 0,
    n_starts: int = D_OPTIMAL_STARTS,
) -> HighPointSelection:
    """D-optimal subset of design points to run at the high level, centre point included.

    Maximises ``det(X'X)`` of a correction model's matrix -- ``X = [low, 1, x]`` for the linear
    delta, ``[low, 1]`` for the constant one -- over subsets of `n_points` distinct rows that
    contain the centre point, by a Fedorov-style exchange (best single swap until none
    improves) from `n_starts` random subsets.

    The linear delta's criterion is the one to use whenever `n_points` allows it, for every
    delta: its matrix holds the constant delta's (and the GP's trend) ``[low, 1]``, so it
    still spreads the low values that rho is estimated from, and it also spreads the points
    over every factor, so that the high points can show a linear discrepancy a constant delta
    misses. The constant delta's criterion alone only spreads the low values (the subset with
    the extreme low values) and may bunch the points in a corner of the design; it is for
    fewer points than the linear delta needs.

    Parameters
    ----------
    coded : (N, k) float or pandas.DataFrame
        Candidate design in coded units (a centre point, all zeros, must be among the rows).
    low : (N,) float
        Low-level response (predicted or observed) at each candidate.
    n_points : int
        Points to select: ``min_high_points(delta, k) <= n_points <= N``.
    delta : {"linear", "constant"}
        Correction model whose matrix the criterion uses.
    seed : int
        Seed of the random starts; the result is deterministic given it.
    n_starts : int
        Random starts, >= 1.

    Returns
    -------
    HighPointSelection
        Selected rows (ascending), the centre's row, log det and D-efficiency.

    Raises
    ------
    ValueError
        Shapes that do not match, non-finite values, no centre point, an unknown `delta`,
        `n_points` outside its range, or candidates that cannot give a nonsingular X'X.
    """
    X = np.asarray(coded.to_numpy() if isinstance(coded, pd.DataFrame) else coded, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"coded must have shape (N, k), got {X.shape}")
    N, k = X.shape
    y = np.asarray(low, dtype=float).reshape(-1)
    if y.shape != (N,):
        raise ValueError(f"low must have one value per candidate ({N}), got {y.shape[0]}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
        raise ValueError("coded and low must be finite, got NaN or inf")
    n_starts = _validate.positive_int("n_starts", n_starts)
    if delta not in OLS_SLOPES:
        raise ValueError(f"delta must be one of {tuple(OLS_SLOPES)}, got {delta!r}")
    need = min_high_points(delta, k)
    if not isinstance(n_points, (int, np.integer)) or not need <= n_points <= N:
        raise ValueError(
            f"n_points must be an integer in [{need}, {N}] for the {delta} correction model "
            f"with {k} factors and {N} candidates, got {n_points!r}"
        )
    centres = np.flatnonzero(np.all(np.abs(X) <= SHARED_POINT_ATOL, axis=1))
    if len(centres) == 0:
        raise ValueError("coded must contain the centre point (all factors 0), got none")
    centre = int(centres[0])
    std = float(np.std(y))
    z = (y - y.mean()) / (std if std > 0 else 1.0)
    M = _delta_matrix(z, X, slopes=OLS_SLOPES[delta])

    def logdet(idx) -> float:
        sub = M[idx]
        sign, val = np.linalg.slogdet(sub.T @ sub)
        return val if sign > 0 else -np.inf

    rng = np.random.default_rng(seed)
    others = np.array([i for i in range(N) if i != centre])
    best_idx, best_val = None, -np.inf
    for _ in range(int(n_starts)):
        sel = [centre, *rng.choice(others, n_points - 1, replace=False).tolist()]
        cur = logdet(sel)
        while True:
            out_set = [i for i in range(N) if i not in sel]
            swap, swap_val = None, cur
            for pos in range(1, n_points):
                for j in out_set:
                    trial = sel.copy()
                    trial[pos] = j
                    val = logdet(trial)
                    if val > swap_val + 1e-10 * max(1.0, abs(swap_val)):
                        swap, swap_val = (pos, j), val
            if swap is None:
                break
            sel[swap[0]] = swap[1]
            cur = swap_val
        key = sorted(sel)
        tol = 1e-10 * max(1.0, abs(best_val)) if np.isfinite(best_val) else 0.0
        better = cur > best_val + tol
        tie = best_idx is not None and abs(cur - best_val) <= tol and key < best_idx
        if better or tie:  # ties go to the lexicographically first subset
            best_idx, best_val = key, cur
    if not np.isfinite(best_val):
        raise ValueError(
            f"coded and low must give a nonsingular correction-model matrix "
            f"{'[low, 1, x]' if OLS_SLOPES[delta] else '[low, 1]'} on {n_points} points, got a "
            "singular one on every subset tried; is low "
            f"{'linear in the factors' if OLS_SLOPES[delta] else 'constant'}?"
        )
    p = M.shape[1]
    return HighPointSelection(
        indices=np.array(best_idx, dtype=int),
        centre_index=centre,
        log_det=float(best_val),
        d_efficiency=float(math.exp(best_val / p) / n_points),
        n_candidates=N,
        delta=delta,
    )

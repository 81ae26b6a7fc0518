"""Convergence evidence for a response over a resolution sequence (parcel sizes).

A response computed at three or more parcel sizes ``h_1 < h_2 < h_3 < ...`` (level 1 the
finest) is judged on its three finest levels with the procedure of Roache's grid-convergence
index as written up by Celik et al. (2008, ASME J. Fluids Eng. 130, 078001):

* refinement ratios ``r21 = h2 / h1``, ``r32 = h3 / h2``; differences ``e21 = f2 - f1``,
  ``e32 = f3 - f2``;
* the observed order ``p`` solves ``p ln r21 = ln|e32 / e21| + q(p)`` with
  ``q(p) = ln((r21^p - s) / (r32^p - s))``, ``s = sign(e32 / e21)``; ``q = 0`` for a constant
  ratio (closed form), otherwise a fixed-point iteration on ``p``;
* the Richardson extrapolation ``f_ext = (r21^p f1 - f2) / (r21^p - 1)`` and the fine-level
  grid-convergence index ``GCI_fine = Fs |(f1 - f2) / f1| / (r21^p - 1)`` with safety factor
  ``Fs = 1.25`` (three or more levels) or ``3.0`` (two levels with an assumed order).

Each level's response is a time average with a batch-means standard error, so before an order is
fitted the differences are compared with their combined standard errors: a change that is within
the noise carries no order, and the sequence is then reported as converged within noise. A
sequence whose finest changes do not shrink (diverging) or change sign (oscillating) gets no
extrapolation, and the result says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from scipy import optimize, stats

import screwdoe._validation as _validate

from ._plots import PlotResult, _figure, _save
from ._results import _plain

Verdict = Literal[
    "monotone",
    "converged_within_noise",
    "oscillating",
    "diverging",
    "order_failed",
    "assumed_order",
]

# Safety factors of the grid-convergence index (Roache 1998; Celik et al. 2008): 1.25 when the
# order is observed from three or more levels, 3.0 when only two levels and an assumed order.
SAFETY_FACTOR_OBSERVED = 1.25
SAFETY_FACTOR_TWO_LEVELS = 3.0

# Bounds on the observed order. Below 0.05 the extrapolation distance 1 / (r^p - 1) exceeds
# about 14 / ln r times the finest change, i.e. the "extrapolated value" is set by the noise in
# p; above 10 the finest change is below 1e-3 of the coarser one even at r = 2, so the sequence
# has stopped moving and an order says nothing. Outside these the order is reported as not found.
ORDER_MIN = 0.05
ORDER_MAX = 10.0

# Fixed-point iteration on p: absolute tolerance (far below the 2-3 digits p is quoted to) and
# the iteration cap (the map contracts geometrically when it converges at all; 200 steps reach
# 1e-12 for contraction factors up to about 0.87).
ORDER_XTOL = 1e-12
ORDER_MAX_ITER = 200

# Two refinement ratios closer than this (relative) are treated as one constant ratio, where
# q(p) = 0 and the order has a closed form.
CONSTANT_RATIO_RTOL = 1e-12


class _OrderError(ValueError):
    """The observed order could not be found within its bounds."""


@dataclass(frozen=True)
class _Order:
    p: float
    method: str
    iterations: int


def _observed_order(r21: float, r32: float, e21: float, e32: float) -> _Order:
    """Observed order p from the three-level relation (Celik et al. 2008, eqs. 3-5).

    ``p = |ln|e32 / e21| + q(p)| / ln r21`` with ``q(p) = ln((r21^p - s) / (r32^p - s))``,
    ``s = sign(e32 / e21)``. Constant ratio: closed form. Otherwise the fixed-point iteration
    from the closed-form value; if it leaves the bounds or does not settle (the map stops
    contracting when r32 is much larger than r21), the root of the same relation is bracketed
    on [ORDER_MIN, ORDER_MAX] when one exists there (s = +1 only, where it is unique).

    Raises
    ------
    _OrderError
        If no order in [ORDER_MIN, ORDER_MAX] satisfies the relation.
    """
    if e21 == 0.0 or e32 == 0.0:
        raise _OrderError(f"differences must be nonzero to observe an order, got {e21}, {e32}")
    s = 1.0 if e32 / e21 > 0 else -1.0
    log_ratio = math.log(abs(e32 / e21))
    ln21 = math.log(r21)
    if abs(r21 - r32) <= CONSTANT_RATIO_RTOL * r21:
        p = abs(log_ratio) / ln21
        _check_order_bounds(p)
        return _Order(p, "closed_form", 0)

    def q(p):
        return math.log((r21**p - s) / (r32**p - s))

    p = max(abs(log_ratio) / ln21, ORDER_MIN)
    failure = ""
    for it in range(1, ORDER_MAX_ITER + 1):
        try:
            nxt = abs(log_ratio + q(p)) / ln21
        except (ValueError, OverflowError):  # log of a non-positive ratio, or r^p overflow
            failure = f"q(p) undefined at p = {p:.4g}"
            break
        if not ORDER_MIN <= nxt <= ORDER_MAX:
            failure = f"the iteration left [{ORDER_MIN}, {ORDER_MAX}] (p = {nxt:.4g})"
            break
        if abs(nxt - p) <= ORDER_XTOL:
            return _Order(nxt, "fixed_point", it)
        p = nxt
    else:
        failure = f"the iteration did not settle in {ORDER_MAX_ITER} steps (p = {p:.4g})"
    if s > 0:

        def residual(p):
            return p * ln21 - log_ratio - q(p)

        lo, hi = residual(ORDER_MIN), residual(ORDER_MAX)
        if lo * hi < 0:
            root = optimize.brentq(residual, ORDER_MIN, ORDER_MAX, xtol=ORDER_XTOL)
            return _Order(float(root), "bracketed", 0)
    raise _OrderError(
        f"observed order not found in [{ORDER_MIN}, {ORDER_MAX}]: {failure}; "
        f"r21 = {r21:.4g}, r32 = {r32:.4g}, e21 = {e21:.4g}, e32 = {e32:.4g}"
    )


def _check_order_bounds(p: float) -> None:
    if not ORDER_MIN <= p <= ORDER_MAX:
        raise _OrderError(f"observed order p = {p:.4g} is outside [{ORDER_MIN}, {ORDER_MAX}]")


@dataclass(frozen=True, eq=False)
class ConvergenceEvidence:
    """How a response moves with the parcel size, and what can be concluded from it.

    Levels are ordered finest first (level 1 = smallest parcel).

    Attributes
    ----------
    response, unit : str or None
        Response name and unit (labels only).
    h : (n,) float, m
        Parcel sizes, ascending.
    mean, stderr : (n,) float, response units
        Response at each level and its batch-means standard error.
    level : float
        Coverage of the noise test and of the error bars (normal quantile ``z``).
    verdict : {"monotone", "converged_within_noise", "oscillating", "diverging", "order_failed", \
"assumed_order"}
        ``monotone``: the two finest changes are both beyond the noise, of one sign and
        shrinking, so an order, an extrapolation and a GCI band are given.
        ``converged_within_noise``: the finest change is within ``z`` combined standard errors;
        no order is fitted to noise, the band is the noise band of that change.
        ``oscillating``: the two finest changes are beyond the noise and of opposite sign.
        ``diverging``: the finest change is not smaller (per unit log h) than the coarser one.
        ``order_failed``: monotone and shrinking, but no order in the bounds fits.
        ``assumed_order``: two levels; extrapolated with the given order, safety factor 3.
    reason : str
        One sentence saying why, with the numbers.
    monotone : bool
        Whether every change along the whole sequence has one sign (no zero change).
    relative_change : float or None
        ``(f1 - f2) / |f1|`` between the two finest levels; None when ``f1 == 0``.
    relative_change_stderr : float or None
        Its standard error ``sqrt(se1^2 + se2^2) / |f1|``.
    ratio_fine, ratio_coarse : float, float or None
        Refinement ratios ``r21 = h2 / h1`` and ``r32 = h3 / h2`` (None with two levels).
    order : float or None
        Observed (or, with two levels, assumed) order p.
    order_method : {"closed_form", "fixed_point", "bracketed", "assumed"} or None
        How p was found.
    extrapolated : float or None
        Richardson-extrapolated response at zero parcel size.
    extrapolated_stderr : float or None
        Its standard error from the level standard errors at fixed p.
    extrapolated_relative_error : float or None
        ``|(f_ext - f1) / f_ext|``.
    gci_fine : float or None
        Grid-convergence index of the finest level, as a fraction of ``|f1|``.
    safety_factor : float or None
        Fs used in the GCI.
    band_lower, band_upper : float or None
        Uncertainty band of the finest level's value: ``f1 -+ gci_fine |f1|`` (``band_kind``
        "gci"), or ``f1 -+ z sqrt(se1^2 + se2^2)`` (``band_kind`` "noise").
    band_kind : {"gci", "noise"} or None
    """

    response: str | None
    unit: str | None
    h: np.ndarray
    mean: np.ndarray
    stderr: np.ndarray
    level: float
    verdict: Verdict
    reason: str
    monotone: bool
    relative_change: float | None
    relative_change_stderr: float | None
    ratio_fine: float
    ratio_coarse: float | None
    order: float | None = None
    order_method: str | None = None
    extrapolated: float | None = None
    extrapolated_stderr: float | None = None
    extrapolated_relative_error: float | None = None
    gci_fine: float | None = None
    safety_factor: float | None = None
    band_lower: float | None = None
    band_upper: float | None = None
    band_kind: str | None = None

    @property
    def z(self) -> float:
        """Normal quantile of `level` (two-sided)."""
        return float(stats.norm.ppf(0.5 + self.level / 2.0))

    def to_dict(self) -> dict:
        """Plain-Python form (lists), JSON-ready."""
        names = self.__dataclass_fields__
        return {k: _plain(getattr(self, k)) for k in names}

    def to_frame(self) -> pd.DataFrame:
        """One row per level, finest first.

        Columns: ``parcel_size`` (m), ``mean``, ``stderr``, ``change`` (this level's mean minus
        the next coarser level's; NaN for the coarsest), ``change_stderr`` and
        ``change_within_noise`` (|change| <= z change_stderr; <NA> for the coarsest).
        """
        n = len(self.h)
        change = np.full(n, np.nan)
        change_se = np.full(n, np.nan)
        change[:-1] = self.mean[:-1] - self.mean[1:]
        change_se[:-1] = np.hypot(self.stderr[:-1], self.stderr[1:])
        within = pd.array([None] * n, dtype="boolean")
        within[:-1] = np.abs(change[:-1]) <= self.z * change_se[:-1]
        return pd.DataFrame(
            {
                "parcel_size": self.h,
                "mean": self.mean,
                "stderr": self.stderr,
                "change": change,
                "change_stderr": change_se,
                "change_within_noise": within,
            }
        )


def _as_vector(name: str, values, n: int | None = None) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if n is not None and len(arr) != n:
        raise ValueError(f"{name} must have one value per level ({n}), got {len(arr)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def assess_convergence(
    h,
    mean,
    stderr,
    *,
    response: str | None = None,
    unit: str | None = None,
    level: float = 0.95,
    assumed_order: float | None = None,
) -> ConvergenceEvidence:
    """Convergence evidence for one response over parcel sizes.

    Parameters
    ----------
    h : (n,) float, m
        Parcel sizes (any order, all distinct, > 0); three or more, or two with
        `assumed_order`.
    mean : (n,) float, response units
        Response at each parcel size.
    stderr : (n,) float, response units
        Batch-means standard error of each mean (>= 0; 0 for a noise-free value).
    response, unit : str, optional
        Labels carried into the result and its plot.
    level : float
        Coverage of the noise test: a change is within the noise when
        ``|change| <= z sqrt(se_a^2 + se_b^2)``, ``z`` the two-sided normal quantile.
    assumed_order : float, optional
        Order assumed with exactly two levels (no order can be observed from two); the GCI
        then uses the safety factor 3.0. Must be None with three or more levels.

    Returns
    -------
    ConvergenceEvidence
        Verdict, reason, order, extrapolation and band; levels sorted finest first.

    Raises
    ------
    ValueError
        Mismatched lengths, non-finite values, non-positive or repeated parcel sizes, negative
        standard errors, fewer than three levels without `assumed_order`, or `assumed_order`
        with three or more levels.
    """
    h = _as_vector("h", h)
    n = len(h)
    mean = _as_vector("mean", mean, n)
    stderr = _as_vector("stderr", stderr, n)
    level = _validate.probability("level", level)
    if np.any(h <= 0):
        raise ValueError(f"h must be > 0 (parcel sizes in m), got {h.tolist()}")
    if np.any(stderr < 0):
        raise ValueError(f"stderr must be >= 0, got {stderr.tolist()}")
    if assumed_order is None and n < 3:
        raise ValueError(
            f"h must have >= 3 levels to observe an order (or give assumed_order with 2), got {n}"
        )
    if assumed_order is not None:
        if n != 2:
            raise ValueError(
                f"assumed_order must be None with {n} levels (the order is observed from "
                f"three or more), got {assumed_order}"
            )
        assumed_order = _validate.positive("assumed_order", assumed_order)
    order_idx = np.argsort(h, kind="stable")
    h, mean, stderr = h[order_idx], mean[order_idx], stderr[order_idx]
    if np.any(np.diff(h) <= 0):
        raise ValueError(f"h must be distinct parcel sizes, got {np.sort(h).tolist()}")

    z = float(stats.norm.ppf(0.5 + level / 2.0))
    f1, f2 = float(mean[0]), float(mean[1])
    se21 = float(math.hypot(stderr[0], stderr[1]))
    e21 = f2 - f1
    changes = mean[:-1] - mean[1:]
    monotone = bool(np.all(changes > 0) or np.all(changes < 0))
    rel = None if f1 == 0 else (f1 - f2) / abs(f1)
    rel_se = None if f1 == 0 else se21 / abs(f1)
    r21 = float(h[1] / h[0])
    r32 = float(h[2] / h[1]) if n >= 3 else None
    base = dict(
        response=response,
        unit=unit,
        h=h,
        mean=mean,
        stderr=stderr,
        level=float(level),
        monotone=monotone,
        relative_change=rel,
        relative_change_stderr=rel_se,
        ratio_fine=r21,
        ratio_coarse=r32,
    )
    fine_noise = abs(e21) <= z * se21

    def noise_result(reason: str) -> ConvergenceEvidence:
        return ConvergenceEvidence(
            **base,
            verdict="converged_within_noise",
            reason=reason,
            band_lower=f1 - z * se21,
            band_upper=f1 + z * se21,
            band_kind="noise",
        )

    fine_text = f"the finest change {-e21:.4g} +- {se21:.3g} (1 s.e.)"
    if n == 2:
        if fine_noise:
            return noise_result(
                f"{fine_text} is within {z:.3g} standard errors: no change is resolved"
            )
        return _extrapolate(
            base,
            p=float(assumed_order),
            method="assumed",
            fs=SAFETY_FACTOR_TWO_LEVELS,
            verdict="assumed_order",
            reason=f"two levels: extrapolated with the assumed order {assumed_order:g}, "
            f"safety factor {SAFETY_FACTOR_TWO_LEVELS:g}",
        )

    f3 = float(mean[2])
    se32 = float(math.hypot(stderr[1], stderr[2]))
    e32 = f3 - f2
    coarse_noise = abs(e32) <= z * se32
    coarse_text = f"the coarser change {-e32:.4g} +- {se32:.3g}"
    tail = "" if monotone or n == 3 else "; the coarser levels are not monotone"
    if fine_noise:
        how = "is also" if coarse_noise else "is not"
        return noise_result(
            f"{fine_text} is within {z:.3g} standard errors ({coarse_text} {how}): "
            f"no order is fitted to noise{tail}"
        )
    if coarse_noise:
        return ConvergenceEvidence(
            **base,
            verdict="diverging",
            reason=f"{fine_text} is beyond the noise while {coarse_text} is within it: the "
            f"response still moves as the parcels get smaller{tail}",
        )
    if e21 * e32 < 0:
        return ConvergenceEvidence(
            **base,
            verdict="oscillating",
            reason=f"{fine_text} and {coarse_text} are beyond the noise and of opposite sign: "
            f"no extrapolation from an oscillating sequence{tail}",
        )
    # one sign: converging only if the change per unit log h shrinks towards the finest level
    # (for a constant ratio, |e21| < |e32|); otherwise no positive order exists
    slope_fine = abs(e21) / math.log(r21)
    slope_coarse = abs(e32) / math.log(r32)
    if slope_fine >= slope_coarse:
        return ConvergenceEvidence(
            **base,
            verdict="diverging",
            reason=f"{fine_text} per unit ln h ({slope_fine:.4g}) is not smaller than "
            f"{coarse_text} per unit ln h ({slope_coarse:.4g}): the changes do not shrink "
            f"with the parcel size{tail}",
        )
    try:
        found = _observed_order(r21, r32, e21, e32)
    except _OrderError as err:
        return ConvergenceEvidence(
            **base,
            verdict="order_failed",
            reason=f"the finest changes shrink but {err}; add a finer level{tail}",
        )
    return _extrapolate(
        base,
        p=found.p,
        method=found.method,
        fs=SAFETY_FACTOR_OBSERVED,
        verdict="monotone",
        reason=f"{fine_text} and {coarse_text} are beyond the noise, of one sign and "
        f"shrinking: observed order {found.p:.3g}{tail}",
    )


def _extrapolate(base: dict, *, p: float, method: str, fs: float, verdict: str, reason: str):
    f1, f2 = float(base["mean"][0]), float(base["mean"][1])
    se1, se2 = float(base["stderr"][0]), float(base["stderr"][1])
    rp = base["ratio_fine"] ** p
    ext = (rp * f1 - f2) / (rp - 1.0)
    ext_se = math.hypot(rp * se1, se2) / (rp - 1.0)
    rel = base["relative_change"]
    gci = None if rel is None else fs * abs(rel) / (rp - 1.0)
    half = None if gci is None else gci * abs(f1)
    return ConvergenceEvidence(
        **base,
        verdict=verdict,
        reason=reason,
        order=float(p),
        order_method=method,
        extrapolated=float(ext),
        extrapolated_stderr=float(ext_se),
        extrapolated_relative_error=None if ext == 0 else abs((ext - f1) / ext),
        gci_fine=gci,
        safety_factor=fs,
        band_lower=None if half is None else f1 - half,
        band_upper=None if half is None else f1 + half,
        band_kind=None if half is None else "gci",
    )


def plot_convergence(evidence: ConvergenceEvidence, path) -> PlotResult:
    """Response against parcel size with error bars, and the extrapolation with its band.

    Parameters
    ----------
    evidence : ConvergenceEvidence
        Result of `assess_convergence`.
    path : str or Path
        PNG to write.

    Returns
    -------
    PlotResult
        kind ``"convergence"``; data: ``parcel_size_mm``, ``mean``, ``lower``, ``upper`` (the
        error bars, mean -+ z stderr) per level, finest first; values: ``xlabel``, ``ylabel``,
        ``verdict``, ``extrapolated``, ``band_lower``, ``band_upper``, ``band_kind``, ``z``.
    """
    if not isinstance(evidence, ConvergenceEvidence):
        raise ValueError(f"evidence must be a ConvergenceEvidence, got {type(evidence).__name__}")
    z = evidence.z
    h_mm = evidence.h * 1e3
    lower = evidence.mean - z * evidence.stderr
    upper = evidence.mean + z * evidence.stderr
    name = evidence.response or "response"
    ylabel = f"{name} [{evidence.unit}]" if evidence.unit else name
    xlabel = "parcel size [mm]"
    fig, ax = _figure()
    ax.errorbar(
        h_mm,
        evidence.mean,
        yerr=z * evidence.stderr,
        fmt="o",
        color="C0",
        capsize=4,
        label=f"simulated, {evidence.level:.0%} batch-means interval",
    )
    if evidence.band_kind is not None:
        label = (
            f"GCI band (Fs {evidence.safety_factor:g})"
            if evidence.band_kind == "gci"
            else "noise band of the finest change"
        )
        ax.axhspan(evidence.band_lower, evidence.band_upper, color="C1", alpha=0.2, label=label)
    if evidence.extrapolated is not None:
        p = evidence.order
        grid = np.linspace(0.0, h_mm.max(), 200)
        f1 = evidence.mean[0]
        curve = evidence.extrapolated + (f1 - evidence.extrapolated) * (grid / h_mm[0]) ** p
        ax.plot(grid, curve, "--", color="C1", label=f"f_ext + C h^p, p = {p:.3g}")
        ax.plot([0.0], [evidence.extrapolated], "s", color="C1", label="extrapolated (h = 0)")
    ax.set_xlim(left=0.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{name}: {evidence.verdict.replace('_', ' ')}")
    ax.legend(fontsize=8)
    path = _save(fig, path)
    data = pd.DataFrame({"parcel_size_mm": h_mm, "mean": evidence.mean, "lower": lower,
                         "upper": upper})  # fmt: skip
    values = {
        "xlabel": xlabel,
        "ylabel": ylabel,
        "verdict": evidence.verdict,
        "extrapolated": evidence.extrapolated,
        "band_lower": evidence.band_lower,
        "band_upper": evidence.band_upper,
        "band_kind": evidence.band_kind,
        "z": z,
    }
    return PlotResult(path=path, kind="convergence", data=data, values=values)

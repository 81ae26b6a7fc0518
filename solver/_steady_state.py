"""Steady-state detection and batch-means averaging for conveyor time series.

A single-flight screw discharges in pulses, once per revolution, so responses are averaged over
whole revolutions. The series is cut into batches of one revolution (or a whole number of
revolutions); the start-up transient is removed by MSER truncation (White, 1997: the truncation
point d minimising the marginal standard error sum_{i>d} (b_i - mean_d)^2 / (n - d)^2 over the
batch means b_i), searched over the first half of the batches. The batches left after the
truncation are the window; the series is still drifting, and the estimate flagged not steady,
when the window's least-squares trend is significant (two-sided t test on the slope at level
`DRIFT_ALPHA`) and changes the mean by more than `DRIFT_TOLERANCE` of it across the window, or
when fewer than `MIN_STEADY_BATCHES` batches remain. (MSER alone cannot tell: on a short, noisy
but stationary series its minimum often lies at the end of the searched half.)

The trend test has n - 2 degrees of freedom: on the three to four batches a short window holds
it cannot reject even a large drift (the two-sided 5 % quantile is 12.7 at one degree of
freedom). Where the series has a conserved quantity, the mass balance needs no such power:
`accumulating` flags a window whose hold-up still changes, per batch, by more than
`ACCUMULATION_TOLERANCE` of the mass conveyed in a batch. At a steady state inflow equals
outflow; a hold-up growing by that fraction of the throughput means the outflow is still about
that fraction away from the inflow it will settle to.

The standard error is the batch-means estimate s_b / sqrt(n_b) over the steady batches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_STEADY_BATCHES = 3  # fewer batch means give no usable standard error
DRIFT_ALPHA = 0.05  # significance level of the window's trend
DRIFT_TOLERANCE = 0.01  # trend change across the window below which it is not a drift
ACCUMULATION_TOLERANCE = 0.03  # hold-up change per batch / mass conveyed per batch


@dataclass(frozen=True)
class SteadyEstimate:
    """A steady-state mean of one signal.

    Attributes
    ----------
    mean : float
        Mean over the steady window (signal units).
    stderr : float
        Batch-means standard error of `mean` (NaN with fewer than 2 batches).
    steady : bool
        False when the signal was still drifting when the series ended.
    start_time : float
        Start of the steady window, s.
    n_batches : int
        Batches in the steady window.
    batch_means : ndarray
        Mean of each batch in the steady window.
    """

    mean: float
    stderr: float
    steady: bool
    start_time: float
    n_batches: int
    batch_means: np.ndarray

    def to_dict(self) -> dict:
        return {
            "mean": self.mean,
            "stderr": self.stderr,
            "steady": self.steady,
            "start_time": self.start_time,
            "n_batches": self.n_batches,
        }


def batch_means(t: np.ndarray, y: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Time-weighted means of `y` over consecutive whole periods.

    Parameters
    ----------
    t : (n,) float
        Sample times, s, increasing; sample i stands for the interval (t[i-1], t[i]].
    y : (n,) float
        Signal; for rates (mass flow) the mean over the interval.
    period : float
        Batch length, s (one or more revolutions).

    Returns
    -------
    starts : (k,) float
        Start time of each complete batch, s.
    means : (k,) float
        Interval-weighted mean of `y` in each batch.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise ValueError(f"t and y must be 1-D of equal length, got {t.shape} and {y.shape}")
    if not period > 0:
        raise ValueError(f"period must be > 0, got {period}")
    if len(t) < 2:
        return np.empty(0), np.empty(0)
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    widths = np.diff(t)
    values = y[1:]
    origin = t[0]
    n_batches = int(np.floor((t[-1] - origin) / period + 1e-9))
    starts = origin + period * np.arange(n_batches)
    means = np.empty(n_batches)
    cumulative = np.concatenate([[0.0], np.cumsum(widths * values)])
    edges = np.concatenate([[origin], t[1:]])
    for k in range(n_batches):
        lo, hi = starts[k], starts[k] + period
        means[k] = (
            _integral_to(edges, cumulative, values, hi)
            - _integral_to(edges, cumulative, values, lo)
        ) / period
    return starts, means


def _integral_to(edges, cumulative, values, x):
    """Integral of the piecewise-constant signal from edges[0] to x."""
    i = int(np.searchsorted(edges, x, side="right")) - 1
    i = min(max(i, 0), len(values))
    partial = 0.0
    if i < len(values):
        partial = values[i] * (x - edges[i])
    return cumulative[i] + partial


def mser_truncation(means: np.ndarray) -> int:
    """MSER truncation point d (number of leading batches to drop), searched in [0, n/2]."""
    means = np.asarray(means, dtype=float)
    n = len(means)
    if n < 2:
        return 0
    scores = [
        np.sum((means[d:] - means[d:].mean()) ** 2) / (n - d) ** 2 for d in range(0, n // 2 + 1)
    ]
    return int(np.argmin(scores))  # the first minimum on ties


def _slope(y: np.ndarray) -> float:
    """Least-squares slope of `y` against its index (units of y per batch)."""
    x = np.arange(len(y)) - 0.5 * (len(y) - 1)
    return float(x @ (y - y.mean()) / (x @ x))


def trend_drifting(window: np.ndarray) -> bool:
    """Whether batch means still drift: a significant trend that moves the mean noticeably.

    Least-squares slope b of the batch means against their index, its standard error s_b from
    the residuals (n - 2 degrees of freedom); drifting when |b| / s_b exceeds the two-sided
    t quantile at `DRIFT_ALPHA` and |b| (n - 1) > `DRIFT_TOLERANCE` |mean|. Fewer than three
    batches cannot show a trend (False).
    """
    from scipy import stats

    y = np.asarray(window, dtype=float)
    n = len(y)
    if n < 3:
        return False
    x = np.arange(n) - 0.5 * (n - 1)
    slope = _slope(y)
    change = abs(slope) * (n - 1)
    if change <= DRIFT_TOLERANCE * abs(y.mean()):
        return False
    resid = y - y.mean() - slope * x
    s2 = float(resid @ resid) / (n - 2)
    if s2 == 0.0:
        return True
    t = abs(slope) / np.sqrt(s2 / float(x @ x))
    return bool(t > stats.t.ppf(1.0 - 0.5 * DRIFT_ALPHA, n - 2))


def accumulating(holdup: np.ndarray, conveyed: np.ndarray) -> bool:
    """Whether the hold-up still grows or shrinks against the mass conveyed (the mass balance).

    Parameters
    ----------
    holdup : (n,) float
        Hold-up in each batch of the window (batch means), kg.
    conveyed : (n,) float
        Mass conveyed through the measuring section in each batch, kg.

    Returns
    -------
    bool
        True when the least-squares slope of the hold-up, kg per batch, exceeds
        `ACCUMULATION_TOLERANCE` of the mean mass conveyed per batch. False with fewer than two
        batches, or when nothing is conveyed (the balance has no scale; the hold-up's own trend
        test still applies).
    """
    holdup = np.asarray(holdup, dtype=float)
    throughput = float(np.mean(conveyed)) if len(conveyed) else 0.0
    if len(holdup) < 2 or not throughput > 0.0:
        return False
    return abs(_slope(holdup)) > ACCUMULATION_TOLERANCE * throughput


def steady_mean(t: np.ndarray, y: np.ndarray, period: float) -> SteadyEstimate:
    """Steady-state mean and standard error of a signal, averaged over whole periods."""
    starts, means = batch_means(t, y, period)
    n = len(means)
    if n == 0:
        return SteadyEstimate(float("nan"), float("nan"), False, float("nan"), 0, means)
    d = mser_truncation(means)
    window = means[d:]
    steady = (not trend_drifting(window)) and len(window) >= MIN_STEADY_BATCHES
    stderr = float(window.std(ddof=1) / np.sqrt(len(window))) if len(window) > 1 else float("nan")
    return SteadyEstimate(
        mean=float(window.mean()),
        stderr=stderr,
        steady=bool(steady),
        start_time=float(starts[d]),
        n_batches=len(window),
        batch_means=window,
    )

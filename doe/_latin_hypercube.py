"""Latin hypercube designs (scipy.stats.qmc) with maximin or low-correlation optimisation."""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Literal, get_args

import numpy as np
from scipy.spatial.distance import pdist, squareform
from scipy.stats import qmc

import screwdoe._validation as _validate

from ._config import LHS_CANDIDATES, LHS_PHI_P, LHS_SWAPS_PER_RUN
from ._design import Design, _check_choice, run_order_for
from ._factor import Factor, as_factors

# scipy >= 1.15 takes the generator as `rng`; older versions as `seed`.
_QMC_RNG_KW = (
    "rng" if "rng" in inspect.signature(qmc.LatinHypercube.__init__).parameters else "seed"
)

Criterion = Literal["maximin", "correlation"]
CRITERIA: tuple[str, ...] = get_args(Criterion)


def _phi(d: np.ndarray) -> float:
    return float(np.sum(d ** (-LHS_PHI_P)))


def _corr_score(x: np.ndarray) -> float:
    c = np.corrcoef(x, rowvar=False)
    return float(np.sum(np.triu(c, 1) ** 2))


def _improve_maximin(x: np.ndarray, rng: np.random.Generator, swaps: int) -> np.ndarray:
    """Column exchanges (swap two entries of one column, keep if phi_p drops)."""
    n, k = x.shape
    dist = squareform(pdist(x))
    np.fill_diagonal(dist, np.inf)
    for _ in range(swaps):
        i, j = rng.choice(n, size=2, replace=False)
        c = rng.integers(k)
        y_i, y_j = x[i].copy(), x[j].copy()
        y_i[c], y_j[c] = x[j, c], x[i, c]
        d_i = np.sqrt(((x - y_i) ** 2).sum(axis=1))
        d_j = np.sqrt(((x - y_j) ** 2).sum(axis=1))
        d_i[i] = d_i[j] = np.inf
        d_j[i] = d_j[j] = np.inf
        d_ij = np.sqrt(((y_i - y_j) ** 2).sum())
        p = LHS_PHI_P
        old = np.sum(dist[i] ** -p) + np.sum(dist[j] ** -p) - dist[i, j] ** -p
        new = np.sum(d_i**-p) + np.sum(d_j**-p) + d_ij**-p
        if new < old:
            x[i], x[j] = y_i, y_j
            dist[i, :], dist[:, i] = d_i, d_i
            dist[j, :], dist[:, j] = d_j, d_j
            dist[i, j] = dist[j, i] = d_ij
            dist[i, i] = dist[j, j] = np.inf
    return x


def _improve_correlation(x: np.ndarray, rng: np.random.Generator, swaps: int) -> np.ndarray:
    n, k = x.shape
    score = _corr_score(x)
    for _ in range(swaps):
        i, j = rng.choice(n, size=2, replace=False)
        c = rng.integers(k)
        x[[i, j], c] = x[[j, i], c]
        new = _corr_score(x)
        if new < score:
            score = new
        else:
            x[[i, j], c] = x[[j, i], c]
    return x


def latin_hypercube(
    factors: Sequence[Factor] | int,
    n: int,
    *,
    criterion: Criterion | None = "maximin",
    seed=None,
) -> Design:
    """Latin hypercube design: each factor's range cut into n strata, each used once.

    Parameters
    ----------
    factors : sequence of Factor, or int
        The factors.
    n : int
        Number of runs (>= 2).
    criterion : {"maximin", "correlation"} or None
        ``"maximin"``: maximise the smallest distance between runs (best of several random
        hypercubes by the phi_p criterion, then column exchanges). ``"correlation"``:
        minimise the correlations between columns the same way. None: one random hypercube.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng`` (which also seeds scipy.stats.qmc).

    Returns
    -------
    Design
        Coded values in [-1, 1): stratum s of n is [-1 + 2 s/n, -1 + 2 (s + 1)/n); run order
        random (a Latin hypercube has no standard order).

    Raises
    ------
    ValueError
        Unknown criterion or n < 2.
    """
    factors = as_factors(factors)
    k = len(factors)
    n = _validate.positive_int("n", n, minimum=2)
    if criterion is not None:
        _check_choice(criterion, CRITERIA, "criterion")
    rng = np.random.default_rng(seed)
    sampler = qmc.LatinHypercube(d=k, **{_QMC_RNG_KW: rng})
    if criterion is None:
        unit = sampler.random(n)
    else:
        candidates = [sampler.random(n) for _ in range(LHS_CANDIDATES)]
        if criterion == "maximin":
            unit = min(candidates, key=lambda u: _phi(pdist(u)))
            unit = _improve_maximin(unit, rng, LHS_SWAPS_PER_RUN * n)
        else:
            unit = min(candidates, key=_corr_score)
            unit = _improve_correlation(unit, rng, LHS_SWAPS_PER_RUN * n)
    coded = 2.0 * unit - 1.0
    block = np.ones(n, dtype=int)
    return Design(
        factors,
        coded,
        point_type=["space-filling"] * n,
        block=block,
        run_order=run_order_for(block, False, None),
        kind="latin_hypercube",
        metadata={
            "n": n,
            "criterion": criterion,
            "seed": seed if isinstance(seed, int) else None,
            "min_distance_coded": float(pdist(coded).min()),
        },
    )

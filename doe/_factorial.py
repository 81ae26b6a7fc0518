"""Full factorial designs (two-level or any number of levels per factor)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

import screwdoe._validation as _validate

from ._design import Design, generated_design, with_center_runs
from ._factor import Factor, as_factors


def full_factorial(
    factors: Sequence[Factor] | int,
    levels: int | Sequence[int] = 2,
    *,
    center: int = 0,
    replicates: int = 1,
    randomize: bool = False,
    seed=None,
) -> Design:
    """Full factorial design in standard order (first factor changes fastest).

    Parameters
    ----------
    factors : sequence of Factor, or int
        The factors (an int k gives factors x1..xk on [-1, 1]).
    levels : int or sequence of int
        Levels per factor (>= 2), one int for all or one per factor. The levels are equally
        spaced over the factor range: coded ``-1 + 2 i / (L - 1)``.
    center : int
        Centre points added after the factorial runs (point_type ``"center"``).
    replicates : int
        Copies of the whole design, appended in standard order.
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        ``prod(levels) * replicates + center * replicates`` runs.

    Raises
    ------
    ValueError
        A level count < 2, a wrong number of level counts, or bad counts.
    """
    factors = as_factors(factors)
    k = len(factors)
    if isinstance(levels, int | np.integer) and not isinstance(levels, bool):
        counts = [int(levels)] * k
    else:
        counts = list(levels)
        if len(counts) != k:
            raise ValueError(f"levels must give one count per factor ({k}), got {len(counts)}")
    for i, c in enumerate(counts):
        _validate.positive_int(f"levels[{i}]" if len(set(counts)) > 1 else "levels", c, minimum=2)
    _validate.positive_int("center", center, minimum=0)
    _validate.positive_int("replicates", replicates)
    grids = [np.linspace(-1.0, 1.0, c) for c in counts]
    index = np.indices(counts[::-1]).reshape(k, -1)[::-1].T  # first factor fastest
    cube = np.column_stack([grids[j][index[:, j]] for j in range(k)])
    points, ptype = with_center_runs(cube, center, replicates)
    return generated_design(
        factors,
        points,
        ptype,
        kind="full_factorial",
        metadata={
            "levels": counts,
            "center": center,
            "replicates": replicates,
            "defining_relation": [],
        },
        randomize=randomize,
        seed=seed,
    )

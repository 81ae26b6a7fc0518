"""One-factor-at-a-time sweeps (seed 002's sensitivity study): each factor alone, others fixed."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

import screwdoe._validation as _validate

from ._design import Design, generated_design
from ._factor import Factor, as_factors


def one_factor_at_a_time(
    factors: Sequence[Factor],
    baseline: Mapping[str, float] | None = None,
    levels: int | Mapping[str, Sequence[float]] = 3,
    *,
    randomize: bool = False,
    seed=None,
) -> Design:
    """One-factor-at-a-time design: a baseline run, then each factor swept alone.

    Parameters
    ----------
    factors : sequence of Factor
        The factors.
    baseline : mapping of str to float, optional
        Natural value of each factor at the baseline (missing factors: the range centre).
        Values must lie within the factor ranges.
    levels : int or mapping of str to sequence of float
        An int L >= 2: every factor swept over L equally spaced natural values from low to
        high. A mapping: the natural values for the factors to sweep (factors not named are
        held at the baseline). Values must lie within the factor ranges.
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        The baseline run (point_type ``"baseline"``), then per swept factor, in factor order,
        its levels in increasing order except the baseline value (``"sweep"``), the other
        factors at the baseline.

    Raises
    ------
    ValueError
        Unknown factor names, values outside a range, no level besides the baseline, or an
        int levels < 2.
    """
    factors = as_factors(factors)
    names = [f.name for f in factors]
    base = {f.name: f.centre for f in factors}
    for name, value in dict(baseline or {}).items():
        if name not in base:
            raise ValueError(f"baseline must name factors of {names}, got {name!r}")
        base[name] = factors[names.index(name)].natural_level(value, f"baseline {name}")
    if isinstance(levels, Mapping):
        sweeps = {}
        for name, values in levels.items():
            if name not in base:
                raise ValueError(f"levels must name factors of {names}, got {name!r}")
            f = factors[names.index(name)]
            sweeps[name] = sorted({f.natural_level(v, f"levels {name}") for v in values})
        if not sweeps:
            raise ValueError("levels must name at least one factor to sweep, got none")
    else:
        count = _validate.positive_int("levels", levels, minimum=2)
        sweeps = {f.name: list(np.linspace(f.low, f.high, count)) for f in factors}
    rows = [[base[n] for n in names]]
    types = ["baseline"]
    for name in names:
        if name not in sweeps:
            continue
        moved = [
            v for v in sweeps[name] if not math.isclose(v, base[name], rel_tol=1e-12, abs_tol=1e-12)
        ]
        if not moved:
            raise ValueError(
                f"levels of {name} must include a value besides the baseline "
                f"{base[name]:g}, got {sweeps[name]}"
            )
        for v in moved:
            row = dict(base)
            row[name] = v
            rows.append([row[n] for n in names])
            types.append("sweep")
    natural = np.array(rows, dtype=float)
    coded = np.column_stack([f.code(natural[:, j]) for j, f in enumerate(factors)])
    return generated_design(
        factors,
        coded,
        types,
        kind="one_factor_at_a_time",
        metadata={
            "baseline": {n: float(base[n]) for n in names},
            "levels": {n: [float(v) for v in vs] for n, vs in sweeps.items()},
        },
        randomize=randomize,
        seed=seed,
        natural=natural,
    )

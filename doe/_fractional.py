"""Regular two-level fractional factorial designs: generators, resolution, minimum aberration."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

import screwdoe._validation as _validate

from ._aliases import (
    Generator,
    defining_relation,
    parse_generators,
    signed_word_text,
    word_order,
    wordlength_pattern,
)
from ._config import FRACTIONAL_SEARCH_LIMIT, MAX_GENERATORS
from ._design import Design, generated_design, with_center_runs
from ._factor import Factor, as_factors
from ._two_level import yates

# Largest number of factors a regular resolution-V fraction with 2**m runs can hold (known
# maxima for 16, 32, 64 and 128 runs); used to refuse impossible requests without a search.
# The 16- and 32-run values are re-derived by exhaustive search in tests/doe/test_fractional.py.
_MAX_FACTORS_RES_V = {4: 5, 5: 6, 6: 8, 7: 11}


def fraction_points(k: int, gens: Sequence[Generator]) -> np.ndarray:
    """Runs of the fraction, (2**(k-p), k): base factors in standard order, generated columns.

    Base factors are those no generator defines, taken in factor order; the first base factor
    changes fastest.
    """
    generated = {g.target for g in gens}
    base = [i for i in range(k) if i not in generated]
    cube = np.zeros((2 ** len(base), k))
    cube[:, base] = yates(len(base))
    for g in gens:
        column = np.full(cube.shape[0], float(g.sign))
        for i in range(k):
            if g.word >> i & 1:
                column *= cube[:, i]
        cube[:, g.target] = column
    return cube


def _score(words) -> tuple:
    k = max((m.bit_length() for _, m in words), default=0)
    wlp = wordlength_pattern(words, max(k, 1))
    resolution = min((word_order(m) for _, m in words), default=math.inf)
    return resolution, wlp


def find_generators(k: int, m: int, min_resolution: int) -> list[Generator]:
    """Generators of a 2**(k-p) fraction (p = k - m) with resolution >= `min_resolution`.

    The first m factors are the base, the last p are generated. Among candidate sets the one
    with the highest resolution and then minimum aberration (smallest word-length pattern,
    lexicographically) is returned; the search is exhaustive up to ``FRACTIONAL_SEARCH_LIMIT``
    candidate sets, greedy beyond.

    Raises
    ------
    ValueError
        If no fraction with 2**m runs reaches the resolution (theory bound or exhaustive
        search), or the greedy search did not find one.
    """
    p = k - m
    runs = 2**m
    if p == 0:
        return []
    what = f"resolution {min_resolution} with {runs} runs for {k} factors"
    if p > MAX_GENERATORS:
        raise ValueError(
            f"generators must number at most {MAX_GENERATORS} here, got {p} for {what}; "
            "use plackett_burman for saturated screening designs"
        )
    if min_resolution >= 3 and k > runs - 1:
        raise ValueError(f"resolution is too high for the runs: {what} needs k <= runs - 1")
    if min_resolution >= 4 and k > runs // 2:
        raise ValueError(f"resolution is too high for the runs: {what} needs k <= runs / 2")
    if min_resolution >= 5 and m in _MAX_FACTORS_RES_V and k > _MAX_FACTORS_RES_V[m]:
        raise ValueError(
            f"resolution is too high for the runs: {what} is impossible "
            f"(at most {_MAX_FACTORS_RES_V[m]} factors at resolution V)"
        )
    candidates = [
        sum(1 << i for i in combo)
        for order in range(2, m + 1)
        for combo in itertools.combinations(range(m), order)
    ]
    targets = list(range(m, k))

    def gens_of(masks) -> list[Generator]:
        return [Generator(t, 1, w) for t, w in zip(targets, masks, strict=False)]

    best, best_key = None, None
    if math.comb(len(candidates), p) <= FRACTIONAL_SEARCH_LIMIT:
        for masks in itertools.combinations(candidates, p):
            res, wlp = _score(defining_relation(gens_of(masks)))
            key = (-res, wlp)
            if best_key is None or key < best_key:
                best, best_key = masks, key
        exhaustive = True
    else:
        chosen: list[int] = []
        pool = list(candidates)
        for _ in range(p):
            scored = []
            for w in pool:
                res, wlp = _score(defining_relation(gens_of(chosen + [w])))
                scored.append(((-res, wlp), w))
            key, w = min(scored)
            chosen.append(w)
            pool.remove(w)
        best, best_key = tuple(chosen), key
        exhaustive = False
    if -best_key[0] < min_resolution:
        how = "no such fraction exists" if exhaustive else "the greedy search found none"
        raise ValueError(
            f"resolution is too high for the runs: {what}: {how}; use more runs or give generators"
        )
    return gens_of(best)


def fractional_factorial(
    factors: Sequence[Factor] | int,
    generators: Sequence[str] | None = None,
    resolution: int | None = None,
    *,
    runs: int | None = None,
    center: int = 0,
    replicates: int = 1,
    randomize: bool = False,
    seed=None,
) -> Design:
    """Regular two-level fractional factorial 2**(k-p).

    Parameters
    ----------
    factors : sequence of Factor, or int
        The k factors; letters A-H, J-Z name them in order.
    generators : sequence of str, optional
        E.g. ``["D=AB", "E=-AC"]``; each defines one factor by an interaction of base
        factors (signs allowed). If omitted, a minimum-aberration fraction is searched.
    resolution : int, optional
        Required resolution (>= 3). Without `runs`, the fewest runs that reach it; with
        `generators`, a check.
    runs : int, optional
        Run count of the fraction (a power of two); without `resolution`, the highest
        resolution for that run count.
    center : int
        Centre points added after the factorial runs.
    replicates : int
        Copies of the whole design.
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        With ``generators``, ``defining_relation`` and ``resolution``; see ``aliases()``.

    Raises
    ------
    ValueError
        Bad generator text, a letter beyond the factors, runs not a power of two, or a
        resolution that the run count cannot reach.
    """
    factors = as_factors(factors, minimum=2)
    k = len(factors)
    _validate.positive_int("center", center, minimum=0)
    _validate.positive_int("replicates", replicates)
    if resolution is not None:
        _validate.positive_int("resolution", resolution, minimum=3)
    if runs is not None:
        _validate.positive_int("runs", runs, minimum=4)
        m = int(round(math.log2(runs)))
        if 2**m != runs:
            raise ValueError(f"runs must be a power of two, got {runs}")
        if m > k:
            raise ValueError(f"runs must be <= 2**k = {2**k} for {k} factors, got {runs}")
    if generators is not None:
        gens = parse_generators(
            list(generators) if not isinstance(generators, str) else generators, k
        )
        if runs is not None and 2 ** (k - len(gens)) != runs:
            raise ValueError(
                f"runs must match the generators ({2 ** (k - len(gens))} runs), got {runs}"
            )
    elif runs is not None:
        gens = find_generators(k, m, resolution or 3)
    elif resolution is not None:
        gens = None
        for m in range(max(2, math.ceil(math.log2(k + 1))), k + 1):
            try:
                gens = find_generators(k, m, resolution)
                break
            except ValueError:
                continue
        assert gens is not None  # m = k (full factorial) always succeeds
    else:
        raise ValueError("fractional_factorial needs generators, resolution or runs, got none")
    if len(gens) > MAX_GENERATORS:
        raise ValueError(
            f"generators must number at most {MAX_GENERATORS} here, got {len(gens)}; "
            "use plackett_burman for saturated screening designs"
        )
    words = defining_relation(gens)
    achieved = min((word_order(mk) for _, mk in words), default=None)
    if resolution is not None and achieved is not None and achieved < resolution:
        raise ValueError(
            f"resolution must be reachable by the generators ({achieved}), got {resolution}"
        )
    points, ptype = with_center_runs(fraction_points(k, gens), center, replicates)
    return generated_design(
        factors,
        points,
        ptype,
        kind="fractional_factorial",
        metadata={
            "generators": [g.text(k) for g in gens],
            "defining_relation": [signed_word_text(s, mk, k) for s, mk in words],
            "center": center,
            "replicates": replicates,
        },
        randomize=randomize,
        seed=seed,
    )

"""Plackett-Burman screening designs: orthogonal two-level designs with N = 4m runs."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.linalg import hadamard

import screwdoe._validation as _validate

from ._aliases import LETTERS, Generator, defining_relation, signed_word_text
from ._config import MAX_GENERATORS
from ._design import Design, generated_design
from ._factor import Factor, as_factors


def _is_prime(n: int) -> bool:
    return n >= 2 and all(n % d for d in range(2, math.isqrt(n) + 1))


def _paley_rows(n: int) -> np.ndarray:
    """Plackett-Burman design with n runs, n - 1 prime and = 3 (mod 4): (n, n - 1).

    The first row is the quadratic-residue sequence (+ for 0 and the residues of q = n - 1,
    - for the non-residues); rows 2..q are its cyclic shifts to the right; the last row is
    all -. This reproduces Plackett & Burman's (1946) generating rows for 8, 12, 20, 24 runs.
    """
    q = n - 1
    residues = {(i * i) % q for i in range(1, q)}
    first = np.array([1.0 if (i == 0 or i in residues) else -1.0 for i in range(q)])
    rows = [np.roll(first, s) for s in range(q)]
    rows.append(-np.ones(q))
    return np.array(rows)


def supported_runs(n: int) -> bool:
    """True if a Plackett-Burman design of `n` runs is available here."""
    if n < 4 or n % 4:
        return False
    return (n & (n - 1)) == 0 or (_is_prime(n - 1) and (n - 1) % 4 == 3)


def plackett_burman(
    factors: Sequence[Factor] | int,
    *,
    runs: int | None = None,
    randomize: bool = False,
    seed=None,
) -> Design:
    """Plackett-Burman design: main effects of k factors from N = 4m runs (N > k).

    Parameters
    ----------
    factors : sequence of Factor, or int
        At least 2 factors; they take the first k columns.
    runs : int, optional
        Run count: a multiple of 4 greater than k that is a power of two (Sylvester
        Hadamard matrix) or one more than a prime = 3 mod 4 (8, 12, 20, 24, 32, 44, 48,
        60, ...: cyclic Plackett-Burman construction). Default: the smallest such count.
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        Columns orthogonal and balanced. Power-of-two run counts are regular fractions
        (resolution III, with generators and aliases); other counts are non-regular
        (main effects partially aliased with two-factor interactions; resolution 3).

    Raises
    ------
    ValueError
        If `runs` is not above k or not a supported count.
    """
    factors = as_factors(factors, minimum=2)
    k = len(factors)
    if runs is None:
        n = 4 * (k // 4 + 1)
        while not supported_runs(n):
            n += 4
    else:
        n = _validate.positive_int("runs", runs, minimum=4)
        if n <= k:
            raise ValueError(f"runs must be > the number of factors ({k}), got {n}")
        if not supported_runs(n):
            raise ValueError(
                "runs must be a multiple of 4 that is a power of two or one more than a prime "
                f"= 3 mod 4, got {n}"
            )
    metadata: dict = {"runs": n}
    if (n & (n - 1)) == 0:
        # Sylvester Hadamard matrix, negated so that column 2**b is factor b in Yates order;
        # column j is then (-1)**(w + 1) times the product of the base columns of the w set
        # bits of j: a regular resolution-III fraction with known generators.
        matrix = -hadamard(n).astype(float)[:, 1:]
        gens = []
        if k > len(LETTERS):  # no letters for an alias table: record the resolution only
            k_letters = 0
        else:
            k_letters = k
        for j in range(1, k_letters + 1):
            bits = [b for b in range(j.bit_length()) if j >> b & 1]
            if len(bits) == 1:
                continue
            word = sum(1 << ((1 << b) - 1) for b in bits)
            gens.append(Generator(j - 1, 1 if len(bits) % 2 == 1 else -1, word))
        if k_letters:
            metadata["generators"] = [g.text(k) for g in gens]
        if k_letters and len(gens) <= MAX_GENERATORS:
            metadata["defining_relation"] = [
                signed_word_text(s, w, k) for s, w in defining_relation(gens)
            ]
        else:
            metadata["resolution"] = 3
    else:
        matrix = _paley_rows(n)
        metadata["regular"] = False
        metadata["resolution"] = 3
    return generated_design(
        factors,
        matrix[:, :k],
        ["factorial"] * n,
        kind="plackett_burman",
        metadata=metadata,
        randomize=randomize,
        seed=seed,
    )

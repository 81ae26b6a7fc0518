"""Box-Behnken designs: balanced incomplete blocks of two-level factorials plus centre points."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

import screwdoe._validation as _validate

from ._design import Design, generated_design
from ._factor import Factor, as_factors
from ._two_level import yates

# Factor groups of Box & Behnken's (1960) designs for 6 and 7 factors (0-based): a balanced
# incomplete block design of triples, each run as a 2**3 factorial (48 and 56 edge runs).
# For 3-5 and 8+ factors every pair of factors is a group (the construction pyDOE3 uses; it is
# Box & Behnken's design for 3, 4 and 5 factors).
_GROUPS = {
    6: ((0, 1, 3), (1, 2, 4), (2, 3, 5), (0, 3, 4), (1, 4, 5), (0, 2, 5)),
    7: ((3, 4, 5), (0, 5, 6), (1, 4, 6), (0, 1, 3), (2, 3, 6), (0, 2, 4), (1, 2, 5)),
}

# Default centre points (Minitab's defaults for 3-7 factors; 6 beyond).
_DEFAULT_CENTER = {3: 3, 4: 3, 5: 6, 6: 6, 7: 6}

# Orthogonal blocks (Box & Behnken): groups of factor pairs in which every factor appears
# equally often, so each block has the same sum of squares per factor. 4 factors: 3 blocks,
# 5 factors: 2 blocks (a 5-cycle of pairs and its complement).
_BLOCKS = {
    4: (((0, 1), (2, 3)), ((0, 2), (1, 3)), ((0, 3), (1, 2))),
    5: (((0, 1), (1, 2), (2, 3), (3, 4), (0, 4)), ((0, 2), (2, 4), (1, 4), (1, 3), (0, 3))),
}


def box_behnken(
    factors: Sequence[Factor] | int,
    *,
    center: int | None = None,
    blocks: bool = False,
    replicates: int = 1,
    randomize: bool = False,
    seed=None,
) -> Design:
    """Box-Behnken design: three levels, no corner points, edge midpoints plus centre points.

    Parameters
    ----------
    factors : sequence of Factor, or int
        At least 3 factors.
    center : int, optional
        Centre points (default 3 for 3-4 factors, 6 otherwise); per block when blocked
        (default: the unblocked count shared out, at least 1 per block).
    blocks : bool
        Orthogonal blocks (4 factors: 3 blocks, 5 factors: 2 blocks; Box & Behnken): blocks
        orthogonal to all quadratic model terms when each block has the same centre points.
    replicates : int
        Copies of the whole design.
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        Edge runs (point_type ``"edge"``) group by group, each group's factors in Yates
        order, the others at 0; then the centre runs. 12/24/40/48/56 edge runs for 3-7
        factors.

    Raises
    ------
    ValueError
        Fewer than 3 factors, blocks for other than 4 or 5 factors, or bad counts.
    """
    factors = as_factors(factors, minimum=3, field="factors of a Box-Behnken design")
    k = len(factors)
    _validate.positive_int("replicates", replicates)
    if blocks:
        if k not in _BLOCKS:
            raise ValueError(f"blocks need 4 or 5 factors in a Box-Behnken design, got {k}")
        block_groups = _BLOCKS[k]
    else:
        groups_all = _GROUPS.get(k) or tuple(itertools.combinations(range(k), 2))
        block_groups = (groups_all,)
    if center is None:
        n_center = max(1, _DEFAULT_CENTER.get(k, 6) // len(block_groups))
    else:
        n_center = _validate.positive_int("center", center, minimum=0)
    one_pts, one_types, one_blocks = [], [], []
    for b, groups in enumerate(block_groups):
        for group in groups:
            part = np.zeros((2 ** len(group), k))
            part[:, list(group)] = yates(len(group))
            one_pts.append(part)
            one_types += ["edge"] * len(part)
            one_blocks += [b + 1] * len(part)
        one_pts.append(np.zeros((n_center, k)))
        one_types += ["center"] * n_center
        one_blocks += [b + 1] * n_center
    one = np.vstack(one_pts)
    points = np.vstack([one] * replicates)
    n_b = len(block_groups)
    block = np.concatenate(
        [np.array(one_blocks) + (r * n_b if blocks else 0) for r in range(replicates)]
    )
    groups = [g for gs in block_groups for g in gs]
    return generated_design(
        factors,
        points,
        one_types * replicates,
        kind="box_behnken",
        metadata={
            "groups": [list(g) for g in groups],
            "center": n_center,
            "blocks": n_b,
            "replicates": replicates,
        },
        randomize=randomize,
        seed=seed,
        block=block,
    )

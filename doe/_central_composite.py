"""Central composite designs: circumscribed, inscribed, faced; full or fractional cube; blocks."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Literal, get_args

import numpy as np

import screwdoe._validation as _validate

from ._aliases import defining_relation, parse_generators, signed_word_text, word_order, word_str
from ._coding_map import CodingMap
from ._design import Design, _check_choice, generated_design
from ._factor import Factor, as_factors
from ._fractional import fraction_points

AlphaRule = Literal["rotatable", "orthogonal", "spherical", "face"]
ALPHA_RULES: tuple[str, ...] = get_args(AlphaRule)
Placement = Literal["circumscribed", "inscribed", "faced"]
PLACEMENTS: tuple[str, ...] = get_args(Placement)
Order = Literal["standard", "sorted"]
ORDERS: tuple[str, ...] = get_args(Order)


def _number(value, rule: str) -> float:
    """`value` as a float if it is a number (not a bool), else ValueError "<rule>, got <value>"."""
    if not isinstance(value, bool):
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise ValueError(f"{rule}, got {value!r}")


def axial_distance(
    alpha,
    *,
    k: int,
    n_factorial: int,
    n_center_cube: int,
    n_center_axial: int,
    blocked: bool,
) -> float:
    """Axial distance (coded units) for an alpha rule or a number.

    Parameters
    ----------
    alpha : {"rotatable", "orthogonal", "spherical", "face"} or float
        ``"rotatable"``: ``F**(1/4)`` (F factorial runs). ``"orthogonal"``: unblocked, the
        value that makes the centred squared columns of the quadratic model orthogonal,
        ``sqrt((sqrt(F N) - F) / 2)`` with N all runs (Myers & Montgomery); blocked, the value
        that makes the blocks orthogonal to the model terms,
        ``sqrt(F (2k + n_axial_centre) / (2 (F + n_cube_centre)))``. ``"spherical"``:
        ``sqrt(k)``. ``"face"``: 1.
    k : int
        Number of factors.
    n_factorial, n_center_cube, n_center_axial : int
        Factorial runs and centre runs in the cube and axial portions (all cube blocks).
    blocked : bool
        Whether cube and axial portions are separate blocks.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Unknown keyword or a non-positive / non-finite number.
    """
    if isinstance(alpha, str):
        _check_choice(alpha, ALPHA_RULES, "alpha")
        f = float(n_factorial)
        if alpha == "rotatable":
            return f**0.25
        if alpha == "spherical":
            return math.sqrt(k)
        if alpha == "face":
            return 1.0
        if blocked:
            return math.sqrt(f * (2 * k + n_center_axial) / (2.0 * (f + n_center_cube)))
        n = f + 2 * k + n_center_cube + n_center_axial
        return math.sqrt((math.sqrt(f * n) - f) / 2.0)
    value = _number(alpha, f"alpha must be one of {', '.join(ALPHA_RULES)} or a number")
    return _validate.positive("alpha", value)


def axial_points(k: int, a: float) -> np.ndarray:
    """The 2k axial runs (2k, k) in standard order: -a and +a on each factor in turn."""
    axial = np.zeros((2 * k, k))
    for i in range(k):
        axial[2 * i, i] = -a
        axial[2 * i + 1, i] = a
    return axial


def _block_words(k: int, base: list[int], words, n_blocks: int) -> list[int]:
    """Block generator words splitting the cube into `n_blocks` blocks, confounding with
    blocks no main effect or two-factor interaction (nor any of their aliases)."""
    q = int(round(math.log2(n_blocks)))
    candidates = [
        sum(1 << i for i in combo)
        for order in range(len(base), 1, -1)
        for combo in itertools.combinations(base, order)
    ]
    dr = [0] + [m for _, m in words]
    best, best_score = None, -1
    for combo in itertools.combinations(candidates, q):
        products = set()
        for r in range(1, q + 1):
            for sub in itertools.combinations(combo, r):
                mask = 0
                for w in sub:
                    mask ^= w
                products.add(mask)
        if len(products) != 2**q - 1 or 0 in products:
            continue
        score = min(word_order(b ^ w) for b in products for w in dr)
        if score > best_score:
            best, best_score = combo, score
        if best_score >= 3 and len(candidates) > 12:
            break
    if best is None or best_score < 3:
        raise ValueError(
            f"blocks must leave main effects and two-factor interactions unconfounded; "
            f"got {n_blocks} cube blocks for a cube of {2 ** len(base)} runs"
        )
    return list(best)


def _sort_key(points: np.ndarray) -> np.ndarray:
    # lexicographic with the last factor slowest (np.lexsort: last key is primary)
    return np.lexsort(points.T, axis=0)


def central_composite(
    factors: Sequence[Factor] | int,
    *,
    alpha: AlphaRule | float = "rotatable",
    placement: Placement = "circumscribed",
    generators: Sequence[str] | None = None,
    center: int | tuple[int, int] = (4, 2),
    blocks: bool | int = False,
    replicates: int = 1,
    randomize: bool = False,
    seed=None,
    factorial_level: float | None = None,
    order: Order | None = None,
) -> Design:
    """Central composite design (cube + axial + centre points).

    Parameters
    ----------
    factors : sequence of Factor, or int
        At least 2 factors; letters A-H, J-Z name them in order (for `generators`).
    alpha : {"rotatable", "orthogonal", "spherical", "face"} or float
        Axial distance in coded units (cube points at +-1); see :func:`axial_distance`.
    placement : {"circumscribed", "inscribed", "faced"}
        Where the factor range sits. ``"circumscribed"``: factor range = cube +-1, axial
        points outside it. ``"inscribed"``: factor range = axial +-alpha, cube points inside
        (at +-1/alpha of the half-range, or at +-`factorial_level`). ``"faced"``: alpha = 1
        (requires ``alpha="face"`` or 1).
    generators : sequence of str, optional
        Fractional cube, e.g. ``["E=ABCD"]`` (signs allowed, ``"E=-ABCD"``).
    center : int or (int, int)
        Centre points: an int (unblocked: in total; blocked: per block) or (cube, axial):
        per cube block and in the axial block.
    blocks : bool or int
        False/1: one block. True/2: cube and axial blocks. An int b > 2: the cube split into
        b - 1 blocks (a power of two) by confounding high-order interactions, plus the axial
        block.
    replicates : int
        Copies of the whole design (their blocks numbered on when blocked).
    randomize : bool
        Random run order within blocks.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.
    factorial_level : float in (0, 1], optional
        Inscribed only (alpha > 1): the cube points' distance as a fraction of the half-range,
        as in Ansys DesignXplorer's CCD (seed 004 Table 2 uses 0.284). Coded values stay +-1
        (cube) and +-alpha (axial); only the map to natural units changes.
    order : {"standard", "sorted"}, optional
        Standard order. ``"standard"`` (Minitab): cube runs in Yates order of the base
        factors, then axial runs (-alpha A, +alpha A, -alpha B, ...), then centre runs; with
        blocks each cube block (cube runs, centre runs), then the axial block. ``"sorted"``:
        within each block the runs sorted by the last factor, then the one before, ... (the
        DesignXplorer listing of seed 004 Table 2). Default: ``"sorted"`` when
        `factorial_level` is given (a DesignXplorer-style design), else ``"standard"``.

    Returns
    -------
    Design
        kind ``"central_composite"``; metadata holds alpha, placement, generators, the cube's
        defining relation, centre counts, blocks and factorial_level.

    Raises
    ------
    ValueError
        Fewer than 2 factors, unknown alpha/placement/order keyword, a generator letter beyond
        the factors, factorial_level outside (0, 1] or given without inscribed placement,
        bad counts, or blocks that would confound low-order effects.

    Examples
    --------
    Seed 004 Table 2 (27 runs):

    >>> from screwdoe.doe import Factor, central_composite
    >>> fs = [Factor("N", 150, 250, "rpm"), Factor("clearance", 2, 10, "mm"),
    ...       Factor("D_screw", 70, 85, "mm"), Factor("D_shaft", 20, 35, "mm"),
    ...       Factor("pitch", 75, 90, "mm")]
    >>> d = central_composite(fs, alpha=2, placement="inscribed", generators=["E=ABCD"],
    ...                       center=1, factorial_level=0.284)
    >>> d.n_runs, d.resolution
    (27, 5)
    """
    factors = as_factors(factors, minimum=2, field="factors of a central composite design")
    k = len(factors)
    _check_choice(placement, PLACEMENTS, "placement")
    if order is not None:
        _check_choice(order, ORDERS, "order")
    _validate.positive_int("replicates", replicates)
    if isinstance(center, tuple | list):
        if len(center) != 2:
            raise ValueError(f"center must be an int or (cube, axial), got {center!r}")
        n_c = _validate.positive_int("center[0] (cube)", center[0], minimum=0)
        n_a = _validate.positive_int("center[1] (axial)", center[1], minimum=0)
        center_pair = True
    else:
        n_c = _validate.positive_int("center", center, minimum=0)
        n_a = 0
        center_pair = False
    if isinstance(blocks, bool):
        n_blocks = 2 if blocks else 1
    else:
        n_blocks = _validate.positive_int("blocks", blocks)
    blocked = n_blocks > 1
    n_cube_blocks = max(1, n_blocks - 1)
    if blocked and 2 ** int(round(math.log2(n_cube_blocks))) != n_cube_blocks:
        raise ValueError(f"blocks must be 1 + a power of two (2, 3, 5, 9), got {n_blocks}")
    if blocked and not center_pair:
        n_a = n_c  # an int gives that many centre points in every block

    gens = parse_generators(generators, k) if generators is not None else []
    words = defining_relation(gens)
    cube = fraction_points(k, gens)
    n_f = cube.shape[0]
    if placement == "faced":
        if not (alpha == "face" or (not isinstance(alpha, str) and float(alpha) == 1.0)):
            raise ValueError(f"alpha must be 'face' or 1 when placement is 'faced', got {alpha!r}")
    a = axial_distance(
        alpha,
        k=k,
        n_factorial=n_f,
        n_center_cube=n_c * n_cube_blocks,
        n_center_axial=n_a,
        blocked=blocked,
    )
    if placement == "inscribed" and a < 1.0:
        raise ValueError(f"alpha must be >= 1 for placement 'inscribed', got {a:g}")
    if factorial_level is not None:
        if placement != "inscribed":
            raise ValueError(
                f"factorial_level needs placement 'inscribed', got placement {placement!r}"
            )
        level = _number(factorial_level, "factorial_level must be in (0, 1]")
        level = _validate.in_range("factorial_level", level, 0.0, 1.0, open_low=True)
        if a <= 1.0:
            raise ValueError(f"factorial_level needs alpha > 1, got alpha {a:g}")
        coding = CodingMap((1.0, a), (level, 1.0))
    elif placement == "inscribed":
        coding = CodingMap.scale(1.0 / a)
    else:
        coding = CodingMap.identity()
    if order is None:
        order = "sorted" if factorial_level is not None else "standard"

    # cube blocks
    base = [i for i in range(k) if i not in {g.target for g in gens}]
    block_words: list[int] = []
    cube_block = np.zeros(n_f, dtype=int)
    if n_cube_blocks > 1:
        block_words = _block_words(k, base, words, n_cube_blocks)
        for j, w in enumerate(block_words):
            col = np.prod(np.where((w >> np.arange(k)) & 1, cube, 1.0), axis=1)
            cube_block += (col > 0).astype(int) << j
    axial = axial_points(k, a)

    # one replicate: list of (points, point types, block) portions in standard order
    portions = []
    if blocked:
        for b in range(n_cube_blocks):
            pts = np.vstack([cube[cube_block == b], np.zeros((n_c, k))])
            types = ["factorial"] * int(np.sum(cube_block == b)) + ["center"] * n_c
            portions.append((pts, types, b + 1))
        pts = np.vstack([axial, np.zeros((n_a, k))])
        portions.append((pts, ["axial"] * (2 * k) + ["center"] * n_a, n_cube_blocks + 1))
    else:
        pts = np.vstack([cube, axial, np.zeros((n_c + n_a, k))])
        types = ["factorial"] * n_f + ["axial"] * (2 * k) + ["center"] * (n_c + n_a)
        portions.append((pts, types, 1))

    all_pts, all_types, all_blocks = [], [], []
    for r in range(replicates):
        for pts, types, b in portions:
            types = np.array(types, dtype=object)
            if order == "sorted":
                idx = _sort_key(pts)
                pts, types = pts[idx], types[idx]
            all_pts.append(pts)
            all_types.extend(types.tolist())
            all_blocks.extend([b + r * n_blocks if blocked else 1] * len(pts))
    points = np.vstack(all_pts)
    block = np.array(all_blocks, dtype=int)
    metadata = {
        "alpha": a,
        "alpha_rule": alpha if isinstance(alpha, str) else None,
        "placement": placement,
        "generators": [g.text(k) for g in gens],
        "defining_relation": [signed_word_text(s, m, k) for s, m in words],
        "center": [n_c, n_a] if (center_pair or blocked) else n_c,
        "blocks": n_blocks,
        "block_generators": [word_str(w, k) for w in block_words],
        "replicates": replicates,
        "factorial_level": None if factorial_level is None else float(factorial_level),
        "order": order,
    }
    return generated_design(
        factors,
        points,
        all_types,
        kind="central_composite",
        metadata=metadata,
        randomize=randomize,
        seed=seed,
        block=block,
        coding=coding,
    )

"""Crossed (inner x outer) designs and grids of explicit levels.

A crossed design runs every run of an inner array at every run of an outer array (Taguchi's
inner/outer arrays; seed 002 runs its one-factor-at-a-time sensitivity sweep of the material
parameters at every speed and fill). ``level_grid`` is the full factorial of levels typed by the
user (10, 40, 80 rpm are not equally spaced, so ``full_factorial`` cannot give them).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ._design import Design, generated_design
from ._factor import Factor, as_factors


def level_grid(
    factors: Sequence[Factor],
    levels: Mapping[str, Sequence[float]],
    *,
    randomize: bool = False,
    seed=None,
) -> Design:
    """Every combination of explicit natural levels, first factor changing fastest.

    Parameters
    ----------
    factors : sequence of Factor
        The factors.
    levels : mapping of str to sequence of float
        Natural levels of every factor (at least one each, within the factor's range, no
        value twice).
    randomize : bool
        Random run order.
    seed : int or numpy.random.Generator, optional
        Passed to ``numpy.random.default_rng``.

    Returns
    -------
    Design
        ``prod(len(levels[f]))`` runs of point_type ``"factorial"``; the natural values are
        exactly the levels given, the coded ones ``(x - centre) / half_range``.

    Raises
    ------
    ValueError
        A factor without levels, an unknown name, a level outside a range or repeated.
    """
    factors = as_factors(factors)
    names = [f.name for f in factors]
    if not isinstance(levels, Mapping):
        raise ValueError(f"levels must map every factor of {names} to its values, got {levels!r}")
    unknown = [n for n in levels if n not in names]
    if unknown:
        raise ValueError(f"levels must name factors of {names}, got {unknown[0]!r}")
    grids = []
    for f in factors:
        if f.name not in levels:
            raise ValueError(f"levels must give the values of every factor, {f.name} has none")
        values = levels[f.name]
        if isinstance(values, str) or not isinstance(values, Sequence) or not values:
            raise ValueError(f"levels of {f.name} must be a non-empty list, got {values!r}")
        checked = [f.natural_level(v, f"levels of {f.name}") for v in values]
        for a, b in itertools.combinations(checked, 2):
            if math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12):
                raise ValueError(f"levels of {f.name} must not repeat a value, got {list(values)}")
        grids.append(checked)
    combos = list(itertools.product(*reversed(grids)))  # last factor slowest
    natural = np.array([combo[::-1] for combo in combos], dtype=float)
    coded = np.column_stack([f.code(natural[:, j]) for j, f in enumerate(factors)])
    return generated_design(
        factors,
        coded,
        ["factorial"] * len(natural),
        kind="level_grid",
        metadata={"levels": {f.name: list(g) for f, g in zip(factors, grids, strict=True)}},
        randomize=randomize,
        seed=seed,
        natural=natural,
    )


def crossed(inner: Design, outer: Design) -> Design:
    """Every run of `inner` at every run of `outer`.

    Parameters
    ----------
    inner : Design
        The inner array (e.g. a one-factor-at-a-time sweep of material parameters).
    outer : Design
        The outer array (e.g. a grid of operating points); its factor names must differ from
        the inner ones.

    Returns
    -------
    Design
        ``len(inner) * len(outer)`` runs: the inner factors' columns, then the outer ones. For
        each outer run (in its run order) the inner runs in their run order; run order = this
        standard order. ``point_type`` is the inner run's (so ``"baseline"`` marks the inner
        baseline at every outer run). Coded columns are each factor's range coding
        ``(x - centre) / half_range`` (an inscribed CCD's own coded units are not kept); natural
        columns are the parts' natural values exactly. ``metadata`` holds both parts' kinds,
        factors and metadata, and ``inner_run`` / ``outer_run``: the 1-based standard order of
        the inner and outer run each row comes from.

    Raises
    ------
    ValueError
        If a factor name is in both parts.
    """
    if not isinstance(inner, Design) or not isinstance(outer, Design):
        raise ValueError(
            f"inner and outer must be Designs, got {type(inner).__name__} and "
            f"{type(outer).__name__}"
        )
    shared = sorted(set(inner.factor_names) & set(outer.factor_names))
    if shared:
        raise ValueError(f"inner and outer factors must differ, got {', '.join(shared)} in both")
    inner_rows = np.argsort(_run_order(inner), kind="stable")
    outer_rows = np.argsort(_run_order(outer), kind="stable")
    pairs = [(i, o) for o in outer_rows for i in inner_rows]
    ii = np.array([p[0] for p in pairs], dtype=int)
    oo = np.array([p[1] for p in pairs], dtype=int)
    coded = np.hstack([inner.points("range")[ii], outer.points("range")[oo]])
    natural = np.hstack([inner.points("natural")[ii], outer.points("natural")[oo]])
    inner_types = inner.coded.sort_values("std_order")["point_type"].to_numpy()
    return Design(
        (*inner.factors, *outer.factors),
        coded,
        point_type=[str(inner_types[i]) for i in ii],
        kind="crossed",
        metadata={
            "inner": {
                "kind": inner.kind,
                "factors": inner.factor_names,
                "metadata": inner.metadata,
            },
            "outer": {
                "kind": outer.kind,
                "factors": outer.factor_names,
                "metadata": outer.metadata,
            },
            "inner_run": (ii + 1).tolist(),
            "outer_run": (oo + 1).tolist(),
        },
        natural=natural,
    )


def _run_order(design: Design) -> np.ndarray:
    """Run order of each standard-order run."""
    frame = design.coded
    order = np.empty(design.n_runs, dtype=int)
    order[frame["std_order"].to_numpy() - 1] = frame["run_order"].to_numpy()
    return order

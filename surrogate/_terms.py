"""Model terms: Minitab-style names ("A", "A*A", "A*B") and their exponent vectors.

A term is stored as a tuple of integer exponents, one per factor; ``(1, 1, 0)`` is ``"A*B"`` for
factors A, B, C. The terms of the standard models come from ``doe.model_terms`` (the project's
one term-list builder); this module parses names, groups terms for the ANOVA and evaluates
model columns.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

MODEL_NAMES = ("linear", "interaction", "quadratic", "cubic")

# Order in which term groups are printed (Minitab layout), followed by any higher groups.
GROUP_ORDER = ("Linear", "Square", "2-Way Interaction", "Cubic", "3-Way Interaction")

Exponents = tuple[int, ...]


def term_name(exponents: Exponents, factor_names: Sequence[str]) -> str:
    """Minitab name of a term: factor names joined by ``*``, repeated by power."""
    parts = []
    for name, power in zip(factor_names, exponents, strict=True):
        parts.extend([name] * power)
    if not parts:
        raise ValueError("term must involve at least one factor, got the constant")
    return "*".join(parts)


def parse_term(name: str, factor_names: Sequence[str]) -> Exponents:
    """Exponent vector of a Minitab-style term name such as ``"speed_rpm*pitch"``.

    Raises
    ------
    ValueError
        If the name uses a factor that is not in `factor_names`.
    """
    index = {f: i for i, f in enumerate(factor_names)}
    exponents = [0] * len(factor_names)
    for part in str(name).split("*"):
        part = part.strip()
        if part not in index:
            known = ", ".join(factor_names)
            raise ValueError(f"term {name!r} must use the factors ({known}), got {part!r}")
        exponents[index[part]] += 1
    return tuple(exponents)


def degree(exponents: Exponents) -> int:
    """Total degree of a term."""
    return int(sum(exponents))


def group_of(exponents: Exponents) -> str:
    """ANOVA group of a term: "Linear", "Square", "2-Way Interaction", "Cubic", ..."""
    d = degree(exponents)
    used = [p for p in exponents if p > 0]
    if d == 1:
        return "Linear"
    if len(used) == 1:
        return {2: "Square", 3: "Cubic", 4: "Quartic"}.get(d, f"Degree {d}")
    if all(p == 1 for p in used):
        return f"{len(used)}-Way Interaction"
    return "Cubic" if d == 3 else f"Degree {d}"


def _group_rank(group: str) -> tuple[int, str]:
    if group in GROUP_ORDER:
        return (GROUP_ORDER.index(group), group)
    return (len(GROUP_ORDER), group)


def sort_terms(terms: Sequence[Exponents]) -> list[Exponents]:
    """Terms in Minitab display order: grouped (Linear, Square, 2-Way Interaction, ...), keeping
    the given order within each group (stable sort)."""
    return sorted(terms, key=lambda e: (_group_rank(group_of(e)), degree(e)))


def _doe_term_names(factor_names: Sequence[str], model: str) -> list[str]:
    """Term names of a standard model from the doe package (the one term-list builder)."""
    from screwdoe.doe import model_terms

    names = [str(n) for n in model_terms(list(factor_names), model)]
    return [n for n in names if n not in ("Constant", "Intercept", "1")]


def canonical_order(terms) -> list[Exponents]:
    """Deterministic display order of an unordered set of terms (e.g. expanded natural-unit
    monomials): by group, degree, then factor order (A before B, A*A*B before A*B*B)."""
    return sorted(terms, key=lambda e: (_group_rank(group_of(e)), degree(e), tuple(-p for p in e)))


def build_terms(factor_names: Sequence[str], model: str | Sequence[str]) -> list[Exponents]:
    """Exponent vectors of a model's terms (without the constant), in display order.

    Parameters
    ----------
    factor_names : sequence of str
        Factor (column) names, in the order of the exponent vectors.
    model : {"linear", "interaction", "quadratic", "cubic"} or sequence of str
        A standard model or an explicit list of Minitab-style term names.

    Returns
    -------
    list of tuple of int
        One exponent vector per term, unique, in Minitab display order.

    Raises
    ------
    ValueError
        Unknown model name, unknown factor in a term, duplicate or empty term list.
    """
    factor_names = list(factor_names)
    if not factor_names:
        raise ValueError("factors must name at least one factor, got none")
    if len(set(factor_names)) != len(factor_names):
        raise ValueError(f"factors must have unique names, got {factor_names}")
    if isinstance(model, str):
        if model not in MODEL_NAMES:
            raise ValueError(
                f"model must be one of {', '.join(MODEL_NAMES)} or a term list, got {model!r}"
            )
        terms = [parse_term(n, factor_names) for n in _doe_term_names(factor_names, model)]
    else:
        names = [str(m) for m in model]
        names = [n for n in names if n != "Constant"]
        if not names:
            raise ValueError("model term list must contain at least one term, got none")
        terms = [parse_term(n, factor_names) for n in names]
    if len(set(terms)) != len(terms):
        dup = [term_name(t, factor_names) for t in terms if terms.count(t) > 1]
        raise ValueError(f"model terms must be unique, got duplicates {sorted(set(dup))}")
    return sort_terms(terms)


def is_subterm(small: Exponents, big: Exponents) -> bool:
    """True if `small` divides `big` as a monomial and is of lower degree (A is in A*A, A*B)."""
    return small != big and all(s <= b for s, b in zip(small, big, strict=True))


def evaluate_terms(coded: np.ndarray, terms: Sequence[Exponents]) -> np.ndarray:
    """Columns of the model matrix (without constant) for coded inputs (n, k), shape (n, p)."""
    coded = np.asarray(coded, dtype=float)
    out = np.ones((coded.shape[0], len(terms)))
    for j, e in enumerate(terms):
        for i, p in enumerate(e):
            if p:
                out[:, j] *= coded[:, i] ** p
    return out

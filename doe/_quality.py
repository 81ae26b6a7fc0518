"""Design quality: model matrices, variance inflation factors, D-efficiency, condition number."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ._config import RANK_RTOL
from ._model_terms import resolve_terms, term_columns

INTERCEPT = "Intercept"


def model_matrix(points, factor_names: Sequence[str], model) -> pd.DataFrame:
    """Model matrix of a polynomial model at the given points.

    Parameters
    ----------
    points : (n, k) float
        Factor values (coded units in normal use).
    factor_names : sequence of str
        Names of the k columns.
    model : {"linear", "interaction", "quadratic", "cubic"} or sequence of str
        A standard model or explicit term names (see :func:`screwdoe.doe.model_terms`).

    Returns
    -------
    DataFrame, (n, 1 + p)
        Column ``"Intercept"`` of ones, then one column per term.
    """
    names = list(factor_names)
    terms = resolve_terms(names, model)
    values = term_columns(points, names, terms)
    frame = pd.DataFrame(values, columns=terms)
    frame.insert(0, INTERCEPT, 1.0)
    return frame


def _check_estimable(x: np.ndarray, what: str) -> None:
    n, p = x.shape
    if n < p:
        raise ValueError(
            f"{what}: the model is not estimable with this design ({p} coefficients but only "
            f"{n} runs); use a smaller model or add runs"
        )
    s = np.linalg.svd(x, compute_uv=False)
    rank = int(np.sum(s > RANK_RTOL * s[0]))
    if rank < p:
        raise ValueError(
            f"{what}: the model is not estimable with this design (model matrix rank {rank} "
            f"< {p} coefficients); drop aliased terms or augment the design"
        )


def vif(x: pd.DataFrame) -> pd.Series:
    """Variance inflation factors of the non-constant columns of a model matrix.

    ``VIF_j = 1 / (1 - R_j^2)`` with ``R_j^2`` from regressing column j on all other columns
    (with the constant); computed as the diagonal of the inverse correlation matrix.

    Parameters
    ----------
    x : DataFrame, (n, 1 + p)
        Model matrix with an ``"Intercept"`` column first.

    Returns
    -------
    Series, (p,)
        VIF per term; 1 for a term orthogonal to all others.

    Raises
    ------
    ValueError
        If the model is not estimable (rank deficient) or a term is constant.
    """
    values = x.to_numpy(dtype=float)
    _check_estimable(values, "vif")
    terms = x.drop(columns=[INTERCEPT])
    z = terms.to_numpy(dtype=float)
    z = z - z.mean(axis=0)
    norms = np.sqrt((z * z).sum(axis=0))
    if np.any(norms <= RANK_RTOL * max(1.0, norms.max())):
        bad = [t for t, nrm in zip(terms.columns, norms, strict=True) if nrm <= 0]
        raise ValueError(f"vif: terms {bad} are constant over the design, so not estimable")
    r = (z.T @ z) / np.outer(norms, norms)
    return pd.Series(np.diag(np.linalg.inv(r)), index=terms.columns, name="VIF")


def d_efficiency(x: pd.DataFrame) -> float:
    """D-efficiency in percent: ``100 * det(X'X)**(1/p) / n``.

    This is the JMP / Design-Expert figure: 100 for an orthogonal design with all columns
    in +-1 (e.g. a two-level factorial for the linear or interaction model), smaller otherwise.
    It depends on the coding, so it is computed in coded units.

    Parameters
    ----------
    x : DataFrame, (n, p)
        Model matrix (with the constant column).

    Returns
    -------
    float
        0 for a rank-deficient matrix.
    """
    values = x.to_numpy(dtype=float)
    n, p = values.shape
    sign, logdet = np.linalg.slogdet(values.T @ values)
    if sign <= 0:
        return 0.0
    return float(100.0 * np.exp(logdet / p) / n)


def condition_number(x: pd.DataFrame) -> float:
    """Condition number of the information matrix: ``max eig(X'X) / min eig(X'X)``.

    Design-Expert's convention; it equals ``numpy.linalg.cond(X) ** 2`` and is 1 for an
    orthogonal design with equal column norms. Infinite for a rank-deficient matrix.

    Parameters
    ----------
    x : DataFrame, (n, p)
        Model matrix (with the constant column).

    Returns
    -------
    float
    """
    s = np.linalg.svd(x.to_numpy(dtype=float), compute_uv=False)
    if s[-1] <= RANK_RTOL * s[0]:
        return float("inf")
    return float((s[0] / s[-1]) ** 2)

"""Response surfaces fitted by OLS (statsmodels) in coded units, with Minitab-style inference."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from math import comb

import numpy as np
import pandas as pd
from scipy import optimize, stats

import screwdoe._validation as _validate

from . import _anova, _config
from ._coding import FactorCoding
from ._results import (
    Canonical,
    Equation,
    FitSummary,
    Prediction,
    Solution,
    StationaryPoint,
    SteepestPath,
)
from ._terms import (
    Exponents,
    build_terms,
    canonical_order,
    degree,
    evaluate_terms,
    group_of,
    is_subterm,
    term_name,
)
from ._transform import TRANSFORMS, fit_transform

INTERVALS = (None, "confidence", "prediction")


class PerfectFitWarning(UserWarning):
    """The model reproduces the data exactly: standard errors, t, F and p are not defined."""


class OutOfRangeWarning(UserWarning):
    """A prediction was asked for outside the fitted range of a factor."""


def _as_frame(data) -> pd.DataFrame:
    if isinstance(data, pd.DataFrame):
        return data
    if isinstance(data, Mapping):
        return pd.DataFrame(dict(data))
    raise ValueError(
        f"data must be a pandas DataFrame or a mapping of columns, got {type(data).__name__}"
    )


def _numeric_column(frame: pd.DataFrame, name: str, role: str) -> np.ndarray:
    if name not in frame.columns:
        raise ValueError(
            f"{role} column {name!r} must be in the data, got columns {list(frame.columns)}"
        )
    try:
        values = frame[name].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"{role} column {name!r} must be numeric, got dtype {frame[name].dtype}"
        ) from None
    bad = ~np.isfinite(values)
    if bad.any():
        raise ValueError(
            f"{role} column {name!r} must be finite, got {int(bad.sum())} "
            f"missing or non-finite values (first at row {int(np.argmax(bad))})"
        )
    return values


def _prediction_inputs(X, names: list[str]) -> tuple[np.ndarray, pd.DataFrame | None]:
    """Natural prediction inputs (m, k) in the factor order `names`, and the frame they came from.

    X is a DataFrame or a mapping of columns (a mapping of scalars is one point), whose
    factor columns must be numeric and finite, or an array (m, k) in factor order (1-D: one
    point, or m points of a one-factor model). The frame is None for an array.
    """
    if isinstance(X, (pd.DataFrame, Mapping)):
        if isinstance(X, pd.DataFrame):
            frame = X
        elif all(np.ndim(v) == 0 for v in X.values()):
            frame = pd.DataFrame([dict(X)])
        else:
            frame = pd.DataFrame(dict(X))
        missing = [n for n in names if n not in frame.columns]
        if missing:
            raise ValueError(f"prediction inputs must include factors {names}, missing {missing}")
        return np.column_stack([_numeric_column(frame, n, "factor") for n in names]), frame
    natural = np.asarray(X, dtype=float)
    if natural.ndim == 1:  # one point, or n points of a one-factor model
        natural = natural.reshape(-1, 1) if len(names) == 1 else natural.reshape(1, -1)
    if natural.ndim != 2 or natural.shape[1] != len(names):
        raise ValueError(
            f"prediction inputs must have shape (n, {len(names)}) in the "
            f"factor order {names}, got {np.shape(X)}"
        )
    if not np.all(np.isfinite(natural)):
        raise ValueError("prediction inputs must be finite, got NaN or inf")
    return natural, None


def _fmt(value: float, digits: int) -> str:
    return f"{value:.{digits}g}"


def _natural_polynomial(
    terms: Sequence[Exponents],
    coefs: np.ndarray,
    constant: float,
    codings: Sequence[FactorCoding],
) -> dict[Exponents, float]:
    """Expand sum_j coef_j * prod_i ((x_i - c_i)/h_i)^p_ij into natural-unit monomials."""
    k = len(codings)
    poly: dict[Exponents, float] = {tuple([0] * k): float(constant)}
    for e, b in zip(terms, coefs, strict=True):
        # product over factors of the binomial expansion of ((x - c) / h)^p
        partial: dict[Exponents, float] = {tuple([0] * k): float(b)}
        for i, p in enumerate(e):
            if p == 0:
                continue
            c, h = codings[i].centre, codings[i].half_range
            nxt: dict[Exponents, float] = {}
            for mono, val in partial.items():
                for q in range(p + 1):
                    coef = comb(p, q) * (-c) ** (p - q) / h**p
                    m = list(mono)
                    m[i] += q
                    m = tuple(m)
                    nxt[m] = nxt.get(m, 0.0) + val * coef
            partial = nxt
        for mono, val in partial.items():
            poly[mono] = poly.get(mono, 0.0) + val
    return poly


def _transform_matrix(terms, codings) -> tuple[list[Exponents], np.ndarray]:
    """Linear map T from coded coefficients [const, terms] to natural monomial coefficients."""
    p = len(terms) + 1
    columns = []
    for j in range(p):
        unit = np.zeros(p)
        unit[j] = 1.0
        columns.append(_natural_polynomial(terms, unit[1:], unit[0], codings))
    monos = set()
    for col in columns:
        monos.update(col)
    zero = tuple([0] * len(codings))
    ordered = [zero] + canonical_order([m for m in monos if m != zero])
    t = np.zeros((len(ordered), p))
    for j, col in enumerate(columns):
        for i, m in enumerate(ordered):
            t[i, j] = col.get(m, 0.0)
    return ordered, t


class ResponseSurface:
    """Polynomial response surface fitted by least squares in coded units.

    Parameters
    ----------
    model : {"linear", "interaction", "quadratic", "cubic"} or sequence of str
        Standard model or explicit term list in Minitab names (``["A", "B", "A*B"]``).
    response_unit : str, optional
        Unit of the response, recorded in the model file and plot labels.
    transform : {"none", "log", "boxcox"}, default "none"
        Fit the surface to a transform of a positive response (Minitab's Box-Cox option):
        ``"log"`` fits ln(y); ``"boxcox"`` fits y ** lambda with lambda the maximum-likelihood
        value rounded to the nearest 0.5 in [-2, 2] (0 meaning ln y). ANOVA, coefficients,
        the equation and the verdicts are on the transformed scale; `predict` returns the
        back-transformed prediction (the median on the response scale) and intervals, which
        stay positive.
    boxcox_lambda : float, optional
        Fixed lambda for ``transform="boxcox"`` instead of the fitted one.

    Attributes
    ----------
    terms_ : list of str
        Fitted term names (without the constant), in display order.
    columns_ : list of str
        Model-matrix columns: "Constant", block columns, terms.
    params_ : (p,) float
        Coefficients in coded units, aligned with `columns_`.
    factors_ : list of FactorCoding
        Coding of each factor.
    results_ : statsmodels RegressionResults
        The underlying OLS fit (on the transformed scale).
    transform_ : ResponseTransform
        The transform fitted ("none" when the response is fitted as it is).
    observed_ : (n,) float
        The response as observed (before any transform), response units.

    Examples
    --------
    >>> rs = ResponseSurface("quadratic").fit(data, "mass_flow", factors)  # doctest: +SKIP
    >>> rs.anova()                                                         # doctest: +SKIP
    """

    def __init__(
        self,
        model: str | Sequence[str] = "quadratic",
        *,
        response_unit: str | None = None,
        transform: str = "none",
        boxcox_lambda: float | None = None,
    ):
        self.model = model
        self.response_unit = response_unit
        self.transform = transform
        self.boxcox_lambda = boxcox_lambda

    # ------------------------------------------------------------------ fitting
    def fit(self, data, response: str, factors: Sequence, blocks: str | None = None):
        """Fit the surface.

        Parameters
        ----------
        data : pandas.DataFrame
            One row per run, in run order; natural units.
        response : str
            Response column.
        factors : sequence of screwdoe.doe.Factor or str
            Factors coded by their low/high range, or column names already in coded units.
        blocks : str, optional
            Column holding the block label of each run; blocks enter the model as sum-to-zero
            (effect-coded) indicator columns named ``"<blocks>[<level>]"`` for all levels but
            the last, so the constant is the average over blocks (Minitab's coding).

        Returns
        -------
        ResponseSurface
            self, fitted.

        Raises
        ------
        ValueError
            Missing or non-numeric columns, fewer runs than coefficients, a saturated model
            (no error degrees of freedom), or aliased (rank-deficient) terms.
        """
        import statsmodels.api as sm

        if self.transform not in TRANSFORMS:
            raise ValueError(f"transform must be one of {TRANSFORMS}, got {self.transform!r}")
        frame = _as_frame(data)
        if not isinstance(response, str):
            raise ValueError(f"response must be a column name, got {response!r}")
        codings = FactorCoding.list_from_any(factors)
        names = [c.name for c in codings]
        if response in names:
            raise ValueError(f"response {response!r} must not also be a factor")
        terms = build_terms(names, self.model)
        y = _numeric_column(frame, response, "response")
        natural = np.column_stack([_numeric_column(frame, n, "factor") for n in names])
        coded = np.column_stack([c.code(natural[:, i]) for i, c in enumerate(codings)])
        block_cols, block_names, block_levels, block_labels = [], [], [], None
        if blocks is not None:
            if blocks not in frame.columns:
                raise ValueError(
                    f"blocks column {blocks!r} must be in the data, got columns "
                    f"{list(frame.columns)}"
                )
            block_labels = frame[blocks].astype(str).to_numpy()
            block_levels = sorted(set(block_labels), key=_natural_key)
            if len(block_levels) < 2:
                raise ValueError(
                    f"blocks column {blocks!r} must have at least 2 levels, got {block_levels}"
                )
            last = block_levels[-1]
            for level in block_levels[:-1]:
                block_cols.append(
                    (block_labels == level).astype(float) - (block_labels == last).astype(float)
                )
                block_names.append(f"{blocks}[{level}]")
        term_cols = evaluate_terms(coded, terms)
        X = (
            np.column_stack([np.ones(len(y)), *block_cols, term_cols])
            if block_cols
            else np.column_stack([np.ones(len(y)), term_cols])
        )
        columns = ["Constant", *block_names, *[term_name(t, names) for t in terms]]
        groups = ["Constant", *(["Blocks"] * len(block_names)), *[group_of(t) for t in terms]]
        n, p = X.shape
        if n <= p:
            raise ValueError(
                f"runs must be > number of coefficients ({p}) to leave error degrees of freedom, "
                f"got {n}; use a smaller model (e.g. reduce the model order) or add runs"
            )
        _check_rank(X, columns)

        observed = y
        transform = fit_transform(
            self.transform, observed, X, response=response, fixed_lambda=self.boxcox_lambda
        )
        y = transform.forward(observed)
        results = sm.OLS(y, X).fit()
        self.transform_ = transform
        self.observed_ = observed
        self.factors_ = codings
        self.factor_names_ = names
        self.response_ = response
        self.blocks_ = blocks
        self.block_levels_ = list(block_levels)
        self.terms_exponents_ = list(terms)
        self.terms_ = [term_name(t, names) for t in terms]
        self.columns_ = columns
        self.column_groups_ = groups
        self.results_ = results
        self.params_ = np.asarray(results.params, dtype=float)
        self.xtx_inv_ = np.asarray(results.normalized_cov_params, dtype=float)
        self.n_ = n
        self.df_resid_ = int(n - p)
        self.ssr_ = float(results.ssr)
        self.sst_ = float(np.sum((y - y.mean()) ** 2))
        self.y_ = y
        self.X_ = X
        self.natural_ = natural
        self.coded_ = coded
        self.fitted_ = X @ self.params_
        self.residuals_ = y - self.fitted_
        self.leverage_ = np.einsum("ij,jk,ik->i", X, self.xtx_inv_, X)
        self.data_min_ = natural.min(axis=0)
        self.data_max_ = natural.max(axis=0)
        keep = list(names) + [response] + ([blocks] if blocks is not None else [])
        self.data_ = frame[keep].reset_index(drop=True).copy()
        if blocks is not None:
            self.data_[blocks] = block_labels  # labels as text, so files round-trip them
        keys = np.round(coded, 9)
        if block_labels is not None:
            codes = np.array([block_levels.index(b) for b in block_labels], dtype=float)
            keys = np.column_stack([keys, codes])
        self.pe_ss_, self.pe_df_ = _anova.pure_error(y, keys)
        self.perfect_fit_ = bool(self.ssr_ <= _config.PERFECT_FIT_RTOL * max(self.sst_, 1e-300))
        if self.perfect_fit_:
            warnings.warn(
                f"{response}: the model reproduces the data exactly (residual SS "
                f"{self.ssr_:.3g}, total SS {self.sst_:.3g}); standard errors, t, F and p are "
                "not meaningful; add replicates or use a smaller model",
                PerfectFitWarning,
                stacklevel=2,
            )
        return self

    def _check_fitted(self):
        if not hasattr(self, "params_"):
            raise ValueError("model must be fitted first: call fit(data, response, factors)")

    # ------------------------------------------------------------------ statistics
    @property
    def s_(self) -> float:
        """Residual standard error sqrt(SSE / df_resid)."""
        return math.sqrt(self.ssr_ / self.df_resid_)

    def _anova_inputs(self) -> _anova.AnovaInputs:
        return _anova.AnovaInputs(
            X=self.X_,
            y=self.y_,
            beta=self.params_,
            xtx_inv=self.xtx_inv_,
            columns=self.columns_,
            column_groups=self.column_groups_,
            ssr=self.ssr_,
            df_resid=self.df_resid_,
            pe_ss=self.pe_ss_,
            pe_df=self.pe_df_,
        )

    def coefficients(self, coded: bool = True) -> pd.DataFrame:
        """Coefficient table.

        Parameters
        ----------
        coded : bool
            Coded-unit coefficients (default, Minitab's "Coded Coefficients") or natural-unit
            coefficients of the expanded polynomial (standard errors by propagation).

        Returns
        -------
        pandas.DataFrame
            Indexed by term ("Constant", block columns, terms); columns ``coef``, ``se``, ``t``,
            ``p``, ``vif``. The constant's VIF is NaN (not defined, blank in Minitab).
        """
        self._check_fitted()
        if coded:
            names, beta, cov = self.columns_, self.params_, self.xtx_inv_ * self.s_**2
            X = self.X_
        else:
            names, beta, cov, X = self._natural_parametrisation()
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        t = np.array([_ratio(b, s) for b, s in zip(beta, se, strict=True)])
        p = np.where(np.isinf(t), 0.0, 2.0 * stats.t.sf(np.abs(t), self.df_resid_))
        p = np.where((se == 0.0) & (beta == 0.0), 1.0, p)
        vif = _vif(X)
        return pd.DataFrame(
            {"coef": beta, "se": se, "t": t, "p": p, "vif": vif}, index=pd.Index(names, name="term")
        )

    def _natural_parametrisation(self):
        """Names, coefficients, covariance and design matrix in natural monomials."""
        nb = len(self.block_levels_) - 1 if self.block_levels_ else 0
        monos, t = _transform_matrix(self.terms_exponents_, self.factors_)
        # coded columns: [const, blocks..., terms...]; blocks pass through unchanged
        p = len(self.columns_)
        full = np.zeros((len(monos) + nb, p))
        term_idx = [0] + list(range(1 + nb, p))
        full[np.ix_([0] + list(range(1 + nb, len(monos) + nb)), term_idx)] = t
        for j in range(nb):
            full[1 + j, 1 + j] = 1.0
        beta = full @ self.params_
        cov = full @ (self.xtx_inv_ * self.s_**2) @ full.T
        names = [
            "Constant",
            *self.columns_[1 : 1 + nb],
            *[term_name(m, self.factor_names_) for m in monos[1:]],
        ]
        mono_cols = evaluate_terms(self.natural_, monos[1:])
        X = np.column_stack([np.ones(self.n_), self.X_[:, 1 : 1 + nb], mono_cols])
        return names, beta, cov, X

    def anova(self, kind: str = "adjusted") -> pd.DataFrame:
        """Analysis of variance.

        Parameters
        ----------
        kind : {"adjusted", "sequential"}
            Minitab's table with adjusted SS, or sequential SS by term group (R rsm order:
            Blocks, Linear, 2-Way Interaction, Square, ...).

        Returns
        -------
        pandas.DataFrame
            Adjusted: rows "Model", "Blocks", "Linear", terms, "Square", terms,
            "2-Way Interaction", terms, ..., "Error", "Lack-of-Fit", "Pure Error", "Total";
            columns "DF", "Adj SS", "Adj MS", "F-Value", "P-Value" (sequential: "Seq SS",
            "Seq MS"). Lack-of-fit rows appear when replicated points leave pure-error and
            lack-of-fit degrees of freedom. NaN marks the cells Minitab leaves blank.
        """
        self._check_fitted()
        if kind == "adjusted":
            return _anova.adjusted_table(self._anova_inputs())
        if kind == "sequential":
            return _anova.sequential_table(self._anova_inputs())
        raise ValueError(f"kind must be 'adjusted' or 'sequential', got {kind!r}")

    def summary(self) -> FitSummary:
        """Model summary: s, R-squared, adjusted and predicted R-squared, PRESS, n, df_resid."""
        self._check_fitted()
        h = self.leverage_
        if np.any(h > 1.0 - _config.LEVERAGE_ATOL):
            press = math.inf
        else:
            press = float(np.sum((self.residuals_ / (1.0 - h)) ** 2))
        sst = self.sst_
        r2 = 1.0 - self.ssr_ / sst if sst > 0 else 1.0
        r2_adj = 1.0 - (self.ssr_ / self.df_resid_) / (sst / (self.n_ - 1)) if sst > 0 else 1.0
        r2_pred = 1.0 - press / sst if sst > 0 else (1.0 if press == 0 else -math.inf)
        return FitSummary(
            s=self.s_,
            r2=float(r2),
            r2_adj=float(r2_adj),
            r2_pred=float(r2_pred),
            press=press,
            n=int(self.n_),
            df_resid=int(self.df_resid_),
        )

    def diagnostics(self) -> pd.DataFrame:
        """Per-run fits, residuals, standardized/deleted residuals, leverage, Cook's distance
        and Minitab's unusual-observation flags (see `surrogate._diagnostics.diagnostics`)."""
        from ._diagnostics import diagnostics

        return diagnostics(self)

    # ------------------------------------------------------------------ equation
    def equation(self, coded: bool = False, digits: int = 6) -> Equation:
        """The regression equation, term by term.

        Parameters
        ----------
        coded : bool
            Natural units (default, as seed 004 eqs 7-11) or coded units.
        digits : int
            Significant digits printed in the text.

        Returns
        -------
        Equation
            Coefficients by term and the printed text. With blocks, the equation is the
            average over blocks and `block_offsets` holds each block's offset.
        """
        self._check_fitted()
        nb = len(self.block_levels_) - 1 if self.block_levels_ else 0
        if coded:
            items = [("Constant", self.params_[0])]
            items += [(n, b) for n, b in zip(self.terms_, self.params_[1 + nb :], strict=True)]
        else:
            poly = _natural_polynomial(
                self.terms_exponents_, self.params_[1 + nb :], self.params_[0], self.factors_
            )
            zero = tuple([0] * len(self.factors_))
            items = [("Constant", poly[zero])]
            items += [
                (term_name(m, self.factor_names_), poly[m])
                for m in canonical_order([m for m in poly if m != zero])
            ]
        offsets = {}
        if nb:
            effects = list(self.params_[1 : 1 + nb])
            effects.append(-sum(effects))
            offsets = {lvl: float(e) for lvl, e in zip(self.block_levels_, effects, strict=True)}
        text = f"{self.transform_.label(self.response_)} = {_fmt(items[0][1], digits)}"
        for name, b in items[1:]:
            sign = "-" if b < 0 else "+"
            text += f" {sign} {_fmt(abs(b), digits)} {name}"
        if offsets:
            text += (
                "  (average over blocks; block offsets: "
                + ", ".join(f"{k}: {_fmt(v, digits)}" for k, v in offsets.items())
                + ")"
            )
        return Equation(
            response=self.response_,
            coefficients={k: float(v) for k, v in items},
            coded=coded,
            block_offsets=offsets,
            text=text,
        )

    # ------------------------------------------------------------------ prediction
    def _design_rows(self, X, *, warn: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Model-matrix rows and natural inputs (m, k) for prediction inputs."""
        natural, frame = _prediction_inputs(X, self.factor_names_)
        block_values = None
        if frame is not None and self.blocks_ is not None and self.blocks_ in frame.columns:
            block_values = frame[self.blocks_].astype(str).to_numpy()
        if warn:
            self._warn_out_of_range(natural)
        coded = np.column_stack([c.code(natural[:, i]) for i, c in enumerate(self.factors_)])
        parts = [np.ones((len(natural), 1))]
        nb = len(self.block_levels_) - 1 if self.block_levels_ else 0
        if nb:
            blk = np.zeros((len(natural), nb))
            if block_values is not None:
                unknown = sorted(set(block_values) - set(self.block_levels_))
                if unknown:
                    raise ValueError(f"block must be one of {self.block_levels_}, got {unknown}")
                last = self.block_levels_[-1]
                for j, level in enumerate(self.block_levels_[:-1]):
                    blk[:, j] = (block_values == level).astype(float) - (block_values == last)
            parts.append(blk)
        parts.append(evaluate_terms(coded, self.terms_exponents_))
        return np.column_stack(parts), natural

    def _warn_out_of_range(self, natural: np.ndarray) -> None:
        span = self.data_max_ - self.data_min_
        tol = 1e-9 * np.where(span > 0, span, 1.0)
        low = natural < self.data_min_ - tol
        high = natural > self.data_max_ + tol
        if low.any() or high.any():
            bad = [self.factor_names_[i] for i in np.where((low | high).any(axis=0))[0]]
            warnings.warn(
                f"prediction outside the fitted range of {bad}: the surface is an "
                "extrapolation there",
                OutOfRangeWarning,
                stacklevel=3,
            )

    def predict(self, X, interval: str | None = None, level: float = 0.95) -> Prediction:
        """Predicted response, optionally with confidence or prediction intervals.

        Parameters
        ----------
        X : pandas.DataFrame, mapping or (n, k) array
            Factor settings in natural units (columns named by factor, or in factor order).
            With blocks fitted, a block column selects the block; otherwise the prediction is
            the average over blocks.
        interval : {None, "confidence", "prediction"}
            No interval, an interval for the mean response, or for a new observation.
        level : float
            Coverage probability, 0 < level < 1.

        Returns
        -------
        Prediction
            ``mean`` (n,); ``lower``/``upper``/``std`` are None when `interval` is None.

        Warns
        -----
        OutOfRangeWarning
            When a setting lies outside the fitted range of a factor.
        """
        self._check_fitted()
        if interval not in INTERVALS:
            raise ValueError(
                f"interval must be None, 'confidence' or 'prediction', got {interval!r}"
            )
        rows, _ = self._design_rows(X)
        mean = rows @ self.params_
        back = self.transform_.inverse
        if interval is None:
            return Prediction(mean=back(mean))
        level = _validate.probability("level", level)
        var_mean = np.einsum("ij,jk,ik->i", rows, self.xtx_inv_, rows) * self.s_**2
        var = var_mean + (self.s_**2 if interval == "prediction" else 0.0)
        std = np.sqrt(np.clip(var, 0.0, None))
        tq = float(stats.t.ppf(0.5 + level / 2.0, self.df_resid_))
        if not self.transform_.active:
            return Prediction.symmetric(mean, std, tq, interval, level)
        ends = np.sort(np.column_stack([back(mean - tq * std), back(mean + tq * std)]), axis=1)
        return Prediction(
            mean=back(mean),
            lower=ends[:, 0],
            upper=ends[:, 1],
            interval=interval,
            level=float(level),
            std=std,
        )

    def _predict_coded(self, coded: np.ndarray) -> np.ndarray:
        """Mean response (average over blocks) at coded points (m, k)."""
        nb = len(self.block_levels_) - 1 if self.block_levels_ else 0
        cols = evaluate_terms(np.atleast_2d(coded), self.terms_exponents_)
        return self.transform_.inverse(self.params_[0] + cols @ self.params_[1 + nb :])

    # ------------------------------------------------------------------ reduction
    def reduce(self, alpha: float = 0.05, hierarchical: bool = True) -> ResponseSurface:
        """Backward elimination of terms with p > alpha.

        At each step the eligible term with the largest p-value is removed and the model is
        refitted; with `hierarchical`, a term is eligible only if no remaining term contains it
        (A stays while A*A or A*B stays). Blocks are never removed; the last term is kept.

        Parameters
        ----------
        alpha : float
            Significance level to keep a term, 0 < alpha < 1.
        hierarchical : bool
            Keep the model hierarchical.

        Returns
        -------
        ResponseSurface
            A new, fitted surface with the remaining terms (this one is unchanged).
        """
        self._check_fitted()
        alpha = _validate.probability("alpha", alpha)
        current = self
        while len(current.terms_exponents_) > 1:
            table = current.coefficients()
            terms = current.terms_exponents_
            eligible = [
                t for t in terms if not hierarchical or not any(is_subterm(t, o) for o in terms)
            ]
            pvals = {
                t: float(table.loc[term_name(t, current.factor_names_), "p"]) for t in eligible
            }
            worst = max(pvals, key=lambda t: pvals[t])
            if pvals[worst] <= alpha:
                break
            remaining = [term_name(t, current.factor_names_) for t in terms if t != worst]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PerfectFitWarning)
                current = self._refit(remaining)
        if current is self:
            current = self._refit(list(self.terms_))
        return current

    def _refit(self, terms: list[str]) -> ResponseSurface:
        """The same options (unit, transform with its lambda) and data, other terms."""
        lam = self.transform_.lam if self.transform_.kind == "boxcox" else None
        return ResponseSurface(
            terms, response_unit=self.response_unit, transform=self.transform, boxcox_lambda=lam
        ).fit(self.data_, self.response_, self.factors_, blocks=self.blocks_)

    # ------------------------------------------------------------------ canonical analysis
    def _second_order_parts(self) -> tuple[float, np.ndarray, np.ndarray]:
        """b0, b (k,), B (k, k) of the coded surface b0 + b'x + x'Bx (average over blocks)."""
        self._check_fitted()
        if any(degree(t) > 2 for t in self.terms_exponents_):
            high = [
                term_name(t, self.factor_names_) for t in self.terms_exponents_ if degree(t) > 2
            ]
            raise ValueError(f"model degree must be <= 2 for canonical analysis, got terms {high}")
        k = len(self.factors_)
        nb = len(self.block_levels_) - 1 if self.block_levels_ else 0
        b, B = np.zeros(k), np.zeros((k, k))
        for t, coef in zip(self.terms_exponents_, self.params_[1 + nb :], strict=True):
            idx = [i for i, p in enumerate(t) if p]
            if degree(t) == 1:
                b[idx[0]] = coef
            elif len(idx) == 1:
                B[idx[0], idx[0]] = coef
            else:
                B[idx[0], idx[1]] = B[idx[1], idx[0]] = coef / 2.0
        return float(self.params_[0]), b, B

    def _point_records(self, coded: np.ndarray) -> tuple[dict, dict]:
        natural = np.array([c.decode(v) for c, v in zip(self.factors_, coded, strict=True)])
        return (
            {n: float(v) for n, v in zip(self.factor_names_, coded, strict=True)},
            {n: float(v) for n, v in zip(self.factor_names_, natural, strict=True)},
        )

    def canonical(self, threshold: float | None = None) -> Canonical:
        """Canonical analysis of the second-order surface in coded units.

        Parameters
        ----------
        threshold : float, optional
            Eigenvalues with magnitude below this count as zero (a ridge). Default
            0.1 * max |eigenvalue|, as R's rsm.

        Returns
        -------
        Canonical
            Eigenvalues (decreasing), eigenvectors, nature ("maximum", "minimum", "saddle",
            "ridge"), and the stationary point computed from the eigenvalues above the
            threshold (for a ridge: the point of the ridge nearest the design centre).

        Raises
        ------
        ValueError
            If the model has no second-order terms or terms above degree 2.
        """
        b0, b, B = self._second_order_parts()
        if not np.any(B):
            raise ValueError(
                "model must have square or interaction terms for canonical "
                "analysis, got a first-order model; use steepest_ascent"
            )
        values, vectors = np.linalg.eigh(B)
        order = np.argsort(values)[::-1]
        values, vectors = values[order], vectors[:, order]
        if threshold is None:
            threshold = _config.RIDGE_THRESHOLD_FRACTION * float(np.max(np.abs(values)))
        threshold = _validate.non_negative("threshold", threshold)
        big = np.abs(values) > threshold
        if not big.all():
            nature = "ridge"
        elif np.all(values < 0):
            nature = "maximum"
        elif np.all(values > 0):
            nature = "minimum"
        else:
            nature = "saddle"
        vb = vectors[:, big]
        xs = -0.5 * vb @ ((vb.T @ b) / values[big])
        natural = np.array([c.decode(v) for c, v in zip(self.factors_, xs, strict=True)])
        predicted = float(self.transform_.inverse(b0 + b @ xs + xs @ B @ xs))
        return Canonical(
            eigenvalues=values,
            eigenvectors=vectors,
            factor_names=tuple(self.factor_names_),
            nature=nature,
            threshold=float(threshold),
            stationary_coded=xs,
            stationary_natural=natural,
            predicted=predicted,
        )

    def stationary_point(self, coded: bool = False) -> StationaryPoint:
        """Stationary point x_s = -B^-1 b / 2 of the second-order surface.

        Parameters
        ----------
        coded : bool
            Report `point` in coded (True) or natural (False) units; both are always included.

        Returns
        -------
        StationaryPoint

        Raises
        ------
        ValueError
            For models without second-order terms, or when B is singular (use canonical()
            for the ridge, or steepest_ascent()).
        """
        b0, b, B = self._second_order_parts()
        if not np.any(B):
            raise ValueError(
                "model must have square or interaction terms for a stationary "
                "point, got a first-order model; use steepest_ascent"
            )
        if np.linalg.cond(B) > 1.0 / _config.RANK_RTOL:
            raise ValueError(
                "second-order coefficient matrix B is singular (a ridge): the "
                "stationary point is not unique; use canonical() or "
                "steepest_ascent()"
            )
        xs = -0.5 * np.linalg.solve(B, b)
        coded_rec, natural_rec = self._point_records(xs)
        nature = self.canonical().nature
        natural = np.array(list(natural_rec.values()))
        span = self.data_max_ - self.data_min_
        tol = 1e-9 * np.where(span > 0, span, 1.0)
        inside = bool(
            np.all(natural >= self.data_min_ - tol) and np.all(natural <= self.data_max_ + tol)
        )
        return StationaryPoint(
            point=coded_rec if coded else natural_rec,
            coded_point=coded_rec,
            natural_point=natural_rec,
            predicted=float(self.transform_.inverse(b0 + b @ xs + xs @ B @ xs)),
            nature=nature,
            distance=float(np.linalg.norm(xs)),
            inside=inside,
        )

    def steepest_ascent(self, distances, descent: bool = False) -> SteepestPath:
        """Path of steepest ascent (or descent) from the design centre, in coded radius.

        First-order models follow the gradient direction b/|b|; second-order models use ridge
        analysis (Hoerl, Draper): at each radius r the point on the sphere |x| = r with the
        highest (lowest) predicted response.

        Parameters
        ----------
        distances : sequence of float
            Radii in coded units, >= 0.
        descent : bool
            Minimise instead of maximise.

        Returns
        -------
        SteepestPath
        """
        d = np.atleast_1d(np.asarray(distances, dtype=float))
        if np.any(d < 0) or not np.all(np.isfinite(d)):
            raise ValueError(f"distances must be finite and >= 0, got {d.tolist()}")
        b0, b, B = self._second_order_parts()
        sign = -1.0 if descent else 1.0
        points = []
        if not np.any(B):
            norm = np.linalg.norm(b)
            if norm == 0:
                raise ValueError("first-order coefficients are all zero: no ascent direction")
            points = [sign * r * b / norm for r in d]
            method = "steepest"
        else:
            method = "ridge"
            # maximise sign*(b'x + x'Bx) on |x| = r: x(mu) = -(sB - mu I)^-1 (s b) / 2, mu > lmax
            sb, sB = sign * b, sign * B
            lmax = float(np.max(np.linalg.eigvalsh(sB)))
            eye = np.eye(len(b))

            def x_of(mu):
                return -0.5 * np.linalg.solve(sB - mu * eye, sb)

            for r in d:
                if r == 0:
                    points.append(np.zeros(len(b)))
                    continue
                lo = lmax + 1e-12 * max(1.0, abs(lmax))
                hi = lmax + max(1.0, abs(lmax))
                while np.linalg.norm(x_of(hi)) > r:
                    hi = lmax + 2.0 * (hi - lmax)
                if np.linalg.norm(x_of(lo)) < r:
                    raise ValueError(
                        f"ridge analysis cannot reach radius {r}: the gradient has "
                        "no component along the top eigenvector (degenerate case)"
                    )
                mu = optimize.brentq(lambda m, r=r: np.linalg.norm(x_of(m)) - r, lo, hi, xtol=1e-14)
                points.append(x_of(mu))
        coded = np.array(points)
        natural = np.column_stack([c.decode(coded[:, i]) for i, c in enumerate(self.factors_)])
        frame = pd.DataFrame({"distance": d})
        for i, n in enumerate(self.factor_names_):
            frame[f"{n}_coded"] = coded[:, i]
        for i, n in enumerate(self.factor_names_):
            frame[n] = natural[:, i]
        frame["predicted"] = self._predict_coded(coded)
        return SteepestPath(frame=frame, method=method)

    # ------------------------------------------------------------------ inverse use
    def solve_for(self, factor: str, target: float, fixed: Mapping[str, float]) -> Solution:
        """Setting of one factor giving `target` response with the other factors fixed.

        Parameters
        ----------
        factor : str
            Factor to solve for; searched within its fitted range.
        target : float
            Wanted response.
        fixed : mapping of str to float
            Natural-unit settings of every other factor.

        Returns
        -------
        Solution
            All roots inside the fitted range, and the one nearest the range centre.

        Raises
        ------
        ValueError
            Unknown factor, missing fixed settings, or a target outside the response range
            reachable inside the fitted range (the message gives that range).
        """
        self._check_fitted()
        if factor not in self.factor_names_:
            raise ValueError(f"factor must be one of {self.factor_names_}, got {factor!r}")
        target = float(target)
        others = [n for n in self.factor_names_ if n != factor]
        missing = [n for n in others if n not in fixed]
        if missing:
            raise ValueError(f"fixed must give a value for {missing}")
        i = self.factor_names_.index(factor)
        lo, hi = float(self.data_min_[i]), float(self.data_max_[i])
        base = np.array([float(fixed[n]) if n != factor else 0.0 for n in self.factor_names_])

        back = self.transform_.inverse

        def f(v):
            x = base.copy()
            x[i] = v
            rows, _ = self._design_rows(x.reshape(1, -1), warn=False)
            return float(back(rows @ self.params_)[0]) - target

        grid = np.linspace(lo, hi, _config.SOLVE_GRID_INTERVALS + 1)
        x = np.tile(base, (len(grid), 1))
        x[:, i] = grid
        rows, _ = self._design_rows(x, warn=False)
        vals = back(rows @ self.params_) - target
        roots = []
        xtol = _config.SOLVE_XTOL_CODED * self.factors_[i].half_range
        for j in range(len(grid) - 1):
            if vals[j] == 0.0:
                roots.append(float(grid[j]))
            elif vals[j] * vals[j + 1] < 0.0:
                roots.append(float(optimize.brentq(f, grid[j], grid[j + 1], xtol=xtol)))
        if vals[-1] == 0.0:
            roots.append(float(grid[-1]))
        if not roots:
            ymin, ymax = float(vals.min() + target), float(vals.max() + target)
            fixed_text = ", ".join(f"{n}={float(fixed[n]):g}" for n in others)
            raise ValueError(
                f"target {self.response_} = {target:g} is unreachable with {factor} in "
                f"[{lo:g}, {hi:g}] ({fixed_text}): the predicted range there is "
                f"[{ymin:.6g}, {ymax:.6g}]"
            )
        centre = 0.5 * (lo + hi)
        value = min(roots, key=lambda r: abs(r - centre))
        return Solution(
            factor=factor,
            value=value,
            roots=tuple(roots),
            target=target,
            predicted=f(value) + target,
            fixed={n: float(fixed[n]) for n in others},
        )

    # ------------------------------------------------------------------ persistence/export
    def save(self, path) -> None:
        """Write the fitted model as versioned JSON (see `surrogate.runtime` for the format)."""
        from ._model_file import write_response_surface

        self._check_exportable("save")
        write_response_surface(self, path)

    @classmethod
    def load(cls, path) -> ResponseSurface:
        """Read a model written by `save`; refits from the stored data and checks the result.

        Raises
        ------
        ValueError
            If the file is not a screwdoe response-surface model of a known version, or the
            refitted coefficients disagree with the stored ones.
        """
        from ._model_file import read_response_surface

        return read_response_surface(path)

    def to_c(self, path, function_name: str | None = None) -> None:
        """Write a C99 source file with a function evaluating the surface (see _codegen)."""
        from ._codegen import write_c

        self._check_exportable("to_c")
        write_c(self, path, function_name=function_name)

    def to_structured_text(self, path, block_name: str | None = None) -> None:
        """Write an IEC 61131-3 Structured Text FUNCTION_BLOCK evaluating the surface."""
        from ._codegen import write_structured_text

        self._check_exportable("to_structured_text")
        write_structured_text(self, path, block_name=block_name)

    def _check_exportable(self, what: str) -> None:
        self._check_fitted()
        if self.transform_.active:
            raise ValueError(
                f"{what} needs transform 'none' (model files and generated code evaluate the "
                f"untransformed polynomial), got transform {self.transform!r} for "
                f"{self.response_}; fit without a transform to export"
            )

    def __repr__(self) -> str:
        return f"ResponseSurface(model={self.model!r})"


def _natural_key(text: str):
    try:
        return (0, float(text), text)
    except ValueError:
        return (1, 0.0, text)


def _ratio(b: float, s: float) -> float:
    if s > 0:
        return float(b / s)
    return 0.0 if b == 0 else math.copysign(math.inf, b)


def _vif(X: np.ndarray) -> np.ndarray:
    """VIF_j = (X'X)^-1_jj * sum (x_j - mean)^2 for the non-constant columns (constant: NaN)."""
    centred = X - X.mean(axis=0)
    out = np.full(X.shape[1], np.nan)
    try:
        inv = np.linalg.pinv(X.T @ X)
    except np.linalg.LinAlgError:  # pragma: no cover
        return out
    ss = np.sum(centred**2, axis=0)
    for j in range(1, X.shape[1]):
        out[j] = float(inv[j, j] * ss[j]) if ss[j] > 0 else math.inf
    return out


def _check_rank(X: np.ndarray, columns: Sequence[str]) -> None:
    """Raise naming the aliased terms when the model matrix is rank deficient."""
    sv = np.linalg.svd(X, compute_uv=False)
    if sv[-1] > _config.RANK_RTOL * sv[0]:
        return
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0] = 1.0
    Xs = X / scale
    kept: list[int] = []
    problems = []
    for j in range(X.shape[1]):
        if kept:
            coef, *_ = np.linalg.lstsq(Xs[:, kept], Xs[:, j], rcond=None)
            resid = np.linalg.norm(Xs[:, j] - Xs[:, kept] @ coef)
        else:
            coef, resid = np.zeros(0), np.linalg.norm(Xs[:, j])
        if resid <= _config.ALIAS_ATOL:
            partners = [
                columns[kept[m]] for m in range(len(kept)) if abs(coef[m]) > _config.ALIAS_ATOL
            ]
            problems.append(f"{columns[j]} with {' + '.join(partners) or 'zero'}")
        else:
            kept.append(j)
    raise ValueError(
        f"model terms must be estimable, got aliased terms (design matrix rank {len(kept)} < "
        f"{X.shape[1]} columns): {'; '.join(problems)}; drop those terms or use a design that "
        "separates them"
    )

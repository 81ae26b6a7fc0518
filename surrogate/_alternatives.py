"""Alternative surrogates with the ResponseSurface fit/predict contract, and their comparison.

`GaussianProcess` (scikit-learn, anisotropic kernel plus white noise, inputs normalised to
[0, 1] by the factor ranges), `RadialBasis` (scipy RBFInterpolator on coded inputs),
`PowerLaw` (y = a x^b by log-log least squares, as seed 000 fits mass flow and power against
batch time) and `compare` (cross-validated RMSE and R^2 of several models).
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

import screwdoe._validation as _validate

from ._coding import FactorCoding
from ._response_surface import (
    INTERVALS,
    OutOfRangeWarning,
    _as_frame,
    _numeric_column,
    _prediction_inputs,
)
from ._results import Prediction


class _Surrogate:
    """Shared input handling: factor coding, column checks, prediction inputs."""

    def _prepare(self, data, response: str, factors) -> tuple[np.ndarray, np.ndarray]:
        frame = _as_frame(data)
        codings = FactorCoding.list_from_any(factors)
        names = [c.name for c in codings]
        if len(set(names)) != len(names):
            raise ValueError(f"factors must have unique names, got {names}")
        y = _numeric_column(frame, response, "response")
        natural = np.column_stack([_numeric_column(frame, n, "factor") for n in names])
        self.factors_ = codings
        self.factor_names_ = names
        self.response_ = response
        self.data_min_ = natural.min(axis=0)
        self.data_max_ = natural.max(axis=0)
        self.n_ = len(y)
        self.data_ = pd.DataFrame(natural, columns=names).assign(**{response: y})
        return natural, y

    def _base_document(self, model_type: str, response_unit=None) -> dict:
        from ._model_file import FORMAT, VERSION

        return {
            "format": FORMAT,
            "version": VERSION,
            "model_type": model_type,
            "response": {"name": self.response_, "unit": response_unit},
            "factors": [
                {**c.to_dict(), "fitted_min": float(lo), "fitted_max": float(hi)}
                for c, lo, hi in zip(self.factors_, self.data_min_, self.data_max_, strict=True)
            ],
            "data": {
                "columns": list(self.data_.columns),
                "rows": self.data_.to_numpy(dtype=float).tolist(),
            },
        }

    @staticmethod
    def _read(path, model_type: str):
        from ._model_file import read_model_document, stored_factors

        doc = read_model_document(path, model_type)
        try:
            factors = stored_factors(doc)
            data = pd.DataFrame(doc["data"]["rows"], columns=doc["data"]["columns"])
            response = doc["response"]["name"]
        except (KeyError, TypeError) as exc:
            raise ValueError(
                f"model file {path} must contain the version-1 fields, missing {exc}"
            ) from None
        return doc, factors, data, response

    def _check_fitted(self):
        if not hasattr(self, "factors_"):
            raise ValueError(
                f"{type(self).__name__} must be fitted first: call fit(data, response, factors)"
            )

    def _inputs(self, X) -> np.ndarray:
        self._check_fitted()
        names = self.factor_names_
        natural, _ = _prediction_inputs(X, names)
        span = self.data_max_ - self.data_min_
        tol = 1e-9 * np.where(span > 0, span, 1.0)
        out = (natural < self.data_min_ - tol) | (natural > self.data_max_ + tol)
        if out.any():
            bad = [names[i] for i in np.where(out.any(axis=0))[0]]
            warnings.warn(
                f"prediction outside the fitted range of {bad}: an extrapolation",
                OutOfRangeWarning,
                stacklevel=3,
            )
        return natural

    def _coded(self, natural: np.ndarray) -> np.ndarray:
        return np.column_stack([c.code(natural[:, i]) for i, c in enumerate(self.factors_)])

    @staticmethod
    def _check_interval(interval, level):
        if interval not in INTERVALS:
            raise ValueError(
                f"interval must be None, 'confidence' or 'prediction', got {interval!r}"
            )
        if interval is not None:
            _validate.probability("level", level)


class GaussianProcess(_Surrogate):
    """Gaussian-process regression surrogate (scikit-learn).

    Kernel: constant * anisotropic RBF or Matern (one length scale per factor) + white noise,
    hyperparameters by maximum marginal likelihood with restarts; inputs are normalised to
    [0, 1] by the factor ranges and the response to zero mean and unit variance.

    Parameters
    ----------
    kernel : {"matern", "rbf"}
        Correlation family.
    nu : float
        Matern smoothness (0.5, 1.5, 2.5 or inf); ignored for "rbf".
    n_restarts : int
        Optimiser restarts from random hyperparameters.
    seed : int
        Seed of the restarts.
    """

    def __init__(
        self, kernel: str = "matern", *, nu: float = 2.5, n_restarts: int = 5, seed: int = 0
    ):
        self.kernel = kernel
        self.nu = nu
        self.n_restarts = n_restarts
        self.seed = seed

    def fit(self, data, response: str, factors, blocks: str | None = None):
        """Fit the GP; `blocks` is not supported (must be None).

        Returns
        -------
        GaussianProcess
            self, with `gp_` (the fitted sklearn regressor) and `noise_variance_` (response
            units squared) set.
        """
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

        if blocks is not None:
            raise ValueError(
                f"GaussianProcess blocks must be None (no block effects), got {blocks!r}"
            )
        if self.kernel not in ("matern", "rbf"):
            raise ValueError(f"kernel must be 'matern' or 'rbf', got {self.kernel!r}")
        natural, y = self._prepare(data, response, factors)
        k = natural.shape[1]
        scale = np.ones(k)
        if self.kernel == "rbf":
            corr = RBF(length_scale=scale, length_scale_bounds=(1e-2, 1e2))
        else:
            corr = Matern(length_scale=scale, length_scale_bounds=(1e-2, 1e2), nu=self.nu)
        kern = ConstantKernel(1.0, (1e-3, 1e3)) * corr + WhiteKernel(1e-2, (1e-10, 1e1))
        fixed = getattr(self, "_fixed_hyper", None)
        if fixed is not None:  # reloading a saved model: same hyperparameters, no optimiser
            if self.kernel == "rbf":
                corr = RBF(length_scale=fixed["length_scale"], length_scale_bounds="fixed")
            else:
                corr = Matern(
                    length_scale=fixed["length_scale"], length_scale_bounds="fixed", nu=self.nu
                )
            kern = ConstantKernel(fixed["constant"], "fixed") * corr + WhiteKernel(
                fixed["noise_level"], "fixed"
            )
        gp = GaussianProcessRegressor(
            kernel=kern,
            normalize_y=True,
            n_restarts_optimizer=self.n_restarts if fixed is None else 0,
            optimizer="fmin_l_bfgs_b" if fixed is None else None,
            random_state=self.seed,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(self._unit(natural), y)
        self.gp_ = gp
        # normalize_y scales y by its population std (1 when constant), so the fitted white
        # noise level is in units of that variance
        y_std = float(np.std(y)) or 1.0
        self.noise_variance_ = float(gp.kernel_.k2.noise_level * y_std**2)
        return self

    def _unit(self, natural):
        return (self._coded(natural) + 1.0) / 2.0

    def save(self, path) -> None:
        """Write a version-1 model file (model_type "gaussian_process").

        It holds the kernel hyperparameters, the normalised training inputs, the dual
        coefficients (so ``surrogate.runtime`` can evaluate the posterior mean with numpy) and
        the fitted runs (so `load` rebuilds the full model).
        """
        from ._model_file import write_document

        self._check_fitted()
        kern = self.gp_.kernel_
        y = self.data_[self.response_].to_numpy()
        doc = self._base_document("gaussian_process")
        doc.update({
            "options": {"kernel": self.kernel, "nu": float(self.nu),
                        "n_restarts": int(self.n_restarts), "seed": int(self.seed)},
            "kernel": {
                "family": self.kernel,
                "nu": None if self.kernel == "rbf" else float(self.nu),
                "constant": float(kern.k1.k1.constant_value),
                "length_scale": np.atleast_1d(kern.k1.k2.length_scale).astype(float).tolist(),
                "noise_level": float(kern.k2.noise_level),
            },
            "x_train": self.gp_.X_train_.tolist(),
            "alpha": np.ravel(self.gp_.alpha_).astype(float).tolist(),
            "y_mean": float(np.mean(y)),
            "y_std": float(np.std(y)) or 1.0,
            "noise_variance": self.noise_variance_,
        })  # fmt: skip
        write_document(doc, path)

    @classmethod
    def load(cls, path) -> GaussianProcess:
        """Rebuild a saved GP (stored hyperparameters, no re-optimisation) and check that it
        reproduces the stored dual coefficients."""
        doc, factors, data, response = cls._read(path, "gaussian_process")
        opts = doc.get("options", {})
        gp = cls(
            opts.get("kernel", "matern"),
            nu=opts.get("nu", 2.5),
            n_restarts=opts.get("n_restarts", 5),
            seed=opts.get("seed", 0),
        )
        gp._fixed_hyper = {k: doc["kernel"][k] for k in ("constant", "length_scale", "noise_level")}
        gp.fit(data, response, factors)
        del gp._fixed_hyper
        stored = np.asarray(doc["alpha"], dtype=float)
        if not np.allclose(
            np.ravel(gp.gp_.alpha_),
            stored,
            rtol=1e-6,
            atol=1e-9 * max(1.0, float(np.max(np.abs(stored)))),
        ):
            raise ValueError(
                f"model file {path} dual coefficients must match a refit of its "
                "stored data, got a mismatch (file edited or corrupted)"
            )
        return gp

    def predict(self, X, interval: str | None = None, level: float = 0.95) -> Prediction:
        """Posterior mean and, optionally, an interval.

        "confidence" uses the latent-function standard deviation, "prediction" adds the fitted
        white-noise variance; both use normal quantiles.
        """
        self._check_interval(interval, level)
        natural = self._inputs(X)
        mean, std = self.gp_.predict(self._unit(natural), return_std=True)
        mean = np.asarray(mean, dtype=float)
        if interval is None:
            return Prediction(mean=mean)
        total_var = np.asarray(std, dtype=float) ** 2
        var = (
            total_var
            if interval == "prediction"
            else np.clip(total_var - self.noise_variance_, 0.0, None)
        )
        sd = np.sqrt(var)
        z = float(stats.norm.ppf(0.5 + level / 2.0))
        return Prediction.symmetric(mean, sd, z, interval, level)

    def __repr__(self) -> str:
        return f"GaussianProcess(kernel={self.kernel!r})"


class RadialBasis(_Surrogate):
    """Radial-basis-function interpolant (scipy.interpolate.RBFInterpolator) on coded inputs.

    Parameters
    ----------
    kernel : str
        Any RBFInterpolator kernel ("thin_plate_spline", "cubic", "multiquadric", ...).
    smoothing : float
        0 interpolates the data; larger values smooth noisy responses.
    epsilon : float, optional
        Shape parameter (required by some kernels).
    degree : int, optional
        Degree of the polynomial tail (default from scipy for the kernel).
    """

    def __init__(
        self,
        kernel: str = "thin_plate_spline",
        *,
        smoothing: float = 0.0,
        epsilon: float | None = None,
        degree: int | None = None,
    ):
        self.kernel = kernel
        self.smoothing = smoothing
        self.epsilon = epsilon
        self.degree = degree

    def fit(self, data, response: str, factors, blocks: str | None = None):
        """Fit the interpolant; `blocks` is not supported (must be None)."""
        from scipy.interpolate import RBFInterpolator

        if blocks is not None:
            raise ValueError(f"RadialBasis blocks must be None, got {blocks!r}")
        _validate.non_negative("smoothing", self.smoothing)
        natural, y = self._prepare(data, response, factors)
        kwargs = {"kernel": self.kernel, "smoothing": self.smoothing}
        if self.epsilon is not None:
            kwargs["epsilon"] = self.epsilon
        if self.degree is not None:
            kwargs["degree"] = self.degree
        try:
            self.rbf_ = RBFInterpolator(self._coded(natural), y, **kwargs)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise ValueError(
                f"RadialBasis fit failed ({exc}); check for duplicate points with "
                "smoothing=0 (use smoothing > 0 for replicates)"
            ) from exc
        return self

    def predict(self, X, interval: str | None = None, level: float = 0.95) -> Prediction:
        """Interpolated response; RBF interpolants have no predictive distribution, so
        `interval` must be None (ValueError otherwise)."""
        self._check_interval(interval, level)
        if interval is not None:
            raise ValueError(
                "RadialBasis interval must be None (an interpolant has no "
                f"predictive distribution), got {interval!r}; use GaussianProcess"
            )
        natural = self._inputs(X)
        return Prediction(mean=np.asarray(self.rbf_(self._coded(natural)), dtype=float))

    def save(self, path) -> None:
        """Write a version-1 model file (model_type "radial_basis": options and fitted runs;
        `load` refits, which is deterministic). Not readable by the numpy-only runtime."""
        from ._model_file import write_document

        self._check_fitted()
        doc = self._base_document("radial_basis")
        doc["options"] = {
            "kernel": self.kernel,
            "smoothing": float(self.smoothing),
            "epsilon": self.epsilon,
            "degree": self.degree,
        }
        doc["check"] = {"predictions": self.predict(self.data_).mean.tolist()}
        write_document(doc, path)

    @classmethod
    def load(cls, path) -> RadialBasis:
        """Refit a saved RadialBasis from its stored runs and options, checking its
        predictions at the runs against the stored ones."""
        doc, factors, data, response = cls._read(path, "radial_basis")
        opts = doc.get("options", {})
        model = cls(
            opts.get("kernel", "thin_plate_spline"),
            smoothing=opts.get("smoothing", 0.0),
            epsilon=opts.get("epsilon"),
            degree=opts.get("degree"),
        ).fit(data, response, factors)
        stored = np.asarray(doc.get("check", {}).get("predictions", []), dtype=float)
        got = model.predict(data).mean
        if stored.shape != got.shape or not np.allclose(got, stored, rtol=1e-9, atol=1e-12):
            raise ValueError(
                f"model file {path} predictions must match a refit of its stored "
                "data, got a mismatch (file edited or corrupted)"
            )
        return model

    def __repr__(self) -> str:
        return f"RadialBasis(kernel={self.kernel!r})"


@dataclass(frozen=True)
class PowerLawSummary:
    """Fit statistics of y = a x^b.

    Attributes
    ----------
    a, b : float
        Coefficient and exponent.
    se_log_a, se_b : float
        Standard errors of ln a and b from the log-log regression.
    r2_adj_log : float
        Adjusted R^2 of the log-log regression.
    r2_adj : float
        Adjusted R^2 of the back-transformed fit in natural units.
    s_log : float
        Residual standard error in ln y.
    n : int
    """

    a: float
    b: float
    se_log_a: float
    se_b: float
    r2_adj_log: float
    r2_adj: float
    s_log: float
    n: int

    def to_dict(self) -> dict:
        """Plain dict."""
        return dict(self.__dict__)

    def to_frame(self) -> pd.DataFrame:
        """One-row DataFrame."""
        return pd.DataFrame([self.to_dict()])


class PowerLaw(_Surrogate):
    """Power law y = a x^b in one factor, by least squares on ln y = ln a + b ln x.

    Intervals are the log-space t intervals transformed back (intervals for the median).
    """

    def __init__(self, response_unit: str | None = None):
        self.response_unit = response_unit

    def fit(self, data, response: str, factors, blocks: str | None = None):
        """Fit; `factors` is one factor (or a one-element list); x and y must be > 0."""
        if blocks is not None:
            raise ValueError(f"PowerLaw blocks must be None, got {blocks!r}")
        natural, y = self._prepare(data, response, factors)
        if natural.shape[1] != 1:
            raise ValueError(
                f"PowerLaw factors must be exactly one factor, got {self.factor_names_}"
            )
        x = natural[:, 0]
        for name, v in ((self.factor_names_[0], x), (response, y)):
            if np.any(v <= 0):
                raise ValueError(
                    f"PowerLaw {name} must be > 0 for a log-log fit, got min {v.min():g}"
                )
        n = len(x)
        if n < 3 or np.ptp(x) == 0:
            raise ValueError(f"PowerLaw needs >= 3 runs at >= 2 distinct x, got {n} runs")
        lx, ly = np.log(x), np.log(y)
        X = np.column_stack([np.ones(n), lx])
        coef, *_ = np.linalg.lstsq(X, ly, rcond=None)
        resid = ly - X @ coef
        df = n - 2
        s2 = float(resid @ resid / df)
        xtx_inv = np.linalg.inv(X.T @ X)
        self.log_coef_ = coef
        self.xtx_inv_ = xtx_inv
        self.s_log_ = math.sqrt(s2)
        self.df_resid_ = df
        self.a_, self.b_ = float(math.exp(coef[0])), float(coef[1])
        sst_log = float(np.sum((ly - ly.mean()) ** 2))
        fitted = self.a_ * x**self.b_
        sse, sst = float(np.sum((y - fitted) ** 2)), float(np.sum((y - y.mean()) ** 2))
        self.summary_ = PowerLawSummary(
            a=self.a_,
            b=self.b_,
            se_log_a=float(math.sqrt(s2 * xtx_inv[0, 0])),
            se_b=float(math.sqrt(s2 * xtx_inv[1, 1])),
            r2_adj_log=float(1.0 - (resid @ resid / df) / (sst_log / (n - 1))),
            r2_adj=1.0 - (sse / df) / (sst / (n - 1)),
            s_log=self.s_log_,
            n=n,
        )
        return self

    def summary(self) -> PowerLawSummary:
        """Coefficients and adjusted R^2 (log space and natural units)."""
        self._check_fitted()
        return self.summary_

    def equation(self, digits: int = 4) -> str:
        """The fitted law as text, e.g. ``mass_flow = 0.646 * batch_time^-0.185``."""
        self._check_fitted()
        return (
            f"{self.response_} = {self.a_:.{digits}g} * "
            f"{self.factor_names_[0]}^{self.b_:.{digits}g}"
        )

    def predict(self, X, interval: str | None = None, level: float = 0.95) -> Prediction:
        """a x^b, with back-transformed log-space intervals when asked."""
        self._check_interval(interval, level)
        x = self._inputs(X)[:, 0]
        if np.any(x <= 0):
            raise ValueError(f"PowerLaw {self.factor_names_[0]} must be > 0, got {x.min():g}")
        mean = self.a_ * x**self.b_
        if interval is None:
            return Prediction(mean=mean)
        rows = np.column_stack([np.ones_like(x), np.log(x)])
        var = np.einsum("ij,jk,ik->i", rows, self.xtx_inv_, rows) * self.s_log_**2
        if interval == "prediction":
            var = var + self.s_log_**2
        sd = np.sqrt(var)
        tq = float(stats.t.ppf(0.5 + level / 2.0, self.df_resid_))
        log_mean = rows @ self.log_coef_
        return Prediction(
            mean=mean,
            lower=np.exp(log_mean - tq * sd),
            upper=np.exp(log_mean + tq * sd),
            interval=interval,
            level=float(level),
            std=sd,
        )

    def save(self, path) -> None:
        """Write a version-1 model file (model_type "power_law") readable by the runtime."""
        from ._model_file import write_document

        self._check_fitted()
        doc = self._base_document("power_law", self.response_unit)
        doc.update({"a": self.a_, "b": self.b_, "statistics": self.summary_.to_dict()})
        write_document(doc, path)

    @classmethod
    def load(cls, path) -> PowerLaw:
        """Refit a saved PowerLaw from its stored runs and check a and b."""
        doc, factors, data, response = cls._read(path, "power_law")
        model = cls(doc["response"].get("unit")).fit(data, response, factors)
        if not (
            np.isclose(model.a_, doc["a"], rtol=1e-10)
            and np.isclose(model.b_, doc["b"], rtol=1e-10, atol=1e-14)
        ):
            raise ValueError(
                f"model file {path} coefficients must match a refit of its stored "
                "data, got a mismatch (file edited or corrupted)"
            )
        return model

    def __repr__(self) -> str:
        return "PowerLaw()"


@dataclass(frozen=True)
class Comparison:
    """Cross-validated comparison of surrogates.

    Attributes
    ----------
    table : pandas.DataFrame
        Indexed by model name; columns ``cv_rmse`` (response units), ``cv_r2``
        (1 - sum of squared CV errors / total SS) and ``folds``.
    best : str
        Name of the model with the lowest CV RMSE.
    cv : str
        "loo" or "<k>-fold".
    predictions : pandas.DataFrame
        Out-of-fold prediction of every run by every model.
    """

    table: pd.DataFrame
    best: str
    cv: str
    predictions: pd.DataFrame

    def to_dict(self) -> dict:
        """Plain dict."""
        return {"table": self.table.to_dict(orient="index"), "best": self.best, "cv": self.cv}

    def to_frame(self) -> pd.DataFrame:
        """The comparison table."""
        return self.table.copy()


def compare(
    models, data, response: str, factors, cv: str | int = "loo", seed: int = 0
) -> Comparison:
    """Cross-validate several surrogates on the same runs.

    Parameters
    ----------
    models : mapping of str to model, or sequence of models
        Unfitted models with ``fit(data, response, factors)`` and ``predict(X).mean``; each fold
        fits a deep copy. A sequence is named by ``repr``.
    data : pandas.DataFrame
    response : str
    factors : sequence of screwdoe.doe.Factor or str
    cv : "loo" or int
        Leave-one-out or k-fold (k >= 2, shuffled with `seed`).
    seed : int
        Shuffle seed for k-fold.

    Returns
    -------
    Comparison

    Raises
    ------
    ValueError
        Bad `cv`, or a model failing on a fold (the message names model and fold).
    """
    frame = _as_frame(data).reset_index(drop=True)
    if isinstance(models, Mapping):
        named = dict(models)
    else:
        named = {}
        for m in models:
            name = repr(m)
            if name in named:
                name = f"{name}#{len(named)}"
            named[name] = m
    if not named:
        raise ValueError("models must contain at least one model, got none")
    y = _numeric_column(frame, response, "response")
    n = len(y)
    if cv == "loo":
        folds = [np.array([i]) for i in range(n)]
        cv_name = "loo"
    elif isinstance(cv, (int, np.integer)) and not isinstance(cv, bool) and 2 <= cv <= n:
        order = np.random.default_rng(seed).permutation(n)
        folds = [np.sort(f) for f in np.array_split(order, int(cv))]
        cv_name = f"{int(cv)}-fold"
    else:
        raise ValueError(f"cv must be 'loo' or an integer in [2, {n}], got {cv!r}")
    sst = float(np.sum((y - y.mean()) ** 2))
    rows, preds = {}, {}
    for name, model in named.items():
        out = np.empty(n)
        for j, test in enumerate(folds):
            train = np.setdiff1d(np.arange(n), test)
            fitted = copy.deepcopy(model)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", OutOfRangeWarning)
                    fitted.fit(frame.iloc[train], response, factors)
                    out[test] = fitted.predict(frame.iloc[test]).mean
            except ValueError as exc:
                raise ValueError(
                    f"model {name} failed on fold {j} (runs {test.tolist()}): {exc}"
                ) from exc
        err = y - out
        rows[name] = {
            "cv_rmse": float(np.sqrt(np.mean(err**2))),
            "cv_r2": float(1.0 - np.sum(err**2) / sst) if sst > 0 else math.nan,
            "folds": len(folds),
        }
        preds[name] = out
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "model"
    best = str(table["cv_rmse"].idxmin())
    return Comparison(table=table, best=best, cv=cv_name, predictions=pd.DataFrame(preds))

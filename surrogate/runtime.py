"""Numpy-only evaluation of exported surrogate models, for controllers and services.

``load(path).predict({"speed_rpm": 167.0, "pitch": 0.08})`` evaluates a model file written by
``ResponseSurface.save``, ``PowerLaw.save`` or ``GaussianProcess.save`` (posterior mean only)
without statsmodels, scikit-learn or scipy.
Inputs outside the fitted range warn (``OutOfRangeWarning``), or raise ``ValueError`` with
``strict=True``. A file written by ``screwdoe export --format json`` also carries the region the
design supports (the facets of the convex hull of the design runs, coded units), which
``outside_design`` checks.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT = "screwdoe-surrogate"
VERSION = 1


class OutOfRangeWarning(UserWarning):
    """An input lies outside the range the model was fitted on."""


@dataclass(frozen=True)
class RuntimeInterval:
    """Mean and interval at one point.

    Attributes
    ----------
    mean, lower, upper : float
        Prediction and interval bounds (response units).
    kind : {"confidence", "prediction"}
    level : float
    """

    mean: float
    lower: float
    upper: float
    kind: str
    level: float

    def to_dict(self) -> dict:
        """Plain dict."""
        return dict(self.__dict__)


class RuntimeModel:
    """A loaded model: scalar `predict` for control loops, `predict_many` for arrays.

    Parameters
    ----------
    document : dict
        Parsed model file (format version 1).
    strict : bool
        Raise instead of warning for inputs outside the fitted range.
    """

    def __init__(self, document: dict, *, strict: bool = False):
        if document.get("format") != FORMAT:
            raise ValueError(f"model format must be {FORMAT!r}, got {document.get('format')!r}")
        if document.get("version") != VERSION:
            raise ValueError(f"model version must be {VERSION}, got {document.get('version')!r}")
        self.model_type = document.get("model_type")
        if self.model_type not in ("response_surface", "power_law", "gaussian_process"):
            raise ValueError(
                "model_type must be 'response_surface', 'power_law' or 'gaussian_process' "
                f"(radial_basis needs screwdoe.surrogate.RadialBasis.load), got {self.model_type!r}"
            )
        self.strict = bool(strict)
        self.response = document["response"]["name"]
        self.response_unit = document["response"].get("unit")
        factors = document["factors"]
        self.factor_names = tuple(f["name"] for f in factors)
        self.bounds = {f["name"]: (float(f["fitted_min"]), float(f["fitted_max"])) for f in factors}
        if self.model_type == "response_surface":
            self._codes = tuple(
                (f["name"], float(f["centre"]), 1.0 / float(f["half_range"])) for f in factors
            )
            self._b0 = float(document["constant"])
            terms = []
            for t, coef in zip(document["terms"], document["coefficients"], strict=True):
                idx = []
                for i, p in enumerate(t["exponents"]):
                    idx.extend([i] * int(p))
                terms.append((float(coef), tuple(idx)))
            self._terms = tuple(terms)
            iv = document.get("intervals") or {}
            self._xtx_inv = np.asarray(iv.get("xtx_inv"), dtype=float) if iv else None
            self._s = float(iv["s"]) if iv else math.nan
            self._tq = {float(k): float(v) for k, v in iv.get("t_quantiles", {}).items()}
        elif self.model_type == "gaussian_process":
            self._codes = tuple(
                (f["name"], float(f["centre"]), 1.0 / float(f["half_range"])) for f in factors
            )
            kern = document["kernel"]
            nu = kern.get("nu")
            if kern["family"] == "rbf" or nu is None or math.isinf(float(nu)):
                self._corr = "rbf"
            elif float(nu) in (0.5, 1.5, 2.5):
                self._corr = float(nu)
            else:
                raise ValueError(
                    f"kernel nu must be 0.5, 1.5, 2.5 or inf for the runtime, got {nu}"
                )
            self._inv_ls = 1.0 / np.asarray(kern["length_scale"], dtype=float)
            self._x_train = np.asarray(document["x_train"], dtype=float) * self._inv_ls
            self._gp_weights = (
                float(document["y_std"])
                * float(kern["constant"])
                * np.asarray(document["alpha"], dtype=float)
            )
            self._y_mean = float(document["y_mean"])
        else:
            self._a = float(document["a"])
            self._b = float(document["b"])
        self._lo = tuple(self.bounds[n][0] for n in self.factor_names)
        self._hi = tuple(self.bounds[n][1] for n in self.factor_names)
        region = document.get("design_region")
        self._facets = None
        if region is not None:
            facets = np.asarray(region["facets"], dtype=float)
            if facets.ndim != 2 or facets.shape[1] != len(self.factor_names) + 1:
                raise ValueError(
                    f"design_region.facets must be an (f, {len(self.factor_names) + 1}) array, "
                    f"got shape {facets.shape}"
                )
            self._facets = facets
            self._hull_tolerance = float(region["tolerance"])

    def _outside(self, name: str, value: float, strict: bool) -> None:
        lo, hi = self.bounds[name]
        message = f"{name} must be within the fitted range [{lo:g}, {hi:g}], got {value:g}"
        if strict:
            raise ValueError(message)
        warnings.warn(
            message + "; the prediction is an extrapolation", OutOfRangeWarning, stacklevel=3
        )

    def _coded(self, x, strict: bool) -> list:
        coded = []
        for (name, centre, inv_half), lo, hi in zip(self._codes, self._lo, self._hi, strict=True):
            try:
                v = float(x[name])
            except KeyError:
                raise ValueError(f"inputs must include {name!r}, got {sorted(x)}") from None
            if not lo <= v <= hi:
                if not math.isfinite(v):
                    raise ValueError(f"{name} must be a finite number, got {v}")
                self._outside(name, v, strict)
            coded.append((v - centre) * inv_half)
        return coded

    def predict(self, x, strict: bool | None = None) -> float:
        """Predicted response at one point.

        Parameters
        ----------
        x : mapping of str to float
            Natural-unit value of every factor, by name.
        strict : bool, optional
            Override the model's `strict` setting for this call.

        Returns
        -------
        float
            Prediction (average over blocks), in the response's unit.

        Raises
        ------
        ValueError
            Missing factor, non-finite input, or (strict) input outside the fitted range.
        """
        strict = self.strict if strict is None else strict
        if self.model_type == "power_law":
            name = self.factor_names[0]
            v = float(x[name])
            if not self._lo[0] <= v <= self._hi[0]:
                self._outside(name, v, strict)
            return self._a * v**self._b
        c = self._coded(x, strict)
        if self.model_type == "gaussian_process":
            return self._gp_mean(c)
        y = self._b0
        for coef, idx in self._terms:
            term = coef
            for i in idx:
                term *= c[i]
            y += term
        return y

    def _gp_mean(self, coded: list) -> float:
        u = (np.asarray(coded) + 1.0) * 0.5 * self._inv_ls
        r2 = np.sum((self._x_train - u) ** 2, axis=1)
        if self._corr == "rbf":
            k = np.exp(-0.5 * r2)
        else:
            r = np.sqrt(r2)
            if self._corr == 0.5:
                k = np.exp(-r)
            elif self._corr == 1.5:
                k = (1.0 + math.sqrt(3.0) * r) * np.exp(-math.sqrt(3.0) * r)
            else:
                k = (1.0 + math.sqrt(5.0) * r + 5.0 / 3.0 * r2) * np.exp(-math.sqrt(5.0) * r)
        return self._y_mean + float(k @ self._gp_weights)

    def outside_design(self, x) -> bool:
        """Whether a point lies outside the region the design supports.

        Outside the fitted range, or inside it but outside the convex hull of the design runs
        (some facet ``n . c + e`` above the file's tolerance, c the coded inputs).

        Parameters
        ----------
        x : mapping of str to float
            Natural-unit value of every factor, by name.

        Returns
        -------
        bool

        Raises
        ------
        ValueError
            When the file holds no design region (a model file as ``fit`` writes it: export it
            with ``screwdoe export --format json``), or an input is missing or not finite.
        """
        if self._facets is None:
            raise ValueError(
                "outside_design needs a model file with a design_region "
                "(screwdoe export --format json), got none"
            )
        values = []
        for name in self.factor_names:
            try:
                v = float(x[name])
            except KeyError:
                raise ValueError(f"inputs must include {name!r}, got {sorted(x)}") from None
            if not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v}")
            values.append(v)
        if any(not lo <= v <= hi for v, lo, hi in zip(values, self._lo, self._hi, strict=True)):
            return True
        coded = np.array(
            [(v - c) * inv for v, (_, c, inv) in zip(values, self._codes, strict=True)]
        )
        return bool(
            np.any(self._facets[:, :-1] @ coded + self._facets[:, -1] > self._hull_tolerance)
        )

    def predict_many(self, X) -> np.ndarray:
        """Predictions for an (n, k) array of natural-unit inputs in `factor_names` order."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != len(self.factor_names):
            raise ValueError(f"inputs must have shape (n, {len(self.factor_names)}), got {X.shape}")
        return np.array([self.predict(dict(zip(self.factor_names, row, strict=True))) for row in X])

    def interval(
        self, x, kind: str = "prediction", level: float = 0.95, strict: bool | None = None
    ) -> RuntimeInterval:
        """Mean with a confidence or prediction interval at one point (response surfaces).

        `level` must be one of the levels stored in the file (0.80, 0.90, 0.95, 0.99).
        """
        if self.model_type != "response_surface" or self._xtx_inv is None:
            raise ValueError("interval needs a response-surface model file with interval data")
        if kind not in ("confidence", "prediction"):
            raise ValueError(f"kind must be 'confidence' or 'prediction', got {kind!r}")
        tq = self._tq.get(round(float(level), 2))
        if tq is None:
            raise ValueError(f"level must be one of {sorted(self._tq)}, got {level}")
        strict = self.strict if strict is None else strict
        c = self._coded(x, strict)
        row = [1.0]
        for _, idx in self._terms:
            term = 1.0
            for i in idx:
                term *= c[i]
            row.append(term)
        row = np.array(row)
        mean = float(
            self._b0 + sum(coef * r for (coef, _), r in zip(self._terms, row[1:], strict=True))
        )
        var = float(row @ self._xtx_inv @ row) * self._s**2
        if kind == "prediction":
            var += self._s**2
        half = tq * math.sqrt(max(var, 0.0))
        return RuntimeInterval(
            mean=mean, lower=mean - half, upper=mean + half, kind=kind, level=float(level)
        )


def load(path, *, strict: bool = False) -> RuntimeModel:
    """Load a model file for evaluation.

    Parameters
    ----------
    path : str or Path
        JSON file written by ``ResponseSurface.save`` / ``PowerLaw.save``.
    strict : bool
        Raise ValueError (instead of warning) for inputs outside the fitted range.

    Returns
    -------
    RuntimeModel

    Raises
    ------
    FileNotFoundError, ValueError
    """
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"model file {path} must be JSON, got a parse error: {exc}") from None
    return RuntimeModel(document, strict=strict)

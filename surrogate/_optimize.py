"""Multi-start desirability optimisation over a coded design region.

`optimize` finds the factor settings that maximise the composite desirability D of several
fitted response models (Derringer & Suich 1980; Minitab's response optimiser). The search
runs in coded units (coded = (x - centre) / half_range) inside a cube (|x_i| <= bound) or a
sphere (|x| <= bound), with factors held fixed and linear inequalities on natural values.

Search: the design centre plus a scrambled Sobol set of starts (uniform in the ball for the
sphere). Starts where some goal fails (d = 0) first climb a smoothed objective, a log-D whose
d = 0 plateau is replaced by a slope towards the acceptable range, so they are pulled towards
feasibility instead of stalling (phase 1, SLSQP, stopped once every d > 0). From every
distinct start that meets all goals, SLSQP then maximises the exact log-D written as a smooth
epigraph problem (max sum r_i t_i subject to t_i <= each branch of log d_i), which turns the
kinks of the desirability functions (at a target, at full desirability) into constraints and
converges like SQP on a smooth problem (phase 2). Every result is scored with the exact D,
distinct optima are kept, and when D = 0 everywhere the closest miss is reported.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

import screwdoe._validation as _validate

from ._desirability import Goal, Maximize, Minimize, Target, composite_desirability

__all__ = ["optimize", "Optimum", "Candidate", "LinearConstraint", "InfeasibleGoalsWarning"]

Region = Literal["cube", "sphere"]
_REGIONS = ("cube", "sphere")

# --- numerics of the search (one place, each value with its reason) ------------------------
# Floor added to d inside the logarithm: keeps log(d) finite on the d = 0 plateau while
# leaving log(d + floor) within 1e-6 (relative) of log(d) for every d above 1e-4.
_LOG_FLOOR = 1e-10
# Slope of the smoothed objective per unit of normalised shortfall (shortfall / (high - low))
# where a goal fails: any positive value gives the pull towards feasibility; 1 keeps it on the
# scale of the log-desirabilities so it never dominates once every goal is met.
_SHORTFALL_SLOPE = 1.0
# Central-difference step, coded units, for the gradients given to SLSQP: near the cube root
# of machine epsilon, the optimum step for central differences of smooth models.
_FD_STEP = 6e-6
# Phase 1 (smoothed objective) only has to reach the basin where every d > 0: a loose
# tolerance and a short iteration cap, since the kinks of d stall it near the optimum anyway.
_SMOOTH_FTOL = 1e-8
_SMOOTH_MAXITER = 60
# Phase 2 (exact log-D as a smooth epigraph problem) converges like SQP on smooth problems;
# 1e-12 on log D is far below any reportable digit of D.
_EXACT_FTOL = 1e-12
_EXACT_MAXITER = 100
# Below this argument the log in the epigraph constraints continues linearly (C1), so trial
# steps of SLSQP into d = 0 stay finite; and t_i >= _T_MIN bounds each log d_i (d >= 1e-13).
_SAFE_LOG_MIN = 1e-12
_T_MIN = -30.0
# Two refined points closer than this (coded, Euclidean) are the same local optimum.
_DISTINCT_DISTANCE = 0.02
# Optima whose D differ by less than this are ties; the one nearer the design centre wins
# (lowest prediction variance), which makes the answer on a D = 1 plateau deterministic.
_D_TIE = 1e-9
# Feasibility tolerance for the region and linear constraints (coded units / natural rhs).
_FEASIBILITY_TOL = 1e-7


class InfeasibleGoalsWarning(UserWarning):
    """The goals cannot all be met (D = 0 everywhere the search went)."""


@dataclass(frozen=True)
class LinearConstraint:
    """A linear inequality on natural factor values: ``sum(coef * x) <op> rhs``.

    Parameters
    ----------
    coefficients : mapping of factor name -> float
        Coefficients of the natural (uncoded) factor values.
    op : {"<=", ">="}
        Direction of the inequality.
    rhs : float
        Right-hand side, in the units the coefficients imply.

    Raises
    ------
    ValueError
        When there are no coefficients, a coefficient or rhs is not finite, or `op` is not
        "<=" or ">=".

    Examples
    --------
    ``LinearConstraint({"speed_rpm": 1.0, "pitch": -2.0}, "<=", 100.0)`` keeps
    speed_rpm - 2 pitch <= 100.
    """

    coefficients: Mapping[str, float]
    op: Literal["<=", ">="]
    rhs: float

    def __post_init__(self):
        if not isinstance(self.coefficients, Mapping) or not self.coefficients:
            raise ValueError(
                "constraint coefficients must be a non-empty mapping of factor name -> "
                f"coefficient, got {self.coefficients!r}"
            )
        coefs = {}
        for name, value in self.coefficients.items():
            coefs[str(name)] = _validate.finite(f"constraint coefficient of {name}", float(value))
        object.__setattr__(self, "coefficients", coefs)
        if self.op not in ("<=", ">="):
            raise ValueError(f"constraint op must be '<=' or '>=', got {self.op!r}")
        object.__setattr__(self, "rhs", _validate.finite("constraint rhs", float(self.rhs)))

    def slack(self, natural: Mapping[str, float]) -> float:
        """rhs - lhs for "<=" (lhs - rhs for ">="): >= 0 when the constraint holds."""
        lhs = sum(c * float(natural[name]) for name, c in self.coefficients.items())
        return self.rhs - lhs if self.op == "<=" else lhs - self.rhs

    def describe(self) -> str:
        """The inequality as text, e.g. ``speed_rpm - 2*pitch <= 100``."""
        text = ""
        for name, c in self.coefficients.items():
            term = name if abs(c) == 1.0 else f"{abs(c):g}*{name}"
            if not text:
                text = f"-{term}" if c < 0 else term
            else:
                text += f" {'-' if c < 0 else '+'} {term}"
        return f"{text} {self.op} {self.rhs:g}"

    def to_dict(self) -> dict:
        """The constraint as a plain dict."""
        return {"coefficients": dict(self.coefficients), "op": self.op, "rhs": self.rhs}


@dataclass(frozen=True)
class _Coding:
    name: str
    centre: float
    half_range: float
    unit: str | None

    def decode(self, z):
        return self.centre + self.half_range * np.asarray(z, dtype=float)

    def code(self, x):
        return (np.asarray(x, dtype=float) - self.centre) / self.half_range


def _coding(factor) -> _Coding:
    if isinstance(factor, str):
        return _Coding(factor, 0.0, 1.0, None)
    try:
        name, low, high = factor.name, float(factor.low), float(factor.high)
    except AttributeError:
        raise ValueError(
            f"factors must be doe.Factor objects (name, low, high) or column names, got {factor!r}"
        ) from None
    if not (math.isfinite(low) and math.isfinite(high)) or not high > low:
        raise ValueError(f"factor {name} high must be > low ({low!r}), got {high!r}")
    return _Coding(str(name), 0.5 * (low + high), 0.5 * (high - low), getattr(factor, "unit", None))


def _as_array(out, n: int, name: str) -> np.ndarray:
    if isinstance(out, (np.ndarray, pd.Series, pd.DataFrame, list, tuple, float, int)):
        arr = np.asarray(out, dtype=float)
    elif hasattr(out, "mean"):
        arr = np.asarray(out.mean, dtype=float)
    else:
        arr = np.asarray(out, dtype=float)
    arr = arr.reshape(-1) if arr.size == n else arr
    if arr.shape != (n,):
        raise ValueError(
            f"model {name} must return one prediction per row ({n}), got shape {arr.shape}"
        )
    return arr


class _Model:
    """Adapter: fitted surrogate with predict(DataFrame), or a callable on a DataFrame."""

    def __init__(self, name: str, model):
        if not (hasattr(model, "predict") or callable(model)):
            raise ValueError(
                f"model {name} must have predict(DataFrame) or be callable, got {type(model)}"
            )
        self.name = name
        self.model = model

    def mean(self, X: pd.DataFrame, *, quiet: bool = True) -> np.ndarray:
        # The search probes the region's edge with finite-difference steps: warnings such as
        # "outside the fitted range" would fire there by the thousand. They stay silenced
        # during the search and are left on for the reported optimum (`interval`).
        with warnings.catch_warnings():
            if quiet:
                warnings.simplefilter("ignore")
            if hasattr(self.model, "predict"):
                out = self.model.predict(X)
            else:
                out = self.model(X)
        return _as_array(out, len(X), self.name)

    def interval(self, X: pd.DataFrame, level: float):
        """(mean, lower, upper) with the prediction interval, NaN bounds when unavailable."""
        mean = self.mean(X, quiet=False)
        nan = np.full(len(X), np.nan)
        if not hasattr(self.model, "predict"):
            return mean, nan, nan
        try:
            out = self.model.predict(X, interval="prediction", level=level)
        except TypeError:
            return mean, nan, nan
        lower = getattr(out, "lower", None)
        upper = getattr(out, "upper", None)
        if lower is None or upper is None:
            return mean, nan, nan
        return (
            _as_array(getattr(out, "mean", mean), len(X), self.name),
            _as_array(lower, len(X), self.name),
            _as_array(upper, len(X), self.name),
        )


@dataclass(frozen=True)
class _Evaluation:
    coded: np.ndarray  # (m, k) all factors
    y: dict  # response -> (m,)
    d: dict  # response -> (m,)
    D: np.ndarray  # (m,)
    smooth: np.ndarray  # (m,)
    shortfall: np.ndarray  # (m,) importance-weighted mean of shortfall / (high - low)


class _Problem:
    """The optimisation problem in the free coded coordinates."""

    def __init__(self, models, goals, factors, region, bound, fixed, constraints):
        self.goals = dict(goals)
        self.models = [_Model(name, models[name]) for name in self.goals]
        self.codings = [_coding(f) for f in factors]
        self.names = [c.name for c in self.codings]
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"factors must have distinct names, got {self.names}")
        self.region = region
        self.bound = bound
        index = {name: i for i, name in enumerate(self.names)}
        self.fixed_natural = {}
        self.fixed_coded = {}
        for name, value in (fixed or {}).items():
            if name not in index:
                raise ValueError(f"fixed factor must be one of {self.names}, got {name!r}")
            value = _validate.finite(f"fixed {name}", float(value))
            coding = self.codings[index[name]]
            self.fixed_natural[name] = value
            self.fixed_coded[name] = float(coding.code(value))
        self.free = [i for i, name in enumerate(self.names) if name not in self.fixed_coded]
        fixed_sq = sum(z * z for z in self.fixed_coded.values())
        for name, z in self.fixed_coded.items():
            if region == "cube" and abs(z) > bound * (1 + 1e-12):
                coding = self.codings[index[name]]
                lo, hi = coding.decode(-bound), coding.decode(bound)
                raise ValueError(
                    f"fixed {name} must lie inside the cube region [{lo:g}, {hi:g}] "
                    f"(coded +-{bound:g}), got {self.fixed_natural[name]:g} (coded {z:.4g})"
                )
        if region == "sphere" and fixed_sq > bound * bound * (1 + 1e-12):
            raise ValueError(
                f"fixed factors must lie inside the sphere region (coded radius {bound:g}), "
                f"got coded radius {math.sqrt(fixed_sq):.4g}"
            )
        self.free_radius_sq = bound * bound - fixed_sq
        self.constraints = tuple(constraints)
        # Linear constraints in free coded coordinates: A z <= b.
        rows, rhs = [], []
        for con in self.constraints:
            unknown = [n for n in con.coefficients if n not in index]
            if unknown:
                raise ValueError(
                    f"constraint factors must be among {self.names}, got {unknown} in "
                    f"'{con.describe()}'"
                )
            sign = 1.0 if con.op == "<=" else -1.0
            row = np.zeros(len(self.free))
            b = sign * con.rhs
            for name, c in con.coefficients.items():
                coding = self.codings[index[name]]
                b -= sign * c * coding.centre
                if name in self.fixed_coded:
                    b -= sign * c * coding.half_range * self.fixed_coded[name]
                else:
                    row[self.free.index(index[name])] = sign * c * coding.half_range
            rows.append(row)
            rhs.append(b)
        self.A = np.array(rows).reshape(len(rows), len(self.free))
        self.b = np.array(rhs, dtype=float)
        self.importance_total = sum(g.importance for g in self.goals.values())
        self.n_evaluations = 0

    # -- coordinates -------------------------------------------------------------------------
    def full_coded(self, Z: np.ndarray) -> np.ndarray:
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        full = np.zeros((Z.shape[0], len(self.names)))
        for i, name in enumerate(self.names):
            if name in self.fixed_coded:
                full[:, i] = self.fixed_coded[name]
        full[:, self.free] = Z
        return full

    def natural_frame(self, full: np.ndarray) -> pd.DataFrame:
        centre = np.array([c.centre for c in self.codings])
        half = np.array([c.half_range for c in self.codings])
        # one float block: far cheaper than a dict of columns, and it is built per SLSQP step
        return pd.DataFrame(centre + half * full, columns=self.names, copy=False)

    def feasible(self, Z: np.ndarray, tol: float = _FEASIBILITY_TOL) -> np.ndarray:
        Z = np.atleast_2d(Z)
        if self.region == "cube":
            ok = np.all(np.abs(Z) <= self.bound + tol, axis=1)
        else:
            ok = np.sum(Z * Z, axis=1) <= self.free_radius_sq + tol
        if len(self.b):
            ok &= np.all(Z @ self.A.T <= self.b + tol * (1.0 + np.abs(self.b)), axis=1)
        return ok

    # -- objective ---------------------------------------------------------------------------
    def evaluate(self, Z: np.ndarray) -> _Evaluation:
        full = self.full_coded(Z)
        X = self.natural_frame(full)
        self.n_evaluations += len(X)
        ys, ds = {}, {}
        smooth = np.zeros(len(X))
        total_miss = np.zeros(len(X))
        for model in self.models:
            goal = self.goals[model.name]
            y = model.mean(X)
            if not np.all(np.isfinite(y)):
                raise ValueError(
                    f"model {model.name} predicted a non-finite value; check the model and "
                    "the factor ranges"
                )
            d = goal(y)
            ys[model.name], ds[model.name] = y, d
            miss = goal.shortfall(y) / goal.span
            smooth += goal.importance * (np.log(d + _LOG_FLOOR) - _SHORTFALL_SLOPE * miss)
            total_miss += goal.importance * miss
        D = composite_desirability(ds, self.goals)
        return _Evaluation(
            full,
            ys,
            ds,
            np.atleast_1d(D),
            smooth / self.importance_total,
            total_miss / self.importance_total,
        )

    def values_and_jacobian(self, z: np.ndarray):
        """Predicted means (k,) at z and their central-difference Jacobian (k, p)."""
        p = len(z)
        h = _FD_STEP * max(1.0, self.bound)
        steps = np.vstack([z, z + h * np.eye(p), z - h * np.eye(p)])
        full = self.full_coded(steps)
        X = self.natural_frame(full)
        self.n_evaluations += len(X)
        Y = np.array([model.mean(X) for model in self.models])
        return Y[:, 0], (Y[:, 1 : p + 1] - Y[:, p + 1 :]) / (2.0 * h)

    def value_and_gradient(self, z: np.ndarray):
        p = len(z)
        h = _FD_STEP * max(1.0, self.bound)
        steps = np.vstack([z, z + h * np.eye(p), z - h * np.eye(p)])
        f = -self.evaluate(steps).smooth
        grad = (f[1 : p + 1] - f[p + 1 :]) / (2.0 * h)
        return float(f[0]), grad


@dataclass(frozen=True, eq=False)
class Candidate:
    """One distinct local optimum of the desirability search.

    Attributes
    ----------
    coded, natural : pandas.Series
        Settings of every factor (fixed ones included), coded and natural units.
    desirability : float
        Exact composite desirability D at the settings.
    individual : pandas.Series
        Individual desirability d of each response.
    predicted : pandas.Series
        Predicted mean of each response.
    """

    coded: pd.Series
    natural: pd.Series
    desirability: float
    individual: pd.Series
    predicted: pd.Series

    def to_dict(self) -> dict:
        """Plain-Python form (JSON-ready)."""
        return {
            "coded": _series_dict(self.coded),
            "natural": _series_dict(self.natural),
            "desirability": float(self.desirability),
            "individual": _series_dict(self.individual),
            "predicted": _series_dict(self.predicted),
        }


def _series_dict(series: pd.Series) -> dict:
    return {str(k): (None if pd.isna(v) else float(v)) for k, v in series.items()}


@dataclass(frozen=True, eq=False)
class Optimum:
    """Result of `optimize`: the best settings, their desirabilities and predictions.

    Attributes
    ----------
    coded, natural : pandas.Series
        Best settings of every factor (fixed factors included), indexed by factor name.
    desirability : float
        Exact composite desirability D there (0 when the goals cannot all be met).
    individual : pandas.Series
        Individual desirability d per response.
    predictions : pandas.DataFrame
        Indexed by response; columns ``mean``, ``lower``, ``upper`` (the prediction
        interval at `level`; NaN when the model gives no interval).
    alternatives : tuple of Candidate
        Up to `top` distinct local optima, best first (the first is this optimum).
    feasible : bool
        False when D = 0 everywhere the search went; the settings are then the closest
        miss and `misses` says which goals fail by how much.
    misses : pandas.DataFrame
        Indexed by failing response; columns ``predicted``, ``limit``, ``shortfall``
        (response units). Empty when feasible.
    message : str
        One-line summary ("D = 0.94 at ..." or "no feasible point: ...").
    goals : dict
        The goals used, by response.
    region : str
        "cube" or "sphere".
    bound : float
        Coded half-width of the cube or radius of the sphere.
    fixed : dict
        Factors held fixed, natural values.
    constraints : tuple of LinearConstraint
        The linear constraints respected.
    level : float
        Confidence level of the prediction intervals.
    n_starts : int
        Local searches run.
    n_evaluations : int
        Model evaluations (rows predicted) spent.
    """

    coded: pd.Series
    natural: pd.Series
    desirability: float
    individual: pd.Series
    predictions: pd.DataFrame
    alternatives: tuple
    feasible: bool
    misses: pd.DataFrame
    message: str
    goals: dict
    region: str
    bound: float
    fixed: dict
    constraints: tuple
    level: float
    n_starts: int
    n_evaluations: int
    _problem: _Problem = field(repr=False)

    def to_dict(self) -> dict:
        """Plain-Python form (JSON-ready: NaN becomes None)."""

        def clean(v):
            return None if pd.isna(v) else float(v)

        return {
            "feasible": bool(self.feasible),
            "message": self.message,
            "desirability": float(self.desirability),
            "coded": _series_dict(self.coded),
            "natural": _series_dict(self.natural),
            "individual": _series_dict(self.individual),
            "predictions": {
                str(r): {c: clean(self.predictions.loc[r, c]) for c in self.predictions.columns}
                for r in self.predictions.index
            },
            "misses": {
                str(r): {c: clean(self.misses.loc[r, c]) for c in self.misses.columns}
                for r in self.misses.index
            },
            "goals": {name: goal.to_dict() for name, goal in self.goals.items()},
            "region": self.region,
            "bound": float(self.bound),
            "fixed": {k: float(v) for k, v in self.fixed.items()},
            "constraints": [c.to_dict() for c in self.constraints],
            "level": float(self.level),
            "alternatives": [c.to_dict() for c in self.alternatives],
            "n_starts": int(self.n_starts),
            "n_evaluations": int(self.n_evaluations),
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per response: goal, predicted mean, interval and d."""
        frame = self.predictions.copy()
        frame.insert(0, "goal", [self.goals[r].describe() for r in frame.index])
        frame["d"] = self.individual.reindex(frame.index)
        return frame

    def trace(self, factor: str, *, points: int = 101) -> pd.DataFrame:
        """D and every predicted response as one factor sweeps its coded range.

        The other factors stay at the optimum (fixed factors at their fixed values).

        Parameters
        ----------
        factor : str
            A free (not fixed) factor.
        points : int, default 101
            Number of settings from coded -bound to +bound.

        Returns
        -------
        pandas.DataFrame
            ``points`` rows; columns ``coded``, ``natural``, ``D``, one per response (the
            predicted mean) and ``feasible`` (inside the region and the constraints).

        Raises
        ------
        ValueError
            When `factor` is not a free factor, or points < 2.
        """
        problem = self._problem
        free_names = [problem.names[i] for i in problem.free]
        if factor not in free_names:
            raise ValueError(f"factor must be one of the free factors {free_names}, got {factor!r}")
        if int(points) != points or points < 2:
            raise ValueError(f"points must be an integer >= 2, got {points!r}")
        j = free_names.index(factor)
        grid = np.linspace(-self.bound, self.bound, int(points))
        Z = np.repeat(self.coded[free_names].to_numpy(dtype=float)[None, :], len(grid), axis=0)
        Z[:, j] = grid
        ev = problem.evaluate(Z)
        coding = problem.codings[problem.names.index(factor)]
        frame = pd.DataFrame({"coded": grid, "natural": coding.decode(grid), "D": ev.D})
        for response in self.goals:
            frame[response] = ev.y[response]
        frame["feasible"] = problem.feasible(Z)
        return frame

    def plot(self, path, *, points: int = 101, dpi: int = 120):
        """Minitab-style optimisation plot, written to `path`.

        One column per free factor and one row for the composite D plus one per response:
        each panel traces D (or the response) as that factor sweeps its coded range
        [-bound, bound] with the others held at the optimum (see `trace`); the optimum is
        marked by a red vertical line and the predicted value by a dashed horizontal line.
        Stretches that leave the region or break a constraint are drawn dotted.

        Parameters
        ----------
        path : str or path-like
            Output image file (format from the suffix, e.g. .png or .pdf).
        points : int, default 101
            Trace resolution per factor.
        dpi : int, default 120
            Resolution of raster output.

        Returns
        -------
        pathlib.Path
            The written file.

        Raises
        ------
        ValueError
            When every factor is fixed (nothing to trace).
        """
        import pathlib

        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        from ._plots import display_name

        problem = self._problem
        free_names = [problem.names[i] for i in problem.free]
        if not free_names:
            raise ValueError("plot needs at least one free factor, got all factors fixed")
        responses = list(self.goals)
        nrows, ncols = 1 + len(responses), len(free_names)
        fig, axes = plt.subplots(
            nrows,
            ncols,
            figsize=(1.8 + 2.4 * ncols, 0.9 + 1.7 * nrows),
            squeeze=False,
            sharey="row",
        )
        for j, name in enumerate(free_names):
            frame = self.trace(name, points=points)
            ok = frame["feasible"].to_numpy()
            x = frame["natural"].to_numpy()
            unit = problem.codings[problem.names.index(name)].unit
            rows = [("D", self.desirability)] + [
                (r, self.predictions.loc[r, "mean"]) for r in responses
            ]
            for i, (label, current) in enumerate(rows):
                ax = axes[i, j]
                values = frame[label].to_numpy()
                ax.plot(x, np.where(ok, values, np.nan), color="tab:blue", lw=1.4)
                ax.plot(x, np.where(ok, np.nan, values), color="tab:blue", lw=1.0, ls=":")
                ax.axvline(self.natural[name], color="tab:red", lw=1.2)
                ax.axhline(current, color="tab:blue", lw=0.8, ls="--")
                ax.tick_params(labelsize=7)
                if i == 0:
                    suffix = f" [{unit}]" if unit else ""
                    ax.set_title(
                        f"{display_name(name, unit)}{suffix}\ncur {self.natural[name]:.4g}",
                        fontsize=8,
                        color="tab:red",
                    )
                if j == 0:
                    if label == "D":
                        text = f"Composite\nD = {self.desirability:.4f}"
                    else:
                        fitted = problem.models[i - 1].model
                        unit_y = getattr(fitted, "response_unit", None)
                        text = (
                            f"{display_name(label, unit_y)}"
                            + (f" [{unit_y}]" if unit_y else "")
                            + f"\ny = {current:.4g}\nd = {self.individual[label]:.4f}"
                        )
                    ax.set_ylabel(text, fontsize=8, rotation=0, ha="right", va="center")
        status = "optimum" if self.feasible else "no feasible point: closest miss"
        fig.suptitle(
            f"Desirability optimisation ({self.region}, bound {self.bound:g}): {status}",
            fontsize=9,
        )
        fig.tight_layout()
        path = pathlib.Path(path)
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        return path


def _normalise_constraints(constraints) -> list[LinearConstraint]:
    out = []
    for con in constraints or ():
        if isinstance(con, LinearConstraint):
            out.append(con)
        elif isinstance(con, Sequence) and not isinstance(con, str) and len(con) == 3:
            out.append(LinearConstraint(con[0], con[1], con[2]))
        else:
            raise ValueError(
                "constraints must be LinearConstraint objects or (coefficients, op, rhs) "
                f"tuples, got {con!r}"
            )
    return out


def _starts(problem: _Problem, n_starts: int, seed) -> np.ndarray:
    from scipy.stats import qmc

    p = len(problem.free)
    centre = np.zeros((1, p))
    if n_starts <= 1:
        return centre
    m = max(1, math.ceil(math.log2(n_starts)))
    if problem.region == "cube":
        u = qmc.Sobol(d=p, scramble=True, seed=seed).random_base2(m)[: n_starts - 1]
        Z = problem.bound * (2.0 * u - 1.0)
    else:
        # Uniform in the ball: a direction from normal quantiles of p Sobol coordinates and
        # a radius r = R * u**(1/p) from one more.
        from scipy.special import ndtri

        u = qmc.Sobol(d=p + 1, scramble=True, seed=seed).random_base2(m)[: n_starts - 1]
        g = ndtri(np.clip(u[:, :p], 1e-12, 1 - 1e-12))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        radius = math.sqrt(max(problem.free_radius_sq, 0.0))
        Z = g * (radius * u[:, p:] ** (1.0 / p))
    return np.vstack([centre, Z])


def _region_constraints(problem: _Problem, p_extra: int = 0) -> list[dict]:
    """SLSQP constraints of the region and the linear inequalities on v = [z, extra]."""
    p = len(problem.free)
    pad = np.zeros(p_extra)
    constraints = []
    if problem.region == "sphere":
        constraints.append(
            {
                "type": "ineq",
                "fun": lambda v: problem.free_radius_sq - v[:p] @ v[:p],
                "jac": lambda v: np.concatenate([-2.0 * v[:p], pad]),
            }
        )
    if len(problem.b):
        A, b = problem.A, problem.b
        A_full = np.hstack([A, np.zeros((A.shape[0], p_extra))])
        constraints.append(
            {"type": "ineq", "fun": lambda v: b - A @ v[:p], "jac": lambda v: -A_full}
        )
    return constraints


def _into_region(problem: _Problem, z: np.ndarray) -> np.ndarray:
    z = np.clip(z, -problem.bound, problem.bound)
    if problem.region == "sphere":
        r2 = z @ z
        if r2 > problem.free_radius_sq > 0:
            z = z * math.sqrt(problem.free_radius_sq / r2)
    return z


def _refine_smooth(problem: _Problem, z0: np.ndarray) -> np.ndarray:
    """Phase 1: SLSQP on the smoothed log-D (pulls infeasible starts towards d > 0)."""
    from scipy.optimize import minimize

    reached = []

    def stop_when_met(intermediate_result):
        z = _into_region(problem, intermediate_result.x)
        if _meets_all(problem, z):
            reached.append(z)
            raise StopIteration

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimize(
            problem.value_and_gradient,
            z0,
            jac=True,
            method="SLSQP",
            bounds=[(-problem.bound, problem.bound)] * len(z0),
            constraints=_region_constraints(problem),
            options={"ftol": _SMOOTH_FTOL, "maxiter": _SMOOTH_MAXITER},
            callback=stop_when_met,
        )
    return reached[-1] if reached else _into_region(problem, result.x)


def _meets_all(problem: _Problem, z: np.ndarray) -> bool:
    return bool(problem.feasible(z)[0] and problem.evaluate(z).D[0] > 0.0)


def _safe_log(arg: np.ndarray):
    """log(arg) and its derivative, continued linearly (C1) below _SAFE_LOG_MIN."""
    arg = np.asarray(arg, dtype=float)
    low = arg < _SAFE_LOG_MIN
    safe = np.where(low, _SAFE_LOG_MIN, arg)
    value = np.where(
        low, math.log(_SAFE_LOG_MIN) + (arg - _SAFE_LOG_MIN) / _SAFE_LOG_MIN, np.log(safe)
    )
    return value, 1.0 / safe


def _branches(goal: Goal) -> list[tuple[float, float, float]]:
    """log d = min over branches of w * log((y - a) / s) (capped at 0); (a, s, w) per branch."""
    if isinstance(goal, Maximize):
        return [(goal.low, goal.high - goal.low, goal.weight)]
    if isinstance(goal, Minimize):
        return [(goal.high, goal.low - goal.high, goal.weight)]
    if isinstance(goal, Target):
        return [
            (goal.low, goal.target - goal.low, goal.weight_low),
            (goal.high, goal.target - goal.high, goal.weight_high),
        ]
    return []  # InRange: d is 0 or 1, handled as two plain constraints


def _last_values_and_jacobian(problem: _Problem, p: int):
    """``v -> problem.values_and_jacobian(v[:p])``, remembering the last z: SLSQP asks every
    constraint in turn at the same point."""
    cache = {}

    def y_jac(v):
        key = v[:p].tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.values_and_jacobian(v[:p])
        return cache[key]

    return y_jac


def _refine_exact(problem: _Problem, z0: np.ndarray) -> np.ndarray:
    """Phase 2: maximise the exact log-D as a smooth epigraph problem.

    Variables v = [z, t]: maximise sum(r_i t_i) / sum(r_i) subject to t_i <= each branch
    w log((y_i - a) / s) of goal i and t_i <= 0, which equals max log D wherever every
    d_i > 0, with the kinks of the desirability functions (at a target, at full
    desirability) turned into smooth constraints.
    """
    from scipy.optimize import minimize

    responses = list(problem.goals)
    p = len(z0)
    graded = [r for r in responses if _branches(problem.goals[r])]
    col = {r: j for j, r in enumerate(graded)}
    m = len(graded)
    weights = np.array([problem.goals[r].importance for r in graded]) / problem.importance_total
    row = {r: i for i, r in enumerate(responses)}

    y_jac = _last_values_and_jacobian(problem, p)

    constraints = _region_constraints(problem, m)
    for r in graded:
        i, j = row[r], col[r]
        for a, s, w in _branches(problem.goals[r]):

            def fun(v, i=i, j=j, a=a, s=s, w=w):
                y, _ = y_jac(v)
                return w * _safe_log((y[i] - a) / s)[0] - v[p + j]

            def jac(v, i=i, j=j, a=a, s=s, w=w):
                y, J = y_jac(v)
                slope = w * _safe_log((y[i] - a) / s)[1] / s
                out = np.zeros(p + m)
                out[:p] = slope * J[i]
                out[p + j] = -1.0
                return out

            constraints.append({"type": "ineq", "fun": fun, "jac": jac})
    for r in responses:
        goal = problem.goals[r]
        if _branches(goal):
            continue
        i = row[r]
        for sign, limit in ((1.0, goal.low), (-1.0, goal.high)):

            def fun(v, i=i, sign=sign, limit=limit):
                return sign * (y_jac(v)[0][i] - limit)

            def jac(v, i=i, sign=sign):
                out = np.zeros(p + m)
                out[:p] = sign * y_jac(v)[1][i]
                return out

            constraints.append({"type": "ineq", "fun": fun, "jac": jac})

    y0, _ = y_jac(np.concatenate([z0, np.zeros(m)]))
    t0 = np.zeros(m)
    for r in graded:
        values = [w * _safe_log((y0[row[r]] - a) / s)[0] for a, s, w in _branches(problem.goals[r])]
        t0[col[r]] = max(min(min(values), 0.0), _T_MIN)
    v0 = np.concatenate([z0, t0])
    gradient = np.concatenate([np.zeros(p), -weights])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimize(
            lambda v: (float(gradient @ v), gradient),
            v0,
            jac=True,
            method="SLSQP",
            bounds=[(-problem.bound, problem.bound)] * p + [(_T_MIN, 0.0)] * m,
            constraints=constraints,
            options={"ftol": _EXACT_FTOL, "maxiter": _EXACT_MAXITER},
        )
    return _into_region(problem, result.x[:p])


def _refine_miss(problem: _Problem, z0: np.ndarray) -> np.ndarray:
    """Closest miss: minimise the importance-weighted normalised shortfall from z0.

    Epigraph form on v = [z, s]: minimise sum(r_i s_i) / sum(r_i) subject to s_i >= 0 and
    s_i >= (low_i - y_i) / (high_i - low_i) (Maximize, Target, InRange) and
    s_i >= (y_i - high_i) / (high_i - low_i) (Minimize, Target, InRange).
    """
    from scipy.optimize import minimize

    responses = list(problem.goals)
    p, m = len(z0), len(responses)
    weights = np.array([problem.goals[r].importance for r in responses]) / problem.importance_total
    y_jac = _last_values_and_jacobian(problem, p)

    constraints = _region_constraints(problem, m)
    for i, r in enumerate(responses):
        goal = problem.goals[r]
        sides = []
        if not isinstance(goal, Minimize):
            sides.append((-1.0, goal.low))  # s >= (low - y) / span
        if not isinstance(goal, Maximize):
            sides.append((1.0, goal.high))  # s >= (y - high) / span
        for sign, limit in sides:

            def fun(v, i=i, sign=sign, limit=limit, span=goal.span):
                return v[p + i] - sign * (y_jac(v)[0][i] - limit) / span

            def jac(v, i=i, sign=sign, span=goal.span):
                out = np.zeros(p + m)
                out[:p] = -sign * y_jac(v)[1][i] / span
                out[p + i] = 1.0
                return out

            constraints.append({"type": "ineq", "fun": fun, "jac": jac})
    ev = problem.evaluate(z0)
    s0 = np.array(
        [problem.goals[r].shortfall(ev.y[r][0]) / problem.goals[r].span for r in responses]
    )
    gradient = np.concatenate([np.zeros(p), weights])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimize(
            lambda v: (float(gradient @ v), gradient),
            np.concatenate([z0, s0]),
            jac=True,
            method="SLSQP",
            bounds=[(-problem.bound, problem.bound)] * p + [(0.0, None)] * m,
            constraints=constraints,
            options={"ftol": _EXACT_FTOL, "maxiter": _EXACT_MAXITER},
        )
    return _into_region(problem, result.x[:p])


def _misses(problem: _Problem, ev: _Evaluation, row: int) -> pd.DataFrame:
    records = {}
    for name, goal in problem.goals.items():
        if ev.d[name][row] > 0.0:
            continue
        y = float(ev.y[name][row])
        if y < goal.low:
            limit = goal.low
        elif y > goal.high:
            limit = goal.high
        else:  # on the boundary itself (d = 0 exactly at low of Maximize, high of Minimize)
            limit = goal.low if abs(y - goal.low) <= abs(y - goal.high) else goal.high
        records[name] = {"predicted": y, "limit": float(limit), "shortfall": abs(y - limit)}
    return pd.DataFrame.from_dict(
        records, orient="index", columns=["predicted", "limit", "shortfall"], dtype=float
    )


def optimize(
    models: Mapping[str, object],
    goals: Mapping[str, Goal],
    factors: Sequence,
    *,
    region: Region = "cube",
    bound: float | None = None,
    fixed: Mapping[str, float] | None = None,
    constraints: Sequence | None = None,
    n_starts: int = 64,
    seed: int | None = 0,
    top: int = 5,
    axial: float | None = None,
    level: float = 0.95,
) -> Optimum:
    """Settings that maximise the composite desirability of several response models.

    Parameters
    ----------
    models : mapping of response name -> model
        A fitted `ResponseSurface`, any surrogate with ``predict(DataFrame)`` (returning an
        array or an object with ``.mean``), or a callable taking a DataFrame. Models get
        one column per factor, in natural units, and return one value per row.
    goals : mapping of response name -> Goal
        `Maximize`, `Minimize`, `Target` or `InRange` per response; every goal needs a model.
    factors : sequence of screwdoe.doe.Factor or str
        Factors to search over (``name``, ``low``, ``high``; coded by their range), or column
        names taken as already coded (natural = coded).
    region : {"cube", "sphere"}, default "cube"
        Cube: every coded factor within +-bound. Sphere: coded radius at most `bound`.
    bound : float, optional
        Coded half-width or radius, > 0. Default: `axial` when given; else, when the models
        record their fitted data (a `ResponseSurface` does), the largest coded distance of
        that data from the centre (the axial distance of a central composite design); else 1.
    fixed : mapping of factor name -> float, optional
        Factors held at these natural values (coded values for name-only factors).
    constraints : sequence of LinearConstraint or (coefficients, op, rhs), optional
        Linear inequalities on natural factor values, e.g.
        ``({"speed_rpm": 1, "pitch": -2}, "<=", 100)``.
    n_starts : int, default 64
        Local searches: the design centre plus ``n_starts - 1`` scrambled Sobol points.
    seed : int or None, default 0
        Seed of the Sobol scrambling.
    top : int, default 5
        Distinct local optima kept in ``alternatives``.
    axial : float, optional
        Axial distance of the design the models were fitted to; the default `bound`.
    level : float, default 0.95
        Confidence level of the prediction intervals reported at the optimum.

    Returns
    -------
    Optimum
        Best settings, exact D, d per response, predictions with prediction intervals and
        the distinct alternatives. Ties in D (a D = 1 plateau) go to the optimum found nearest
        the design centre. When no point meets every goal, ``feasible`` is False, the settings
        are the closest miss (the smallest importance-weighted sum of shortfall / (high -
        low) over the goals that fail), ``misses`` lists each failing goal and its shortfall,
        and an `InfeasibleGoalsWarning` is issued.

    Raises
    ------
    ValueError
        Unknown region, non-positive bound, goals without a model, unknown fixed or
        constraint factors, fixed values outside the region, constraints that no point
        of the region satisfies, or models that return the wrong shape.
    """
    if region not in _REGIONS:
        raise ValueError(f"region must be one of {_REGIONS}, got {region!r}")
    if not isinstance(goals, Mapping) or not goals:
        raise ValueError(f"goals must be a non-empty mapping of response -> Goal, got {goals!r}")
    for name, goal in goals.items():
        if not isinstance(goal, Goal):
            raise ValueError(
                f"goal of {name} must be Maximize, Minimize, Target or InRange, got {goal!r}"
            )
    missing = [name for name in goals if name not in models]
    if missing:
        raise ValueError(f"models must include every response with a goal, missing {missing}")
    if axial is not None:
        _validate.positive("axial", float(axial))
    if bound is None:
        if axial is not None:
            bound = float(axial)
        else:
            bound = _fitted_extent(models, goals, factors) or 1.0
    bound = _validate.positive("bound", float(bound))
    if isinstance(factors, (str, bytes)) or not isinstance(factors, Sequence) or not factors:
        raise ValueError(f"factors must be a non-empty sequence, got {factors!r}")
    if int(n_starts) != n_starts or n_starts < 1:
        raise ValueError(f"n_starts must be an integer >= 1, got {n_starts!r}")
    if int(top) != top or top < 1:
        raise ValueError(f"top must be an integer >= 1, got {top!r}")
    _validate.probability("level", float(level))

    problem = _Problem(
        models, goals, factors, region, bound, fixed, _normalise_constraints(constraints)
    )
    _check_linear_feasibility(problem)

    if problem.free:
        starts = _starts(problem, int(n_starts), seed)
        ev0 = problem.evaluate(starts)
        met0 = problem.feasible(starts) & (ev0.D > 0.0)
        # Phase 1 only where some goal fails at the start; it stops once every d > 0.
        seeds, misses_ = [], []
        for z0, met in zip(starts, met0, strict=True):
            z = z0 if met else _refine_smooth(problem, z0)
            (seeds if met or _meets_all(problem, z) else misses_).append(z)
        # Phase 2 from every distinct seed, best first.
        optima: list[np.ndarray] = []
        if seeds:
            ev_s = problem.evaluate(np.array(seeds))
            for idx in np.argsort(-ev_s.smooth, kind="stable"):
                z = seeds[idx]
                if any(np.linalg.norm(z - o) <= _DISTINCT_DISTANCE for o in optima):
                    continue
                optima.append(_refine_exact(problem, z))
        # Converged optima are the candidates (their seeds, which meet every goal, only if
        # no optimum passes the feasibility check); without any, the closest misses are.
        if optima:
            candidates = np.array(optima)
            if not np.any(problem.feasible(candidates)):
                candidates = np.array(seeds)
        else:
            candidates = np.array([_refine_miss(problem, z) for z in misses_])
    else:
        starts = np.zeros((1, 0))
        candidates = np.zeros((1, 0))
    ok = problem.feasible(candidates)
    if not np.any(ok):
        raise ValueError(
            "constraints leave no feasible settings in the region; loosen a constraint or "
            f"enlarge the bound ({bound:g})"
        )
    candidates = candidates[ok]
    ev = problem.evaluate(candidates)
    radius = np.linalg.norm(ev.coded, axis=1)
    # Best first: exact D; on a D = 0 plateau the smallest weighted shortfall (closest miss),
    # then the smoothed objective; ties go to the point nearest the centre.
    D_key = np.round(ev.D / _D_TIE) * _D_TIE
    miss_key = np.round(ev.shortfall, 9)
    order = np.lexsort((radius, -np.round(ev.smooth, 9), miss_key, -D_key))
    kept: list[int] = []
    for idx in order:
        if all(np.linalg.norm(ev.coded[idx] - ev.coded[k]) > _DISTINCT_DISTANCE for k in kept):
            kept.append(int(idx))
        if len(kept) == top:
            break
    best = kept[0]
    feasible = bool(ev.D[best] > 0.0)

    names = problem.names
    responses = list(problem.goals)
    X_best = problem.natural_frame(ev.coded[best : best + 1])
    pred = {}
    for model in problem.models:
        mean, lower, upper = model.interval(X_best, level)
        pred[model.name] = {"mean": mean[0], "lower": lower[0], "upper": upper[0]}
    predictions = pd.DataFrame.from_dict(pred, orient="index", columns=["mean", "lower", "upper"])
    predictions = predictions.reindex(responses)

    def candidate(i):
        full = ev.coded[i]
        nat = problem.natural_frame(full[None, :]).iloc[0]
        return Candidate(
            coded=pd.Series(full, index=names, name="coded"),
            natural=pd.Series(nat.to_numpy(dtype=float), index=names, name="natural"),
            desirability=float(ev.D[i]),
            individual=pd.Series([ev.d[r][i] for r in responses], index=responses, name="d"),
            predicted=pd.Series([ev.y[r][i] for r in responses], index=responses, name="mean"),
        )

    alternatives = tuple(candidate(i) for i in kept)
    first = alternatives[0]
    misses = _misses(problem, ev, best)
    settings = ", ".join(f"{n}={v:.4g}" for n, v in first.natural.items())
    if feasible:
        message = f"D = {first.desirability:.4f} at {settings}"
    else:
        failing = "; ".join(
            f"{r} {row.predicted:.4g} misses {row.limit:.4g} by {row.shortfall:.4g}"
            for r, row in misses.iterrows()
        )
        message = f"no feasible point: every setting has D = 0; closest miss at {settings}: " + (
            failing
        )
        warnings.warn(message, InfeasibleGoalsWarning, stacklevel=2)
    return Optimum(
        coded=first.coded,
        natural=first.natural,
        desirability=first.desirability,
        individual=first.individual,
        predictions=predictions,
        alternatives=alternatives,
        feasible=feasible,
        misses=misses,
        message=message,
        goals=dict(problem.goals),
        region=region,
        bound=bound,
        fixed=dict(problem.fixed_natural),
        constraints=problem.constraints,
        level=float(level),
        n_starts=len(starts),
        n_evaluations=problem.n_evaluations,
        _problem=problem,
    )


def _fitted_extent(models, goals, factors) -> float | None:
    """Largest |coded| of the fitted data the models record (``factors_``, ``data_min_``,
    ``data_max_``, as `ResponseSurface` has), coded with `factors`; None when unknown."""
    try:
        codings = {c.name: c for c in map(_coding, factors)}
    except ValueError:
        return None
    extent = None
    for name in goals:
        model = models.get(name)
        try:
            names = [f.name for f in model.factors_]
            lows, highs = np.asarray(model.data_min_, float), np.asarray(model.data_max_, float)
        except (AttributeError, TypeError):
            continue
        for fname, lo, hi in zip(names, lows, highs, strict=False):
            if fname in codings:
                c = codings[fname]
                value = float(max(abs(c.code(lo)), abs(c.code(hi))))
                if math.isfinite(value) and value > 0:
                    extent = value if extent is None else max(extent, value)
    return extent


def _check_linear_feasibility(problem: _Problem) -> None:
    """Fail early when the linear constraints exclude the whole cube around the region."""
    if not len(problem.b) or not problem.free:
        if len(problem.b) and not np.all(problem.b >= -_FEASIBILITY_TOL):
            raise ValueError(
                "constraints are violated by the fixed settings: "
                + "; ".join(c.describe() for c in problem.constraints)
            )
        return
    from scipy.optimize import linprog

    p = len(problem.free)
    res = linprog(
        np.zeros(p),
        A_ub=problem.A,
        b_ub=problem.b,
        bounds=[(-problem.bound, problem.bound)] * p,
        method="highs",
    )
    if res.status == 2:
        raise ValueError(
            "constraints leave no feasible settings in the region: "
            + "; ".join(c.describe() for c in problem.constraints)
        )

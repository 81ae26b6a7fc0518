"""Surrogates of the measured quantities and the inverse problem against the targets.

Each target's quantity gets its surrogate over the finished design points
(`screwdoe.studies._analysis.fit_response`, the studies' own fits), then:

* **best set**: the weighted least squares ``sum_i ((f_i(x) - t_i) / u_i)**2`` over the box of
  parameter ranges (L-BFGS-B from the best of `SAMPLES` quasi-random points), with f_i the
  surrogate means, t_i the targets and u_i their uncertainties;
* **consistent set**: every x of the box with ``|f_i(x) - t_i| <= sqrt(u_i**2 + se_i(x)**2)``
  for every target, se_i the standard error of the surrogate's mean at x (so a poorly resolved
  surrogate widens the set rather than narrowing it), estimated on `SAMPLES` scrambled Sobol
  points; calibration is rarely unique and the set shows how far it is not;
* **reach**: the lowest and highest value of each quantity over the box; a target farther
  outside that span than its band is *unreachable*; all reachable but no consistent point means
  the targets are *mutually inconsistent* within these ranges;
* **sensitivities** at the best set: the derivative of each quantity by each parameter, the
  change over the parameter's whole range, and the derivative times the range over the
  uncertainty (how many bands the parameter sweeps); their singular values say how many
  directions of the parameters the targets fix.

Nothing is clipped: a best set that misses a target is reported as missing it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from screwdoe.studies._calibration_spec import CalibrationSpec
from screwdoe.studies._calibration_tests import QUANTITIES

#: Quasi-random points over the parameter box for the consistent set and the starts (a power
#: of two for a balanced Sobol sequence; 8192 puts about 80 points in a region of 1 % of a box).
SAMPLES = 8192
#: Local least-squares searches, started from the best samples.
STARTS = 8
#: Relative step of the finite differences, of each parameter's range.
DIFFERENCE_STEP = 1e-3
#: A best set within this share of a range from its end lies on the bound.
BOUND_TOLERANCE = 1e-3


def fit_quantities(spec: CalibrationSpec, data: pd.DataFrame) -> dict:
    """Each target quantity's surrogate on the finished design points.

    Returns
    -------
    dict
        quantity -> `studies._analysis.ResponseFit` (``model`` None and ``error`` set when it
        cannot be fitted).
    """
    from screwdoe.studies._analysis import fit_response
    from screwdoe.studies._spec import ResponseSpec

    done = data[data["status"] == "done"] if "status" in data else data
    return {
        t.quantity: fit_response(
            spec, done, ResponseSpec(t.quantity, QUANTITIES[t.quantity].unit, t.surrogate)
        )
        for t in spec.targets
    }


def fit_quality(spec: CalibrationSpec, fits: dict) -> pd.DataFrame:
    """One row per quantity: points, R-sq, R-sq(pred), the residual and leave-one-out RMS
    errors, the LOO error over the target's uncertainty and the model verdict."""
    rows = []
    for t in spec.targets:
        fit = fits[t.quantity]
        row = {"quantity": t.quantity, "surrogate": t.surrogate, "points": fit.n_points}
        if fit.model is not None:
            row.update(_loo(fit.model, spec))
            row["loo_over_uncertainty"] = row["rmse_loo"] / t.uncertainty
        row["verdict"] = fit.verdict.verdict if fit.verdict is not None else fit.error or ""
        row["status"] = fit.verdict.status if fit.verdict is not None else ""
        rows.append(row)
    return pd.DataFrame(rows).set_index("quantity")


def _loo(model, spec: CalibrationSpec) -> dict:
    """R-sq, R-sq(pred), residual RMS and leave-one-out RMS of a fitted surrogate."""
    from screwdoe import surrogate
    from screwdoe.studies._plan import doe_factors

    y = np.asarray(model.data_[model.response_], dtype=float)
    sst = float(((y - y.mean()) ** 2).sum())
    if isinstance(model, surrogate.ResponseSurface):
        s = model.summary()
        return {"r2": s.r2, "r2_pred": s.r2_pred, "rmse": math.sqrt(model.ssr_ / model.n_),
                "rmse_loo": math.sqrt(s.press / model.n_)}  # fmt: skip
    data, factors = model.data_, doe_factors(spec)
    fitted = _predict(model, data)[0]
    loo = np.empty(len(y))
    for i in range(len(y)):
        rest = data.drop(index=data.index[i])
        refit = type(model)().fit(rest, model.response_, factors)
        loo[i] = _predict(refit, data.iloc[[i]])[0][0]
    press = float(((y - loo) ** 2).sum())
    return {"r2": 1.0 - float(((y - fitted) ** 2).sum()) / sst if sst > 0 else 1.0,
            "r2_pred": 1.0 - press / sst if sst > 0 else 1.0,
            "rmse": math.sqrt(float(((y - fitted) ** 2).mean())),
            "rmse_loo": math.sqrt(press / len(y))}  # fmt: skip


def _predict(model, frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(mean, standard error of the mean) of a surrogate at the rows of ``frame``."""
    from screwdoe import surrogate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", surrogate.OutOfRangeWarning)
        p = model.predict(frame, interval="confidence")
    return np.asarray(p.mean, dtype=float), np.nan_to_num(np.asarray(p.std, dtype=float))


class InverseProblem:
    """The targets against the surrogates over the box of parameter ranges.

    Parameters
    ----------
    spec : CalibrationSpec
    models : dict
        quantity -> fitted surrogate (``predict(frame, interval="confidence")``), one per
        target.

    Attributes
    ----------
    names : list of str
        Parameter names (columns of every ``X``).
    low, high : (k,) float
        The ranges.
    quantities : list of str
    values, uncertainties : (m,) float
        Targets and their uncertainties, in the quantities' units.
    """

    def __init__(self, spec: CalibrationSpec, models: dict):
        self.names = [p.name for p in spec.parameters]
        self.low = np.array([p.low for p in spec.parameters])
        self.high = np.array([p.high for p in spec.parameters])
        self.quantities = [t.quantity for t in spec.targets]
        self.values = np.array([t.value for t in spec.targets])
        self.uncertainties = np.array([t.uncertainty for t in spec.targets])
        missing = [q for q in self.quantities if models.get(q) is None]
        if missing:
            raise ValueError(f"models must hold a fitted surrogate of every target, got none for "
                             f"{', '.join(missing)}")  # fmt: skip
        self.models = {q: models[q] for q in self.quantities}

    def frame(self, X) -> pd.DataFrame:
        """(n, k) parameter values as a frame with the parameter names."""
        return pd.DataFrame(np.atleast_2d(np.asarray(X, dtype=float)), columns=self.names)

    def predict(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Surrogate means and their standard errors at (n, k) points: two (n, m) arrays."""
        frame = self.frame(X)
        out = [_predict(self.models[q], frame) for q in self.quantities]
        return np.column_stack([o[0] for o in out]), np.column_stack([o[1] for o in out])

    def objective(self, X) -> np.ndarray:
        """Weighted sum of squares ``sum ((f - t) / u)**2`` at (n, k) points: (n,)."""
        mean, _ = self.predict(X)
        return (((mean - self.values) / self.uncertainties) ** 2).sum(axis=1)

    def band(self, se: np.ndarray) -> np.ndarray:
        """Half-width of each target's band given the surrogate errors ``se`` (n, m)."""
        return np.sqrt(self.uncertainties**2 + se**2)

    def consistent(self, X) -> np.ndarray:
        """Whether each of (n, k) points meets every target within its band: (n,) bool."""
        mean, se = self.predict(X)
        return (np.abs(mean - self.values) <= self.band(se)).all(axis=1)

    def samples(self, n: int = SAMPLES, seed: int = 0) -> np.ndarray:
        """(n, k) scrambled Sobol points over the box, natural units."""
        from scipy.stats import qmc

        unit = qmc.Sobol(d=len(self.names), scramble=True, seed=seed).random(n)
        return self.low + unit * (self.high - self.low)

    def minimise(self, fun, starts: np.ndarray) -> np.ndarray:
        """The best of L-BFGS-B minimisations of ``fun`` (of one (k,) point) over the box."""
        from scipy.optimize import minimize

        span = self.high - self.low
        best, best_value = None, math.inf
        for x0 in np.atleast_2d(starts):
            res = minimize(lambda u: fun(self.low + u * span), (x0 - self.low) / span,
                           method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(span))  # fmt: skip
            x = self.low + np.clip(res.x, 0.0, 1.0) * span
            value = fun(x)
            if value < best_value:
                best, best_value = x, value
        return best


@dataclass(frozen=True)
class CalibrationVerdict:
    """Whether the targets can be met within the ranges, in words.

    Attributes
    ----------
    status : {"pass", "warn", "fail"}
    kind : {"calibrated", "unreachable", "inconsistent"}
    headline : str
    lines : tuple of str
        The figures behind it and the notes (non-uniqueness, bounds, surrogate precision).
    unreachable : tuple of str
        Quantities no parameter set in the ranges reaches.
    missed : tuple of str
        Quantities the best set misses (beyond their band).
    """

    status: str
    kind: str
    headline: str
    lines: tuple[str, ...] = ()
    unreachable: tuple[str, ...] = ()
    missed: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class InverseSolution:
    """The calibration's answer.

    Attributes
    ----------
    best : dict
        Parameter -> value of the weighted least-squares best set.
    predictions : pandas.DataFrame
        Per quantity: target, uncertainty, predicted (at the best set), its standard error,
        band, residual (predicted - target), normalised residual, met.
    objective : float
        The weighted sum of squares at the best set (each term: squared residual over
        uncertainty).
    consistent : pandas.DataFrame
        The sampled parameter vectors consistent with every target (parameter columns).
    n_samples : int
    consistent_fraction : float
        Share of the box's volume that is consistent (sampled).
    ranges : pandas.DataFrame
        Per parameter: low, high, best, and the lowest and highest consistent value (NaN when
        none is).
    reach : pandas.DataFrame
        Per quantity: target, uncertainty, lowest and highest value over the box, the gap
        between the target and that span, reachable.
    sensitivities : pandas.DataFrame
        Per (quantity, parameter): derivative (quantity unit per parameter unit), change over
        the range with the others at the best set, scaled (derivative x range / uncertainty).
    singular_values : tuple of float
        Of the scaled sensitivity matrix, largest first (as many as parameters; a zero or small
        one is a direction the targets do not fix).
    weakest_direction : dict
        Parameter -> component (in range units) of the direction the targets fix least.
    verdict : CalibrationVerdict
    """

    best: dict
    predictions: pd.DataFrame
    objective: float
    consistent: pd.DataFrame
    n_samples: int
    consistent_fraction: float
    ranges: pd.DataFrame
    reach: pd.DataFrame
    sensitivities: pd.DataFrame
    singular_values: tuple
    weakest_direction: dict
    verdict: CalibrationVerdict

    def to_dict(self) -> dict:
        """Plain data (tables as lists of records)."""
        return {
            "best": dict(self.best),
            "objective": self.objective,
            "predictions": self.predictions.reset_index().to_dict(orient="records"),
            "consistent_fraction": self.consistent_fraction,
            "n_samples": self.n_samples,
            "ranges": self.ranges.reset_index().to_dict(orient="records"),
            "reach": self.reach.reset_index().to_dict(orient="records"),
            "sensitivities": self.sensitivities.to_dict(orient="records"),
            "singular_values": list(self.singular_values),
            "weakest_direction": dict(self.weakest_direction),
            "verdict": self.verdict.to_dict(),
        }


def solve_inverse(spec: CalibrationSpec, problem: InverseProblem, *, samples: int = SAMPLES,
                  fit_quality_frame: pd.DataFrame | None = None) -> InverseSolution:  # fmt: skip
    """Best set, consistent set, reach, sensitivities and the verdict (module docstring).

    Parameters
    ----------
    spec : CalibrationSpec
    problem : InverseProblem
    samples : int
        Quasi-random points over the box (seeded by the spec's seed).
    fit_quality_frame : pandas.DataFrame, optional
        `fit_quality`; surrogates whose leave-one-out error exceeds the target's uncertainty
        are named in the verdict.

    Returns
    -------
    InverseSolution
    """
    points = problem.samples(samples, seed=spec.seed)
    mean, se = problem.predict(points)
    scores = (((mean - problem.values) / problem.uncertainties) ** 2).sum(axis=1)
    starts = points[np.argsort(scores)[:STARTS]]
    best = problem.minimise(lambda x: float(problem.objective(x)[0]), starts)
    ok = (np.abs(mean - problem.values) <= problem.band(se)).all(axis=1)
    consistent = problem.frame(points[ok])
    notes = ()
    if not problem.consistent(best)[0] and ok.any():
        # the least-squares optimum trades one target against another while sets exist that
        # meet them all: the best set is the consistent one of least weighted squares
        best = points[ok][np.argmin(scores[ok])]
        notes = ("the least-squares optimum misses a target that consistent sets meet; the "
                 "best set is the sampled consistent set of least weighted squares",)  # fmt: skip
    predictions = _predictions(problem, best)
    reach = _reach(problem, points, mean)
    sens, singular, weakest = _sensitivities(problem, best)
    ranges = pd.DataFrame({
        "low": problem.low, "high": problem.high, "best": best,
        "consistent_low": consistent.min().to_numpy() if len(consistent) else np.nan,
        "consistent_high": consistent.max().to_numpy() if len(consistent) else np.nan,
    }, index=pd.Index(problem.names, name="parameter"))  # fmt: skip
    verdict = _verdict(spec, problem, predictions, reach, ranges, len(consistent), singular,
                       weakest, fit_quality_frame, notes)  # fmt: skip
    return InverseSolution(
        best=dict(zip(problem.names, map(float, best), strict=True)),
        predictions=predictions,
        objective=float(problem.objective(best)[0]),
        consistent=consistent,
        n_samples=len(points),
        consistent_fraction=float(ok.mean()),
        ranges=ranges,
        reach=reach,
        sensitivities=sens,
        singular_values=tuple(float(s) for s in singular),
        weakest_direction=weakest,
        verdict=verdict,
    )


def _predictions(problem: InverseProblem, best: np.ndarray) -> pd.DataFrame:
    """The surrogates at the best set against the targets, one row per quantity."""
    mean, se = (a[0] for a in problem.predict(best))
    band = problem.band(se)
    return pd.DataFrame({
        "target": problem.values, "uncertainty": problem.uncertainties, "predicted": mean,
        "predicted_se": se, "band": band, "residual": mean - problem.values,
        "normalised": (mean - problem.values) / problem.uncertainties,
        "met": np.abs(mean - problem.values) <= band,
    }, index=pd.Index(problem.quantities, name="quantity"))  # fmt: skip


def _reach(problem: InverseProblem, points: np.ndarray, mean: np.ndarray) -> pd.DataFrame:
    """Lowest and highest surrogate value of each quantity over the box (sampled, then refined
    by a local search from the extreme sample), and how far each target lies outside."""
    rows = []
    for i, q in enumerate(problem.quantities):
        extremes = []
        for sign in (1.0, -1.0):
            start = points[np.argmin(sign * mean[:, i])]
            x = problem.minimise(lambda x, i=i, s=sign: s * float(problem.predict(x)[0][0, i]),
                                 start)  # fmt: skip
            m, s = problem.predict(x)
            extremes.append((float(m[0, i]), float(s[0, i])))
        (lo, lo_se), (hi, hi_se) = extremes
        t, u = problem.values[i], problem.uncertainties[i]
        gap = max(lo - t, t - hi, 0.0)
        edge_se = lo_se if t < lo else hi_se
        rows.append({"quantity": q, "target": t, "uncertainty": u, "lowest": lo, "highest": hi,
                     "gap": gap, "reachable": gap <= math.hypot(u, edge_se)})  # fmt: skip
    return pd.DataFrame(rows).set_index("quantity")


def _derivatives(problem: InverseProblem, x: np.ndarray) -> np.ndarray:
    """(m, k) derivatives of the surrogate means at x: central differences inside the box,
    one-sided at its ends."""
    k = len(x)
    span = problem.high - problem.low
    out = np.empty((len(problem.quantities), k))
    for j in range(k):
        h = DIFFERENCE_STEP * span[j]
        up, down = x.copy(), x.copy()
        up[j] = min(x[j] + h, problem.high[j])
        down[j] = max(x[j] - h, problem.low[j])
        m = problem.predict(np.vstack([up, down]))[0]
        out[:, j] = (m[0] - m[1]) / (up[j] - down[j])
    return out


def _sensitivities(problem: InverseProblem, best: np.ndarray):
    """The sensitivity table at the best set, the singular values of the scaled matrix and its
    weakest direction (range units, unit length, largest component positive)."""
    deriv = _derivatives(problem, best)
    span = problem.high - problem.low
    scaled = deriv * span / problem.uncertainties[:, None]
    rows = []
    for j, name in enumerate(problem.names):
        ends = np.vstack([best, best])
        ends[0, j], ends[1, j] = problem.low[j], problem.high[j]
        m = problem.predict(ends)[0]
        for i, q in enumerate(problem.quantities):
            rows.append({"quantity": q, "parameter": name, "derivative": deriv[i, j],
                         "range_effect": m[1, i] - m[0, i], "scaled": scaled[i, j]})  # fmt: skip
    _, singular, vt = np.linalg.svd(scaled, full_matrices=True)
    singular = np.concatenate([singular, np.zeros(len(problem.names) - len(singular))])
    weakest = vt[-1]
    weakest = weakest * np.sign(weakest[np.argmax(np.abs(weakest))])
    return (pd.DataFrame(rows), singular,
            dict(zip(problem.names, map(float, weakest), strict=True)))  # fmt: skip


def _describe(q: str) -> str:
    quantity = QUANTITIES[q]
    return f"{q} ({quantity.label}, {quantity.unit})"


def _verdict(spec, problem, predictions, reach, ranges, n_consistent, singular, weakest,
             quality, notes=()) -> CalibrationVerdict:  # fmt: skip
    """The verdict and its lines (module docstring); ``notes`` go with them."""
    unit = {q: QUANTITIES[q].unit for q in problem.quantities}
    box = ", ".join(f"{p.name} {p.low:g}-{p.high:g}" for p in spec.parameters)
    unreachable = tuple(q for q in problem.quantities if not reach.loc[q, "reachable"])
    missed = tuple(q for q in problem.quantities if not predictions.loc[q, "met"])
    lines = []
    for q in unreachable:
        r = reach.loc[q]
        lines.append(
            f"{q} = {r['target']:g} {unit[q]} is unreachable: over {box} the surrogate spans "
            f"{r['lowest']:.4g}-{r['highest']:.4g} {unit[q]}, {r['gap']:.3g} {unit[q]} short "
            f"of the target (uncertainty {r['uncertainty']:g} {unit[q]}); widen a range or "
            "free another parameter"
        )
    for q in missed:
        p = predictions.loc[q]
        if q not in unreachable:
            lines.append(
                f"{q}: the best set gives {p['predicted']:.4g} {unit[q]} against "
                f"{p['target']:g} +- {p['uncertainty']:g} {unit[q]} (residual "
                f"{p['residual']:+.3g} {unit[q]}, {p['normalised']:+.2f} uncertainties)"
            )
    at_bound = [name for name in problem.names if _on_bound(ranges.loc[name])]
    notes = list(notes)
    if at_bound:
        notes.append(
            "the best set lies on the bound of " + ", ".join(
                f"{n} ({ranges.loc[n, 'best']:g} in {ranges.loc[n, 'low']:g}-"
                f"{ranges.loc[n, 'high']:g})" for n in at_bound
            ) + ": the consistent set may extend beyond the range"
        )  # fmt: skip
    k, m = len(problem.names), len(problem.quantities)
    top = singular[0] if len(singular) and singular[0] > 0 else 1.0
    if k > m or singular[-1] < 0.05 * top:
        direction = ", ".join(f"{v:+.2f} {n}" for n, v in weakest.items())
        notes.append(
            f"not unique: {m} target(s) for {k} parameter(s); the targets barely constrain the "
            f"direction ({direction}) in range units (smallest singular value "
            f"{singular[-1]:.3g} of {top:.3g})"
        )
    if quality is not None and "loo_over_uncertainty" in quality:
        coarse = quality.index[quality["loo_over_uncertainty"] > 1.0].tolist()
        if coarse:
            notes.append(
                "surrogate coarser than the target's band (leave-one-out error above the "
                "uncertainty): " + ", ".join(
                    f"{q} ({quality.loc[q, 'rmse_loo']:.3g} {unit[q]} vs "
                    f"{problem.uncertainties[problem.quantities.index(q)]:g})" for q in coarse
                )
            )  # fmt: skip
    if unreachable:
        names = ", ".join(_describe(q) for q in unreachable)
        return CalibrationVerdict("fail", "unreachable",
                                  f"not calibrated: unreachable target {names}",
                                  tuple(lines + notes), unreachable, missed)  # fmt: skip
    if n_consistent == 0 and missed:
        names = ", ".join(_describe(q) for q in missed)
        head = (
            f"not calibrated: the targets are mutually inconsistent within the ranges; no "
            f"parameter set meets them together (missed at the best compromise: {names})"
        )
        return CalibrationVerdict("fail", "inconsistent", head, tuple(lines + notes), (),
                                  missed)  # fmt: skip
    best = ", ".join(f"{n} = {v:.4g}" for n, v in ranges["best"].items())
    status = "warn" if notes and (at_bound or any("coarser" in n for n in notes)) else "pass"
    head = (
        f"calibrated: {best} meets every target within its uncertainty "
        f"(surrogates); {n_consistent} sampled sets are consistent"
    )
    return CalibrationVerdict(status, "calibrated", head, tuple(lines + notes), (), missed)


def _on_bound(row) -> bool:
    span = row["high"] - row["low"]
    return min(row["best"] - row["low"], row["high"] - row["best"]) <= BOUND_TOLERANCE * span


@dataclass(frozen=True)
class ConfirmationCheck:
    """The bulk tests run at the best set against the targets.

    Attributes
    ----------
    table : pandas.DataFrame
        Per quantity: target, uncertainty, predicted, measured, measured_se, deviation
        (measured - target), within (|deviation| <= uncertainty), status, and repeatability
        (the standard deviation of one bulk test between packing seeds at the same parameters,
        pooled over the replicated design points; NaN without replicates) and its degrees of
        freedom, repeatability_dof.
    confirmed : bool
        Every target within its uncertainty.
    runs : int
        Confirmation runs averaged.
    design_matches : pandas.DataFrame
        The design points whose own bulk tests met every target within its uncertainty
        (parameters and quantities); empty when none did.
    """

    table: pd.DataFrame
    confirmed: bool
    runs: int = 1
    design_matches: pd.DataFrame = None

    @property
    def text(self) -> str:
        """The confirmation in a sentence; when it misses, why it may have and what to do."""
        off = self.table.index[~self.table["within"]].tolist()
        if self.confirmed:
            return (
                "confirmed: the bulk tests at the best set meet every target within its uncertainty"
            )
        parts = ["not confirmed: the bulk tests at the best set miss " + ", ".join(
            f"{q} ({self.table.loc[q, 'measured']:.4g} against {self.table.loc[q, 'target']:g} "
            f"+- {self.table.loc[q, 'uncertainty']:g} {QUANTITIES[q].unit})" for q in off
        )]  # fmt: skip
        for q in off:
            sd, u = self.table.loc[q, "repeatability"], self.table.loc[q, "uncertainty"]
            if np.isfinite(sd) and sd / math.sqrt(self.runs) > 0.5 * u:
                needed = math.ceil((2.0 * sd / u) ** 2)
                parts.append(
                    f"{q} repeats to +- {sd:.3g} {QUANTITIES[q].unit} between packing seeds "
                    f"({self.table.loc[q, 'repeatability_dof']:d} degree(s) of freedom from the "
                    f"replicated design points), so the mean of {self.runs} confirmation "
                    f"run(s) scatters by +- {sd / math.sqrt(self.runs):.3g} against the band of "
                    f"+- {u:g}: about {needed} runs (confirmation_runs) would resolve it, or a "
                    "larger bulk test"
                )
        matches = self.design_matches
        if matches is not None and len(matches):
            shown = "; ".join(
                f"#{int(i)} (" + ", ".join(f"{c} {row[c]:.4g}" for c in matches.columns) + ")"
                for i, row in matches.head(3).iterrows()
            )
            parts.append(f"design points whose own bulk tests met every target: {shown}")
        return "; ".join(parts)

    def to_dict(self) -> dict:
        matches = self.design_matches
        return {"confirmed": self.confirmed, "text": self.text, "runs": self.runs,
                "table": self.table.reset_index().to_dict(orient="records"),
                "design_matches": [] if matches is None
                else matches.reset_index().to_dict(orient="records")}  # fmt: skip


def repeatability(data: pd.DataFrame, parameters: list[str], quantity: str) -> tuple:
    """(standard deviation, degrees of freedom) of ``quantity`` between runs at the same
    parameters, pooled over the replicated points of ``data`` ((NaN, 0) without replicates)."""
    from screwdoe.surrogate._anova import pure_error

    done = data[data["status"] == "done"] if "status" in data else data
    done = done[done[quantity].notna()]
    if not len(done):
        return math.nan, 0
    squares, dof = pure_error(done[quantity].to_numpy(dtype=float),
                              done[parameters].to_numpy(dtype=float))  # fmt: skip
    return (math.sqrt(squares / dof) if dof else math.nan), dof


def design_matches(data: pd.DataFrame, solution: InverseSolution) -> pd.DataFrame:
    """The design points of ``data`` whose measured quantities meet every target (see
    `ConfirmationCheck.design_matches`), indexed by design index."""
    p = solution.predictions
    done = data[data["status"] == "done"] if "status" in data else data
    if "role" in done:
        done = done[done["role"] == "design"]
    ok = np.ones(len(done), dtype=bool)
    for q in p.index:
        ok &= (done[q] - p.loc[q, "target"]).abs().to_numpy() <= p.loc[q, "uncertainty"]
    columns = list(solution.best) + list(p.index)
    frame = done.loc[ok, columns]
    return frame.set_axis(done.loc[ok, "design_index"].to_numpy() if "design_index" in done
                          else frame.index, axis=0)  # fmt: skip


def confirm(solution: InverseSolution, measured: dict, data: pd.DataFrame | None = None,
            runs: int = 1) -> ConfirmationCheck:  # fmt: skip
    """Compare the confirmation run's ``measured`` quantities (quantity -> (value, se), the
    mean of ``runs`` runs) with the targets and the surrogates' predictions at the best set;
    with the design points' ``data``, also each quantity's repeatability and the design points
    that met every target."""
    p = solution.predictions
    value = np.array([measured[q][0] for q in p.index])
    se = np.array([np.nan if measured[q][1] is None else measured[q][1] for q in p.index])
    deviation = value - p["target"].to_numpy()
    within = np.abs(deviation) <= p["uncertainty"].to_numpy()
    spread = [(math.nan, 0) if data is None else repeatability(data, list(solution.best), q)
              for q in p.index]  # fmt: skip
    table = pd.DataFrame({
        "target": p["target"], "uncertainty": p["uncertainty"], "predicted": p["predicted"],
        "measured": value, "measured_se": se, "deviation": deviation, "within": within,
        "status": np.where(within, "pass", "fail"),
        "repeatability": [sd for sd, _ in spread], "repeatability_dof": [n for _, n in spread],
    }, index=p.index)  # fmt: skip
    matches = None if data is None else design_matches(data, solution)
    return ConfirmationCheck(table=table, confirmed=bool(within.all()), runs=int(runs),
                             design_matches=matches)  # fmt: skip

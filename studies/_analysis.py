"""Fit each response's surrogate from the stored points and run the desirability optimisation.

The analysis reads only the store and the spec, so `screwdoe report DIR` can rebuild it at any
time; it is deterministic (fixed optimiser seed). In a multi-fidelity study the fits are the
low level's, each response also gets its corrected model from the high points
(`screwdoe.studies._multifidelity_analysis`), and the corrected models drive the optimum, its
intervals, the extrapolation flags and the confirmation verdict; the low models' own optimum is
kept beside it for the comparison.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field, replace

import pandas as pd

from screwdoe.studies._plan import doe_factors
from screwdoe.studies._spec import GoalSpec, StudySpec

log = logging.getLogger("screwdoe.analysis")

POLYNOMIAL_MODELS = ("linear", "interaction", "quadratic", "cubic")

#: significance level of the model verdicts and of the Pareto chart's line
ALPHA = 0.05


@dataclass(frozen=True)
class ResponseFit:
    """The fitted surrogate of one response, or why there is none; `verdict` is the
    `screwdoe.surrogate.ModelVerdict` of a response surface (None for other surrogates)."""

    name: str
    unit: str | None
    model: object | None
    n_points: int
    error: str | None = None
    warnings: tuple[str, ...] = ()
    verdict: object | None = None


@dataclass(frozen=True)
class StudyAnalysis:
    """Fits, optimum and the data they came from; `extrapolation` maps each goal's response
    to its `surrogate.Extrapolation` at the optimum (empty without a polynomial optimum)."""

    data: pd.DataFrame
    fits: dict[str, ResponseFit]
    optimum: object | None
    optimum_error: str | None
    missing: pd.DataFrame
    bound: float
    notes: tuple[str, ...] = field(default_factory=tuple)
    extrapolation: dict = field(default_factory=dict)
    fidelity: object | None = None  # screwdoe.studies._multifidelity_analysis.FidelityAnalysis

    def driving_models(self) -> dict:
        """The model of every response that the optimum rests on: the corrected model in a
        multi-fidelity study (None where it has none), else the fitted surrogate."""
        if self.fidelity is not None:
            return {name: fit.model for name, fit in self.fidelity.corrected.items()}
        return {name: fit.model for name, fit in self.fits.items()}

    def driving_verdicts(self) -> dict:
        """The verdict of every response's driving model (`driving_models`), where it has one:
        `CorrectedVerdict` in a multi-fidelity study, else `screwdoe.surrogate.ModelVerdict`."""
        fits = self.fidelity.corrected if self.fidelity is not None else self.fits
        return {name: fit.verdict for name, fit in fits.items() if fit.verdict is not None}


def fit_response(spec: StudySpec, data: pd.DataFrame, response) -> ResponseFit:
    """Fit one response's surrogate (as the spec chooses) on the finished points."""
    from screwdoe import surrogate

    factors = doe_factors(spec)
    usable = data.dropna(subset=[response.name]) if response.name in data else data.iloc[:0]
    if len(usable) == 0:
        return ResponseFit(response.name, response.unit, None, 0, "no finished point has it")
    caught: list[str] = []
    try:
        with warnings.catch_warnings(record=True) as records:
            warnings.simplefilter("always")
            if response.surrogate in POLYNOMIAL_MODELS:
                model = surrogate.ResponseSurface(
                    response.surrogate, response_unit=response.unit, transform=response.transform
                ).fit(usable, response=response.name, factors=factors)
                if response.reduce:
                    model = model.reduce()
            elif response.surrogate == "gp":
                model = surrogate.GaussianProcess().fit(
                    usable, response=response.name, factors=factors
                )
            elif response.surrogate == "rbf":
                model = surrogate.RadialBasis().fit(usable, response=response.name, factors=factors)
            else:
                if len(factors) != 1:
                    raise ValueError(
                        f"surrogate 'power-law' needs exactly one factor, got {len(factors)}"
                    )
                model = surrogate.PowerLaw().fit(usable, response=response.name, factors=factors)
        caught = [str(r.message) for r in records]
    except ValueError as exc:
        return ResponseFit(response.name, response.unit, None, len(usable), str(exc))
    verdict = None
    if isinstance(model, surrogate.ResponseSurface):
        verdict = surrogate.model_verdict(model, alpha=ALPHA)
    return ResponseFit(
        response.name, response.unit, model, len(usable), None, tuple(caught), verdict
    )


def surrogate_goal(goal: GoalSpec):
    """The surrogate package's goal object for a spec goal."""
    from screwdoe import surrogate

    if goal.kind == "max":
        return surrogate.Maximize(
            low=goal.low, high=goal.high, weight=goal.weight, importance=goal.importance
        )
    if goal.kind == "min":
        return surrogate.Minimize(
            low=goal.low, high=goal.high, weight=goal.weight, importance=goal.importance
        )
    if goal.kind == "target":
        return surrogate.Target(
            low=goal.low,
            target=goal.target,
            high=goal.high,
            weight_low=goal.weight,
            weight_high=goal.weight,
            importance=goal.importance,
        )
    return surrogate.InRange(low=goal.low, high=goal.high, importance=goal.importance)


def design_bound(spec: StudySpec, data: pd.DataFrame) -> float:
    """Largest coded distance (factor range = coded +-1) any design point reaches, at least 1."""
    bound = 1.0
    for factor in doe_factors(spec):
        if factor.name in data and len(data):
            bound = max(bound, float(abs(factor.code(data[factor.name].to_numpy())).max()))
    return round(bound, 9)


def optimise(spec: StudySpec, models: dict, bound: float, *, what: str = "surrogate"):
    """The desirability optimum of the spec's goals over `models` (response -> model or None).

    Returns
    -------
    tuple
        ``(optimum or None, error or None, warning messages)``; `what` names the models in the
        error when a goal's model is missing.
    """
    from screwdoe import surrogate

    failed = [g.response for g in spec.goals if models.get(g.response) is None]
    if failed:
        return None, f"no {what} for {', '.join(failed)}; optimisation skipped", []
    goals = {g.response: surrogate_goal(g) for g in spec.goals}
    try:
        with warnings.catch_warnings(record=True) as records:
            warnings.simplefilter("always")
            optimum = surrogate.optimize(
                {name: models[name] for name in goals}, goals, factors=doe_factors(spec),
                region="cube", bound=bound, seed=0,
            )  # fmt: skip
    except ValueError as exc:
        return None, str(exc), []
    return optimum, None, [str(r.message) for r in records]


def analyse(
    spec: StudySpec, frame: pd.DataFrame, high: pd.DataFrame | None = None
) -> StudyAnalysis:
    """Fit every response and optimise the goals over the design region.

    Parameters
    ----------
    spec : StudySpec
    frame : DataFrame
        `RunStore.points_frame()` of the design points.
    high : DataFrame, optional
        A multi-fidelity study's high points (`RunStore.points_frame("high")`).
    """
    from screwdoe import surrogate

    done = frame[frame["status"] == "done"] if len(frame) else frame
    missing = frame[frame["status"] != "done"] if len(frame) else frame
    fits = {r.name: fit_response(spec, done, r) for r in spec.responses}
    bound = design_bound(spec, frame)
    fidelity = None
    if spec.multifidelity is not None:
        from screwdoe.studies._multifidelity_analysis import analyse_fidelity

        fidelity = analyse_fidelity(spec, fits, done, high, ALPHA)
    optimum, optimum_error = None, None
    optimum_warnings: list[str] = []
    if spec.goals:
        if fidelity is None:
            optimum, optimum_error, optimum_warnings = optimise(
                spec, {n: f.model for n, f in fits.items()}, bound
            )
        else:
            models = {n: f.model for n, f in fidelity.corrected.items()}
            optimum, optimum_error, optimum_warnings = optimise(
                spec, models, bound, what="corrected model"
            )
            low_opt, low_error, _ = optimise(spec, {n: f.model for n, f in fits.items()}, bound)
            fidelity = replace(fidelity, low_optimum=low_opt, low_optimum_error=low_error)
    flags = {}
    if optimum is not None:
        settings = {k: float(v) for k, v in optimum.natural.items()}
        for name in optimum.goals:
            low_model = fits[name].model
            if fidelity is not None:
                from screwdoe.studies._multifidelity_analysis import corrected_extrapolation

                flag = corrected_extrapolation(low_model, fidelity.corrected[name].model, settings)
            elif isinstance(low_model, surrogate.ResponseSurface):
                flag = surrogate.extrapolation(low_model, settings)
            else:
                flag = None
            if flag is not None:
                flags[name] = flag
    notes = [f"optimisation: {message}" for message in optimum_warnings]
    if len(missing):
        notes.append(
            f"{len(missing)} of {len(frame)} design points have no result "
            "(failed or not run); the fits use the remaining points"
        )
    return StudyAnalysis(
        data=done,
        fits=fits,
        optimum=optimum,
        optimum_error=optimum_error,
        missing=missing,
        bound=bound,
        notes=tuple(notes),
        extrapolation=flags,
        fidelity=fidelity,
    )


def study_confirmation_verdict(analysis: StudyAnalysis, confirmation):
    """The confirmation run judged goal by goal (`surrogate.confirmation_verdict`), with the
    driving models' verdicts (`StudyAnalysis.driving_verdicts`) and the optimum's distance from
    the design's hull; None without an optimum or a confirmation."""
    from screwdoe.surrogate import confirmation_verdict

    opt = analysis.optimum
    if opt is None or confirmation is None:
        return None
    verdicts = {n: v for n, v in analysis.driving_verdicts().items() if n in opt.goals}
    hull = max((f.hull_distance for f in analysis.extrapolation.values()), default=None)
    return confirmation_verdict(confirmation, opt.goals, model_verdicts=verdicts, outside_hull=hull)

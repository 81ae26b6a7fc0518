"""The corrected models of a multi-fidelity study, their verdicts, and what they change.

Each response's low-level response surface (fitted on every design point, as in any study) is
corrected with the high points: ``high ~ rho * low + delta(x)`` (`screwdoe.surrogate.MultiFidelity`,
delta as the spec says). The corrected model drives the optimisation, the optimum's
prediction intervals and the confirmation.

The corrected model is not one least-squares fit of polynomial terms, so it has no ANOVA
F-table. Its evidence is what it estimates: rho and (for the constant and linear deltas) the
delta coefficients with Student-t intervals, main effects with intervals, and the leave-one-out
residuals at the high points. Its verdict (`CorrectedVerdict`) reads two checks off them:

- prediction: the leave-one-out R-sq(pred) = 1 - PRESS / SS about the mean of the high points,
  not negative (as the response-surface verdict's rule; negative means a left-out high point is
  predicted worse than by the mean of the high points);
- low informs high: rho's interval (at 1 - alpha) excludes 0; otherwise the high level is not
  shown to follow the low one and the correction rests on delta and its few points ("use with
  care").

`conclusions` lists what the low-only analysis would have concluded beside the corrected one:
main-effect signs (from intervals), each model's verdict, the optimum's settings, its predicted
values and its desirability.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from screwdoe.studies._plan import doe_factors
from screwdoe.studies._spec import StudySpec

#: Two optima whose settings differ by less than this (coded units, per factor) are the same
#: design: 0.1 is 5 % of a factor's range, below what a conveyor is built to; the optimiser's own
#: distinct-optimum distance (0.02) is finer still.
SETTING_CHANGE_CODED = 0.1


@dataclass(frozen=True)
class CorrectedVerdict:
    """Whether a corrected model can be used to predict, and why (see the module docstring).

    Attributes
    ----------
    response : str
    alpha : float
        1 - the interval level of rho.
    verdict : {"predicts", "use with care", "does not predict"}
    status : {"pass", "warn", "fail"}
    r2_pred : float
        Leave-one-out R-sq(pred) at the high points, fraction (NaN when undefined).
    loo_rmse : float
        Leave-one-out RMSE, response units.
    checks : tuple of surrogate Check
        Prediction, low informs high, degrees of freedom (a note).
    """

    response: str
    alpha: float
    verdict: str
    status: str
    r2_pred: float
    loo_rmse: float
    checks: tuple

    @property
    def text(self) -> str:
        """One sentence: the verdict and the statements of the checks that set it."""
        from screwdoe.surrogate._verdict import verdict_sentence

        label = f"{self.response} (corrected)"
        return verdict_sentence(label, self.verdict, self.status, self.checks)

    def to_frame(self) -> pd.DataFrame:
        """One row per check: status, statement, rule."""
        from screwdoe.surrogate._verdict import checks_frame

        return checks_frame(self.checks)


@dataclass(frozen=True)
class CorrectedFit:
    """One response's corrected model, or why there is none."""

    name: str
    unit: str | None
    model: object | None  # screwdoe.surrogate.MultiFidelity
    n_points: int
    error: str | None = None
    warnings: tuple[str, ...] = ()
    verdict: CorrectedVerdict | None = None


@dataclass(frozen=True)
class FidelityAnalysis:
    """The multi-fidelity part of a study's analysis.

    Attributes
    ----------
    low, high : str
        The presets.
    high_data : pandas.DataFrame
        The finished high points (the store's rows of role "high").
    corrected : dict of str -> CorrectedFit
    low_optimum : screwdoe.surrogate.Optimum or None
        The optimum of the low-level models alone (for the comparison; the study's optimum is
        the corrected one).
    low_optimum_error : str or None
    """

    low: str
    high: str
    high_data: pd.DataFrame
    corrected: dict
    low_optimum: object | None = None
    low_optimum_error: str | None = None


def corrected_verdict(model, alpha: float) -> CorrectedVerdict:
    """The verdict of a fitted `surrogate.MultiFidelity` (rules in the module docstring)."""
    from screwdoe.surrogate._verdict import VERDICTS, Check

    loo = model.loo()
    finite = np.isfinite(loo.residuals)
    y = loo.observed[finite]
    press = float(np.sum(loo.residuals[finite] ** 2))
    ss = float(np.sum((y - y.mean()) ** 2)) if len(y) else 0.0
    r2_pred = 1.0 - press / ss if ss > 0 else math.nan
    n = len(loo.observed)
    pct = f"{100 * r2_pred:.2f}%" if math.isfinite(r2_pred) else "undefined"
    statement = (
        f"R-sq(pred) {pct} from leave-one-out at the {int(finite.sum())} high points "
        f"(RMSE {loo.rmse:.4g}, {model.delta_} delta)"
    )
    if not math.isfinite(r2_pred):
        prediction = "n/a"
    else:
        prediction = "pass" if r2_pred >= 0 else "fail"
    checks = [
        Check(
            "prediction",
            prediction,
            statement,
            "leave-one-out R-sq(pred) = 1 - PRESS / SS about the mean of the high points must "
            "not be negative (negative: a left-out high point is predicted worse than by the "
            "mean of the high points)",
        )
    ]
    rho = model.rho(level=1.0 - alpha)
    excludes = rho.lower > 0 or rho.upper < 0
    span = f"rho = {rho.value:.4g} ({rho.level:.0%} interval {rho.lower:.4g} to {rho.upper:.4g})"
    checks.append(
        Check(
            "low informs high",
            "pass" if excludes else "warn",
            f"{span} excludes 0: the high level follows the low one"
            if excludes
            else f"{span} includes 0: the high level is not shown to follow the low one; the "
            "correction rests on delta and its few high points",
            "rho's interval (Student-t on the residual DF for the constant and linear deltas, "
            "normal for the GP) must exclude 0",
        )
    )
    df = model.rho(level=0.95).df
    if df is not None:  # a least-squares delta (constant or linear): Student-t intervals
        from scipy import stats

        df = int(df)
        q = float(stats.t.ppf(0.975, df))
        note = f"{n} high points, {df} residual DF: 95% intervals use t = {q:.3g}"
    else:
        note = (
            f"{n} high points; GP intervals are normal and take the kernel's hyperparameters "
            "as known"
        )
    unleft = int((~finite).sum())
    if unleft:
        note += f"; {unleft} point(s) cannot be left out (leverage 1)"
    checks.append(Check("degrees of freedom", "note", note, "the intervals' basis, stated"))
    statuses = [c.status for c in checks]
    status = "fail" if "fail" in statuses else "warn" if "warn" in statuses else "pass"
    return CorrectedVerdict(
        response=model.response_,
        alpha=alpha,
        verdict=VERDICTS[status],
        status=status,
        r2_pred=r2_pred,
        loo_rmse=loo.rmse,
        checks=tuple(checks),
    )


def fit_corrected(
    spec: StudySpec, low_fit, low: pd.DataFrame, high: pd.DataFrame, alpha: float
) -> CorrectedFit:
    """Fit one response's corrected model on the finished low and high points.

    Parameters
    ----------
    spec : StudySpec
        A multi-fidelity study.
    low_fit : screwdoe.studies._analysis.ResponseFit
        The response's low-level fit.
    low, high : pandas.DataFrame
        Finished design points and finished high points (natural units and responses).
    alpha : float
        Significance level of the verdict.
    """
    from screwdoe import surrogate

    name = low_fit.name
    if low_fit.model is None:
        return CorrectedFit(name, low_fit.unit, None, 0, f"no low-level model ({low_fit.error})")
    usable = high.dropna(subset=[name]) if name in high else high.iloc[:0]
    if not len(usable):
        return CorrectedFit(name, low_fit.unit, None, 0, "no finished high-fidelity point has it")
    names = [f.name for f in spec.factors]
    low_points = low.dropna(subset=[name])[[*names, name]]
    try:
        with warnings.catch_warnings(record=True) as records:
            warnings.simplefilter("always")
            model = surrogate.MultiFidelity(spec.multifidelity.delta, seed=spec.seed).fit(
                low_fit.model,
                usable[[*names, name]],
                response=name,
                factors=doe_factors(spec),
                low_points=low_points,
            )
        caught = tuple(str(r.message) for r in records)
    except ValueError as exc:
        return CorrectedFit(name, low_fit.unit, None, len(usable), str(exc))
    return CorrectedFit(
        name, low_fit.unit, model, len(usable), None, caught, corrected_verdict(model, alpha)
    )


def analyse_fidelity(
    spec: StudySpec, fits: dict, low: pd.DataFrame, high: pd.DataFrame | None, alpha: float
) -> FidelityAnalysis:
    """Every response's corrected model (the optimum is added by `screwdoe.studies._analysis`)."""
    mf = spec.multifidelity
    if high is None or not len(high):
        high = pd.DataFrame(columns=["status"])
    done = high[high["status"] == "done"]
    corrected = {name: fit_corrected(spec, fit, low, done, alpha) for name, fit in fits.items()}
    return FidelityAnalysis(low=mf.low, high=mf.high, high_data=done, corrected=corrected)


def corrected_extrapolation(low_model, model, settings: dict):
    """Extrapolation flags of a corrected model at `settings`: the hull distance of the low
    design (the region the correction covers) and the corrected prediction against the range
    of the high observations; None when the low model is not a response surface."""
    from screwdoe import surrogate

    if not isinstance(low_model, surrogate.ResponseSurface):
        return None
    flag = surrogate.extrapolation(low_model, settings)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        predicted = float(model.predict(pd.DataFrame([settings]), interval=None).mean[0])
    lo, hi = float(np.min(model.y_)), float(np.max(model.y_))
    beyond = max(lo - predicted, predicted - hi, 0.0)
    return replace(flag, predicted=predicted, observed_min=lo, observed_max=hi,
                   beyond_range=float(beyond))  # fmt: skip


def _interval_text(mean: float, lower: float, upper: float) -> str:
    if not (math.isfinite(lower) and math.isfinite(upper)):
        return f"{mean:.4g}"
    return f"{mean:.4g} ({lower:.4g} to {upper:.4g})"


def conclusions(spec: StudySpec, analysis) -> pd.DataFrame:
    """What the low-only analysis concludes beside the corrected one.

    Parameters
    ----------
    spec : StudySpec
    analysis : screwdoe.studies._analysis.StudyAnalysis
        Of a multi-fidelity study (``analysis.fidelity`` set).

    Returns
    -------
    pandas.DataFrame
        One row per conclusion: ``conclusion`` (main-effect sign, model verdict, optimum
        setting, optimum prediction, optimum desirability), ``response``, ``item``, ``low only``,
        ``corrected`` (text), ``changes`` (bool) and ``status`` ("warn" where it changes). The
        rules: a main-effect sign changes when the signs from the 95% intervals differ ("0"
        where the interval includes 0); a verdict when its words differ; a setting when the
        two optima differ by more than `SETTING_CHANGE_CODED` coded units; a prediction when
        the corrected model's mean at the low-only optimum lies outside the low model's
        prediction interval there; the desirability when the low-only optimum misses a goal
        on the corrected models (D = 0) or the two optima differ in feasibility.
    """
    fid = analysis.fidelity
    rows = []

    def add(kind, response, item, low_text, corrected_text, changes):
        rows.append({
            "conclusion": kind, "response": response, "item": item, "low only": low_text,
            "corrected": corrected_text, "changes": bool(changes),
            "status": "warn" if changes else "pass",
        })  # fmt: skip

    for name, cfit in fid.corrected.items():
        if cfit.model is None:
            continue
        effects = cfit.model.main_effects(level=0.95)
        for factor, row in effects.iterrows():
            low_text = _interval_text(row["low_effect"], row["low_lower"], row["low_upper"])
            corrected_text = _interval_text(row["effect"], row["lower"], row["upper"])
            add(
                "main-effect sign",
                name,
                factor,
                f"{row['low_sign']} {low_text}",
                f"{row['sign']} {corrected_text}",
                not row["signs_agree"],
            )
    for name, cfit in fid.corrected.items():
        low_verdict = analysis.fits[name].verdict
        low_text = low_verdict.verdict if low_verdict is not None else "no verdict"
        corrected_text = cfit.verdict.verdict if cfit.verdict is not None else "no model"
        add("model verdict", name, "verdict", low_text, corrected_text, low_text != corrected_text)
    opt, low_opt = analysis.optimum, fid.low_optimum
    if opt is None or low_opt is None:
        return pd.DataFrame(rows, columns=_CONCLUSION_COLUMNS)
    units = {f.name: f.unit for f in spec.factors}
    for factor in opt.natural.index:
        unit = f" {units[factor]}" if units.get(factor) else ""
        moved = abs(float(opt.coded[factor]) - float(low_opt.coded[factor]))
        add(
            "optimum setting",
            "",
            factor,
            f"{float(low_opt.natural[factor]):.4g}{unit}",
            f"{float(opt.natural[factor]):.4g}{unit}",
            moved > SETTING_CHANGE_CODED,
        )
    at_low = pd.DataFrame([{k: float(v) for k, v in low_opt.natural.items()}])
    corrected_at_low = {}
    for name in opt.goals:
        model = fid.corrected[name].model
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            there = model.predict(at_low, interval="prediction", level=opt.level)
        mean = float(there.mean[0])
        corrected_at_low[name] = mean
        lp = low_opt.predictions.loc[name]
        cp = opt.predictions.loc[name]
        outside = not (float(lp["lower"]) <= mean <= float(lp["upper"]))
        add(
            "optimum prediction",
            name,
            f"predicted at the optimum ({opt.level:.0%} prediction interval)",
            f"{_interval_text(lp['mean'], lp['lower'], lp['upper'])}; corrected model there: "
            f"{_interval_text(mean, float(there.lower[0]), float(there.upper[0]))}",
            _interval_text(cp["mean"], cp["lower"], cp["upper"]),
            outside,
        )
    from screwdoe.surrogate import composite_desirability

    d_at_low = {name: float(goal(corrected_at_low[name])) for name, goal in opt.goals.items()}
    D_at_low = float(composite_desirability(d_at_low, opt.goals))
    add(
        "optimum desirability",
        "",
        "composite desirability D",
        f"{low_opt.desirability:.4f} (low models); {D_at_low:.4f} on the corrected models",
        f"{opt.desirability:.4f}",
        (D_at_low == 0.0 and opt.desirability > 0.0) or (low_opt.feasible != opt.feasible),
    )
    return pd.DataFrame(rows, columns=_CONCLUSION_COLUMNS)


_CONCLUSION_COLUMNS = ["conclusion", "response", "item", "low only", "corrected", "changes",
                       "status"]  # fmt: skip


def corrected_export_refusal(analysis) -> str:
    """Why a multi-fidelity study's corrected models are not exported (one paragraph)."""
    names = ", ".join(analysis.fidelity.corrected)
    return (
        f"Not exported: {names}. The answer of this study is each response's corrected model "
        f"(high = rho * low + delta, {analysis.fidelity.high} over {analysis.fidelity.low}), "
        "and the model files and code generators hold one fitted surrogate refitted from its "
        "own stored runs on load, which a corrected model is not. Exporting the low-level "
        "models instead would hand a controller the low-fidelity answer as if it were the "
        "corrected one."
    )

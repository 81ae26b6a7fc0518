"""Verdicts on a fitted response surface and on a confirmation run, in words, with the rule used.

A model verdict reads four checks off the fit, each stated with its rule:

- significance: the model's F-test p-value (adjusted ANOVA, "Model" row) below `alpha`;
- lack of fit: where replicated settings give pure error, the lack-of-fit F-test p-value
  at or above `alpha` (otherwise the check is not possible and says so);
- prediction: R-sq(pred) not negative and no more than `PREDICTION_GAP` below R-sq(adj)
  (Design-Expert's rule of thumb: "Pred R-Squared in reasonable agreement with Adj
  R-Squared, i.e. the difference is less than 0.2"); a negative R-sq(pred) means a left-out
  run is predicted worse than by the mean of the others;
- terms below the noise: terms whose coefficient is not distinguishable from zero at
  `alpha` (|t| below the critical t of the Pareto chart); a note, not a failure.

The overall verdict is "does not predict" when significance or prediction fails, "use with
care" when lack of fit is significant, and "predicts" otherwise.

A confirmation verdict compares the simulated response at the optimum with each goal's limits
(met, or missed by how much) and with the prediction interval, and, when it fails, says what
to do next.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import pandas as pd

import screwdoe._validation as _validate

__all__ = [
    "Check",
    "ModelVerdict",
    "model_verdict",
    "GoalCheck",
    "ConfirmationVerdict",
    "confirmation_verdict",
]

# Largest drop from R-sq(adj) to R-sq(pred) (as fractions) for a model that predicts: the
# Design-Expert rule of thumb ("within approximately 0.20 of each other"); a larger drop means
# a few runs drive the fit (overfitting or influential points).
PREDICTION_GAP = 0.20

#: check statuses, from best to worst; "note" informs without changing the verdict
STATUSES = ("pass", "note", "n/a", "warn", "fail")

VERDICTS = {"pass": "predicts", "warn": "use with care", "fail": "does not predict"}


@dataclass(frozen=True)
class Check:
    """One check of a verdict.

    Attributes
    ----------
    name : str
        What is checked ("significance", "lack of fit", "prediction", "terms below noise").
    status : {"pass", "note", "n/a", "warn", "fail"}
        Outcome; "n/a" when the check is not possible (e.g. no pure error).
    statement : str
        The outcome in words, with the figures.
    rule : str
        The rule applied.
    """

    name: str
    status: str
    statement: str
    rule: str

    def to_dict(self) -> dict:
        """Plain dict."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class ModelVerdict:
    """Whether a fitted response surface can be used to predict, and why.

    Attributes
    ----------
    response : str
        Response name.
    alpha : float
        Significance level of the F- and t-tests.
    verdict : {"predicts", "use with care", "does not predict"}
        Overall verdict.
    status : {"pass", "warn", "fail"}
        The verdict as a status (green, amber, red in a report).
    model_p : float
        p-value of the model F-test (NaN for an exact fit).
    lack_of_fit_p : float or None
        p-value of the lack-of-fit F-test; None without pure error.
    r2, r2_adj, r2_pred : float
        R-squared, adjusted and predicted, as fractions.
    noise_terms : tuple of str
        Terms with p >= alpha (effect below the noise), by term name (``speed_rpm*pitch``);
        the statements write them with display names (``speed*pitch``).
    checks : tuple of Check
        Significance, lack of fit, prediction, terms below noise, in that order.
    """

    response: str
    alpha: float
    verdict: str
    status: str
    model_p: float
    lack_of_fit_p: float | None
    r2: float
    r2_adj: float
    r2_pred: float
    noise_terms: tuple
    checks: tuple

    @property
    def text(self) -> str:
        """One sentence: the verdict and the statements of the checks that set it."""
        return verdict_sentence(self.response, self.verdict, self.status, self.checks)

    def to_dict(self) -> dict:
        """Plain-Python form (JSON-ready: NaN becomes None)."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "checks"}
        out["noise_terms"] = list(self.noise_terms)
        out["checks"] = [c.to_dict() for c in self.checks]
        for key in ("model_p", "lack_of_fit_p", "r2", "r2_adj", "r2_pred"):
            value = out[key]
            out[key] = None if value is None or not math.isfinite(value) else float(value)
        return out

    def to_frame(self) -> pd.DataFrame:
        """One row per check: status, statement, rule."""
        return checks_frame(self.checks)


def verdict_sentence(label: str, verdict: str, status: str, checks) -> str:
    """One sentence: ``label: verdict`` and, unless it passed, the statements of the checks
    whose status set it."""
    reasons = [c.statement for c in checks if c.status == status]
    head = f"{label}: {verdict}"
    return head + (": " + "; ".join(reasons) if reasons and status != "pass" else "")


def checks_frame(checks) -> pd.DataFrame:
    """One row per check (index ``check``): status, statement, rule."""
    return pd.DataFrame(
        [
            {"check": c.name, "status": c.status, "statement": c.statement, "rule": c.rule}
            for c in checks
        ]
    ).set_index("check")


def format_p(p: float | None) -> str:
    """A p-value as Minitab prints it: three decimals (``0.000``), blank for NaN/None."""
    if p is None or not math.isfinite(p):
        return ""
    return f"{p:.3f}"


def _percent(value: float) -> str:
    return f"{100.0 * value:.2f}%" if math.isfinite(value) else f"{value}"


def model_verdict(rs, alpha: float = 0.05) -> ModelVerdict:
    """Verdict on a fitted `ResponseSurface`: significance, lack of fit, prediction, noise terms.

    Parameters
    ----------
    rs : ResponseSurface
        A fitted surface (on the transformed scale when it has a transform: the tests are
        those of the ANOVA).
    alpha : float, default 0.05
        Significance level, 0 < alpha < 1.

    Returns
    -------
    ModelVerdict

    Raises
    ------
    ValueError
        When alpha is not in (0, 1) or the surface is not fitted.
    """
    alpha = _validate.probability("alpha", float(alpha))
    rs._check_fitted()
    anova = rs.anova()
    summary = rs.summary()
    model_p = float(anova.loc["Model", "P-Value"])
    checks = []

    rule = f"model F-test p-value < alpha = {alpha:g}"
    if not math.isfinite(model_p):
        checks.append(
            Check("significance", "fail", "not testable: the model reproduces the data", rule)
        )
    elif model_p < alpha:
        checks.append(Check("significance", "pass", f"model significant (p = {model_p:.3f})", rule))
    else:
        checks.append(
            Check(
                "significance",
                "fail",
                f"model not significant (p = {model_p:.3f} >= {alpha:g}): it explains no more "
                "than the scatter of the runs",
                rule,
            )
        )

    lof_p = None
    rule = f"lack-of-fit F-test (against pure error) p-value >= alpha = {alpha:g}"
    if "Lack-of-Fit" in anova.index:
        lof_p = float(anova.loc["Lack-of-Fit", "P-Value"])
        pe_df = int(anova.loc["Pure Error", "DF"])
        if lof_p < alpha:
            checks.append(
                Check(
                    "lack of fit",
                    "warn",
                    f"significant lack of fit (p = {lof_p:.3f}, {pe_df} pure-error DF): the "
                    "surface misses a systematic part of the response",
                    rule,
                )
            )
        else:
            checks.append(
                Check(
                    "lack of fit",
                    "pass",
                    f"no significant lack of fit (p = {lof_p:.3f}, {pe_df} pure-error DF)",
                    rule,
                )
            )
    else:
        checks.append(
            Check(
                "lack of fit",
                "n/a",
                "not tested: no replicated settings, so no pure error to test against",
                rule,
            )
        )

    r2, r2_adj, r2_pred = summary.r2, summary.r2_adj, summary.r2_pred
    rule = (
        f"R-sq(pred) >= 0 and R-sq(adj) - R-sq(pred) <= {100 * PREDICTION_GAP:.0f} points "
        "(Design-Expert's rule)"
    )
    figures = f"R-sq(pred) = {_percent(r2_pred)}, R-sq(adj) = {_percent(r2_adj)}"
    if not math.isfinite(r2_pred) or r2_pred < 0.0:
        checks.append(
            Check(
                "prediction",
                "fail",
                f"R-sq(pred) negative ({figures}): a left-out run is predicted worse than by "
                "the mean of the others",
                rule,
            )
        )
    elif r2_adj - r2_pred > PREDICTION_GAP:
        checks.append(
            Check(
                "prediction",
                "fail",
                f"R-sq(pred) far below R-sq(adj) ({figures}, {100 * (r2_adj - r2_pred):.1f} "
                "points apart): a few runs drive the fit",
                rule,
            )
        )
    else:
        checks.append(Check("prediction", "pass", f"predicts left-out runs: {figures}", rule))

    table = rs.coefficients()
    terms = [t for t in rs.terms_ if t in table.index]
    pvalues = table.loc[terms, "p"].to_numpy(dtype=float)
    noise = tuple(t for t, p in zip(terms, pvalues, strict=True) if not p < alpha)
    rule = f"term t-test p-value < alpha = {alpha:g} (|t| above the Pareto chart's line)"
    if noise:
        from ._plots import _term_label

        statement = f"{len(noise)} of {len(terms)} terms have effects below the noise: " + (
            ", ".join(_term_label(rs, t) for t in noise)
        )
    else:
        statement = f"every term's effect stands above the noise ({len(terms)} terms)"
    checks.append(Check("terms below noise", "note", statement, rule))

    worst = max((c.status for c in checks), key=STATUSES.index)
    status = worst if worst in ("warn", "fail") else "pass"
    return ModelVerdict(
        response=rs.response_,
        alpha=alpha,
        verdict=VERDICTS[status],
        status=status,
        model_p=model_p,
        lack_of_fit_p=lof_p,
        r2=float(r2),
        r2_adj=float(r2_adj),
        r2_pred=float(r2_pred),
        noise_terms=noise,
        checks=tuple(checks),
    )


# ---------------------------------------------------------------------------- confirmation
@dataclass(frozen=True)
class GoalCheck:
    """One goal at the confirmation run.

    Attributes
    ----------
    response : str
    goal : str
        The goal in words (``Goal.describe()``).
    predicted, simulated : float
        Response at the optimum, predicted and simulated (response units).
    d_predicted, d_simulated : float
        Individual desirability of each.
    met : bool
        Whether the simulated value lies inside the goal's acceptable range (d > 0).
    shortfall : float
        How far the simulated value lies outside that range, response units (0 when met).
    limit : float or None
        The limit it misses (None when met).
    inside_interval : bool or None
        Whether the simulated value lies in the prediction interval (None without one).
    """

    response: str
    goal: str
    predicted: float
    simulated: float
    d_predicted: float
    d_simulated: float
    met: bool
    shortfall: float
    limit: float | None
    inside_interval: bool | None

    @property
    def statement(self) -> str:
        """The goal's outcome in words."""
        if self.met:
            text = f"{self.response} {self.simulated:.4g} meets its goal ({self.goal})"
        else:
            text = (
                f"{self.response} {self.simulated:.4g} misses the limit {self.limit:.4g} by "
                f"{self.shortfall:.4g} ({self.goal})"
            )
        if self.inside_interval is None:
            return text + "; no prediction interval"
        where = "inside" if self.inside_interval else "outside"
        return text + f"; {where} the prediction interval"


@dataclass(frozen=True)
class ConfirmationVerdict:
    """Whether the confirmation run confirms the optimum, per goal and overall.

    Attributes
    ----------
    confirmed : bool
        Every goal met and every simulated value inside its prediction interval.
    status : {"pass", "warn", "fail"}
        pass: confirmed; warn: goals met but a value outside its interval (the model is off
        there although the goals hold); fail: a goal missed.
    goals : tuple of GoalCheck
    D_predicted, D_simulated : float
        Composite desirability of the predictions and of the simulated values.
    advice : tuple of str
        What to do next when not confirmed (empty when confirmed).
    """

    confirmed: bool
    status: str
    goals: tuple
    D_predicted: float
    D_simulated: float
    advice: tuple

    @property
    def text(self) -> str:
        """One sentence summary."""
        if self.confirmed:
            return (
                f"Confirmed: every goal met and every simulated value inside its prediction "
                f"interval (D simulated {self.D_simulated:.3f}, predicted {self.D_predicted:.3f})."
            )
        missed = [g.response for g in self.goals if not g.met]
        outside = [g.response for g in self.goals if g.inside_interval is False]
        parts = []
        if missed:
            parts.append(f"goal(s) missed: {', '.join(missed)}")
        if outside:
            parts.append(f"outside the prediction interval: {', '.join(outside)}")
        return (
            f"Not confirmed ({'; '.join(parts)}): D simulated {self.D_simulated:.3f} against "
            f"{self.D_predicted:.3f} predicted."
        )

    def to_frame(self) -> pd.DataFrame:
        """One row per goal."""
        return pd.DataFrame(
            [{**g.__dict__, "statement": g.statement} for g in self.goals]
        ).set_index("response")

    def to_dict(self) -> dict:
        """Plain-Python form."""
        return {
            "confirmed": self.confirmed,
            "status": self.status,
            "D_predicted": float(self.D_predicted),
            "D_simulated": float(self.D_simulated),
            "goals": [dict(g.__dict__) for g in self.goals],
            "advice": list(self.advice),
        }


def _limit(goal, y: float) -> float | None:
    """The limit of the acceptable range that y breaks (None inside)."""
    if goal.shortfall(y) <= 0.0:
        return None
    if getattr(goal, "kind", "") == "max":
        return float(goal.low)
    if getattr(goal, "kind", "") == "min":
        return float(goal.high)
    return float(goal.low) if y < goal.low else float(goal.high)


def confirmation_verdict(
    confirmation,
    goals: Mapping,
    *,
    model_verdicts: Mapping[str, ModelVerdict] | None = None,
    outside_hull: float | None = None,
) -> ConfirmationVerdict:
    """Judge a confirmation run against the goals and the prediction intervals.

    Parameters
    ----------
    confirmation : Confirmation
        Result of `confirm` (its ``table`` has ``predicted``, ``simulated``,
        ``inside_interval`` per response).
    goals : mapping of response -> Goal
        The goals of the optimisation (``Optimum.goals``).
    model_verdicts : mapping of response -> ModelVerdict, optional
        Verdicts of the models; a model that does not predict changes the advice.
    outside_hull : float, optional
        Coded distance of the optimum from the convex hull of the design points (0 inside);
        an optimum outside changes the advice.

    Returns
    -------
    ConfirmationVerdict

    Raises
    ------
    ValueError
        When a goal's response is not in the confirmation table.
    """
    from ._desirability import composite_desirability

    table = confirmation.table
    missing = [r for r in goals if r not in table.index]
    if missing:
        raise ValueError(
            f"confirmation must hold every goal's response, missing {missing} "
            f"(has {list(table.index)})"
        )
    checks = []
    for response, goal in goals.items():
        row = table.loc[response]
        predicted, simulated = float(row["predicted"]), float(row["simulated"])
        inside = row["inside_interval"]
        inside = None if inside is pd.NA or pd.isna(inside) else bool(inside)
        shortfall = float(goal.shortfall(simulated))
        checks.append(
            GoalCheck(
                response=str(response),
                goal=goal.describe(),
                predicted=predicted,
                simulated=simulated,
                d_predicted=float(goal(predicted)),
                d_simulated=float(goal(simulated)),
                met=shortfall <= 0.0,
                shortfall=shortfall,
                limit=_limit(goal, simulated),
                inside_interval=inside,
            )
        )
    D_pred = composite_desirability({g.response: g.d_predicted for g in checks}, dict(goals))
    D_sim = composite_desirability({g.response: g.d_simulated for g in checks}, dict(goals))
    all_met = all(g.met for g in checks)
    all_inside = all(g.inside_interval is not False for g in checks)
    confirmed = all_met and all_inside
    status = "pass" if confirmed else ("warn" if all_met else "fail")
    advice = () if confirmed else _advice(checks, model_verdicts or {}, outside_hull)
    return ConfirmationVerdict(
        confirmed=confirmed,
        status=status,
        goals=tuple(checks),
        D_predicted=D_pred,
        D_simulated=D_sim,
        advice=advice,
    )


def _advice(checks, model_verdicts, outside_hull) -> tuple[str, ...]:
    advice = []
    outside = [g.response for g in checks if g.inside_interval is False]
    wide = [g.response for g in checks if not g.met and g.inside_interval]
    poor = [r for r, v in model_verdicts.items() if v.status == "fail"]
    if outside_hull is not None and outside_hull > 0.0:
        advice.append(
            f"the optimum lies {outside_hull:.3g} coded units outside the convex hull of the "
            "design points: augment the design around it (add runs there, e.g. a small "
            "factorial with centre points, or screwdoe.doe.Design.augment) and refit"
        )
    elif outside:
        advice.append(
            f"the simulation falls outside the prediction interval for {', '.join(outside)}: "
            "the surface is wrong near the optimum; augment the design around the optimum "
            "(screwdoe.doe.Design.augment) and refit"
        )
    if wide or poor:
        names = ", ".join(dict.fromkeys(wide + poor))
        advice.append(
            f"the models of {names} are too noisy to place the optimum: add replicated runs "
            "(centre points with other packing seeds) to measure the noise, or raise the "
            "fidelity so that the scatter between packings shrinks"
        )
    if not advice:
        advice.append(
            "repeat the confirmation with other packing seeds to tell scatter from bias, then "
            "augment the design around the optimum"
        )
    return tuple(advice)

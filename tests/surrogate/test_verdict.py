"""Model and confirmation verdicts against statsmodels and hand-computed figures."""

import itertools
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm
from statsmodels.stats.outliers_influence import OLSInfluence

from screwdoe import surrogate
from screwdoe.surrogate._verdict import (
    PREDICTION_GAP,
    confirmation_verdict,
    format_p,
    model_verdict,
)


def _grid_with_centres(centres: int) -> pd.DataFrame:
    """3^2 factorial in coded units plus `centres` extra centre runs."""
    runs = list(itertools.product([-1.0, 0.0, 1.0], repeat=2)) + [(0.0, 0.0)] * centres
    return pd.DataFrame(runs, columns=["a", "b"])


def _statsmodels_reference(data: pd.DataFrame, formula: str):
    fit = smf.ols(formula, data=data).fit()
    cells = smf.ols("y ~ C(a):C(b)", data=data).fit()  # one mean per distinct setting
    lof = anova_lm(fit, cells)
    press = float(np.sum((fit.resid / (1.0 - OLSInfluence(fit).hat_matrix_diag)) ** 2))
    sst = float(np.sum((data["y"] - data["y"].mean()) ** 2))
    return fit, float(lof["Pr(>F)"].iloc[1]), 1.0 - press / sst


def test_curvature_under_a_linear_model_is_lack_of_fit_with_the_statsmodels_p_values():
    data = _grid_with_centres(3)
    scatter = np.array([0.05, -0.04, 0.03, -0.05, 0.02, 0.04, -0.03, 0.01, -0.02, 0.03, -0.01, 0.0])
    data["y"] = 10 + 2 * data["a"] + data["b"] + 1.5 * data["a"] ** 2 + scatter
    rs = surrogate.ResponseSurface("linear").fit(data, "y", ["a", "b"])
    verdict = model_verdict(rs, alpha=0.05)
    fit, lof_p, r2_pred = _statsmodels_reference(data, "y ~ a + b")
    assert verdict.model_p == pytest.approx(fit.f_pvalue, rel=1e-9)
    assert verdict.lack_of_fit_p == pytest.approx(lof_p, rel=1e-9)
    assert verdict.r2 == pytest.approx(fit.rsquared, rel=1e-12)
    assert verdict.r2_pred == pytest.approx(r2_pred, rel=1e-9)
    assert lof_p < 0.05 and fit.f_pvalue < 0.05  # the data were built for this
    checks = verdict.to_frame()["status"]
    assert checks["significance"] == "pass" and checks["lack of fit"] == "warn"
    assert verdict.verdict == "use with care" and verdict.status == "warn"
    assert f"p = {lof_p:.3f}" in verdict.text and "3 pure-error DF" in verdict.text


def test_quadratic_on_the_same_data_predicts_and_names_the_terms_below_the_noise():
    data = _grid_with_centres(3)
    scatter = np.array([0.05, -0.04, 0.03, -0.05, 0.02, 0.04, -0.03, 0.01, -0.02, 0.03, -0.01, 0.0])
    data["y"] = 10 + 2 * data["a"] + data["b"] + 1.5 * data["a"] ** 2 + scatter
    rs = surrogate.ResponseSurface("quadratic").fit(data, "y", ["a", "b"])
    verdict = model_verdict(rs)
    fit, lof_p, r2_pred = _statsmodels_reference(data, "y ~ a + b + I(a**2) + I(b**2) + a:b")
    assert verdict.lack_of_fit_p == pytest.approx(lof_p, rel=1e-9) and lof_p >= 0.05
    assert verdict.r2_pred == pytest.approx(r2_pred, rel=1e-9)
    assert verdict.verdict == "predicts"
    # statsmodels' t-test p-values say which terms are below the noise: b*b and a*b
    by_name = {"a": "a", "b": "b", "I(a ** 2)": "a*a", "I(b ** 2)": "b*b", "a:b": "a*b"}
    expected = {by_name[k] for k, p in fit.pvalues.items() if k in by_name and p >= 0.05}
    assert set(verdict.noise_terms) == expected and expected == {"b*b", "a*b"}


def test_noise_only_is_not_significant_and_does_not_predict():
    data = _grid_with_centres(0)
    data["y"] = [3.1, 2.7, 3.4, 2.9, 3.3, 2.8, 3.0, 3.2, 2.6]
    rs = surrogate.ResponseSurface("linear").fit(data, "y", ["a", "b"])
    verdict = model_verdict(rs)
    fit = sm.OLS(data["y"], sm.add_constant(data[["a", "b"]])).fit()
    assert fit.f_pvalue >= 0.05
    assert verdict.model_p == pytest.approx(fit.f_pvalue, rel=1e-9)
    checks = verdict.to_frame()
    assert checks.loc["significance", "status"] == "fail"
    assert checks.loc["lack of fit", "status"] == "n/a"  # no replicated settings
    assert verdict.verdict == "does not predict" and verdict.status == "fail"
    assert verdict.r2_pred < 0 and checks.loc["prediction", "status"] == "fail"


def test_prediction_gap_rule_uses_adjusted_minus_predicted():
    # a high-leverage run carries the fit: R-sq(adj) high, R-sq(pred) far below (> 20 points)
    data = pd.DataFrame(
        {"a": [-1, -0.8, -0.6, -0.4, -0.2, 0, 1.0], "y": [0.0, 0.3, -0.2, 0.4, 0.1, 0.3, 1.0]}
    )
    rs = surrogate.ResponseSurface("linear").fit(data, "y", ["a"])
    summary = rs.summary()
    verdict = model_verdict(rs)
    # hand: PRESS from the leave-one-out residuals e_i / (1 - h_ii) of the straight line
    x, y = data["a"].to_numpy(), data["y"].to_numpy()
    X = np.column_stack([np.ones(len(x)), x])
    h = np.diag(X @ np.linalg.inv(X.T @ X) @ X.T)
    e = y - X @ np.linalg.lstsq(X, y, rcond=None)[0]
    r2_pred = 1 - np.sum((e / (1 - h)) ** 2) / np.sum((y - y.mean()) ** 2)
    assert summary.r2_pred == pytest.approx(r2_pred, rel=1e-12)
    assert summary.r2_adj - summary.r2_pred > PREDICTION_GAP and summary.r2_pred >= 0
    prediction = verdict.to_frame().loc["prediction"]
    assert prediction["status"] == "fail" and "points apart" in prediction["statement"]


def test_alpha_is_checked_and_p_values_print_as_minitab():
    data = _grid_with_centres(0)
    data["y"] = data["a"] + 0.1 * data["b"] ** 2
    rs = surrogate.ResponseSurface("linear").fit(data, "y", ["a", "b"])
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\), got 1.5"):
        model_verdict(rs, alpha=1.5)
    assert format_p(3.2e-7) == "0.000" and format_p(0.07549) == "0.075"
    assert format_p(float("nan")) == ""


def _confirmation(predicted, lower, upper, simulated):
    opt = SimpleNamespace(
        natural=pd.Series({"speed_rpm": 200.0}),
        predictions=pd.DataFrame(
            {"mean": predicted, "lower": lower, "upper": upper},
        ),
        level=0.95,
    )
    return surrogate.confirm(opt, lambda settings: simulated)


GOALS = {
    "mass_flow_tph": surrogate.Target(low=5.0, target=5.35, high=5.7),
    "shear_intensity": surrogate.Minimize(low=10.0, high=20.0),
}


def test_missed_goals_inside_wide_intervals_say_by_how_much_and_advise_replicates():
    conf = _confirmation(
        {"mass_flow_tph": 5.35, "shear_intensity": 12.0},
        {"mass_flow_tph": 3.0, "shear_intensity": 0.0},
        {"mass_flow_tph": 7.7, "shear_intensity": 30.0},
        {"mass_flow_tph": 4.8, "shear_intensity": 25.0},
    )
    verdict = confirmation_verdict(conf, GOALS)
    flow, shear = verdict.goals
    assert not flow.met and flow.limit == 5.0 and flow.shortfall == pytest.approx(0.2)
    assert not shear.met and shear.limit == 20.0 and shear.shortfall == pytest.approx(5.0)
    assert flow.inside_interval and shear.inside_interval
    # hand: d(5.35) = 1, d(12) = (20 - 12) / 10 = 0.8, D = sqrt(0.8); simulated: D = 0
    assert verdict.D_predicted == pytest.approx(np.sqrt(0.8))
    assert verdict.D_simulated == 0.0
    assert not verdict.confirmed and verdict.status == "fail"
    assert "misses the limit 5 by 0.2" in flow.statement
    assert any("add replicated runs" in a and "raise the fidelity" in a for a in verdict.advice)


def test_simulation_outside_the_interval_advises_augmenting_around_the_optimum():
    conf = _confirmation(
        {"mass_flow_tph": 5.35, "shear_intensity": 12.0},
        {"mass_flow_tph": 5.3, "shear_intensity": 11.0},
        {"mass_flow_tph": 5.4, "shear_intensity": 13.0},
        {"mass_flow_tph": 5.5, "shear_intensity": 14.0},
    )
    verdict = confirmation_verdict(conf, GOALS)
    assert all(g.met for g in verdict.goals) and verdict.status == "warn"
    assert [g.inside_interval for g in verdict.goals] == [False, False]
    # hand: d(5.5) = (5.7 - 5.5) / 0.35, d(14) = 0.6
    assert verdict.D_simulated == pytest.approx(np.sqrt(0.2 / 0.35 * 0.6))
    assert "augment the design around the optimum" in verdict.advice[0]
    hull = confirmation_verdict(conf, GOALS, outside_hull=0.42)
    assert "0.42 coded units outside the convex hull" in hull.advice[0]


def test_a_confirmed_optimum_gives_no_advice():
    conf = _confirmation(
        {"mass_flow_tph": 5.35, "shear_intensity": 12.0},
        {"mass_flow_tph": 5.0, "shear_intensity": 9.0},
        {"mass_flow_tph": 5.7, "shear_intensity": 15.0},
        {"mass_flow_tph": 5.31, "shear_intensity": 14.56},
    )
    verdict = confirmation_verdict(conf, GOALS)
    assert verdict.confirmed and verdict.status == "pass" and verdict.advice == ()
    with pytest.raises(ValueError, match="missing \\['power'\\]"):
        confirmation_verdict(conf, {**GOALS, "power": surrogate.Minimize(low=1.0, high=2.0)})

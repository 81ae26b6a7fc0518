"""Log and Box-Cox response transforms against statsmodels fits of the transformed response."""

import itertools

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm

from screwdoe import surrogate
from screwdoe.surrogate._transform import boxcox_profile


def _data() -> pd.DataFrame:
    """3^2 factorial + 2 centre runs of a positive response spanning two decades."""
    runs = list(itertools.product([-1.0, 0.0, 1.0], repeat=2)) + [(0.0, 0.0)] * 2
    data = pd.DataFrame(runs, columns=["a", "b"])
    wiggle = np.array([1.04, 0.97, 1.02, 0.95, 1.05, 0.98, 1.01, 0.96, 1.03, 1.0, 0.99])
    data["y"] = np.exp(1.0 + 1.8 * data["a"] + 0.6 * data["b"]) * wiggle
    return data


def test_log_fit_is_ols_on_ln_y_and_intervals_are_its_exponentials():
    data = _data()
    rs = surrogate.ResponseSurface("linear", transform="log").fit(data, "y", ["a", "b"])
    X = sm.add_constant(data[["a", "b"]])
    ref = sm.OLS(np.log(data["y"]), X).fit()
    assert rs.params_ == pytest.approx(ref.params.to_numpy(), rel=1e-10)
    assert rs.anova().loc["Model", "P-Value"] == pytest.approx(ref.f_pvalue, rel=1e-8)
    new = pd.DataFrame({"a": [1.0, -1.0], "b": [0.5, 0.0]})
    frame = ref.get_prediction(sm.add_constant(new, has_constant="add")).summary_frame(alpha=0.05)
    pred = rs.predict(new, interval="prediction", level=0.95)
    assert pred.mean == pytest.approx(np.exp(frame["mean"]), rel=1e-10)
    assert pred.lower == pytest.approx(np.exp(frame["obs_ci_lower"]), rel=1e-10)
    assert pred.upper == pytest.approx(np.exp(frame["obs_ci_upper"]), rel=1e-10)
    assert str(rs.equation()).startswith("ln(y) = ")


def test_untransformed_interval_goes_below_zero_where_the_log_one_cannot():
    data = _data()
    low = pd.DataFrame({"a": [-1.0], "b": [-1.0]})
    plain = surrogate.ResponseSurface("linear").fit(data, "y", ["a", "b"])
    logged = surrogate.ResponseSurface("linear", transform="log").fit(data, "y", ["a", "b"])
    assert plain.predict(low, interval="prediction").lower[0] < 0.0
    assert logged.predict(low, interval="prediction").lower[0] > 0.0


def test_boxcox_lambda_is_the_likelihood_maximum_of_statsmodels_fits_rounded_to_a_half():
    data = _data()
    rs = surrogate.ResponseSurface("linear", transform="boxcox").fit(data, "y", ["a", "b"])
    y = data["y"].to_numpy()
    X = sm.add_constant(data[["a", "b"]]).to_numpy()
    g = np.exp(np.mean(np.log(y)))

    def loglik(lam):  # the Box-Cox profile likelihood with statsmodels' residual SS
        z = g * np.log(y) if lam == 0 else (y**lam - 1) / (lam * g ** (lam - 1))
        return -0.5 * len(y) * np.log(sm.OLS(z, X).fit().ssr / len(y))

    grid = np.round(np.arange(-2.0, 2.0001, 0.001), 3)
    best = grid[np.argmax([loglik(lam) for lam in grid])]
    assert rs.transform_.lam_optimal == pytest.approx(best, abs=1.5e-3)
    assert boxcox_profile(y, X, 0.3) == pytest.approx(loglik(0.3), rel=1e-10)
    assert rs.transform_.lam == round(best * 2) / 2
    lo, hi = rs.transform_.lam_ci
    # the 95% likelihood-ratio interval: the log-likelihood 3.841 / 2 below its maximum
    assert lo < best < hi
    for end in (lo, hi):
        assert loglik(best) - loglik(end) == pytest.approx(1.9207, abs=2e-3)
    w = y**rs.transform_.lam if rs.transform_.lam else np.log(y)
    ref = sm.OLS(w, X).fit()
    assert rs.params_ == pytest.approx(ref.params, rel=1e-9)


def test_transforms_refuse_non_positive_responses_and_exports():
    data = _data()
    bad = data.assign(y=data["y"] - data["y"].min())
    with pytest.raises(
        ValueError, match="response y must be > 0 for transform 'log', got minimum 0"
    ):
        surrogate.ResponseSurface("linear", transform="log").fit(bad, "y", ["a", "b"])
    with pytest.raises(ValueError, match="transform must be one of"):
        surrogate.ResponseSurface("linear", transform="sqrt").fit(data, "y", ["a", "b"])
    rs = surrogate.ResponseSurface("linear", transform="log").fit(data, "y", ["a", "b"])
    with pytest.raises(ValueError, match="save needs transform 'none'.*got transform 'log'"):
        rs.save("never.json")


def test_reduce_keeps_the_transform_and_its_lambda():
    data = _data()
    rs = surrogate.ResponseSurface("quadratic", transform="boxcox").fit(data, "y", ["a", "b"])
    reduced = rs.reduce()
    assert reduced.transform_.kind == "boxcox" and reduced.transform_.lam == rs.transform_.lam
    assert len(reduced.terms_) < len(rs.terms_)

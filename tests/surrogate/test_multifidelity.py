"""Two-level correction models on synthetic functions with known rho and delta."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import linalg, stats

from screwdoe.surrogate import (
    MultiFidelity,
    Prediction,
    ResponseSurface,
    min_high_points,
    select_high_points,
)
from screwdoe.surrogate._coding import FactorCoding

# two factors with natural units, so the coding path is exercised
FACTORS = [
    FactorCoding("speed_rpm", centre=50.0, half_range=10.0, low=40.0, high=60.0, unit="rpm"),
    FactorCoding("clearance", centre=0.005, half_range=0.002, low=0.003, high=0.007, unit="m"),
]
NAMES = [f.name for f in FACTORS]
A = math.sqrt(2.0)
CCD2 = np.array(
    [[-1, -1], [1, -1], [-1, 1], [1, 1], [-A, 0], [A, 0], [0, -A], [0, A], [0, 0], [0, 0], [0, 0]]
)


def _natural(coded):
    return pd.DataFrame({f.name: f.decode(coded[:, i]) for i, f in enumerate(FACTORS)})


def _coded(frame):
    return np.column_stack([f.code(frame[f.name].to_numpy()) for f in FACTORS])


def f_low(c):
    return (
        10 + 3 * c[:, 0] - 2 * c[:, 1] + 1.5 * c[:, 0] ** 2 + c[:, 0] * c[:, 1] + 2 * c[:, 1] ** 2
    )


RHO, DELTA = 0.8, np.array([1.0, 0.5, -0.7])  # delta = 1 + 0.5 x1 - 0.7 x2


def f_high(c):
    return RHO * f_low(c) + DELTA[0] + c @ DELTA[1:]


class TrueLow:
    """A noise-free low level: the known function, with predict on natural-unit frames."""

    def predict(self, X):
        return f_low(_coded(X))


def _high_frame(coded, rng, sigma):
    frame = _natural(coded)
    frame["y"] = f_high(coded) + rng.normal(0.0, sigma, len(coded))
    return frame


def _fit_linear(coded, rng, sigma=0.3):
    high = _high_frame(coded, rng, sigma)
    return MultiFidelity("linear").fit(
        TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2)
    ), high


# --------------------------------------------------------------------------- linear delta
def test_linear_rho_delta_and_prediction_intervals_have_nominal_coverage():
    # 7 high points -> 3 residual df: a normal quantile instead of Student-t would cover ~80 %
    rng = np.random.default_rng(2024)
    sel = select_high_points(CCD2, f_low(CCD2), 7, seed=0)
    coded = CCD2[sel.indices]
    new = np.array([[0.5, -0.5]])
    draws, level = 400, 0.90
    hits = {"rho": 0, "Constant": 0, "speed_rpm": 0, "clearance": 0, "new_obs": 0}
    rhos = []
    for _ in range(draws):
        mf, _ = _fit_linear(coded, rng)
        est = mf.rho(level)
        rhos.append(est.value)
        hits["rho"] += est.lower < RHO < est.upper
        table = mf.coefficients(level)
        for name, truth in zip(["Constant", *NAMES], DELTA, strict=True):
            hits[name] += table.loc[name, "lower"] < truth < table.loc[name, "upper"]
        pred = mf.predict(_natural(new), interval="prediction", level=level)
        y_new = f_high(new)[0] + rng.normal(0.0, 0.3)
        hits["new_obs"] += pred.lower[0] < y_new < pred.upper[0]
    half = 3.5 * math.sqrt(level * (1 - level) / draws)
    for name, n_hit in hits.items():
        assert level - half < n_hit / draws < level + half, name
    # unbiased: the mean estimate is within 4 of its standard errors of the truth
    assert abs(np.mean(rhos) - RHO) < 4 * np.std(rhos) / math.sqrt(draws)


def test_linear_delta_matches_an_independent_least_squares_fit():
    rng = np.random.default_rng(7)
    mf, high = _fit_linear(CCD2, rng)
    X = np.column_stack([f_low(CCD2), np.ones(len(CCD2)), CCD2])
    beta, *_ = np.linalg.lstsq(X, high["y"].to_numpy(), rcond=None)
    np.testing.assert_allclose(mf.coefficients()["coef"].to_numpy(), beta, rtol=1e-10)
    assert mf.rho_ == pytest.approx(beta[0], rel=1e-10)
    parts = mf.decompose(_natural(CCD2[:3]))
    np.testing.assert_allclose(parts["scaled_low"], beta[0] * f_low(CCD2[:3]))
    np.testing.assert_allclose(parts["delta"], beta[1] + CCD2[:3] @ beta[2:])
    np.testing.assert_allclose(parts["mean"], mf.predict(_natural(CCD2[:3])).mean)


def test_linear_loo_equals_brute_force_refits_and_the_hat_matrix_formula():
    rng = np.random.default_rng(8)
    mf, high = _fit_linear(CCD2, rng)
    y = high["y"].to_numpy()
    X = np.column_stack([f_low(CCD2), np.ones(len(CCD2)), CCD2])
    H = X @ np.linalg.inv(X.T @ X) @ X.T
    hat_formula = (y - H @ y) / (1 - np.diag(H))
    brute = []
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        b, *_ = np.linalg.lstsq(X[keep], y[keep], rcond=None)
        brute.append(y[i] - X[i] @ b)
    loo = mf.loo()
    np.testing.assert_allclose(loo.residuals, hat_formula, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(loo.residuals, brute, rtol=1e-9, atol=1e-12)
    assert loo.rmse == pytest.approx(math.sqrt(np.mean(np.square(brute))))
    np.testing.assert_allclose(loo.predicted, y - np.asarray(brute))


def test_main_effects_against_closed_forms_with_a_response_surface_low():
    rng = np.random.default_rng(9)
    low_data = _natural(CCD2)
    low_data["y"] = f_low(CCD2) + rng.normal(0.0, 0.1, len(CCD2))
    low = ResponseSurface("quadratic").fit(low_data, "y", FACTORS)
    high = _high_frame(CCD2[[0, 1, 2, 3, 4, 6, 8]], rng, 0.2)
    mf = MultiFidelity("linear").fit(low, high)  # response, factors, low points from `low`
    assert mf.response_ == "y" and mf.factor_names_ == NAMES
    effects = mf.main_effects(level=0.9)
    b = mf.coefficients()["coef"]
    cov = mf._fit.cov
    low_table = low.coefficients()
    tq_low = stats.t.ppf(0.95, low.df_resid_)
    for j, name in enumerate(NAMES):
        # quadratic low with the others at the centre: L(+1) - L(-1) = 2 b_j (the square cancels)
        low_b, low_se = low_table.loc[name, "coef"], low_table.loc[name, "se"]
        assert effects.loc[name, "low_effect"] == pytest.approx(2 * low_b, rel=1e-9)
        assert effects.loc[name, "low_std"] == pytest.approx(2 * low_se, rel=1e-9)
        assert effects.loc[name, "low_lower"] == pytest.approx(2 * low_b - tq_low * 2 * low_se)
        # corrected effect = rho (2 b_j^low) + 2 b_j^delta, linear in (rho, b0, b)
        c = np.zeros(4)
        c[0], c[2 + j] = 2 * low_b, 2.0
        assert effects.loc[name, "effect"] == pytest.approx(c @ b.to_numpy(), rel=1e-9)
        assert effects.loc[name, "std"] == pytest.approx(math.sqrt(c @ cov @ c), rel=1e-9)
    # the true high effects are +2*(0.8*3 + 0.5) = +5.8 and 2*(0.8*-2 - 0.7) = -4.6
    assert effects["sign"].tolist() == ["+", "-"]
    assert effects["signs_agree"].all()


def test_summary_compares_low_and_high_observations_at_shared_points():
    rng = np.random.default_rng(10)
    low_data = _natural(CCD2)
    low_data["y"] = f_low(CCD2) + rng.normal(0.0, 0.1, len(CCD2))
    low = ResponseSurface("quadratic").fit(low_data, "y", FACTORS)
    idx = [0, 1, 2, 3, 5, 7, 8]
    high = _high_frame(CCD2[idx], rng, 0.2)
    mf = MultiFidelity("linear").fit(low, high)
    # the centre point (row 8) has three low replicates (rows 8-10): their mean is its low value
    low_obs = low_data["y"].to_numpy()[idx].copy()
    low_obs[-1] = low_data["y"].to_numpy()[8:].mean()
    shared = mf.shared_points()
    np.testing.assert_allclose(shared["low_observed"], low_obs)
    np.testing.assert_allclose(shared["ratio"], high["y"].to_numpy() / low_obs)
    s = mf.summary()
    assert s.low_basis == "observed" and s.n_high == 7 and s.n_low == 11
    assert s.ratio == pytest.approx(high["y"].mean() / low_obs.mean())
    assert s.correlation == pytest.approx(np.corrcoef(low_obs, high["y"])[0, 1])
    assert s.delta == "linear" and s.rho.value == mf.rho_
    assert s.to_frame().loc["y", "rho_value"] == mf.rho_


def test_predict_returns_the_package_prediction_type():
    rng = np.random.default_rng(11)
    mf, _ = _fit_linear(CCD2, rng)
    X = _natural(np.array([[0.2, 0.3], [-0.5, 0.9]]))
    pi = mf.predict(X)
    ci = mf.predict(X, interval="confidence")
    bare = mf.predict(X, interval=None)
    assert isinstance(pi, Prediction) and pi.interval == "prediction" and pi.level == 0.95
    assert bare.lower is None and bare.upper is None
    np.testing.assert_allclose(bare.mean, pi.mean)
    # prediction variance = confidence variance + residual variance
    s2 = mf._fit.s2
    np.testing.assert_allclose(pi.std**2, ci.std**2 + s2, rtol=1e-10)
    tq = stats.t.ppf(0.975, len(CCD2) - 4)
    np.testing.assert_allclose(pi.upper - pi.mean, tq * pi.std)


# --------------------------------------------------------------------------- constant delta
RHO_C, B0_C = 0.8, 1.5  # high = 0.8 low + 1.5: a scale and an offset, no slope in the factors


def _constant_high(coded, rng, sigma, slopes=(0.0, 0.0)):
    frame = _natural(coded)
    delta = B0_C + coded @ np.asarray(slopes, dtype=float)
    frame["y"] = RHO_C * f_low(coded) + delta + rng.normal(0.0, sigma, len(coded))
    return frame


def test_constant_rho_b0_and_prediction_intervals_have_nominal_coverage():
    # 5 high points, D-optimal for the constant delta: 3 residual DF. A normal quantile in
    # place of Student-t would cover about 86 % (P(|t_3| < 1.96)), below the 88 % floor.
    rng = np.random.default_rng(2025)
    sel = select_high_points(CCD2, f_low(CCD2), 5, delta="constant", seed=0)
    assert sel.delta == "constant"
    coded = CCD2[sel.indices]
    new = np.array([[0.5, -0.5]])
    draws, level, sigma = 200, 0.95, 0.3
    hits = {"rho": 0, "Constant": 0, "new_obs": 0}
    normal_hits, rhos = 0, []
    for _ in range(draws):
        mf = MultiFidelity("constant").fit(
            TrueLow(), _constant_high(coded, rng, sigma), "y", FACTORS, low_points=_natural(CCD2)
        )
        assert mf.delta_ == "constant" and mf.candidates_.keys() == {"constant"}
        est = mf.rho(level)
        assert est.df == len(coded) - 2
        rhos.append(est.value)
        hits["rho"] += est.lower < RHO_C < est.upper
        normal_hits += abs(est.value - RHO_C) < stats.norm.ppf(0.975) * est.std
        table = mf.coefficients(level)
        assert table.index.tolist() == ["rho", "Constant"]
        hits["Constant"] += table.loc["Constant", "lower"] < B0_C < table.loc["Constant", "upper"]
        pred = mf.predict(_natural(new), interval="prediction", level=level)
        y_new = RHO_C * f_low(new)[0] + B0_C + rng.normal(0.0, sigma)
        hits["new_obs"] += pred.lower[0] < y_new < pred.upper[0]
    # measured: rho 95.5 %, b0 94 %, a new observation 97 %; rho's normal interval 83.5 %
    for name, n_hit in hits.items():
        assert 0.88 < n_hit / draws < 0.99, (name, n_hit)
    assert normal_hits / draws < 0.88  # the t quantile is what covers
    # unbiased: the mean estimate is within 4 of its standard errors of the truth
    assert abs(np.mean(rhos) - RHO_C) < 4 * np.std(rhos) / math.sqrt(draws)


def test_constant_delta_matches_least_squares_and_brute_force_leave_one_out():
    rng = np.random.default_rng(21)
    idx = [0, 3, 5, 6, 8, 9]
    high = _constant_high(CCD2[idx], rng, 0.3)
    mf = MultiFidelity("constant").fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))
    y = high["y"].to_numpy()
    X = np.column_stack([f_low(CCD2[idx]), np.ones(len(idx))])
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    table = mf.coefficients()
    np.testing.assert_allclose(table["coef"].to_numpy(), beta, rtol=1e-10)
    s2 = float(np.sum((y - X @ beta) ** 2)) / (len(y) - 2)
    np.testing.assert_allclose(table["se"], np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X))))
    brute = []
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        b, *_ = np.linalg.lstsq(X[keep], y[keep], rcond=None)
        brute.append(y[i] - X[i] @ b)
    np.testing.assert_allclose(mf.loo().residuals, brute, rtol=1e-9, atol=1e-12)
    # the delta is the constant everywhere, and the parts add up to the prediction
    parts = mf.decompose(_natural(CCD2[:4]))
    np.testing.assert_allclose(parts["delta"], beta[1])
    np.testing.assert_allclose(parts["mean"], mf.predict(_natural(CCD2[:4])).mean)


def test_constant_delta_main_effects_are_rho_times_the_low_effects():
    rng = np.random.default_rng(22)
    mf = MultiFidelity("constant").fit(
        TrueLow(), _constant_high(CCD2, rng, 0.2), "y", FACTORS, low_points=_natural(CCD2)
    )
    effects = mf.main_effects(level=0.95)
    q = stats.t.ppf(0.975, len(CCD2) - 2)
    for name, low_effect in zip(NAMES, (6.0, -4.0), strict=True):  # 2 * (3, -2) in f_low
        row = effects.loc[name]
        assert row["low_effect"] == pytest.approx(low_effect)
        assert row["effect"] == pytest.approx(mf.rho_ * low_effect, rel=1e-9)
        assert row["std"] == pytest.approx(abs(low_effect) * mf.rho_std_, rel=1e-9)
        assert row["upper"] - row["effect"] == pytest.approx(q * row["std"], rel=1e-9)
    # the truth's effects, 0.8 * 6 = 4.8 and 0.8 * -4 = -3.2, resolved with the low ones' signs
    assert effects["sign"].tolist() == ["+", "-"] and effects["signs_agree"].all()


def _noisy_low_case(rng, idx, sigma_low, sigma_high):
    low_data = _natural(CCD2)
    low_data["y"] = f_low(CCD2) + rng.normal(0.0, sigma_low, len(CCD2))
    low = ResponseSurface("quadratic").fit(low_data, "y", FACTORS)
    return low, _constant_high(CCD2[idx], rng, sigma_high)


def test_constant_delta_main_effects_carry_the_low_models_uncertainty():
    # the corrected effect is rho times the low model's: with a noisy low model its interval
    # must carry the low model's error too. Truth: 0.8 * 6 = 4.8 and 0.8 * -4 = -3.2
    rng = np.random.default_rng(26)
    idx = select_high_points(CCD2, f_low(CCD2), 6, seed=0).indices
    truth, draws = np.array([4.8, -3.2]), 200
    hits, given_low, values, stds = np.zeros(2), np.zeros(2), [], []
    for _ in range(draws):
        low, high = _noisy_low_case(rng, idx, 1.0, 0.3)
        mf = MultiFidelity("constant").fit(low, high)
        effects = mf.main_effects(level=0.95)
        lower, upper = effects["lower"].to_numpy(), effects["upper"].to_numpy()
        hits += (lower < truth) & (truth < upper)
        values.append(effects["effect"].to_numpy())
        stds.append(effects["std"].to_numpy())
        # the interval given the low model (rho's alone), for comparison
        half = stats.t.ppf(0.975, len(idx) - 2) * np.abs(effects["low_effect"]) * mf.rho_std_
        given_low += np.abs(effects["effect"].to_numpy() - truth) < half.to_numpy()
    # measured: coverage 100 % and 97.5 %, standard errors 1.33 and 1.09 times the spread of
    # the estimates. The high residuals hold part of the low model's error as well, so the
    # interval errs on the safe side where that error dominates. rho's interval alone covers
    # the clearance effect 83 % of the time.
    assert np.all(hits / draws >= 0.93)
    ratio = np.mean(stds, axis=0) / np.std(values, axis=0, ddof=1)
    assert np.all((1.0 < ratio) & (ratio < 1.5)), ratio
    assert given_low[1] / draws < 0.88


def test_constant_delta_inherited_variance_matches_a_numerical_derivative_of_rho():
    rng = np.random.default_rng(27)
    idx = [0, 1, 2, 3, 4, 6, 8]
    low, high = _noisy_low_case(rng, idx, 0.5, 0.3)
    mf = MultiFidelity("constant").fit(low, high)
    D, _ = low._design_rows(high[NAMES], warn=False)
    beta_low = np.linalg.lstsq(D, mf.low_at_high_, rcond=None)[0]  # low = D beta_L there
    np.testing.assert_allclose(D @ beta_low, mf.low_at_high_, rtol=1e-10)
    y = high["y"].to_numpy()

    def rho_of(beta):
        return np.linalg.lstsq(np.column_stack([D @ beta, np.ones(len(y))]), y, rcond=None)[0][0]

    step = 1e-6
    grad = np.array([(rho_of(beta_low + step * e) - rho_of(beta_low - step * e)) / (2 * step)
                     for e in np.eye(len(beta_low))])  # fmt: skip
    effects = mf.main_effects(level=0.95)
    sigma_low = low.s_**2 * low.xtx_inv_
    for j, name in enumerate(NAMES):
        c = np.zeros(2)
        c[j] = 1.0
        rows, _ = low._design_rows(_natural(np.array([-c, c])), warn=False)
        contrast = rows[1] - rows[0]
        e_low = float(contrast @ beta_low)
        g = mf.rho_ * contrast + e_low * grad
        var = e_low**2 * mf.rho_std_**2 + g @ sigma_low @ g
        assert effects.loc[name, "std"] == pytest.approx(math.sqrt(var), rel=1e-5)
        parts = [(e_low**2 * mf.rho_std_**2, len(idx) - 2), (g @ sigma_low @ g, low.df_resid_)]
        df = sum(v for v, _ in parts) ** 2 / sum(v**2 / d for v, d in parts)
        assert effects.loc[name, "df"] == pytest.approx(df, rel=1e-5)


def _auto_choices(idx, slopes, draws, sigma, seed):
    rng = np.random.default_rng(seed)
    chosen = []
    for _ in range(draws):
        high = _constant_high(CCD2[idx], rng, sigma, slopes)
        mf = MultiFidelity("auto").fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))
        assert mf.candidates_.keys() == {"constant", "linear"}  # 6 < k + 5: no GP
        rmse = {kind: loo.rmse for kind, loo in mf.candidates_.items()}
        assert mf.delta_ == min(rmse, key=rmse.get)  # the smaller leave-one-out RMSE
        chosen.append(mf.delta_)
    return chosen


def test_auto_picks_the_constant_delta_on_a_constant_truth_and_linear_on_a_linear_one():
    # 6 high points (k + 4): the constant and the linear delta are candidates, the GP is not
    idx = select_high_points(CCD2, f_low(CCD2), 6, seed=0).indices
    constant = _auto_choices(idx, (0.0, 0.0), 200, 0.3, seed=23)
    # leave-one-out picks the linear delta by chance on some draws (its two spare slopes fit
    # noise): 35 of these 200 draws (17.5 %); the rule must keep it a minority
    assert constant.count("constant") / len(constant) >= 0.7
    # slopes of 3 and -2 per coded unit, 10 and 7 times the noise: always linear
    linear = _auto_choices(idx, (3.0, -2.0), 200, 0.3, seed=24)
    assert linear.count("linear") == len(linear)


def test_auto_with_a_point_it_cannot_leave_out_ranks_behind_a_candidate_that_can():
    from screwdoe.surrogate._multifidelity import LeaveOneOut, _loo_rank

    def loo(kind, residuals):
        res = np.asarray(residuals, dtype=float)
        finite = res[np.isfinite(res)]
        return LeaveOneOut(kind, res, res, res, float(np.sqrt(np.mean(finite**2))))

    candidates = {"constant": loo("constant", [1.0, -1.0, 1.0]),
                  "linear": loo("linear", [0.1, np.nan, 0.1])}  # fmt: skip
    assert min(candidates, key=lambda k: _loo_rank(candidates[k])) == "constant"
    # equal RMSEs: the simpler delta, the first candidate
    candidates["linear"] = loo("linear", [1.0, 1.0, -1.0])
    assert min(candidates, key=lambda k: _loo_rank(candidates[k])) == "constant"


def test_a_linear_low_model_serves_the_constant_delta():
    # rho is identifiable from [low, 1] whenever low varies, which a linear low model does
    rng = np.random.default_rng(25)
    low_data = _natural(CCD2)
    low_data["y"] = 3 + 2 * CCD2[:, 0] + rng.normal(0.0, 0.1, len(CCD2))
    low = ResponseSurface("linear").fit(low_data, "y", FACTORS)
    high = _natural(CCD2)
    high["y"] = 0.5 * (3 + 2 * CCD2[:, 0]) + 1.0 + rng.normal(0.0, 0.05, len(CCD2))
    mf = MultiFidelity("constant").fit(low, high)
    est = mf.rho(0.99)
    assert est.lower < 0.5 < est.upper


# --------------------------------------------------------------------------- GP delta
G5 = np.array(list(itertools.product(np.linspace(-1, 1, 5), repeat=2)))


def _wavy_low(c):
    return 10 + 2 * np.sin(4 * c[:, 0]) * np.cos(3 * c[:, 1]) + c[:, 1] ** 2


def _smooth_delta(c):
    return 1 + 0.8 * c[:, 0] - 0.5 * c[:, 1] + 0.6 * np.cos(2 * c[:, 0])


class WavyLow:
    def predict(self, X):
        return _wavy_low(_coded(X))


def _gp_case(rng, rho=1.3, sigma=0.1):
    high = _natural(G5)
    high["y"] = rho * _wavy_low(G5) + _smooth_delta(G5) + rng.normal(0.0, sigma, len(G5))
    return high


def test_gp_delta_recovers_rho_and_predicts_new_points_within_intervals():
    rng = np.random.default_rng(12)
    rho, draws, level = 1.3, 20, 0.90
    values, stds, rho_hits, pi_hits, n_pi = [], [], 0, 0, 0
    test = rng.uniform(-1, 1, (15, 2))
    for rep in range(draws):
        high = _gp_case(rng, rho)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mf = MultiFidelity("auto", n_restarts=1, seed=rep).fit(
                WavyLow(), high, "y", FACTORS, low_points=high
            )
        # a curved delta: the GP predicts left-out points far better than a linear delta
        assert mf.delta_ == "gp"
        assert mf.candidates_["gp"].rmse < 0.5 * mf.candidates_["linear"].rmse
        est = mf.rho(level)
        assert est.df is None  # normal quantile
        values.append(est.value)
        stds.append(est.std)
        rho_hits += est.lower < rho < est.upper
        y_new = rho * _wavy_low(test) + _smooth_delta(test) + rng.normal(0.0, 0.1, len(test))
        pred = mf.predict(_natural(test), level=level)
        pi_hits += int(np.sum((pred.lower < y_new) & (y_new < pred.upper)))
        n_pi += len(test)
    spread = np.std(values, ddof=1)
    # unbiased: the mean estimate is within 4 of its standard errors of the truth
    assert abs(np.mean(values) - rho) < 4 * spread / math.sqrt(draws)
    # the GLS standard error holds the kernel fixed, so it is somewhat optimistic: over 40
    # draws of this case it was 0.83 of the spread of the estimates (coverage 0.82 at 0.90).
    # It must still be of the right size: within a factor 1.5 of the spread, either way.
    assert 1 / 1.5 < np.mean(stds) / spread < 1.5
    assert rho_hits / draws >= 0.7
    # prediction intervals share that optimism (the fitted noise is an ML estimate, 0.06-0.08
    # against the true 0.1, sometimes at its lower bound): 0.78 here at nominal 0.90; a
    # missing noise or trend term would drop it far lower
    assert pi_hits / n_pi >= 0.7


def test_gp_loo_equals_the_universal_kriging_closed_form():
    rng = np.random.default_rng(13)
    high = _gp_case(rng)
    mf = MultiFidelity("gp", n_restarts=0).fit(WavyLow(), high, "y", FACTORS, low_points=high)
    fit = mf._fit
    # Dubrule (1983): with Q = K^-1 - K^-1 F (F'K^-1 F)^-1 F'K^-1, e_i = (Q y)_i / Q_ii
    Ki = linalg.inv(fit.K)
    Q = Ki - Ki @ fit.F @ np.linalg.inv(fit.F.T @ Ki @ fit.F) @ fit.F.T @ Ki
    closed = (Q @ fit.ys) / np.diag(Q) * fit.scale
    np.testing.assert_allclose(mf.loo().residuals, closed, rtol=1e-7, atol=1e-9)


def test_gp_rho_is_the_gls_estimate_at_the_fitted_kernel():
    rng = np.random.default_rng(14)
    high = _gp_case(rng)
    mf = MultiFidelity("gp", n_restarts=0).fit(WavyLow(), high, "y", FACTORS, low_points=high)
    fit = mf._fit
    Ki = linalg.inv(fit.K)
    beta = np.linalg.solve(fit.F.T @ Ki @ fit.F, fit.F.T @ Ki @ fit.ys)
    assert mf.rho_ == pytest.approx(beta[0], rel=1e-8)
    assert mf.rho_std_ == pytest.approx(math.sqrt(np.linalg.inv(fit.F.T @ Ki @ fit.F)[0, 0]))
    # at the training points the GP mean with white noise smooths, never exceeds the data range
    pred = mf.predict(high, interval="confidence")
    assert np.all(np.abs(pred.mean - high["y"]) < 5 * math.sqrt(fit.s2) + 1e-9)


# --------------------------------------------------------------------------- refusals
def test_refuses_too_few_high_points_for_the_linear_delta():
    coded3 = np.array(list(itertools.product([-1, 1], repeat=3)) + [[0, 0, 0]], dtype=float)
    names = ["a", "b", "c"]
    low_points = pd.DataFrame(coded3, columns=names)
    high = low_points.iloc[:5].copy()
    high["y"] = 1.0

    class Low:
        def predict(self, X):
            return np.asarray(X["a"] ** 2 + X["b"], dtype=float)

    with pytest.raises(ValueError) as err:
        MultiFidelity("linear").fit(Low(), high, "y", names, low_points=low_points)
    assert str(err.value) == "high_points must be >= 6 for delta='linear' with 3 factors, got 5"
    assert min_high_points("linear", 3) == 6 and min_high_points("auto", 3) == 6


@pytest.mark.parametrize(
    "delta, n, message",
    [
        ("constant", 2, "high_points must be >= 3 for delta='constant' with 2 factors, got 2"),
        ("auto", 4, "high_points must be >= 5 for delta='auto' with 2 factors, got 4"),
    ],
)
def test_refuses_too_few_high_points_for_the_constant_and_auto_deltas(delta, n, message):
    high = _constant_high(CCD2[:n], np.random.default_rng(18), 0.1)
    with pytest.raises(ValueError) as err:
        MultiFidelity(delta).fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))
    assert str(err.value) == message
    # the constant delta's minimum does not grow with the factors; auto's is the linear one's
    assert min_high_points("constant", 2) == min_high_points("constant", 7) == 3
    assert min_high_points("auto", 7) == min_high_points("linear", 7) == 10


def test_refuses_a_low_model_constant_over_the_high_points_for_the_constant_delta():
    class FlatLow:
        def predict(self, X):
            return np.full(len(X), 4.0)

    high = _constant_high(CCD2[:5], np.random.default_rng(19), 0.1)
    with pytest.raises(ValueError, match=r"^low predictions must vary over the high points "
                       r"\(columns \[low, 1\] are collinear, .*: rho is then not identifiable "
                       "from a constant delta$"):  # fmt: skip
        MultiFidelity("constant").fit(FlatLow(), high, "y", FACTORS, low_points=_natural(CCD2))


def test_refuses_too_few_high_points_for_the_gp_delta():
    rng = np.random.default_rng(15)
    high = _high_frame(CCD2[:6], rng, 0.1)
    with pytest.raises(ValueError) as err:
        MultiFidelity("gp").fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))
    assert str(err.value) == "high_points must be >= 7 for delta='gp' with 2 factors, got 6"


def test_refuses_levels_that_do_not_share_points():
    rng = np.random.default_rng(16)
    off = np.array([[0.5, 0.5]])
    high = _high_frame(np.vstack([CCD2[:6], off]), rng, 0.1)
    with pytest.raises(ValueError, match=r"must be low design points .*: 1 of 7 are not, first "
                       r"at high row 6 \(speed_rpm=55, clearance=0.006\)"):  # fmt: skip
        MultiFidelity("linear").fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))
    # no shared point at all
    shifted = _high_frame(CCD2 * 0.5 + 0.1, rng, 0.1)
    with pytest.raises(ValueError, match="11 of 11 are not"):
        MultiFidelity("auto").fit(TrueLow(), shifted, "y", FACTORS, low_points=_natural(CCD2))


def test_refuses_a_low_model_that_is_linear_in_the_factors():
    rng = np.random.default_rng(17)
    low_data = _natural(CCD2)
    low_data["y"] = 3 + 2 * CCD2[:, 0] + rng.normal(0.0, 0.1, len(CCD2))
    low = ResponseSurface("linear").fit(low_data, "y", FACTORS)
    high = _high_frame(CCD2, rng, 0.1)
    with pytest.raises(ValueError, match="rho is then not identifiable from a linear delta"):
        MultiFidelity("linear").fit(low, high)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(delta="quadratic"), "delta must be one of"),
        (dict(kernel="exponential"), "kernel must be one of"),
    ],
)
def test_refuses_unknown_options(kwargs, message):
    high = _high_frame(CCD2, np.random.default_rng(0), 0.1)
    with pytest.raises(ValueError, match=message):
        MultiFidelity(**kwargs).fit(TrueLow(), high, "y", FACTORS, low_points=_natural(CCD2))


def test_refuses_missing_low_points_for_a_bare_low_model():
    high = _high_frame(CCD2, np.random.default_rng(0), 0.1)
    with pytest.raises(ValueError, match="low_points must be given"):
        MultiFidelity("linear").fit(TrueLow(), high, "y", FACTORS)


# --------------------------------------------------------------------------- selection
CCD3 = np.vstack(
    [
        np.array(list(itertools.product([-1, 1], repeat=3)), dtype=float),
        np.vstack([s * 1.682 * np.eye(3)[i] for i in range(3) for s in (-1, 1)]),
        np.zeros((3, 3)),
    ]
)


def _f3(c):
    return 5 + c[:, 0] - 2 * c[:, 1] + 0.5 * c[:, 2] + c[:, 0] ** 2 - 0.8 * c[:, 1] * c[:, 2]


def _logdet(coded, low, idx):
    z = (low - low.mean()) / low.std()
    X = np.column_stack([z, np.ones(len(z)), coded])[idx]
    return np.linalg.slogdet(X.T @ X)[1]


def test_d_optimal_subset_beats_random_subsets_and_keeps_the_centre():
    low = _f3(CCD3)
    sel = select_high_points(CCD3, low, 8, seed=3)
    assert len(sel.indices) == 8 and len(set(sel.indices)) == 8
    assert sel.centre_index in sel.indices and np.all(CCD3[sel.centre_index] == 0)
    assert sel.log_det == pytest.approx(_logdet(CCD3, low, sel.indices))
    rng = np.random.default_rng(0)
    others = [i for i in range(len(CCD3)) if i != sel.centre_index]
    random_best = max(
        _logdet(CCD3, low, [sel.centre_index, *rng.choice(others, 7, replace=False)])
        for _ in range(500)
    )
    assert sel.log_det >= random_best - 1e-12
    # deterministic given the seed
    again = select_high_points(CCD3, low, 8, seed=3)
    np.testing.assert_array_equal(again.indices, sel.indices)


def test_d_optimal_subset_equals_exhaustive_search_on_a_small_design():
    low = f_low(CCD2)
    sel = select_high_points(CCD2, low, 6, seed=0)
    centre = sel.centre_index
    others = [i for i in range(len(CCD2)) if i != centre]
    best = max(_logdet(CCD2, low, [centre, *c]) for c in itertools.combinations(others, 5))
    assert sel.log_det == pytest.approx(best, rel=1e-12)


def test_d_optimal_subset_for_the_constant_delta_equals_exhaustive_search():
    low = f_low(CCD2)
    sel = select_high_points(CCD2, low, 4, delta="constant", seed=0)
    z = (low - low.mean()) / low.std()

    def logdet(idx):
        X = np.column_stack([z, np.ones(len(z))])[list(idx)]
        return np.linalg.slogdet(X.T @ X)[1]

    centre = sel.centre_index
    others = [i for i in range(len(CCD2)) if i != centre]
    best = max(logdet([centre, *c]) for c in itertools.combinations(others, 3))
    assert sel.log_det == pytest.approx(best, rel=1e-12) and centre in sel.indices
    assert sel.d_efficiency == pytest.approx(math.exp(sel.log_det / 2) / 4)
    # the linear delta's subset is the default, recorded as such
    assert select_high_points(CCD2, low, 6, seed=0).delta == "linear"


@pytest.mark.parametrize(
    "coded, n, delta, message",
    [
        (CCD2[:8], 5, "linear", "coded must contain the centre point"),
        (CCD2, 4, "linear", r"n_points must be an integer in \[5, 11\] for the linear "
                            r"correction model with 2 factors and 11 candidates, got 4"),
        (CCD2, 12, "linear", r"n_points must be an integer in \[5, 11\]"),
        (CCD2, 2, "constant", r"n_points must be an integer in \[3, 11\] for the constant "
                              r"correction model with 2 factors and 11 candidates, got 2"),
        (CCD2, 7, "gp", r"delta must be one of \('constant', 'linear'\), got 'gp'"),
    ],
)  # fmt: skip
def test_selection_refusals(coded, n, delta, message):
    with pytest.raises(ValueError, match=message):
        select_high_points(coded, f_low(coded), n, delta=delta)

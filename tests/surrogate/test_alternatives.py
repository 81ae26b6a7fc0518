"""GaussianProcess, RadialBasis, PowerLaw and compare against independent implementations."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
from rs_published_data import random_ccd
from scipy import stats

from screwdoe.surrogate import (
    GaussianProcess,
    OutOfRangeWarning,
    PowerLaw,
    Prediction,
    RadialBasis,
    ResponseSurface,
    compare,
    runtime,
)


def _smooth_data(n, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 10, (n, 2))
    y = np.sin(0.4 * x[:, 0]) + 0.05 * (x[:, 1] - 5) ** 2 + rng.normal(0, 0.05, n)
    return pd.DataFrame({"p": x[:, 0], "q": x[:, 1], "y": y})


class _F:
    def __init__(self, name, low, high):
        self.name, self.low, self.high = name, low, high


FACTORS = [_F("p", 0, 10), _F("q", 0, 10)]


@pytest.fixture(scope="module")
def gp_fit():
    data = _smooth_data(40, 0)
    return data, GaussianProcess("matern", nu=2.5, n_restarts=1).fit(data, "y", FACTORS)


def _matern52(a, b, ls, var):
    d = (a[:, None, :] - b[None, :, :]) / ls
    r = np.sqrt(np.sum(d**2, axis=-1))
    return var * (1 + np.sqrt(5) * r + 5 * r**2 / 3) * np.exp(-np.sqrt(5) * r)


@pytest.mark.filterwarnings("ignore:prediction outside the fitted range")
def test_gp_posterior_matches_numpy_reference(gp_fit):
    data, gp = gp_fit
    kern = gp.gp_.kernel_
    var, ls, noise = kern.k1.k1.constant_value, kern.k1.k2.length_scale, kern.k2.noise_level
    u = data[["p", "q"]].to_numpy() / 10.0  # [0, 10] -> [0, 1]
    y = data["y"].to_numpy()
    mu, sd = y.mean(), y.std()
    K = _matern52(u, u, ls, var) + noise * np.eye(len(u))
    alpha = np.linalg.solve(K, (y - mu) / sd)
    test = np.random.default_rng(9).uniform(0, 10, (25, 2))
    ks = _matern52(test / 10.0, u, ls, var)
    mean = mu + sd * ks @ alpha
    latent = sd**2 * (var - np.einsum("ij,ji->i", ks, np.linalg.solve(K, ks.T)))
    pred = gp.predict(pd.DataFrame(test, columns=["p", "q"]), interval="confidence", level=0.9)
    np.testing.assert_allclose(pred.mean, mean, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(pred.std, np.sqrt(latent), rtol=1e-5, atol=1e-7)
    z = stats.norm.ppf(0.95)
    np.testing.assert_allclose(pred.upper - pred.mean, z * pred.std, rtol=1e-12)
    full = gp.predict(pd.DataFrame(test, columns=["p", "q"]), interval="prediction")
    np.testing.assert_allclose(full.std**2, latent + sd**2 * noise, rtol=1e-5)


@pytest.mark.filterwarnings("ignore:prediction outside the fitted range")
def test_gp_prediction_interval_coverage(gp_fit):
    _, gp = gp_fit
    held = _smooth_data(300, 1)
    pred = gp.predict(held, interval="prediction", level=0.95)
    inside = (held["y"] >= pred.lower) & (held["y"] <= pred.upper)
    assert 0.88 <= inside.mean() <= 1.0  # nominal 0.95 on 300 draws from the same process
    assert isinstance(gp.predict(held).lower, type(None))


@pytest.mark.filterwarnings("ignore:prediction outside the fitted range")
def test_rbf_matches_thin_plate_spline_solve():
    data = _smooth_data(15, 2)
    rbf = RadialBasis("thin_plate_spline").fit(data, "y", FACTORS)
    c = (data[["p", "q"]].to_numpy() - 5.0) / 5.0
    y = data["y"].to_numpy()

    def phi(r):
        return np.where(r > 0, r**2 * np.log(np.where(r > 0, r, 1.0)), 0.0)

    r = np.linalg.norm(c[:, None] - c[None], axis=-1)
    P = np.column_stack([np.ones(len(c)), c])
    A = np.block([[phi(r), P], [P.T, np.zeros((3, 3))]])
    sol = np.linalg.solve(A, np.concatenate([y, np.zeros(3)]))
    w, poly = sol[: len(c)], sol[len(c) :]
    test = np.random.default_rng(4).uniform(0, 10, (30, 2))
    ct = (test - 5.0) / 5.0
    ref = phi(np.linalg.norm(ct[:, None] - c[None], axis=-1)) @ w + poly[0] + ct @ poly[1:]
    got = rbf.predict(pd.DataFrame(test, columns=["p", "q"])).mean
    np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(rbf.predict(data).mean, y, atol=1e-9)  # interpolates
    with pytest.raises(ValueError, match="RadialBasis interval must be None"):
        rbf.predict(data, interval="prediction")


def test_power_law_recovers_seed000_law_and_matches_loglog_ols(tmp_path):
    # seed 000: mass flow rate = 0.646 x^0.185 (adj R^2 0.9), power = 5.416 x^0.343 vs batch time
    x = np.linspace(5, 55, 11)
    exact = PowerLaw().fit(pd.DataFrame({"t": x, "m": 0.646 * x**0.185}), "m", "t")
    assert exact.a_ == pytest.approx(0.646, rel=1e-12)
    assert exact.b_ == pytest.approx(0.185, rel=1e-12)
    rng = np.random.default_rng(5)
    y = 5.416 * x**0.343 * np.exp(rng.normal(0, 0.03, x.size))
    pl = PowerLaw("kW").fit(pd.DataFrame({"t": x, "P": y}), "P", ["t"])
    lr = stats.linregress(np.log(x), np.log(y))
    assert pl.b_ == pytest.approx(lr.slope, rel=1e-12)
    assert pl.a_ == pytest.approx(np.exp(lr.intercept), rel=1e-12)
    ols = sm.OLS(np.log(y), sm.add_constant(np.log(x))).fit()
    s = pl.summary()
    assert s.r2_adj_log == pytest.approx(ols.rsquared_adj, rel=1e-12)
    assert s.se_b == pytest.approx(ols.bse[1], rel=1e-10)
    fitted = pl.a_ * x**pl.b_
    n = x.size
    r2_adj = 1 - (np.sum((y - fitted) ** 2) / (n - 2)) / (np.sum((y - y.mean()) ** 2) / (n - 1))
    assert s.r2_adj == pytest.approx(r2_adj, rel=1e-12)
    sf = ols.get_prediction(np.array([[1.0, np.log(20.0)]])).summary_frame(alpha=0.05)
    pred = pl.predict([20.0], interval="prediction")
    assert pred.lower[0] == pytest.approx(np.exp(sf["obs_ci_lower"].iloc[0]), rel=1e-10)
    assert pl.equation().startswith("P = ")
    pl.save(tmp_path / "p.json")
    assert runtime.load(tmp_path / "p.json").predict({"t": 20.0}) == pytest.approx(
        pred.mean[0], rel=1e-14
    )
    with pytest.raises(ValueError, match="must be > 0"):
        PowerLaw().fit(pd.DataFrame({"t": [0.0, 1, 2], "P": [1.0, 2, 3]}), "P", "t")


def test_compare_loo_of_response_surface_equals_press():
    frame, factors = random_ccd(seed=4, blocks=False)
    rs = ResponseSurface("quadratic").fit(frame, "y", factors)
    result = compare({"quad": ResponseSurface("quadratic"), "lin": ResponseSurface("linear")},
                     frame, "y", factors, cv="loo")  # fmt: skip
    assert result.table.loc["quad", "cv_r2"] == pytest.approx(rs.summary().r2_pred, rel=1e-9)
    assert result.table.loc["quad", "cv_rmse"] == pytest.approx(
        np.sqrt(rs.summary().press / len(frame)), rel=1e-9
    )
    assert result.best == "quad"  # truth is quadratic
    assert (result.table["folds"] == len(frame)).all()


def test_compare_kfold_and_errors():
    data = _smooth_data(24, 3)
    models = [RadialBasis(smoothing=1e-3), ResponseSurface("quadratic")]
    result = compare(models, data, "y", FACTORS, cv=4, seed=1)
    assert set(result.table.index) == {"RadialBasis(kernel='thin_plate_spline')",
                                       "ResponseSurface(model='quadratic')"}  # fmt: skip
    assert result.best == result.table["cv_rmse"].idxmin()
    # out-of-fold predictions reproduce the reported RMSE
    for name in result.table.index:
        err = data["y"] - result.predictions[name]
        assert np.sqrt(np.mean(err**2)) == pytest.approx(result.table.loc[name, "cv_rmse"])
    with pytest.raises(ValueError, match="cv must be 'loo' or an integer"):
        compare(models, data, "y", FACTORS, cv=1)


def test_contract_prediction_type_and_range_warning(gp_fit):
    data, gp = gp_fit
    assert isinstance(gp.predict({"p": 5.0, "q": 5.0}), Prediction)
    with pytest.warns(OutOfRangeWarning):
        gp.predict({"p": 50.0, "q": 5.0})
    with pytest.raises(ValueError, match="blocks must be None"):
        GaussianProcess().fit(data, "y", FACTORS, blocks="b")


@pytest.mark.parametrize(("kernel", "nu"), [("matern", 2.5), ("matern", 1.5), ("rbf", 2.5)])
def test_gp_save_load_and_numpy_runtime(tmp_path, kernel, nu):
    data = _smooth_data(20, 6)
    gp = GaussianProcess(kernel, nu=nu, n_restarts=0).fit(data, "y", FACTORS)
    gp.save(tmp_path / "gp.json")
    back = GaussianProcess.load(tmp_path / "gp.json")
    test = pd.DataFrame(np.random.default_rng(1).uniform(2, 8, (20, 2)), columns=["p", "q"])
    ref = gp.predict(test, interval="prediction")
    got = back.predict(test, interval="prediction")
    np.testing.assert_allclose(got.mean, ref.mean, rtol=1e-9)
    np.testing.assert_allclose(got.std, ref.std, rtol=1e-7)
    rt = runtime.load(tmp_path / "gp.json")
    np.testing.assert_allclose(rt.predict_many(test.to_numpy()), ref.mean, rtol=1e-10)
    with pytest.raises(ValueError, match="interval needs a response-surface model"):
        rt.interval({"p": 5.0, "q": 5.0})


def test_rbf_and_power_law_save_load(tmp_path):
    data = _smooth_data(15, 7)
    rbf = RadialBasis("cubic", smoothing=1e-4).fit(data, "y", FACTORS)
    rbf.save(tmp_path / "rbf.json")
    back = RadialBasis.load(tmp_path / "rbf.json")
    test = pd.DataFrame({"p": [3.0, 6.5], "q": [4.0, 2.5]})
    np.testing.assert_allclose(back.predict(test).mean, rbf.predict(test).mean, rtol=1e-12)
    with pytest.raises(ValueError, match="radial_basis needs screwdoe.surrogate.RadialBasis.load"):
        runtime.load(tmp_path / "rbf.json")
    x = np.linspace(1, 9, 9)
    pl = PowerLaw("t/h").fit(pd.DataFrame({"t": x, "m": 2 * x**0.5 * (1 + 0.01 * np.sin(x))}),
                             "m", "t")  # fmt: skip
    pl.save(tmp_path / "pl.json")
    again = PowerLaw.load(tmp_path / "pl.json")
    assert (again.a_, again.b_) == pytest.approx((pl.a_, pl.b_), rel=1e-12)
    with pytest.raises(ValueError, match="model_type must be 'power_law'"):
        PowerLaw.load(tmp_path / "rbf.json")

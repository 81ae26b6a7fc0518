"""ResponseSurface against published CCD analyses and independent statsmodels/numpy fits."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf
from rs_published_data import (
    CHEM_FACTORS,
    MBT_FACTORS,
    MONTGOMERY_FACTORS,
    SEED004_EQ7,
    SEED004_FACTORS,
    Factor,
    chem_react,
    codata,
    heli,
    mbt,
    montgomery_11_2,
    random_ccd,
    seed004_eq7_frame,
)
from statsmodels.stats.outliers_influence import variance_inflation_factor

from screwdoe.surrogate import OutOfRangeWarning, PerfectFitWarning, Prediction, ResponseSurface

# ----------------------------------------------------------------------------- published examples


@pytest.fixture(scope="module")
def chem():
    return ResponseSurface("quadratic").fit(chem_react(), "Yield", CHEM_FACTORS, blocks="Block")


def test_chemreact_stationary_point_matches_rsm(chem):
    # rsm vignette / summary(rsm(Yield ~ Block + SO(x1, x2))): stationary point
    # x1 = 0.3722954, x2 = 0.3343802; original units Time = 86.86148, Temp = 176.67190.
    sp = chem.stationary_point()
    assert sp.coded_point["Time"] == pytest.approx(0.3722954, abs=5e-7)
    assert sp.coded_point["Temp"] == pytest.approx(0.3343802, abs=5e-7)
    assert sp.point["Time"] == pytest.approx(86.86148, abs=5e-5)
    assert sp.point["Temp"] == pytest.approx(176.67190, abs=5e-5)
    assert sp.nature == "maximum" and sp.inside
    assert chem.stationary_point(coded=True).point == sp.coded_point


def test_chemreact_r2_and_sequential_anova_match_rsm(chem):
    # rsm prints Multiple R-squared 0.9981, Adjusted 0.9964, and the sequential ANOVA
    # Block 69.531 (1), FO 9.626 (2), TWI 0.063 (1), PQ 17.791 (2).
    s = chem.summary()
    assert s.r2 == pytest.approx(0.9981, abs=5e-5)
    assert s.r2_adj == pytest.approx(0.9964, abs=5e-5)
    seq = chem.anova(kind="sequential")
    expected = {"Blocks": (1, 69.531), "Linear": (2, 9.626), "2-Way Interaction": (1, 0.063),
                "Square": (2, 17.791)}  # fmt: skip
    for row, (df, ss) in expected.items():
        assert seq.loc[row, "DF"] == df
        assert seq.loc[row, "Seq SS"] == pytest.approx(ss, abs=6e-4)  # printed to 3 decimals
    assert list(seq.index[:4]) == ["Blocks", "Linear", "2-Way Interaction", "Square"]


def test_chemreact_pure_error_is_within_blocks(chem):
    # Centre points: B1 83.9, 84.3, 84.0 and B2 79.7, 79.8, 79.5 -> within-block SS
    # 0.0866667 + 0.0466667 = 0.1333333 on 2 + 2 DF (pooling across blocks would give ~31).
    table = chem.anova()
    assert table.loc["Pure Error", "DF"] == 4
    assert table.loc["Pure Error", "Adj SS"] == pytest.approx(0.1333333, abs=1e-6)
    assert table.loc["Lack-of-Fit", "DF"] == 3
    assert table.loc["Lack-of-Fit", "Adj SS"] == pytest.approx(
        table.loc["Error", "Adj SS"] - 0.1333333, abs=1e-6
    )
    f = table.loc["Lack-of-Fit", "Adj MS"] / table.loc["Pure Error", "Adj MS"]
    assert table.loc["Lack-of-Fit", "F-Value"] == pytest.approx(f)


def test_chemreact_canonical_maximum(chem):
    can = chem.canonical()
    assert can.nature == "maximum"
    assert np.all(can.eigenvalues < 0) and can.eigenvalues[0] >= can.eigenvalues[1]
    # independent: eigen-decomposition of B built from the coded coefficients
    c = chem.coefficients()["coef"]
    B = np.array([[c["Time*Time"], c["Time*Temp"] / 2], [c["Time*Temp"] / 2, c["Temp*Temp"]]])
    np.testing.assert_allclose(np.sort(can.eigenvalues), np.linalg.eigvalsh(B), rtol=1e-12)
    for j in range(2):
        v = can.eigenvectors[:, j]
        np.testing.assert_allclose(B @ v, can.eigenvalues[j] * v, atol=1e-12)


def test_chemreact_block_coefficients_are_effect_coded(chem):
    # rsm (treatment coding) gives Block2 = -4.4575 (MMA-C 2009); effect coding gives
    # Block[B1] = +4.4575 / 2 and the constant is the average of the two block intercepts.
    coef = chem.coefficients()["coef"]
    assert coef["Block[B1]"] == pytest.approx(4.4575 / 2, abs=5e-5)
    ref = smf.ols("Yield ~ C(Block) + x1 + x2 + I(x1*x2) + I(x1**2) + I(x2**2)",
                  data=chem_react().assign(x1=lambda d: (d.Time - 85) / 5,
                                           x2=lambda d: (d.Temp - 175) / 5)).fit()  # fmt: skip
    assert ref.params["C(Block)[T.B2]"] == pytest.approx(-2 * coef["Block[B1]"], rel=1e-10)
    assert coef["Constant"] == pytest.approx(ref.params["Intercept"] - coef["Block[B1]"])


def test_montgomery_example_11_2():
    # Montgomery DAE Example 11.2: y = 79.94 + 0.995 x1 + 0.515 x2 - 1.376 x1^2 - 1.001 x2^2
    # + 0.250 x1 x2; Model SS 28.25 (5 DF), Residual 0.50 (7), Lack of fit 0.28 (3),
    # Pure error 0.21 (4); R^2 = 0.9827; stationary point x1 = 0.389, x2 = 0.306,
    # time 86.95, temperature 176.53, predicted 80.21; eigenvalues -0.9634, -1.4141.
    rs = ResponseSurface("quadratic").fit(montgomery_11_2(), "y", MONTGOMERY_FACTORS)
    c = rs.coefficients()["coef"]
    published = {"Constant": 79.94, "time": 0.995, "temp": 0.515, "time*time": -1.376,
                 "temp*temp": -1.001, "time*temp": 0.250}  # fmt: skip
    for term, value in published.items():
        assert c[term] == pytest.approx(value, abs=6e-3)
    a = rs.anova()
    assert a.loc["Model", "DF"] == 5 and a.loc["Model", "Adj SS"] == pytest.approx(28.25, abs=6e-3)
    assert a.loc["Error", "DF"] == 7 and a.loc["Error", "Adj SS"] == pytest.approx(0.50, abs=6e-3)
    assert a.loc["Lack-of-Fit", "DF"] == 3
    assert a.loc["Lack-of-Fit", "Adj SS"] == pytest.approx(0.28, abs=6e-3)
    assert a.loc["Pure Error", "DF"] == 4
    assert a.loc["Pure Error", "Adj SS"] == pytest.approx(0.212, abs=1e-9)  # by hand
    assert rs.summary().r2 == pytest.approx(0.9827, abs=5e-5)
    sp = rs.stationary_point()
    assert sp.coded_point["time"] == pytest.approx(0.389, abs=6e-4)
    assert sp.coded_point["temp"] == pytest.approx(0.306, abs=6e-4)
    assert sp.point["time"] == pytest.approx(86.95, abs=6e-3)
    assert sp.point["temp"] == pytest.approx(176.53, abs=6e-3)
    assert sp.predicted == pytest.approx(80.21, abs=6e-3)
    np.testing.assert_allclose(rs.canonical().eigenvalues, [-0.9634, -1.4141], atol=6e-4)


def test_heli_saddle_point():
    # rsm vignette: the paper-helicopter surface (BHH 2005 Table 12.5) has eigenvalues of mixed
    # sign -- a saddle point -- fairly near the experimental region.
    rs = ResponseSurface("quadratic").fit(heli(), "ave", ["x1", "x2", "x3", "x4"], blocks="block")
    can = rs.canonical()
    assert can.nature == "saddle"
    assert can.eigenvalues.max() > 0 > can.eigenvalues.min()
    sp = rs.stationary_point(coded=True)
    assert sp.nature == "saddle" and sp.distance < 2.0
    # independent stationary point: gradient of the fitted polynomial vanishes there
    x = np.array(list(sp.coded_point.values()))
    h = 1e-5
    for i in range(4):
        e = np.zeros(4)
        e[i] = h
        up = rs.predict(pd.DataFrame([x + e], columns=rs.factor_names_)).mean[0]
        down = rs.predict(pd.DataFrame([x - e], columns=rs.factor_names_)).mean[0]
        assert abs(up - down) / (2 * h) < 1e-6
    # the ridge path from the centre rises monotonically with radius
    path = rs.steepest_ascent([0, 0.5, 1.0, 1.5]).frame
    assert np.all(np.diff(path["predicted"]) > 0)


def test_sas_mbt_saddle_matches_rsreg():
    # SAS PROC RSREG output: response mean 79.916667, root MSE 4.615964, R-square 0.8003;
    # lack of fit highly significant; the surface is a saddle (no unique optimum).
    rs = ResponseSurface("quadratic").fit(mbt(), "MBT", MBT_FACTORS)
    assert rs.y_.mean() == pytest.approx(79.916667, abs=5e-7)
    assert rs.summary().s == pytest.approx(4.615964, abs=5e-7)
    assert rs.summary().r2 == pytest.approx(0.8003, abs=5e-5)
    table = rs.anova()
    assert table.loc["Pure Error", "DF"] == 3  # (12, 250) three times, (4, 250) twice
    assert table.loc["Lack-of-Fit", "P-Value"] < 0.01
    assert rs.canonical().nature == "saddle"
    # SAS's coding (x - 12)/8, (x - 250)/30 is ours: low/high 4..20 and 220..280
    assert [c.centre for c in rs.factors_] == [12.0, 250.0]
    assert [c.half_range for c in rs.factors_] == [8.0, 30.0]


def test_codata_rising_ridge():
    # rsm vignette on codata: with the default threshold one eigenvalue is treated as zero
    # (a ridge); with threshold = 0 the stationary point is at about (-15, 15), far outside.
    rs = ResponseSurface("quadratic").fit(codata(), "y", ["x1", "x2"])
    can = rs.canonical()
    assert can.nature == "ridge"
    assert np.linalg.norm(can.stationary_coded) < 2.0
    far = rs.canonical(threshold=0.0)
    assert far.stationary_coded[0] == pytest.approx(-15, abs=1.5)
    assert far.stationary_coded[1] == pytest.approx(15, abs=1.5)
    assert not rs.stationary_point().inside


# ----------------------------------------------------------------------------- against statsmodels


@pytest.fixture(scope="module")
def ccd():
    frame, factors = random_ccd()
    return frame, factors, ResponseSurface("quadratic").fit(frame, "y", factors, blocks="block")


def _coded_frame(frame, factors):
    out = frame.copy()
    for name, f in zip(["x1", "x2", "x3"], factors, strict=True):
        out[name] = (frame[f.name] - (f.low + f.high) / 2) / ((f.high - f.low) / 2)
    return out


FORMULA = ("y ~ C(block, Sum) + x1 + x2 + x3 + I(x1**2) + I(x2**2) + I(x3**2) + I(x1*x2)"
           " + I(x1*x3) + I(x2*x3)")  # fmt: skip


def test_coefficients_and_se_match_statsmodels_formula(ccd):
    frame, factors, rs = ccd
    ref = smf.ols(FORMULA, data=_coded_frame(frame, factors)).fit()
    table = rs.coefficients()
    np.testing.assert_allclose(table["coef"].to_numpy(), ref.params.to_numpy(), rtol=1e-10)
    np.testing.assert_allclose(table["se"].to_numpy(), ref.bse.to_numpy(), rtol=1e-10)
    np.testing.assert_allclose(table["p"].to_numpy(), ref.pvalues.to_numpy(), rtol=1e-8)


def test_natural_coefficients_match_natural_fit(ccd):
    frame, factors, rs = ccd
    f = ("y ~ C(block, Sum) + u + v + w + I(u**2) + I(v**2) + I(w**2) + I(u*v) + I(u*w)"
         " + I(v*w)")  # fmt: skip
    ref = smf.ols(f, data=frame).fit()
    table = rs.coefficients(coded=False)
    order = ["Constant", "block[1]", "u", "v", "w", "u*u", "v*v", "w*w", "u*v", "u*w", "v*w"]
    np.testing.assert_allclose(table.loc[order, "coef"], ref.params.to_numpy(), rtol=1e-8)
    np.testing.assert_allclose(table.loc[order, "se"], ref.bse.to_numpy(), rtol=1e-8)
    eq = rs.equation(coded=False)
    for name in order[2:]:
        assert eq.coefficients[name] == pytest.approx(table.loc[name, "coef"], rel=1e-10)


def test_vif_matches_statsmodels(ccd):
    _, _, rs = ccd
    vif = rs.coefficients()["vif"]
    for j, name in enumerate(rs.columns_):
        if j == 0:
            assert np.isnan(vif[name])
            continue
        assert vif[name] == pytest.approx(variance_inflation_factor(rs.X_, j), rel=1e-9)


def test_adjusted_ss_matches_type3_refits(ccd):
    frame, factors, rs = ccd
    table = rs.anova()
    full = sm.OLS(rs.y_, rs.X_).fit().ssr
    groups = {"Linear": ["u", "v", "w"], "Square": ["u*u", "v*v", "w*w"],
              "Blocks": ["block[1]"], "v*w": ["v*w"], "u*u": ["u*u"]}  # fmt: skip
    for row, cols in groups.items():
        keep = [j for j, c in enumerate(rs.columns_) if c not in cols]
        reduced = sm.OLS(rs.y_, rs.X_[:, keep]).fit().ssr
        assert table.loc[row, "Adj SS"] == pytest.approx(reduced - full, rel=1e-9)
        assert table.loc[row, "DF"] == len(cols)
    sst = np.sum((rs.y_ - rs.y_.mean()) ** 2)
    assert table.loc["Model", "Adj SS"] + table.loc["Error", "Adj SS"] == pytest.approx(sst)
    assert table.loc["Total", "DF"] == len(frame) - 1
    expected_rows = ["Model", "Blocks", "Linear", "u", "v", "w", "Square", "u*u", "v*v", "w*w",
                     "2-Way Interaction", "u*v", "u*w", "v*w", "Error", "Lack-of-Fit",
                     "Pure Error", "Total"]  # fmt: skip
    assert list(table.index) == expected_rows
    assert list(table.columns) == ["DF", "Adj SS", "Adj MS", "F-Value", "P-Value"]


def test_sequential_ss_matches_statsmodels_type1(ccd):
    frame, factors, rs = ccd
    f = ("y ~ C(block, Sum) + x1 + x2 + x3 + I(x1*x2) + I(x1*x3) + I(x2*x3) + I(x1**2)"
         " + I(x2**2) + I(x3**2)")  # fmt: skip
    ref = sm.stats.anova_lm(smf.ols(f, data=_coded_frame(frame, factors)).fit(), typ=1)
    seq = rs.anova(kind="sequential")
    assert seq.loc["Blocks", "Seq SS"] == pytest.approx(ref["sum_sq"].iloc[0], rel=1e-9)
    assert seq.loc["Linear", "Seq SS"] == pytest.approx(ref["sum_sq"].iloc[1:4].sum(), rel=1e-9)
    assert seq.loc["2-Way Interaction", "Seq SS"] == pytest.approx(
        ref["sum_sq"].iloc[4:7].sum(), rel=1e-9
    )
    assert seq.loc["Square", "Seq SS"] == pytest.approx(ref["sum_sq"].iloc[7:10].sum(), rel=1e-9)


def test_press_equals_leave_one_out_refits(ccd):
    _, _, rs = ccd
    press = 0.0
    for i in range(rs.n_):
        keep = np.arange(rs.n_) != i
        beta = np.linalg.lstsq(rs.X_[keep], rs.y_[keep], rcond=None)[0]
        press += (rs.y_[i] - rs.X_[i] @ beta) ** 2
    s = rs.summary()
    assert s.press == pytest.approx(press, rel=1e-9)
    assert s.r2_pred == pytest.approx(1 - press / rs.sst_, rel=1e-9)
    assert s.df_resid == rs.n_ - len(rs.columns_)


def test_intervals_match_statsmodels_get_prediction(ccd):
    frame, factors, rs = ccd
    ref = smf.ols(FORMULA, data=_coded_frame(frame, factors)).fit()
    pts = frame.iloc[[0, 5, 13]]
    sf = ref.get_prediction(_coded_frame(pts, factors)).summary_frame(alpha=0.10)
    conf = rs.predict(pts, interval="confidence", level=0.90)
    pred = rs.predict(pts, interval="prediction", level=0.90)
    np.testing.assert_allclose(conf.mean, sf["mean"], rtol=1e-10)
    np.testing.assert_allclose(conf.lower, sf["mean_ci_lower"], rtol=1e-10)
    np.testing.assert_allclose(pred.upper, sf["obs_ci_upper"], rtol=1e-10)
    plain = rs.predict(pts)
    assert isinstance(plain, Prediction) and plain.lower is None and plain.upper is None


def test_prediction_without_block_is_average_of_blocks(ccd):
    frame, _, rs = ccd
    x = frame.iloc[[2]][["u", "v", "w"]]
    b1 = rs.predict(x.assign(block="1")).mean[0]
    b2 = rs.predict(x.assign(block="2")).mean[0]
    assert rs.predict(x).mean[0] == pytest.approx((b1 + b2) / 2, rel=1e-12)
    assert rs.predict({"u": 20.0, "v": 0.3, "w": 2.0}).mean[0] == pytest.approx(
        rs.coefficients()["coef"]["Constant"], rel=1e-12
    )


def test_out_of_range_prediction_warns(ccd):
    _, _, rs = ccd
    with pytest.warns(OutOfRangeWarning, match="u"):
        rs.predict({"u": 100.0, "v": 0.3, "w": 2.0})


# ----------------------------------------------------------------------------- seed 004


def test_seed004_anova_layout_and_eq7_roundtrip():
    # Table 3 DF column: Model 20, Linear 5, Square 5, 2-Way Interaction 10, Error 6, Total 26;
    # no replicates (one centre point), so no lack-of-fit rows. Data generated from eq. (7) with
    # noise; a noiseless version must give back eq. (7)'s natural-unit coefficients.
    frame = seed004_eq7_frame(noise=0.05)
    rs = ResponseSurface("quadratic", response_unit="t/h").fit(
        frame, "mass_flow_tph", SEED004_FACTORS
    )
    a = rs.anova()
    for row, df in {"Model": 20, "Linear": 5, "Square": 5, "2-Way Interaction": 10, "Error": 6,
                    "Total": 26}.items():  # fmt: skip
        assert a.loc[row, "DF"] == df
    assert "Lack-of-Fit" not in a.index and "Pure Error" not in a.index
    exact = seed004_eq7_frame(noise=0.0)
    with pytest.warns(PerfectFitWarning):
        rs0 = ResponseSurface("quadratic").fit(exact, "mass_flow_tph", SEED004_FACTORS)
    eq = rs0.equation(coded=False)
    for term, value in SEED004_EQ7.items():
        assert eq.coefficients[term] == pytest.approx(value, rel=1e-6, abs=1e-9)
    assert eq.text.startswith("mass_flow_tph = 24.4 - 0.0346 N + 0.305 clearance")


# ----------------------------------------------------------------------------- reduction


def test_reduce_removes_insignificant_terms_hierarchically(ccd):
    frame, factors, rs = ccd
    reduced = rs.reduce(alpha=0.05)
    # truth has no u*w, w*w or v*w of size comparable to noise except v*w = 0.3
    assert "u*w" not in reduced.terms_
    assert "u" in reduced.terms_ and "v" in reduced.terms_
    # hierarchy: every remaining product's factors stay as main effects
    for term in reduced.terms_:
        for part in term.split("*"):
            assert part in reduced.terms_
    c = reduced.coefficients()
    last = c.drop(index=["Constant", "block[1]"])
    # every term that could still be removed is significant
    removable = [t for t in reduced.terms_
                 if not any(t != o and all(p in o.split("*") for p in t.split("*"))
                            for o in reduced.terms_)]  # fmt: skip
    assert (last.loc[removable, "p"] <= 0.05).all()
    assert rs.terms_ != reduced.terms_  # original untouched
    assert len(rs.terms_) == 9


def test_reduce_non_hierarchical_can_drop_main_effect():
    rng = np.random.default_rng(3)
    x = np.repeat([-1.0, 0.0, 1.0], 6)
    z = np.tile([-1.0, 0.0, 1.0], 6)
    y = 5 + 3 * x**2 + 2 * z + rng.normal(0, 0.1, x.size)  # no linear x effect
    frame = pd.DataFrame({"x": x, "z": z, "y": y})
    rs = ResponseSurface(["x", "z", "x*x"]).fit(frame, "y", ["x", "z"])
    assert "x" in rs.reduce(hierarchical=True).terms_
    assert "x" not in rs.reduce(hierarchical=False).terms_


# ----------------------------------------------------------------------------- errors


def test_rank_deficient_cubic_on_face_centred_ccd_names_the_alias():
    cube = [(a, b) for a in (-1, 1) for b in (-1, 1)]
    axial = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    pts = np.array(cube + axial + [(0, 0)] * 5, float)
    y = np.random.default_rng(0).normal(size=len(pts))
    frame = pd.DataFrame({"A": pts[:, 0], "B": pts[:, 1], "y": y})
    with pytest.raises(ValueError, match=r"aliased.*A\*A\*A with A"):
        ResponseSurface("cubic").fit(frame, "y", ["A", "B"])


def test_saturated_model_raises_and_perfect_fit_warns_without_nans():
    frame = pd.DataFrame({"A": [-1.0, 1.0, 0.0], "y": [1.0, 3.0, 2.5]})
    with pytest.raises(ValueError, match="error degrees of freedom"):
        ResponseSurface("quadratic").fit(frame, "y", ["A"])
    exact = pd.DataFrame({"A": [-1.0, 1.0, 0.0, 0.5], "y": [1.0, 3.0, 2.0, 2.5]})
    with pytest.warns(PerfectFitWarning):
        rs = ResponseSurface("quadratic").fit(exact, "y", ["A"])
    table = rs.coefficients()
    assert not table[["coef", "se", "t", "p"]].isna().any().any()
    assert abs(table.loc["A", "t"]) > 1e6  # round-off residuals: inference is meaningless
    anova = rs.anova()
    assert not anova.loc[["Model", "Linear", "A"], ["F-Value", "P-Value"]].isna().any().any()


def test_bad_inputs_name_field_and_value():
    frame = pd.DataFrame({"A": [-1.0, 1.0, 0.0, 0.5, 0.2], "y": [1.0, 3.0, 2.0, np.nan, 1]})
    with pytest.raises(ValueError, match="response column 'y' must be finite"):
        ResponseSurface("linear").fit(frame, "y", ["A"])
    with pytest.raises(ValueError, match="factor column 'B' must be in the data"):
        ResponseSurface("linear").fit(frame, "A", ["B"])
    with pytest.raises(ValueError, match="model must be one of"):
        ResponseSurface("quartic").fit(frame, "A", ["y"])
    with pytest.raises(ValueError, match="high must be > low"):
        ResponseSurface("linear").fit(frame, "y", [Factor("A", 1, 1)])
    with pytest.raises(ValueError, match="must be fitted first"):
        ResponseSurface().anova()


# ----------------------------------------------------------------------------- helpers


def test_steepest_ascent_first_order_path_is_gradient_direction():
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, (12, 2))
    y = 3 + 2 * x[:, 0] - 1 * x[:, 1] + rng.normal(0, 0.01, 12)
    rs = ResponseSurface("linear").fit(pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": y}), "y",
                                       ["a", "b"])  # fmt: skip
    path = rs.steepest_ascent([0.0, 1.0, 2.0]).frame
    b = rs.coefficients()["coef"][["a", "b"]].to_numpy()
    np.testing.assert_allclose(
        path[["a_coded", "b_coded"]].to_numpy()[2], 2 * b / np.linalg.norm(b)
    )
    with pytest.raises(ValueError, match="first-order"):
        rs.stationary_point()


def test_ridge_path_maximises_on_each_sphere(chem):
    path = chem.steepest_ascent([0.25, 0.75]).frame
    angles = np.linspace(0, 2 * np.pi, 3601)
    for _, row in path.iterrows():
        r = row["distance"]
        pts = np.column_stack([r * np.cos(angles), r * np.sin(angles)])
        best = chem._predict_coded(pts).max()
        assert row["predicted"] == pytest.approx(best, abs=1e-5)
        assert np.hypot(row["Time_coded"], row["Temp_coded"]) == pytest.approx(r)


def test_solve_for_roots_and_unreachable(chem):
    sol = chem.solve_for("Time", 82.0, {"Temp": 175.0})
    for root in sol.roots:
        assert chem.predict({"Time": root, "Temp": 175.0}).mean[0] == pytest.approx(82.0, abs=1e-9)
    assert len(sol.roots) == 2 and sol.value in sol.roots
    # quadratic in Time: roots from the closed form
    c = chem.coefficients()["coef"]
    t = 0.0  # Temp coded
    a2, a1 = c["Time*Time"], c["Time"] + c["Time*Temp"] * t
    a0 = c["Constant"] + c["Temp"] * t + c["Temp*Temp"] * t * t - 82.0
    closed = np.sort(85 + 5 * np.roots([a2, a1, a0]).real)
    np.testing.assert_allclose(sol.roots, closed, rtol=1e-10)
    with pytest.raises(ValueError, match=r"unreachable with Time in \[77.93, 92.07\]"):
        chem.solve_for("Time", 95.0, {"Temp": 175.0})
    with pytest.raises(ValueError, match="fixed must give a value for"):
        chem.solve_for("Time", 82.0, {})


def test_save_load_roundtrip(tmp_path, chem):
    path = tmp_path / "yield.json"
    chem.save(path)
    back = ResponseSurface.load(path)
    pd.testing.assert_frame_equal(back.anova(), chem.anova())
    pd.testing.assert_frame_equal(back.coefficients(), chem.coefficients())
    assert back.stationary_point().point == pytest.approx(chem.stationary_point().point)


def test_equation_coded_text(chem):
    eq = chem.equation(coded=True, digits=4)
    assert eq.text.startswith("Yield = 81.87 + 0.9325 Time + 0.5777 Temp - 1.309 Time*Time")
    assert eq.block_offsets["B1"] == pytest.approx(-eq.block_offsets["B2"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert str(eq) == eq.text


# ----------------------------------------------------------------------------- doe integration


def test_fit_on_doe_blocked_ccd():
    from screwdoe import doe

    factors = [doe.Factor("speed_rpm", 150, 250, "rpm"), doe.Factor("pitch", 60, 100, "mm")]
    design = doe.central_composite(factors, blocks=True)
    data = design.natural.copy()
    c = design.coded
    x1, x2 = c["speed_rpm"].to_numpy(), c["pitch"].to_numpy()
    rng = np.random.default_rng(12)
    data["mass_flow"] = (2.0 + 0.5 * x1 + 0.2 * x2 - 0.1 * x1**2 + 0.05 * x1 * x2
                         + np.where(data["block"] == 1, 0.1, -0.1)
                         + rng.normal(0, 0.01, len(data)))  # fmt: skip
    rs = ResponseSurface("quadratic").fit(data, "mass_flow", factors, blocks="block")
    table = rs.anova()
    centres = data[data["point_type"] == "center"].groupby("block").size()
    assert table.loc["Pure Error", "DF"] == int((centres - 1).sum())
    assert table.loc["Lack-of-Fit", "DF"] == rs.df_resid_ - table.loc["Pure Error", "DF"]
    coef = rs.coefficients()["coef"]
    assert coef["speed_rpm"] == pytest.approx(0.5, abs=0.02)
    assert coef["speed_rpm*speed_rpm"] == pytest.approx(-0.1, abs=0.02)
    assert coef["block[1]"] == pytest.approx(0.1, abs=0.02)


# ----------------------------------------------------------------------------- Monte Carlo (slow)


@pytest.mark.slow
def test_interval_coverage_and_lack_of_fit_size_monte_carlo():
    # Under a correct quadratic model with normal errors on the ChemReact design (2 blocks),
    # 95% confidence intervals for the mean must cover the truth 95% of the time and the
    # lack-of-fit F test (pure error within blocks) must reject 5% of the time.
    base = chem_react()
    rs0 = ResponseSurface("quadratic").fit(base, "Yield", CHEM_FACTORS, blocks="Block")
    truth = rs0.fitted_
    point = base.iloc[[0]][["Time", "Temp", "Block"]]
    true_mean = truth[0]
    rng = np.random.default_rng(2024)
    n_sim, covered, rejected = 2000, 0, 0
    for _ in range(n_sim):
        data = base.assign(Yield=truth + rng.normal(0, 0.2, len(base)))
        rs = ResponseSurface("quadratic").fit(data, "Yield", CHEM_FACTORS, blocks="Block")
        ci = rs.predict(point, interval="confidence")
        covered += ci.lower[0] <= true_mean <= ci.upper[0]
        rejected += rs.anova().loc["Lack-of-Fit", "P-Value"] < 0.05
    se = np.sqrt(0.05 * 0.95 / n_sim)  # binomial standard error, ~0.0049
    assert abs(covered / n_sim - 0.95) < 3.5 * se
    assert abs(rejected / n_sim - 0.05) < 3.5 * se
    print(f"coverage {covered / n_sim:.4f}, lack-of-fit size {rejected / n_sim:.4f}")

"""VIF, D-efficiency and condition number against statsmodels, numpy and hand-derived values."""

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.outliers_influence import variance_inflation_factor

from screwdoe.doe import box_behnken, central_composite, full_factorial
from screwdoe.doe._quality import condition_number, d_efficiency, model_matrix, vif


@pytest.mark.parametrize(
    "design",
    [
        central_composite(3, alpha="face", center=(2, 1)),
        box_behnken(4, center=3),
        central_composite(5, generators=["E=ABCD"], alpha=2, center=1),
    ],
    ids=["ccf3", "bbd4", "ccd5-half"],
)
def test_vif_matches_statsmodels(design):
    x = design.model_matrix("quadratic")
    ours = vif(x)
    theirs = [variance_inflation_factor(x.to_numpy(), j) for j in range(1, x.shape[1])]
    np.testing.assert_allclose(ours.to_numpy(), theirs, rtol=1e-10)


def test_vif_of_the_13_run_two_factor_ccd():
    # 2 factors, alpha = sqrt(2), 5 centre points: linear and interaction VIF 1, squares 1.02
    # (the value Minitab prints for this textbook design); exact value from the algebra:
    # the squared columns correlate with r = -1/7.67..., VIF = 1 / (1 - r**2)
    d = central_composite(2, alpha="rotatable", center=5)
    v = d.vif("quadratic")
    assert v["x1"] == pytest.approx(1.0) and v["x1*x2"] == pytest.approx(1.0)
    assert round(v["x1*x1"], 2) == 1.02
    sq = d.model_matrix()[["x1*x1", "x2*x2"]].to_numpy()
    r = np.corrcoef(sq, rowvar=False)[0, 1]
    assert v["x1*x1"] == pytest.approx(1 / (1 - r**2))


def test_d_efficiency_of_two_level_factorial_is_100_percent():
    d = full_factorial(4)
    assert d.d_efficiency("linear") == pytest.approx(100.0)
    assert d.d_efficiency("interaction") == pytest.approx(100.0)


@pytest.mark.parametrize(
    "design",
    [
        central_composite(3, alpha="rotatable", center=(4, 2)),
        box_behnken(3),
        full_factorial(3, levels=3),
    ],
    ids=["ccd3", "bbd3", "3^3"],
)
def test_d_efficiency_matches_pydoe3(design):
    from pyDOE3.doe_optimal.efficiency import d_efficiency as pydoe_d_efficiency

    x = design.model_matrix("quadratic")
    assert d_efficiency(x) == pytest.approx(pydoe_d_efficiency(x.to_numpy()), rel=1e-10)


def test_d_efficiency_of_3x3_factorial_quadratic_by_hand():
    # X'X of the 3^2 factorial for (1, A, B, AA, BB, AB): det = 36 * 6 * 6 * 4 = 5184,
    # D-eff = 100 * 5184**(1/6) / 9 = 46.22 %
    d = full_factorial(2, levels=3)
    assert d.d_efficiency("quadratic") == pytest.approx(100 * 5184 ** (1 / 6) / 9)
    assert d.d_efficiency("quadratic") == pytest.approx(46.22, abs=0.01)


def test_condition_number_is_cond_of_X_squared_and_one_when_orthogonal():
    d = central_composite(3, alpha="rotatable", center=(2, 2))
    x = d.model_matrix("quadratic")
    assert condition_number(x) == pytest.approx(np.linalg.cond(x.to_numpy()) ** 2)
    assert full_factorial(3).condition_number("interaction") == pytest.approx(1.0)


def test_non_estimable_model_is_reported():
    d = full_factorial(3, center=3)  # 11 runs, but squares cannot be separated
    with pytest.raises(ValueError, match=r"not estimable with this design \(model matrix rank"):
        d.vif("quadratic")
    assert d.d_efficiency("quadratic") == 0.0
    assert d.condition_number("quadratic") == float("inf")
    cube = full_factorial(3)
    with pytest.raises(ValueError, match=r"\(10 coefficients but only 8 runs\)"):
        vif(model_matrix(cube.points(), cube.factor_names, "quadratic"))


def test_model_matrix_columns():
    x = model_matrix(np.array([[1.0, 2.0], [3.0, 4.0]]), ["a", "b"], "interaction")
    assert isinstance(x, pd.DataFrame)
    assert x.columns.tolist() == ["Intercept", "a", "b", "a*b"]
    np.testing.assert_allclose(x.to_numpy(), [[1, 1, 2, 2], [1, 3, 4, 12]])
    assert d_efficiency(x.iloc[:, :2]) > 0

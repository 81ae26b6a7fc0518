"""ANOVA building blocks: pure error, extra sums of squares, F tests, table layout."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
from scipy import stats

from screwdoe.surrogate import ResponseSurface
from screwdoe.surrogate._anova import _f_and_p, extra_ss, pure_error


def test_pure_error_by_hand():
    y = np.array([1.0, 2.0, 4.0, 10.0, 12.0, 7.0])
    keys = np.array([[0, 0], [0, 0], [0, 0], [1, 0], [1, 0], [1, 1]], float)
    ss, df = pure_error(y, keys)
    # groups {1,2,4}: mean 7/3, SS = 4.6667; {10,12}: SS = 2; {7}: 0
    assert ss == pytest.approx(14 / 3 + 2.0) and df == 3


def test_f_and_p_and_zero_denominator():
    f, p = _f_and_p(6.0, 2.0, 2, 10)
    assert f == 3.0 and p == pytest.approx(stats.f.sf(3.0, 2, 10))
    assert _f_and_p(1.0, 0.0, 1, 5) == (np.inf, 0.0)
    assert _f_and_p(0.0, 0.0, 1, 5) == (0.0, 1.0)


def test_extra_ss_equals_refit_and_no_replicates_no_lof():
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, (15, 2))
    y = 1 + x[:, 0] - 2 * x[:, 1] + 0.5 * x[:, 0] ** 2 + rng.normal(0, 0.1, 15)
    rs = ResponseSurface("quadratic").fit(pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": y}),
                                          "y", ["a", "b"])  # fmt: skip
    inputs = rs._anova_inputs()
    idx = [rs.columns_.index("a*a"), rs.columns_.index("a*b")]
    keep = [j for j in range(len(rs.columns_)) if j not in idx]
    reduced = sm.OLS(rs.y_, rs.X_[:, keep]).fit().ssr
    assert extra_ss(inputs, idx) == pytest.approx(reduced - rs.ssr_, rel=1e-10)
    table = rs.anova()
    assert "Lack-of-Fit" not in table.index and "Pure Error" not in table.index
    # F of each single-DF term equals the squared t of its coefficient
    t = rs.coefficients()["t"]
    for term in rs.terms_:
        assert table.loc[term, "F-Value"] == pytest.approx(t[term] ** 2, rel=1e-10)

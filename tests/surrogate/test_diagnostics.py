"""Regression diagnostics against statsmodels' OLSInfluence."""

from __future__ import annotations

import numpy as np
import statsmodels.api as sm
from rs_published_data import random_ccd
from statsmodels.stats.outliers_influence import OLSInfluence

from screwdoe.surrogate import ResponseSurface


def test_diagnostics_match_statsmodels_influence():
    frame, factors = random_ccd(seed=11)
    frame.loc[3, "y"] += 3.0  # an outlier that must be flagged "R"
    rs = ResponseSurface("quadratic").fit(frame, "y", factors, blocks="block")
    d = rs.diagnostics()
    infl = OLSInfluence(sm.OLS(rs.y_, rs.X_).fit())
    np.testing.assert_allclose(d["leverage"], infl.hat_matrix_diag, rtol=1e-10)
    np.testing.assert_allclose(d["std_resid"], infl.resid_studentized_internal, rtol=1e-10)
    np.testing.assert_allclose(d["del_resid"], infl.resid_studentized_external, rtol=1e-10)
    np.testing.assert_allclose(d["cooks_d"], infl.cooks_distance[0], rtol=1e-10)
    np.testing.assert_allclose(d["observed"] - d["fitted"], d["residual"], atol=1e-12)
    assert "R" in d.loc[3, "flag"]
    assert set(d["flag"]) <= {"", "R", "X", "RX"}
    n, p = rs.X_.shape
    assert (d["flag"].str.contains("X") == (d["leverage"] > 3 * p / n)).all()

"""The Mohr-Coulomb fit against exact lines and statsmodels' OLS
(screwdoe.solver.bulk_tests._yield_locus)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import statsmodels.api as sm

from screwdoe.solver.bulk_tests import fit_yield_locus


def test_points_on_a_line_give_its_angle_and_cohesion():
    sigma = np.array([2e3, 5e3, 10e3, 20e3])
    loc = fit_yield_locus(sigma, 300.0 + sigma * math.tan(math.radians(31.0)))
    assert loc.friction_angle_deg == pytest.approx(31.0, rel=1e-12)
    assert loc.cohesion == pytest.approx(300.0, rel=1e-9)
    assert loc.friction_angle_stderr_deg == pytest.approx(0.0, abs=1e-9)
    assert loc.r_squared == pytest.approx(1.0)
    assert loc.shear_stress(0.0) == pytest.approx(300.0, rel=1e-9)


def test_scattered_points_match_statsmodels_ols():
    rng = np.random.default_rng(3)
    sigma = np.repeat([3e3, 6e3, 9e3, 12e3], 2)
    tau = 50.0 + 0.6 * sigma + rng.normal(0.0, 150.0, sigma.size)
    loc = fit_yield_locus(sigma, tau)
    ref = sm.OLS(tau, sm.add_constant(sigma)).fit()
    assert loc.cohesion == pytest.approx(ref.params[0], rel=1e-9)
    assert loc.slope == pytest.approx(ref.params[1], rel=1e-9)
    assert loc.cohesion_stderr == pytest.approx(ref.bse[0], rel=1e-9)
    # the angle's error is the slope's through d(atan b)/db
    assert loc.friction_angle_stderr_deg == pytest.approx(
        math.degrees(ref.bse[1] / (1 + ref.params[1] ** 2)), rel=1e-9)  # fmt: skip
    assert loc.r_squared == pytest.approx(ref.rsquared, rel=1e-9)
    assert loc.n_points == 8


def test_two_points_have_no_standard_error():
    loc = fit_yield_locus([1e3, 2e3], [600.0, 1200.0])
    assert loc.friction_angle_deg == pytest.approx(math.degrees(math.atan(0.6)))
    assert math.isnan(loc.friction_angle_stderr_deg) and math.isnan(loc.cohesion_stderr)


@pytest.mark.parametrize(("sigma", "tau", "message"), [
    ([1e3], [600.0], "normal_stress must hold >= 2 finite points"),
    ([1e3, 1e3], [600.0, 700.0], "normal_stress must hold >= 2 distinct values"),
    ([1e3, 2e3], [600.0], "shear_stress must have one value per normal stress"),
    ([1e3, math.nan], [600.0, 1.0], "normal_stress must hold >= 2 finite points"),
])  # fmt: skip
def test_bad_points_are_refused(sigma, tau, message):
    with pytest.raises(ValueError, match=message):
        fit_yield_locus(sigma, tau)

"""Convergence evidence against published and hand-computed three-level examples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from screwdoe.surrogate import ConvergenceEvidence, assess_convergence, plot_convergence
from screwdoe.surrogate._convergence import ORDER_MAX, _observed_order


def _h_from_cells(*cells):
    """Representative 2-D cell size h = (1 / N)^(1/2) (Celik et al. 2008, eq. 1)."""
    return [(1.0 / n) ** 0.5 for n in cells]


# Celik et al. (2008) "Procedure for estimation and reporting of uncertainty due to
# discretization in CFD applications", ASME J. Fluids Eng. 130, 078001, Table 1:
# (cells, phi_1..3, published p, phi_ext21, e_a21, GCI_fine21), percentages as printed.
CELIK_MONOTONE = [
    ((18000, 8000, 4500), (6.063, 5.972, 5.863), 1.53, 6.1685, 1.5, 2.2),
    ((18000, 4500, 980), (10.7880, 10.7250, 10.6050), 0.75, 10.8801, 0.6, 1.1),
]
CELIK_OSCILLATING = ((18000, 4500, 980), (6.0042, 5.9624, 6.0909), 1.51, 6.0269, 0.7, 0.5)


@pytest.mark.parametrize("case", CELIK_MONOTONE, ids=["reattachment", "velocity_p_below_1"])
def test_celik_table1_monotone_columns(case):
    cells, phi, p, ext, ea, gci = case
    ev = assess_convergence(_h_from_cells(*cells), phi, [0.0, 0.0, 0.0])
    assert ev.verdict == "monotone"
    assert ev.order == pytest.approx(p, abs=0.005)
    assert ev.extrapolated == pytest.approx(ext, abs=0.00005)
    assert abs(ev.relative_change) * 100 == pytest.approx(ea, abs=0.05)
    assert ev.extrapolated_relative_error == pytest.approx(abs(ext - phi[0]) / ext, abs=1e-5)
    assert ev.gci_fine * 100 == pytest.approx(gci, abs=0.05)
    assert ev.safety_factor == 1.25
    assert ev.order_method == "fixed_point"  # both columns have r21 != r32
    half = ev.gci_fine * abs(phi[0])
    assert (ev.band_lower, ev.band_upper) == pytest.approx((phi[0] - half, phi[0] + half))


def test_celik_table1_oscillating_column():
    cells, phi, p, ext, ea, gci = CELIK_OSCILLATING
    h = _h_from_cells(*cells)
    # the three-level relation with s = -1 reproduces the published order and extrapolation ...
    r21, r32 = h[1] / h[0], h[2] / h[1]
    found = _observed_order(r21, r32, phi[1] - phi[0], phi[2] - phi[1])
    assert found.p == pytest.approx(p, abs=0.005)
    rp = r21**found.p
    assert (rp * phi[0] - phi[1]) / (rp - 1) == pytest.approx(ext, abs=0.00005)
    # ... but the evidence refuses to extrapolate an oscillating sequence and says why
    ev = assess_convergence(h, phi, [0.0, 0.0, 0.0])
    assert ev.verdict == "oscillating"
    assert ev.order is None and ev.extrapolated is None and ev.gci_fine is None
    assert ev.band_kind is None
    assert "opposite sign" in ev.reason
    assert not ev.monotone


def test_hand_computed_constant_ratio():
    # h = 1, 2, 4 mm; e21 = 0.4, e32 = 0.8 -> p = ln 2 / ln 2 = 1; f_ext = (2*10 - 10.4) / 1
    # = 9.6; GCI = 1.25 * 0.04 / (2 - 1) = 0.05; band 10 -+ 0.5
    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.4, 11.2], [0.01, 0.01, 0.01])
    assert ev.verdict == "monotone" and ev.order_method == "closed_form"
    assert ev.order == pytest.approx(1.0, rel=1e-12)
    assert ev.extrapolated == pytest.approx(9.6, rel=1e-12)
    assert ev.relative_change == pytest.approx(-0.04, rel=1e-12)
    assert ev.gci_fine == pytest.approx(0.05, rel=1e-12)
    assert (ev.band_lower, ev.band_upper) == pytest.approx((9.5, 10.5), rel=1e-12)
    # f_ext = 2 f1 - f2: se = sqrt(4 * 0.01^2 + 0.01^2)
    assert ev.extrapolated_stderr == pytest.approx(0.01 * math.sqrt(5), rel=1e-12)


@pytest.mark.parametrize(
    "h, method",
    [
        ([0.002, 0.004, 0.008], "closed_form"),
        ([0.0027, 0.0036, 0.0054], "fixed_point"),
        # r32 = 1.67 > r21^2 = 1.44: the fixed-point map stops contracting; bracketed root
        ([0.001, 0.0012, 0.002], "bracketed"),
        # |e32| < |e21| yet converging: the ratio criterion is per unit ln h, not |e32| > |e21|
        ([0.001, 0.002, 0.0022], "fixed_point"),
    ],
)
@pytest.mark.parametrize("p", [0.7, 1.0, 2.0])
def test_power_law_recovers_f0_and_p_exactly(h, method, p):
    f0, c = 5.3, -40.0
    h = np.array(h)
    f = f0 + c * (h / h[0]) ** p * 0.1
    ev = assess_convergence(h, f, np.zeros(3))
    assert ev.verdict == "monotone"
    assert ev.order_method == method
    assert ev.order == pytest.approx(p, rel=1e-9)
    assert ev.extrapolated == pytest.approx(f0, rel=1e-9)
    # for an exact power law |f1 - f2| / (r^p - 1) = |f1 - f0|, so the GCI band half-width is
    # 1.25 |f1 - f0| and the band holds f0
    assert ev.band_upper - f[0] == pytest.approx(1.25 * abs(f[0] - f0), rel=1e-9)
    assert ev.band_lower < f0 < ev.band_upper


def test_levels_are_sorted_finest_first():
    ev = assess_convergence([4e-3, 1e-3, 2e-3], [11.2, 10.0, 10.4], [0.03, 0.01, 0.02])
    np.testing.assert_array_equal(ev.h, [1e-3, 2e-3, 4e-3])
    np.testing.assert_array_equal(ev.mean, [10.0, 10.4, 11.2])
    np.testing.assert_array_equal(ev.stderr, [0.01, 0.02, 0.03])
    frame = ev.to_frame()
    np.testing.assert_allclose(frame["change"].to_numpy()[:2], [-0.4, -0.8])
    expected_se = [np.hypot(0.01, 0.02), np.hypot(0.02, 0.03)]
    np.testing.assert_allclose(frame["change_stderr"].to_numpy()[:2], expected_se)
    assert frame["change_within_noise"].tolist()[:2] == [False, False]
    assert frame["change_within_noise"].isna().tolist() == [False, False, True]


def test_converged_within_noise_fits_no_order():
    se = 0.05
    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.05, 10.5], [se, se, se])
    z = stats.norm.ppf(0.975)
    assert ev.verdict == "converged_within_noise"
    assert ev.order is None and ev.extrapolated is None and ev.gci_fine is None
    assert ev.band_kind == "noise"
    assert (ev.band_lower, ev.band_upper) == pytest.approx(
        (10.0 - z * se * math.sqrt(2), 10.0 + z * se * math.sqrt(2))
    )
    assert "no order is fitted to noise" in ev.reason


def test_noise_test_has_its_nominal_size():
    # a response that does not move at all: the finest change is declared within the noise
    # with probability `level` (the test uses the combined s.e. sqrt(se1^2 + se2^2))
    rng = np.random.default_rng(11)
    se = np.array([0.02, 0.03, 0.05])
    draws = 4000
    hits = 0
    for _ in range(draws):
        f = 7.0 + rng.normal(0.0, se)
        ev = assess_convergence([1e-3, 2e-3, 4e-3], f, se, level=0.9)
        hits += ev.verdict == "converged_within_noise"
    rate = hits / draws
    half = 3.5 * math.sqrt(0.9 * 0.1 / draws)
    assert 0.9 - half < rate < 0.9 + half


def test_finest_change_beyond_noise_after_a_flat_coarse_step_is_not_converged():
    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.6, 10.62], [0.05, 0.05, 0.05])
    assert ev.verdict == "diverging"
    assert ev.extrapolated is None
    assert "still moves" in ev.reason


def test_diverging_sequence_gets_no_extrapolation():
    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.8, 11.2], [0.01, 0.01, 0.01])
    assert ev.verdict == "diverging"
    assert ev.monotone  # one sign, but growing changes
    assert ev.order is None and ev.extrapolated is None and ev.band_kind is None
    assert "do not shrink" in ev.reason


def test_order_above_bound_is_a_clear_failure():
    # e21 = 1e-4, e32 = 1 at r = 2: p = log2(1e4) = 13.3 > ORDER_MAX
    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.0001, 11.0001], [0.0, 0.0, 0.0])
    assert ev.verdict == "order_failed"
    assert ev.extrapolated is None
    assert f"{ORDER_MAX}" in ev.reason and "13.29" in ev.reason


def test_four_levels_use_the_finest_three_and_report_the_coarse_wiggle():
    h = [1e-3, 2e-3, 4e-3, 8e-3]
    f = [10.0, 10.4, 11.2, 10.9]  # the coarsest level breaks the monotone run
    ev = assess_convergence(h, f, [0.01] * 4)
    assert ev.verdict == "monotone"
    assert ev.order == pytest.approx(1.0)
    assert ev.extrapolated == pytest.approx(9.6)
    assert not ev.monotone
    assert "coarser levels are not monotone" in ev.reason


def test_two_levels_with_assumed_order_use_safety_factor_three():
    ev = assess_convergence([1e-3, 2e-3], [10.0, 10.4], [0.01, 0.01], assumed_order=2.0)
    assert ev.verdict == "assumed_order" and ev.order_method == "assumed"
    assert ev.safety_factor == 3.0
    # f_ext = (4 * 10 - 10.4) / 3; GCI = 3 * 0.04 / 3
    assert ev.extrapolated == pytest.approx((40.0 - 10.4) / 3.0)
    assert ev.gci_fine == pytest.approx(0.04)


def test_extrapolated_stderr_matches_monte_carlo():
    rng = np.random.default_rng(3)
    se = np.array([0.04, 0.02])
    ev = assess_convergence([1e-3, 1.5e-3], [10.0, 10.5], se, assumed_order=1.0)
    draws = [
        assess_convergence(
            [1e-3, 1.5e-3], [10.0, 10.5] + rng.normal(0, se), se, assumed_order=1.0
        ).extrapolated
        for _ in range(3000)
    ]
    assert np.mean(draws) == pytest.approx(ev.extrapolated, abs=4 * ev.extrapolated_stderr / 55)
    assert np.std(draws) == pytest.approx(ev.extrapolated_stderr, rel=0.05)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(h=[1e-3, 2e-3], mean=[1, 2], stderr=[0, 0]), "h must have >= 3 levels"),
        (dict(h=[1e-3, 2e-3, 2e-3], mean=[1, 2, 3], stderr=[0, 0, 0]), "h must be distinct"),
        (dict(h=[-1e-3, 2e-3, 3e-3], mean=[1, 2, 3], stderr=[0, 0, 0]), "h must be > 0"),
        (dict(h=[1e-3, 2e-3, 3e-3], mean=[1, 2], stderr=[0, 0, 0]), "mean must have one value"),
        (dict(h=[1e-3, 2e-3, 3e-3], mean=[1, 2, 3], stderr=[0, -1, 0]), "stderr must be >= 0"),
        (dict(h=[1e-3, 2e-3, 3e-3], mean=[1, np.nan, 3], stderr=[0, 0, 0]), "mean must be finite"),
        (
            dict(h=[1e-3, 2e-3, 3e-3], mean=[1, 2, 3], stderr=[0, 0, 0], assumed_order=2.0),
            "assumed_order must be None with 3 levels",
        ),
        (dict(h=[1e-3, 2e-3, 3e-3], mean=[1, 2, 3], stderr=[0, 0, 0], level=1.0), "level must"),
    ],
)
def test_refusals_name_field_rule_and_value(kwargs, message):
    with pytest.raises(ValueError, match=message):
        assess_convergence(**kwargs)


def test_to_dict_is_json_ready():
    import json

    ev = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.4, 11.2], [0.01] * 3, response="x")
    doc = json.loads(json.dumps(ev.to_dict()))
    assert doc["verdict"] == "monotone" and doc["h"] == [1e-3, 2e-3, 4e-3]
    assert doc["extrapolated"] == pytest.approx(9.6)


def test_plot_shows_the_levels_error_bars_and_band(tmp_path):
    se = np.array([0.01, 0.02, 0.03])
    ev = assess_convergence(
        [1e-3, 2e-3, 4e-3], [10.0, 10.4, 11.2], se, response="mass_flow", unit="kg/s"
    )
    out = plot_convergence(ev, tmp_path / "conv.png")
    assert out.path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    z = stats.norm.ppf(0.975)
    np.testing.assert_allclose(out.data["parcel_size_mm"], [1.0, 2.0, 4.0])
    np.testing.assert_allclose(out.data["lower"], ev.mean - z * se)
    np.testing.assert_allclose(out.data["upper"], ev.mean + z * se)
    assert out.values["xlabel"] == "parcel size [mm]"
    assert out.values["ylabel"] == "mass_flow [kg/s]"
    assert out.values["extrapolated"] == pytest.approx(9.6)
    assert (out.values["band_lower"], out.values["band_upper"]) == pytest.approx((9.5, 10.5))

    osc = assess_convergence([1e-3, 2e-3, 4e-3], [10.0, 10.5, 9.8], se)
    out = plot_convergence(osc, tmp_path / "osc.png")
    assert out.values["verdict"] == "oscillating" and out.values["extrapolated"] is None
    with pytest.raises(ValueError, match="evidence must be a ConvergenceEvidence"):
        plot_convergence({"verdict": "monotone"}, tmp_path / "x.png")
    assert isinstance(ev, ConvergenceEvidence)

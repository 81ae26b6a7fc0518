import numpy as np
import pytest
from scipy import stats

from screwdoe.solver._steady_state import (
    ACCUMULATION_TOLERANCE,
    accumulating,
    batch_means,
    mser_truncation,
    steady_mean,
    trend_drifting,
)


def test_batch_means_of_a_pulse_per_period_equal_its_mean():
    # a discharge pulse once per revolution: the batch mean is the pulse's average
    period = 0.3
    t = np.linspace(0.0, 3.0, 3001)
    y = 2.0 + np.sin(2 * np.pi * t / period) + (np.mod(t, period) < 0.05) * 6.0
    starts, means = batch_means(t, y, period)
    assert len(starts) == 10
    fine = np.linspace(0, period, 200001)
    pulse = 2.0 + np.sin(2 * np.pi * fine / period) + (fine < 0.05) * 6.0
    assert np.allclose(means, np.trapezoid(pulse, fine) / period, rtol=1e-2)


def test_batch_means_are_exact_for_a_piecewise_constant_signal():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    y = np.array([np.nan, 1.0, 3.0, 5.0, 7.0, 9.0, 11.0])  # y[i] holds on (t[i-1], t[i]]
    _, means = batch_means(t, y, 1.2)
    # [0, 1.2]: 0.5*1 + 0.5*3 + 0.2*5 = 3.0; [1.2, 2.4]: 0.3*5 + 0.5*7 + 0.4*9 = 8.6
    assert means == pytest.approx([3.0 / 1.2, 8.6 / 1.2])


def test_transient_is_cut_and_the_mean_is_recovered():
    rng = np.random.default_rng(1)
    period = 0.2
    t = np.arange(0, 12.0 + 1e-9, 0.01)
    y = 5.0 - 4.0 * np.exp(-t / 0.5) + rng.normal(0, 0.3, t.size)
    est = steady_mean(t, y, period)
    assert est.steady
    assert 1.0 <= est.start_time <= 6.0  # after ~2-12 time constants
    assert abs(est.mean - 5.0) < 4 * est.stderr
    assert est.n_batches >= 30


def test_a_ramp_is_not_steady():
    t = np.arange(0, 5.0 + 1e-9, 0.01)
    est = steady_mean(t, 1.0 + 0.5 * t, 0.25)
    assert not est.steady


def test_mser_keeps_everything_for_stationary_noise():
    rng = np.random.default_rng(2)
    assert mser_truncation(rng.normal(size=50)) <= 10


def test_batch_means_standard_error_has_its_nominal_coverage():
    rng = np.random.default_rng(3)
    period, n_batches = 0.1, 20
    t = np.arange(0, period * n_batches + 1e-9, 0.005)
    quantile = stats.t.ppf(0.975, n_batches - 1)
    covered = 0
    trials = 400
    for _ in range(trials):
        y = 1.0 + rng.normal(0, 1.0, t.size)
        est = steady_mean(t, y, period)
        covered += abs(est.mean - 1.0) <= quantile * est.stderr
    # nominal 95 %; MSER truncation makes it slightly optimistic. Binomial sd is 1.1 %.
    assert 0.88 <= covered / trials <= 0.99


@pytest.mark.parametrize("period", [0.0, -1.0])
def test_bad_period_is_refused(period):
    with pytest.raises(ValueError, match="period must be > 0"):
        batch_means(np.arange(3.0), np.arange(3.0), period)


def test_short_stationary_noise_is_steady_at_about_the_trend_tests_level():
    # eight noisy revolutions with no drift: the trend test rejects about DRIFT_ALPHA of them
    # (MSER alone flagged nearly half of such series because its minimum sat at n/2)
    from screwdoe.solver._steady_state import trend_drifting

    rng = np.random.default_rng(5)
    trials = 2000
    flagged = sum(trend_drifting(1.0 + rng.normal(0, 0.05, 8)) for _ in range(trials))
    # binomial sd at p = 0.05 over 2000 trials is 0.5 %
    assert 0.03 <= flagged / trials <= 0.07


def test_a_trend_of_several_standard_errors_is_drifting():
    from screwdoe.solver._steady_state import trend_drifting

    rng = np.random.default_rng(6)
    series = 1.0 + 0.03 * np.arange(8) + rng.normal(0, 0.01, 8)
    assert trend_drifting(series)
    # a significant but tiny trend (0.3 % across the window) is below the tolerance
    assert not trend_drifting(1.0 + 0.0004 * np.arange(8) + rng.normal(0, 1e-5, 8))


def test_one_degree_of_freedom_cannot_reject_a_rise_of_a_third():
    # why the mass balance is needed: the window a hopper run at 8 housing diameters of head was
    # accepted on (seed 004's 10 mm clearance, quick, seed 0), mass flow per revolution in kg/s,
    # passes the trend test (t = 5.7 against the 5 % quantile 12.7 at one degree of freedom)
    assert not trend_drifting(np.array([1.256657, 1.531967, 1.678503]))


def test_a_hold_up_growing_against_the_throughput_is_accumulating():
    # the same run's hold-up, kg per revolution mean, grew 0.22 kg a revolution while
    # 0.45 kg a revolution passed the section (0.3 s revolutions)
    holdup = np.array([2.852851, 3.104606, 3.290336])
    conveyed = np.array([1.256657, 1.531967, 1.678503]) * 0.3
    assert accumulating(holdup, conveyed)
    # the balance is a ratio: the same growth against 20 times the throughput (a growth of
    # 2.4 % of it) is within the tolerance
    assert not accumulating(holdup, 20.0 * conveyed)


def test_a_balanced_hold_up_is_not_accumulating_and_nothing_conveyed_has_no_scale():
    rng = np.random.default_rng(7)
    conveyed = np.full(4, 0.5)
    holdup = 3.0 + rng.normal(0, 1e-4, 4)
    assert not accumulating(holdup, conveyed)
    assert accumulating(holdup + 2.0 * ACCUMULATION_TOLERANCE * 0.5 * np.arange(4), conveyed)
    assert not accumulating(holdup + np.arange(4), np.zeros(4))


def test_a_steady_hold_up_is_rarely_taken_for_accumulation():
    # revolutions 8-13 of a 14-revolution hopper run (seed 004's 10 mm clearance, quick, 2 D of
    # head, seed 0): hold-up 3.517 kg with a revolution-to-revolution sd of 0.0086 kg (0.0039
    # about its trend), 0.559 kg conveyed per revolution. On three-revolution windows the
    # tolerance is 2.8 standard errors of the slope: about 0.6 % of stationary windows are
    # flagged (binomial sd 0.12 % at 4000 trials).
    rng = np.random.default_rng(11)
    trials = 4000
    conveyed = np.full(3, 0.559)
    flagged = sum(accumulating(3.517 + rng.normal(0, 0.0086, 3), conveyed) for _ in range(trials))
    assert flagged / trials < 0.015
    # and a hold-up still filling at 5 % of the throughput a revolution is caught on most
    growing = 3.517 + 0.05 * 0.559 * np.arange(3)
    caught = sum(accumulating(growing + rng.normal(0, 0.0086, 3), conveyed) for _ in range(trials))
    assert caught / trials > 0.9

"""Section counting and steady-window reduction against exact and statistical references."""

from __future__ import annotations

import numpy as np
import pytest

from screwdoe.solver._conveyor_measure import SectionCounter, bed_kinematics, reduce_window


def test_periodic_section_count_is_the_exact_net_number_of_crossings():
    """Particles moving at constant speeds in a periodic box: the signed crossings of x_c in
    time T are floor((x0 + vT - x_c)/L) - floor((x0 - x_c)/L), whatever the sampling."""
    rng = np.random.default_rng(0)
    n, length, x_c = 200, 0.15, 0.075
    x0 = rng.uniform(0, length, n)
    v = rng.normal(0.05, 0.2, n)  # back-flow included
    m = rng.uniform(1e-4, 2e-4, n)
    tags = rng.integers(0, 3, n)
    counter = SectionCounter(x_c, 3, period=length)
    ids = np.arange(n)
    t_end, steps = 2.0, 400
    for t in np.linspace(0, t_end, steps + 1):
        counter.update(ids, np.mod(x0 + v * t, length), m, tags)
    crossings = np.floor((x0 + v * t_end - x_c) / length) - np.floor((x0 - x_c) / length)
    assert counter.total_mass == pytest.approx(np.sum(m * crossings), rel=1e-12)
    for k in range(3):
        assert counter.mass[k] == pytest.approx(np.sum((m * crossings)[tags == k]), abs=1e-15)
    assert counter.count.sum() == crossings.sum()


def test_open_section_counts_inserted_and_deleted_particles_once():
    counter = SectionCounter(0.5, 1)
    counter.update([0, 1, 2], [0.1, 0.4, 0.6], [1.0, 2.0, 4.0], [0, 0, 0])
    # 1 crosses forward, 2 goes back across, 3 is new upstream
    counter.update([0, 1, 2, 3], [0.2, 0.55, 0.45, 0.05], [1.0, 2.0, 4.0, 8.0], [0, 0, 0, 0])
    assert counter.total_mass == pytest.approx(2.0 - 4.0)
    # 0 and 2 leave through an outlet downstream (deleted while upstream of it -> crossed);
    # 1 is deleted after crossing already (no double count)
    counter.update([3], [0.06], [8.0], [0])
    assert counter.total_mass == pytest.approx(2.0 - 4.0 + 1.0 + 4.0)


def test_window_cuts_the_transient_and_gives_the_batch_means_error():
    rng = np.random.default_rng(4)
    n, sigma, level = 40, 0.05, 2.0
    k = np.arange(n)
    flow = level * (1 - 0.8 * np.exp(-k / 1.5)) + rng.normal(0, sigma, n)
    torque = 3.0 + rng.normal(0, 0.1, n)
    w = reduce_window({"mass_flow": flow, "torque": torque}, ("mass_flow", "torque"))
    assert w.steady and 2 <= w.start <= 10
    assert w.means["mass_flow"] == pytest.approx(level, abs=4 * sigma / np.sqrt(w.n_batches))
    assert w.stderrs["mass_flow"] == pytest.approx(sigma / np.sqrt(w.n_batches), rel=0.35)


def test_a_drifting_series_is_not_steady():
    flow = np.linspace(0.0, 1.0, 12)
    w = reduce_window({"mass_flow": flow, "torque": np.ones(12)}, ("mass_flow", "torque"))
    assert not w.steady


def test_ratio_standard_error_matches_monte_carlo():
    rng = np.random.default_rng(9)
    n, reps = 12, 4000
    estimates, errors = [], []
    for _ in range(reps):
        q = 2.0 + rng.normal(0, 0.1, n)
        p = 50.0 + 10.0 * (q - 2.0) + rng.normal(0, 1.0, n)  # correlated, as power and flow
        w = reduce_window({"power": p, "mass_flow": q}, ())
        r, e = w.ratio("power", "mass_flow", {"power": p, "mass_flow": q})
        estimates.append(r)
        errors.append(e)
    assert np.mean(errors) == pytest.approx(np.std(estimates), rel=0.1)


@pytest.mark.parametrize("omega", [4.19, -4.19])
def test_bed_kinematics_of_a_rigid_helical_motion_is_exact(omega):
    """A body turning at Omega about x and advancing at V: corotation Omega / omega and axial
    speed ratio V / (|omega| p / 2 pi), whatever the masses and where the particles sit."""
    rng = np.random.default_rng(1)
    n, pitch = 300, 0.075
    r = rng.uniform(0.035, 0.08, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    pos = np.column_stack([rng.uniform(0, 0.15, n), r * np.cos(phi), r * np.sin(phi)])
    m = rng.uniform(1e-4, 5e-4, n)
    spin, advance = 0.37 * omega, 0.021  # rad/s, m/s
    vel = np.column_stack([np.full(n, advance), -spin * pos[:, 2], spin * pos[:, 1]])
    axial, corotation = bed_kinematics(pos, vel, m, omega, pitch)
    assert corotation == pytest.approx(0.37, rel=1e-12)
    assert axial == pytest.approx(advance / (abs(omega) * pitch / (2 * np.pi)), rel=1e-12)


def test_bed_kinematics_weighs_by_moment_of_inertia_and_is_nan_when_empty():
    """Two particles turning at different rates: L / I, not the plain mean of the rates."""
    pos = np.array([[0.0, 0.04, 0.0], [0.0, 0.08, 0.0]])
    w1, w2 = 1.0, 3.0
    vel = np.array([[0.0, 0.0, w1 * 0.04], [0.0, 0.0, w2 * 0.08]])
    m = np.array([1.0, 1.0])
    _, corotation = bed_kinematics(pos, vel, m, 2.0, 0.1)
    expected = (w1 * 0.04**2 + w2 * 0.08**2) / (0.04**2 + 0.08**2) / 2.0
    assert corotation == pytest.approx(expected, rel=1e-12)
    axial, corotation = bed_kinematics(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 2.0, 0.1)
    assert np.isnan(axial) and np.isnan(corotation)


def test_a_window_whose_hold_up_still_grows_is_not_steady():
    # seed 004's 10 mm clearance at quick, 8 housing diameters of head, seed 0: per-revolution
    # mass flow (kg/s), torque (N m) and hold-up (kg) of 0.3 s revolutions. The trend tests
    # accept revolutions 2-4 (one degree of freedom each); the hold-up's balance does not.
    batches = {
        "mass_flow": np.array([1.092359, 1.079038, 1.256657, 1.531967, 1.678503]),
        "torque": np.array([0.996811, 1.106787, 1.445881, 1.861902, 2.066776]),
        "holdup_mass": np.array([2.233883, 2.569396, 2.852851, 3.104606, 3.290336]),
    }
    steering = ("mass_flow", "torque", "holdup_mass")
    assert reduce_window(batches, steering).steady
    w = reduce_window(batches, steering, balance=("holdup_mass", "mass_flow", 0.3))
    assert w.start == 2 and not w.steady

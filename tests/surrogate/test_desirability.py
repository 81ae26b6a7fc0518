"""Desirability functions against Derringer & Suich (1980) / R `desirability` by hand values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwdoe.surrogate import InRange, Maximize, Minimize, Target, composite_desirability


def test_maximize_ramp_and_weight_follow_the_formula():
    goal = Maximize(low=2.0, high=6.0)
    y = np.array([0.0, 2.0, 3.0, 4.0, 6.0, 9.0])
    np.testing.assert_allclose(goal(y), [0.0, 0.0, 0.25, 0.5, 1.0, 1.0])
    # d = ((y - low) / (high - low)) ** weight
    np.testing.assert_allclose(Maximize(2.0, 6.0, weight=2.0)(4.0), 0.25)
    np.testing.assert_allclose(Maximize(2.0, 6.0, weight=0.5)(4.0), math.sqrt(0.5))


def test_weight_above_one_makes_every_goal_harder_to_satisfy():
    inside = np.linspace(2.01, 5.99, 50)
    for goal_type in (Maximize, Minimize):
        easy, plain, hard = (goal_type(2.0, 6.0, weight=w)(inside) for w in (0.3, 1.0, 3.0))
        assert np.all(hard < plain) and np.all(plain < easy)
    tgt = np.linspace(0.1, 9.9, 50)
    tgt = tgt[np.abs(tgt - 4.0) > 1e-9]
    plain = Target(0.0, 4.0, 10.0)(tgt)
    hard = Target(0.0, 4.0, 10.0, weight_low=3.0, weight_high=3.0)(tgt)
    assert np.all(hard < plain)


def test_minimize_is_the_mirror_image_of_maximize():
    y = np.linspace(-5.0, 15.0, 81)
    for w in (0.5, 1.0, 2.5):
        np.testing.assert_allclose(
            Minimize(1.0, 9.0, weight=w)(y), Maximize(-9.0, -1.0, weight=w)(-y)
        )
    np.testing.assert_allclose(
        Minimize(10.0, 20.0)([5.0, 10.0, 14.0, 20.0, 25.0]), [1, 1, 0.6, 0, 0]
    )


def test_target_two_sided_with_separate_weights():
    goal = Target(low=0.0, target=4.0, high=10.0, weight_low=2.0, weight_high=0.5)
    # rising side ((y - L)/(T - L))^s1, falling side ((U - y)/(U - T))^s2, 0 outside
    np.testing.assert_allclose(goal(2.0), 0.25)
    np.testing.assert_allclose(goal(7.0), math.sqrt(0.5))
    np.testing.assert_allclose(goal([4.0, -1.0, 0.0, 10.0, 11.0]), [1.0, 0.0, 0.0, 0.0, 0.0])
    # seed 004 goal: target 5.35 t/h between 5.0 and 5.7
    mass = Target(5.0, 5.35, 5.7)
    np.testing.assert_allclose(mass([5.35, 5.175, 5.525, 5.31]), [1.0, 0.5, 0.5, 0.31 / 0.35])


def test_in_range_is_a_box():
    goal = InRange(1.0, 2.0)
    np.testing.assert_array_equal(goal([0.99, 1.0, 1.5, 2.0, 2.01]), [0, 1, 1, 1, 0])


def test_shortfall_measures_distance_outside_the_acceptable_range():
    np.testing.assert_allclose(Maximize(5.0, 8.0).shortfall([3.0, 6.0, 9.0]), [2.0, 0.0, 0.0])
    np.testing.assert_allclose(Minimize(5.0, 8.0).shortfall([3.0, 6.0, 9.5]), [0.0, 0.0, 1.5])
    np.testing.assert_allclose(Target(5.0, 6.0, 8.0).shortfall([4.0, 7.0, 9.0]), [1.0, 0.0, 1.0])


def test_composite_is_the_importance_weighted_geometric_mean():
    goals = {"a": Maximize(0, 1, importance=1.0), "b": Maximize(0, 1, importance=3.0)}
    D = composite_desirability({"a": 0.25, "b": 0.81}, goals)
    # Minitab: D = (prod d_i^r_i)^(1/sum r_i)
    assert D == pytest.approx((0.25 * 0.81**3) ** 0.25, rel=1e-12)
    # equal importances: Derringer-Suich plain geometric mean; scaling all r_i changes nothing
    equal = {"a": Maximize(0, 1, importance=2.0), "b": Maximize(0, 1, importance=2.0)}
    assert composite_desirability({"a": 0.25, "b": 0.81}, equal) == pytest.approx(0.45)
    # a zero anywhere gives D = 0 exactly
    D = composite_desirability({"a": np.array([0.0, 0.5]), "b": np.array([1.0, 0.5])}, goals)
    np.testing.assert_array_equal(D, [0.0, 0.5])


def test_r_vignette_centre_point_desirability():
    # R desirability vignette (Myers & Montgomery conversion / activity): at the design centre
    # conversion = 81.09, activity = 59.85 and predict(overallD, ...) prints 0.06202466.
    goals = {"conversion": Maximize(80, 97), "activity": Target(55, 57.5, 60)}
    d = {"conversion": goals["conversion"](81.09), "activity": goals["activity"](59.85)}
    assert composite_desirability(d, goals) == pytest.approx(0.06202466, abs=5e-9)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Maximize(5.0, 5.0), "Maximize high must be > low"),
        (lambda: Minimize(1.0, 0.0), "Minimize high must be > low"),
        (lambda: Target(0.0, 0.0, 1.0), "Target target must be > low"),
        (lambda: Target(0.0, 2.0, 1.0), "Target high must be > target"),
        (lambda: Maximize(0.0, 1.0, weight=0.0), "Maximize weight must be > 0"),
        (lambda: Target(0.0, 1.0, 2.0, weight_high=-1.0), "Target weight_high must be > 0"),
        (lambda: InRange(0.0, 1.0, importance=0.0), "InRange importance must be > 0"),
        (lambda: Maximize(float("nan"), 1.0), "Maximize low must be a finite number"),
    ],
)
def test_invalid_goals_are_rejected_with_field_rule_and_value(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_composite_rejects_missing_and_out_of_range_desirabilities():
    goals = {"a": Maximize(0, 1), "b": Minimize(0, 1)}
    with pytest.raises(ValueError, match="missing"):
        composite_desirability({"a": 0.5}, goals)
    with pytest.raises(ValueError, match=r"must lie in \[0, 1\]"):
        composite_desirability({"a": 0.5, "b": 1.5}, goals)

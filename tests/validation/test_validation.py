"""Input checks: each rule rejects what it should, with the field, rule and value named."""

import numpy as np
import pytest

import screwdoe._validation as _validate


@pytest.mark.parametrize("value", [1, 2.5, np.float64(3.0), np.int32(4)])
def test_finite_accepts_real_numbers_as_float(value):
    out = _validate.finite("x", value)
    assert type(out) is float and out == float(value)


@pytest.mark.parametrize(
    "value, shown",
    [
        (True, "True"),
        ("1", "'1'"),
        (None, "None"),
        (float("nan"), "nan"),
        (float("-inf"), "-inf"),
        (1j, "1j"),
    ],
)
def test_finite_rejects_non_numbers(value, shown):
    with pytest.raises(ValueError, match=rf"^x must be a finite number, got {shown}$"):
        _validate.finite("x", value)


def test_positive_and_non_negative_boundaries():
    assert _validate.positive("p", 1e-300) == 1e-300
    with pytest.raises(ValueError, match=r"^p must be > 0, got 0$"):
        _validate.positive("p", 0.0)
    assert _validate.non_negative("c", 0.0) == 0.0
    with pytest.raises(ValueError, match=r"^c must be >= 0, got -1e-09$"):
        _validate.non_negative("c", -1e-9)


def test_in_range_closed_and_half_open():
    assert _validate.in_range("a", 0, 0, 90) == 0.0
    assert _validate.in_range("a", 90, 0, 90) == 90.0
    with pytest.raises(ValueError, match=r"^a must be in \[0, 90\], got 90.5$"):
        _validate.in_range("a", 90.5, 0, 90)
    with pytest.raises(ValueError, match=r"^f must be in \(0, 1\], got 0$"):
        _validate.in_range("f", 0, 0, 1, open_low=True)


def test_positive_int():
    assert _validate.positive_int("n", np.int64(3)) == 3
    with pytest.raises(ValueError, match=r"^n must be an integer >= 1, got 0$"):
        _validate.positive_int("n", 0)
    with pytest.raises(ValueError, match=r"^n must be an integer >= 1, got 2.0$"):
        _validate.positive_int("n", 2.0)
    with pytest.raises(ValueError, match=r"^n must be an integer >= 1, got True$"):
        _validate.positive_int("n", True)


def test_units_follow_the_bound():
    with pytest.raises(ValueError, match=r"^radius must be > 0 m, got -0.001$"):
        _validate.positive("radius", -1e-3, unit="m")
    with pytest.raises(ValueError, match=r"^gap must be >= 0 m, got -1$"):
        _validate.non_negative("gap", -1, unit="m")


@pytest.mark.parametrize("value", [-0.1, 0.5, 0.7, float("nan")])
def test_poisson_ratio_is_half_open_zero_to_one_half(value):
    assert _validate.poisson_ratio("nu", 0.0) == 0.0
    assert _validate.poisson_ratio("nu", 0.49) == 0.49
    with pytest.raises(ValueError, match=r"^nu must (be in \[0, 0.5\)|be a finite number), got "):
        _validate.poisson_ratio("nu", value)


def test_restitution_is_open_at_zero_and_closed_at_one():
    assert _validate.restitution("e", 1) == 1.0
    with pytest.raises(ValueError, match=r"^e must be in \(0, 1\], got 0$"):
        _validate.restitution("e", 0.0)


@pytest.mark.parametrize("value", [0.0, 1.0, -0.5, 1.5, float("nan"), True])
def test_probability_is_open_at_both_ends(value):
    assert _validate.probability("level", 0.95) == 0.95
    assert _validate.probability("level", np.float64(0.05)) == 0.05
    with pytest.raises(ValueError, match=r"^level must (be in \(0, 1\)|be a finite number), got "):
        _validate.probability("level", value)

"""Factor coding and validation."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from screwdoe.doe import Factor


def test_code_decode_round_trip_and_contract_values():
    speed = Factor("speed_rpm", 150, 250, unit="rpm")
    assert speed.code(200) == 0.0 and speed.decode(1.0) == 250.0
    assert speed.code(150) == -1.0 and speed.decode(-2.0) == 100.0
    x = np.array([150.0, 175.0, 233.3])
    np.testing.assert_allclose(speed.decode(speed.code(x)), x, rtol=1e-15)
    assert speed.centre == 200 and speed.half_range == 50
    assert speed.label == "speed_rpm [rpm]"
    assert Factor.from_dict(speed.to_dict()) == speed


@pytest.mark.parametrize(
    "args,words",
    [
        (("pitch", 0.09, 0.075), ["pitch", "low must be < high", "0.09"]),
        (("pitch", 0.08, 0.08), ["pitch", "low", "0.08"]),
        (("pitch", float("nan"), 1.0), ["pitch low", "finite", "nan"]),
        (("pitch", "a", 1.0), ["pitch low", "number", "'a'"]),
        (("2pitch", 0, 1), ["identifier", "'2pitch'"]),
        (("speed rpm", 0, 1), ["identifier", "'speed rpm'"]),
        (("lambda", 0, 1), ["keyword", "'lambda'"]),
    ],
)
def test_invalid_factors_name_field_and_value(args, words):
    with pytest.raises(ValueError) as info:
        Factor(*args)
    for w in words:
        assert w in str(info.value)


def test_unit_is_a_label_and_must_not_contain_commas():
    assert Factor("clearance", 2, 10, "mm").decode(1) == 10.0  # no conversion to metres
    with pytest.raises(ValueError, match="unit"):
        Factor("clearance", 2, 10, "m,m")


@given(
    low=st.floats(-1e6, 1e6),
    width=st.floats(1e-3, 1e6),
    u=st.floats(-3, 3),
)
def test_coding_is_affine_and_invertible(low, width, u):
    f = Factor("x", low, low + width)
    tol = 1e-12 * max(1.0, abs(low) / width)  # round-off of the centre relative to the width
    assert abs(f.code(f.decode(u)) - u) <= 10 * tol
    assert abs(f.code(f.low) + 1.0) <= tol and abs(f.code(f.high) - 1.0) <= tol
    assert f.code(f.centre) == 0.0
    assert f.decode(-1.0) == f.low and f.decode(1.0) == f.high  # range ends exactly

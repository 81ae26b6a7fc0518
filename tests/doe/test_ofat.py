"""One-factor-at-a-time designs: each sweep run differs from the baseline in one factor only."""

import numpy as np
import pytest

from screwdoe.doe import Factor, one_factor_at_a_time


def factors():
    # a seed 002 style sensitivity study: speed, fill, friction each varied alone
    return [Factor("speed_rpm", 10, 80), Factor("fill", 0.5, 0.95), Factor("friction", 0.2, 0.8)]


def test_sweeps_change_one_factor_at_a_time():
    d = one_factor_at_a_time(
        factors(),
        baseline={"speed_rpm": 40, "fill": 0.5, "friction": 0.5},
        levels={"speed_rpm": [10, 40, 80], "fill": [0.5, 0.95], "friction": [0.2, 0.5, 0.8]},
    )
    nat = d.natural
    names = d.factor_names
    base = nat.iloc[0][names].to_numpy(dtype=float)
    assert nat.point_type.tolist() == ["baseline"] + ["sweep"] * 5
    np.testing.assert_allclose(base, [40, 0.5, 0.5])
    changed = [
        names[int(np.flatnonzero(~np.isclose(r, base))[0])]
        for r in nat[names].to_numpy(dtype=float)[1:]
    ]
    assert changed == ["speed_rpm", "speed_rpm", "fill", "friction", "friction"]
    for r in nat[names].to_numpy(dtype=float)[1:]:
        assert np.count_nonzero(~np.isclose(r, base)) == 1
    np.testing.assert_allclose(nat.speed_rpm[1:3], [10, 80])


def test_integer_levels_sweep_every_factor_over_its_range_from_the_centre():
    d = one_factor_at_a_time(factors(), levels=3)
    assert d.n_runs == 1 + 3 * 2
    coded = d.points()
    np.testing.assert_allclose(coded[0], 0)
    assert sorted(coded[1:].ravel().tolist()).count(0.0) == 12
    assert set(np.round(coded[1:].ravel(), 12)) == {-1.0, 0.0, 1.0}


@pytest.mark.parametrize(
    "kwargs,words",
    [
        ({"baseline": {"speed_rpm": 100}}, ["baseline speed_rpm", "[10, 80]", "100"]),
        ({"baseline": {"speed": 40}}, ["baseline", "'speed'"]),
        ({"levels": {"fill": [0.725]}}, ["levels of fill", "baseline"]),
        ({"levels": 1}, ["levels", "1"]),
        ({"levels": {}}, ["levels", "none"]),
    ],
)
def test_errors_name_field_and_value(kwargs, words):
    with pytest.raises(ValueError) as info:
        one_factor_at_a_time(factors(), **kwargs)
    for w in words:
        assert w in str(info.value)

"""Full factorial designs against pyDOE3 and the algebra of their information matrices."""

import numpy as np
import pytest
from pyDOE3 import ff2n, fullfact

from screwdoe.doe import Factor, full_factorial


def _multiset(rows):
    return sorted(tuple(r) for r in np.asarray(rows) + 0.0)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_two_level_agrees_with_pydoe3_and_is_in_yates_order(k):
    d = full_factorial(k)
    assert _multiset(d.points()) == _multiset(ff2n(k))
    np.testing.assert_array_equal(d.points(), ff2n(k)[:, ::-1])  # first factor fastest


def test_mixed_levels_agree_with_pydoe3_fullfact():
    d = full_factorial(3, levels=[3, 2, 4])
    idx = fullfact([3, 2, 4])
    expected = np.column_stack([-1 + 2 * idx[:, j] / (n - 1) for j, n in enumerate([3, 2, 4])])
    np.testing.assert_allclose(d.points(), expected)  # pyDOE3 also has the first fastest


def test_natural_levels_equally_spaced_over_the_range():
    d = full_factorial([Factor("speed_rpm", 10, 80), Factor("fill", 0.5, 0.95)], levels=3)
    nat = d.natural
    assert sorted(set(nat.speed_rpm)) == [10.0, 45.0, 80.0]
    assert np.allclose(sorted(set(nat.fill)), [0.5, 0.725, 0.95])


@pytest.mark.parametrize("k", [2, 3, 4])
def test_orthogonal_for_the_interaction_model(k):
    d = full_factorial(k)
    x = d.model_matrix("interaction").to_numpy()
    np.testing.assert_array_equal(x.T @ x, d.n_runs * np.eye(x.shape[1]))
    assert d.d_efficiency("interaction") == pytest.approx(100.0)
    assert d.resolution is None
    assert all(len(c) == 1 for c in d.aliases().chains)  # nothing aliased


def test_centre_points_and_replicates():
    d = full_factorial(2, center=3, replicates=2)
    assert d.n_runs == 2 * (4 + 3)
    assert d.coded.point_type.tolist().count("center") == 6


@pytest.mark.parametrize(
    "kwargs,words",
    [
        ({"levels": 1}, ["levels", "1"]),
        ({"levels": [2, 3]}, ["levels", "3", "2"]),
        ({"center": -2}, ["center", "-2"]),
        ({"replicates": 0}, ["replicates", "0"]),
    ],
)
def test_errors_name_field_and_value(kwargs, words):
    with pytest.raises(ValueError) as info:
        full_factorial(3, **kwargs)
    for w in words:
        assert w in str(info.value)

"""Coding maps between coded and factor-range units."""

import numpy as np
import pytest

from screwdoe.doe import CodingMap


def test_designxplorer_map_of_seed_004():
    m = CodingMap((1.0, 2.0), (0.284, 1.0))
    np.testing.assert_allclose(m.to_range([-2, -1, 0, 1, 2]), [-1, -0.284, 0, 0.284, 1])
    np.testing.assert_allclose(m.to_range(1.5), 0.642)  # linear between knots
    np.testing.assert_allclose(m.to_range(3.0), 1.716)  # continues the last segment
    x = np.linspace(-3, 3, 13)
    np.testing.assert_allclose(m.to_coded(m.to_range(x)), x, atol=1e-12)
    assert not m.is_linear and not m.is_identity


def test_linear_maps():
    assert CodingMap.identity().is_identity
    s = CodingMap.scale(0.5)
    assert s.is_linear and not s.is_identity
    np.testing.assert_allclose(s.to_range([-2, 1]), [-1, 0.5])
    assert CodingMap.from_dict(s.to_dict()) == s


@pytest.mark.parametrize(
    "coded,ranged", [((1.0, 1.0), (0.5, 1.0)), ((1.0,), (-0.5,)), ((1.0, 2.0), (0.5,))]
)
def test_invalid_knots_are_refused(coded, ranged):
    with pytest.raises(ValueError, match="coding"):
        CodingMap(coded, ranged)

"""FactorCoding agrees with screwdoe.doe.Factor and rejects bad ranges."""

from __future__ import annotations

import numpy as np
import pytest

from screwdoe import doe
from screwdoe.surrogate import FactorCoding


def test_coding_matches_doe_factor():
    f = doe.Factor("speed_rpm", 150, 250, unit="rpm")
    c = FactorCoding.from_any(f)
    x = np.array([150.0, 167.0, 200.0, 250.0, 300.0])
    np.testing.assert_allclose(c.code(x), f.code(x), rtol=1e-15)
    np.testing.assert_allclose(c.decode(c.code(x)), x, rtol=1e-15)
    assert (c.centre, c.half_range, c.unit) == (200.0, 50.0, "rpm")


def test_column_name_means_already_coded_and_errors():
    c = FactorCoding.from_any("x1")
    assert c.code(0.7) == pytest.approx(0.7) and c.decode(-1.0) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="factor p high must be > low"):
        FactorCoding(name="p", centre=0.0, half_range=0.0, low=0.0, high=0.0)
    with pytest.raises(ValueError, match="factors must be screwdoe.doe.Factor objects"):
        FactorCoding.from_any(3.5)
    assert FactorCoding.from_any(c) is c

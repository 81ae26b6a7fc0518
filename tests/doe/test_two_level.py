"""Two-level helpers against pyDOE3."""

import numpy as np
import pytest
from pyDOE3 import ff2n

from screwdoe.doe._two_level import check_count, yates


@pytest.mark.parametrize("m", [1, 2, 4])
def test_yates_order_is_pydoe3_ff2n_with_first_factor_fastest(m):
    np.testing.assert_array_equal(yates(m), ff2n(m)[:, ::-1])


def test_check_count():
    assert check_count(3, "center", 0) == 3
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(ValueError, match="center must be an integer >= 0"):
            check_count(bad, "center", 0)

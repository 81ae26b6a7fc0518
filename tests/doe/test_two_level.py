"""Two-level helpers against pyDOE3."""

import numpy as np
import pytest
from pyDOE3 import ff2n

from screwdoe.doe import full_factorial
from screwdoe.doe._two_level import yates


@pytest.mark.parametrize("m", [1, 2, 4])
def test_yates_order_is_pydoe3_ff2n_with_first_factor_fastest(m):
    np.testing.assert_array_equal(yates(m), ff2n(m)[:, ::-1])


def test_generators_check_counts_with_the_shared_rule():
    assert full_factorial(2, center=3).n_runs == 7
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises(ValueError, match="center must be an integer >= 0"):
            full_factorial(2, center=bad)

"""Plackett-Burman designs: orthogonality, the 1946 generating rows, projection, regular cases."""

import itertools

import numpy as np
import pytest

from screwdoe.doe import plackett_burman

# Plackett & Burman (1946) generating rows (first row; the others are its cyclic shifts).
PB_ROWS = {
    12: "++-+++---+-",
    20: "++--++++-+-+----++-",
    24: "+++++-+-++--++--+-+----",
}


@pytest.mark.parametrize("n", [12, 20, 24])
def test_orthogonal_balanced_and_equal_to_published_rows(n):
    d = plackett_burman(n - 1)
    x = d.points()
    assert d.n_runs == n
    np.testing.assert_array_equal(x.T @ x, n * np.eye(n - 1))
    np.testing.assert_array_equal(x.sum(axis=0), 0)
    first = np.array([1.0 if c == "+" else -1.0 for c in PB_ROWS[n]])
    np.testing.assert_array_equal(x[0], first)
    for s in range(1, n - 1):  # cyclic shifts, then the row of minuses
        np.testing.assert_array_equal(x[s], np.roll(first, s))
    np.testing.assert_array_equal(x[-1], -np.ones(n - 1))
    assert d.d_efficiency("linear") == pytest.approx(100.0)
    assert d.resolution == 3


def test_twelve_runs_project_to_full_factorial_in_any_three_factors():
    x = plackett_burman(11).points()
    for cols in itertools.combinations(range(11), 3):
        assert len({tuple(r) for r in x[:, cols]}) == 8


def test_non_regular_design_has_no_alias_chains():
    d = plackett_burman(7, runs=12)
    with pytest.raises(ValueError, match="non-regular"):
        d.aliases()
    # partial aliasing: a main effect correlates +-1/3 with two-factor interactions
    x = d.points()
    corr = x[:, 0] @ (x[:, 1] * x[:, 2]) / 12
    assert abs(corr) == pytest.approx(1 / 3)


def test_power_of_two_runs_are_regular_resolution_III():
    d = plackett_burman(7)
    assert d.n_runs == 8 and d.resolution == 3
    a = d.aliases(max_order=2)
    assert all(len(c) == 4 for c in a.chains if len(c[0]) == 1)  # each main effect + 3 2fi


@pytest.mark.parametrize("k,n", [(3, 4), (4, 8), (8, 12), (12, 16), (16, 20), (23, 24), (24, 32)])
def test_default_run_count_is_smallest_supported(k, n):
    assert plackett_burman(k).n_runs == n


@pytest.mark.parametrize("runs,words", [(8, ["runs", "8", "> the number"]), (28, ["runs", "28"])])
def test_errors_name_field_and_value(runs, words):
    with pytest.raises(ValueError) as info:
        plackett_burman(9, runs=runs)
    for w in words:
        assert w in str(info.value)

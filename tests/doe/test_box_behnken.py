"""Box-Behnken designs against pyDOE3 and rotatability theory (moments of the design)."""

import numpy as np
import pytest
from pyDOE3 import bbdesign

from screwdoe.doe import box_behnken


def _multiset(rows):
    return sorted(tuple(r) for r in np.asarray(rows) + 0.0)


@pytest.mark.parametrize("k,center", [(3, 3), (4, 2), (5, 6)])
def test_agrees_with_pydoe3_bbdesign(k, center):
    d = box_behnken(k, center=center)
    assert _multiset(d.points()) == _multiset(bbdesign(k, center=center))


@pytest.mark.parametrize("k,edges", [(3, 12), (4, 24), (5, 40), (6, 48), (7, 56)])
def test_run_counts_three_levels_no_corners(k, edges):
    d = box_behnken(k, center=0)
    x = d.points()
    assert d.n_runs == edges
    assert set(np.unique(x)) == {-1.0, 0.0, 1.0}
    m = np.count_nonzero(x, axis=1)
    assert len(set(m)) == 1 and m[0] < k  # every run varies the same number of factors
    assert np.all(x.sum(axis=0) == 0)
    d6 = box_behnken(k)
    assert np.linalg.matrix_rank(d6.model_matrix("quadratic").to_numpy()) == (k + 1) * (k + 2) // 2


def _moments(x):
    k = x.shape[1]
    pure = np.array([np.sum(x[:, i] ** 4) for i in range(k)])
    mixed = np.array(
        [np.sum(x[:, i] ** 2 * x[:, j] ** 2) for i in range(k) for j in range(k) if i < j]
    )
    return pure, mixed


@pytest.mark.parametrize("k", [4, 7])
def test_four_and_seven_factor_designs_are_rotatable(k):
    # rotatability of a symmetric second-order design: [iiii] = 3 [iijj] for all i, j
    pure, mixed = _moments(box_behnken(k).points())
    assert np.all(pure == pure[0]) and np.all(mixed == mixed[0])
    assert pure[0] == 3 * mixed[0]


def test_three_factor_design_is_not_rotatable():
    pure, mixed = _moments(box_behnken(3).points())
    assert pure[0] != 3 * mixed[0]


@pytest.mark.parametrize("k,n_blocks,runs", [(4, 3, 27), (5, 2, 46)])
def test_orthogonal_blocks_are_orthogonal_to_the_quadratic_model(k, n_blocks, runs):
    d = box_behnken(k, blocks=True)
    assert d.n_runs == runs  # Minitab's default blocked designs: 27 and 46 runs
    unblocked = box_behnken(k, center=0)
    edges = d.points()[d.coded.sort_values("std_order").point_type.to_numpy() == "edge"]
    assert _multiset(edges) == _multiset(unblocked.points())
    x = d.model_matrix("quadratic").drop(columns="Intercept").to_numpy()
    block = d.coded.block.to_numpy()
    assert sorted(set(block)) == list(range(1, n_blocks + 1))
    for b in range(1, n_blocks + 1):
        ind = (block == b).astype(float)
        assert np.abs((ind - ind.mean()) @ x).max() < 1e-10
    # an unbalanced split (the first pairs of the unblocked listing) is not orthogonal
    xu = unblocked.model_matrix("quadratic").drop(columns="Intercept").to_numpy()
    ind = (np.arange(unblocked.n_runs) < 8).astype(float)
    assert np.abs((ind - ind.mean()) @ xu).max() > 1
    with pytest.raises(ValueError, match="blocks need 4 or 5 factors"):
        box_behnken(3, blocks=True)


def test_fewer_than_three_factors_is_refused():
    with pytest.raises(ValueError, match="Box-Behnken design must number at least 3, got 2"):
        box_behnken(2)

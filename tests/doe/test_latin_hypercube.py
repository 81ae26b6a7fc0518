"""Latin hypercubes: strata are permutations; optimised criteria beat random ones."""

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from screwdoe.doe import Factor, latin_hypercube


def _strata(design):
    n = design.n_runs
    return np.floor((design.points() + 1.0) / 2.0 * n).astype(int)


@pytest.mark.parametrize("criterion", [None, "maximin", "correlation"])
@pytest.mark.parametrize("k,n", [(2, 7), (5, 20)])
def test_each_stratum_used_exactly_once_per_factor(criterion, k, n):
    d = latin_hypercube(k, n, criterion=criterion, seed=3)
    s = _strata(d)
    for j in range(k):
        assert sorted(s[:, j]) == list(range(n))
    assert np.all(d.points() >= -1) and np.all(d.points() < 1)


def test_natural_units_cover_the_ranges_stratum_by_stratum():
    f = [Factor("speed_rpm", 100, 500), Factor("inclination_deg", 0, 45)]
    d = latin_hypercube(f, 10, seed=1)
    nat = d.natural
    bins = np.floor((nat.speed_rpm - 100) / 40).astype(int)
    assert sorted(bins) == list(range(10))


def test_maximin_beats_random_lhs_on_minimum_distance_in_distribution():
    seeds = range(12)
    opt = [pdist(latin_hypercube(3, 15, criterion="maximin", seed=s).points()).min() for s in seeds]
    rnd = [
        pdist(latin_hypercube(3, 15, criterion=None, seed=100 + s).points()).min() for s in seeds
    ]
    # every optimised design beats the median random one, and the medians differ widely
    assert min(opt) > np.median(rnd)
    assert np.median(opt) > 1.5 * np.median(rnd)


def test_correlation_criterion_lowers_column_correlations_in_distribution():
    def max_corr(d):
        c = np.corrcoef(d.points(), rowvar=False)
        return np.abs(c[np.triu_indices_from(c, 1)]).max()

    opt = [max_corr(latin_hypercube(4, 20, criterion="correlation", seed=s)) for s in range(8)]
    rnd = [max_corr(latin_hypercube(4, 20, criterion=None, seed=50 + s)) for s in range(8)]
    assert max(opt) < np.median(rnd)


def test_seeded_and_reproducible():
    a = latin_hypercube(3, 8, seed=42)
    b = latin_hypercube(3, 8, seed=42)
    c = latin_hypercube(3, 8, seed=43)
    assert a.equals(b) and not np.array_equal(a.points(), c.points())


@pytest.mark.parametrize(
    "kwargs,words", [({"criterion": "maxmin"}, ["criterion", "'maxmin'"]), ({"n": 1}, ["n", "1"])]
)
def test_errors_name_field_and_value(kwargs, words):
    args = {"n": 5, **kwargs}
    with pytest.raises(ValueError) as info:
        latin_hypercube(3, args.pop("n"), **args)
    for w in words:
        assert w in str(info.value)

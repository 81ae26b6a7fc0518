"""Cell sort, half neighbour list and history carry-over against brute force numpy."""

from __future__ import annotations

import numpy as np

from screwdoe.solver import _neighbors
from screwdoe.solver._law import HIST_WIDTH


def _brute_pairs(pos, rad, cut_extra, period):
    d = pos[:, None] - pos[None]
    for a in range(3):
        if period[a] > 0:
            d[..., a] -= period[a] * np.floor(d[..., a] / period[a] + 0.5)
    dist = np.linalg.norm(d, axis=2)
    cut = rad[:, None] + rad[None] + cut_extra
    i, j = np.nonzero(np.triu(dist < cut, 1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def _build(pos, rad, cut_extra, period, box_lo):
    _neighbors.wrap_positions(pos, box_lo, period)
    cell = 2 * rad.max() + cut_extra
    lo, size, counts = _neighbors.make_grid(pos, box_lo, period, cell, 8 * len(rad) + 64)
    perm, cs = _neighbors.sort_by_cell(pos, lo, size, counts)
    pos, rad = pos[perm].copy(), rad[perm].copy()
    start, nbr = _neighbors.build_half_list(pos, rad, cut_extra, period, lo, size, counts, cs)
    return perm, pos, rad, start, nbr


def test_half_list_equals_brute_force_polydisperse_periodic():
    rng = np.random.default_rng(0)
    n = 600
    period = np.array([0.03, 0.0, 0.025])
    box_lo = np.array([-0.01, 0.0, 0.0])
    pos = rng.uniform([-0.01, 0.0, -0.005], [0.02, 0.04, 0.03], (n, 3))
    rad = rng.uniform(0.0005, 0.002, n)
    perm, spos, srad, start, nbr = _build(pos.copy(), rad, 3e-4, period, box_lo)
    # the sort is a permutation and keeps each particle's data together
    assert sorted(perm.tolist()) == list(range(n))
    np.testing.assert_array_equal(srad, rad[perm])
    rows = np.repeat(np.arange(n), np.diff(start))
    got = set(zip(rows.tolist(), nbr.tolist(), strict=True))
    assert all(i < j for i, j in got)
    assert got == _brute_pairs(spos, srad, 3e-4, period)


def test_history_carried_through_a_resort_with_sign_for_flipped_pairs():
    rng = np.random.default_rng(1)
    n = 300
    period = np.array([0.02, 0.02, 0.0])
    pos = rng.uniform(0, 0.02, (n, 3))
    rad = np.full(n, 0.001)
    perm1, pos1, rad1, start1, nbr1 = _build(pos.copy(), rad, 2e-4, period, np.zeros(3))
    ids1 = perm1.copy()  # original id of each sorted particle
    hist1 = rng.normal(size=(nbr1.size, HIST_WIDTH))
    hist1[:, 6] = 1.0
    rows1 = np.repeat(np.arange(n), np.diff(start1))
    by_pair = {}
    for e, (i, j) in enumerate(zip(rows1, nbr1, strict=True)):
        by_pair[(ids1[i], ids1[j])] = hist1[e]
    # move everything a little, shuffle, rebuild: the new list has a different order
    shuffle = rng.permutation(n)
    pos2 = pos1[shuffle] + rng.normal(0, 2e-5, (n, 3))
    ids2 = ids1[shuffle]
    origin = shuffle.astype(np.int64)  # index in the old list of each particle
    perm2, pos2s, rad2, start2, nbr2 = _build(pos2, rad1[shuffle], 2e-4, period, np.zeros(3))
    ids2 = ids2[perm2]
    hist2 = _neighbors.carry_history(origin[perm2], start2, nbr2, start1, nbr1, hist1)
    rows2 = np.repeat(np.arange(n), np.diff(start2))
    matched = 0
    for e, (i, j) in enumerate(zip(rows2, nbr2, strict=True)):
        a, b = ids2[i], ids2[j]
        if (a, b) in by_pair:
            np.testing.assert_array_equal(hist2[e], by_pair[(a, b)])
            matched += 1
        elif (b, a) in by_pair:
            expect = -by_pair[(b, a)]
            expect[6] = by_pair[(b, a)][6]
            np.testing.assert_array_equal(hist2[e], expect)
            matched += 1
        else:
            assert np.all(hist2[e] == 0)
    assert matched > 0.9 * len(by_pair)


def test_min_image_and_wrap():
    pos = np.array([[0.031, -0.001, 5.0]])
    _neighbors.wrap_positions(pos, np.array([0.0, 0.0, 0.0]), np.array([0.03, 0.01, 0.0]))
    np.testing.assert_allclose(pos, [[0.001, 0.009, 5.0]], atol=1e-15)
    assert _neighbors.min_image(0.029, 0.03) == 0.029 - 0.03
    assert _neighbors.min_image(0.029, 0.0) == 0.029


def test_in_place_row_permutation_equals_a_gather():
    rng = np.random.default_rng(7)
    for n, w in ((1, 3), (2, 1), (57, 3), (200, 28)):
        full = rng.permutation(n)
        partial = np.arange(n)  # some fixed points, the rest shuffled among themselves
        moved = rng.choice(n, n // 2, replace=False)
        partial[moved] = rng.permutation(moved)
        for perm in (full, partial):
            for a in (
                rng.normal(size=(n, w)),
                rng.integers(-9, 9, (n, w)),
                rng.random((n, w)) > 0.5,
            ):
                want = a[perm].copy()
                _neighbors.permute_rows(a, perm, np.empty(n, dtype=np.uint8))
                assert np.array_equal(a, want)


def test_the_grid_coarsens_to_the_cell_cap_and_always_ends():
    """A long periodic axis and a few particles spread over the others: the grid coarsens the
    non-periodic axes until it fits the cap (or they are one cell each), and the pairs stay
    those of brute force. The earlier halving rule, (c + 1) // 2 + 1, left 2 and 3 cells as
    they were and never returned (a periodic pour's first batches hung in it)."""
    import threading

    rng = np.random.default_rng(1)
    period = np.array([0.5, 0.0, 0.0])
    box_lo = np.zeros(3)
    cases = []
    for spread in (0.03, 0.2, 3.0):  # y, z extents of 2-3 cells up to 300 cells
        pos = np.column_stack([rng.uniform(0, 0.5, 6), rng.uniform(0, spread, (6, 2))])
        cases.append(pos)
    results = []

    def grids():
        for pos in cases:
            results.append(_neighbors.make_grid(pos, box_lo, period, 0.01, 64))

    worker = threading.Thread(target=grids, daemon=True)
    worker.start()
    worker.join(timeout=20.0)
    assert not worker.is_alive(), "make_grid did not return"
    for pos, (lo, size, counts) in zip(cases, results, strict=True):
        assert counts[0] == int(0.5 // 0.01)  # the periodic axis keeps its cells
        assert counts.prod() <= 64 or (counts[1], counts[2]) == (1, 1)
        for a in (1, 2):  # every particle inside the grid
            assert np.all(pos[:, a] >= lo[a]) and np.all(pos[:, a] < lo[a] + counts[a] * size[a])
        rad = np.full(len(pos), 0.004)
        _, spos, srad, start, nbr = _build(pos.copy(), rad, 1e-3, period, box_lo)
        found = {(min(i, j), max(i, j)) for i in range(len(spos))
                 for j in nbr[start[i]:start[i + 1]]}  # fmt: skip
        assert found == _brute_pairs(spos, srad, 1e-3, period)

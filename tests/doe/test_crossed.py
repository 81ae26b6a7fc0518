"""Crossed inner x outer designs and explicit level grids, against an independent enumeration."""

import itertools

import numpy as np
import pytest

from screwdoe.doe import (
    Design,
    Factor,
    central_composite,
    crossed,
    full_factorial,
    level_grid,
    one_factor_at_a_time,
)

MATERIAL = [
    Factor("radius", 2, 4, "mm"),
    Factor("friction", 0.1, 0.5),
    Factor("restitution", 0.3, 0.7),
]
OPERATING = [Factor("speed_rpm", 10, 80, "rpm"), Factor("fill", 0.5, 0.95)]


def _inner():
    return one_factor_at_a_time(
        MATERIAL,
        baseline={"radius": 3, "friction": 0.24, "restitution": 0.5},
        levels={"radius": [2, 3, 4], "friction": [0.1, 0.24, 0.5], "restitution": [0.3, 0.7]},
    )


def _outer():
    return level_grid(OPERATING, {"speed_rpm": [10, 40, 80], "fill": [0.5, 0.95]})


def test_level_grid_holds_every_combination_of_the_typed_levels():
    grid = _outer()
    natural = grid.points("natural")
    assert natural.shape == (6, 2)
    want = {(s, f) for s in (10, 40, 80) for f in (0.5, 0.95)}
    assert {tuple(row) for row in natural} == want
    assert natural[:3, 0].tolist() == [10, 40, 80]  # first factor fastest
    coded = grid.points("coded")
    np.testing.assert_allclose(coded[:, 0], (natural[:, 0] - 45) / 35, rtol=0, atol=1e-15)
    np.testing.assert_allclose(coded[:, 1], (natural[:, 1] - 0.725) / 0.225, rtol=0, atol=1e-15)
    assert set(grid.natural["point_type"]) == {"factorial"}


def test_level_grid_at_equally_spaced_levels_equals_the_full_factorial():
    factors = [Factor("a", 0, 10), Factor("b", -1, 1)]
    grid = level_grid(factors, {"a": [0, 5, 10], "b": [-1, 1]})
    ff = full_factorial(factors, [3, 2])
    np.testing.assert_allclose(grid.points("natural"), ff.points("natural"), atol=1e-12)
    np.testing.assert_allclose(grid.points("coded"), ff.points("coded"), atol=1e-12)


def test_crossed_runs_every_inner_run_at_every_outer_run_once():
    inner, outer = _inner(), _outer()
    design = crossed(inner, outer)
    assert inner.n_runs == 1 + 2 + 2 + 2 and outer.n_runs == 6
    assert design.n_runs == inner.n_runs * outer.n_runs == 42
    assert design.factor_names == ["radius", "friction", "restitution", "speed_rpm", "fill"]
    # independent enumeration: the Cartesian product of the two natural tables
    want = sorted(
        tuple(a) + tuple(b)
        for a, b in itertools.product(inner.points("natural"), outer.points("natural"))
    )
    got = sorted(tuple(row) for row in design.points("natural"))
    assert got == want
    assert len(set(got)) == design.n_runs  # every combination once
    meta = design.metadata
    pairs = list(zip(meta["inner_run"], meta["outer_run"], strict=True))
    assert sorted(pairs) == sorted(itertools.product(range(1, 8), range(1, 7)))


def test_crossed_coded_columns_are_each_factors_range_coding():
    design = crossed(_inner(), _outer())
    natural, coded = design.points("natural"), design.points("coded")
    for j, f in enumerate(design.factors):
        np.testing.assert_allclose(
            coded[:, j], (natural[:, j] - f.centre) / f.half_range, rtol=0, atol=1e-14
        )
    # the inner baseline is marked at every operating point, the operating point is constant
    # over each block of inner runs
    frame = design.natural
    baselines = frame[frame["point_type"] == "baseline"]
    assert len(baselines) == 6
    assert {(r.speed_rpm, r.fill) for r in baselines.itertuples()} == {
        (s, f) for s in (10, 40, 80) for f in (0.5, 0.95)
    }
    assert (baselines["radius"] == 3).all() and (baselines["friction"] == 0.24).all()
    assert frame["run_order"].tolist() == list(range(1, 43))


def test_crossing_an_inscribed_ccd_keeps_its_natural_points():
    inner = central_composite(MATERIAL[:2], alpha=2, placement="inscribed", center=1)
    outer = level_grid(OPERATING[:1], {"speed_rpm": [10, 80]})
    design = crossed(inner, outer)
    assert design.n_runs == 2 * inner.n_runs
    np.testing.assert_allclose(
        design.points("natural")[: inner.n_runs, :2],
        inner.points("natural")[np.argsort(inner.coded["std_order"].to_numpy())],
    )
    # coded columns are range units: the axial points (coded +-2) sit at the range ends, +-1
    assert np.abs(design.points("coded")[:, :2]).max() == pytest.approx(1.0)


def test_crossed_design_round_trips_through_csv(tmp_path):
    design = crossed(_inner(), _outer())
    path = design.to_csv(tmp_path / "crossed.csv")
    assert Design.from_csv(path).equals(design)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: crossed(_inner(), _inner()), "inner and outer factors must differ, got"),
        (lambda: crossed(_inner(), "grid"), "inner and outer must be Designs"),
        (
            lambda: level_grid(OPERATING, {"speed_rpm": [10, 90], "fill": [0.5]}),
            "levels of speed_rpm must be within [10, 80], got 90",
        ),
        (
            lambda: level_grid(OPERATING, {"speed_rpm": [10, 10.0], "fill": [0.5]}),
            "levels of speed_rpm must not repeat a value",
        ),
        (
            lambda: level_grid(OPERATING, {"speed_rpm": [10]}),
            "levels must give the values of every factor, fill has none",
        ),
        (
            lambda: level_grid(OPERATING, {"speed_rpm": [10], "fill": [0.5], "x": [1]}),
            "levels must name factors of",
        ),
        (
            lambda: level_grid(OPERATING, {"speed_rpm": [], "fill": [0.5]}),
            "levels of speed_rpm must be a non-empty list",
        ),
    ],
)
def test_bad_input_is_refused_with_the_rule(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert message in str(info.value)

"""The numerics constants meet the requirements their comments claim."""

import math

from screwdoe.geometry import _config
from screwdoe.geometry._mesh import sagitta


def test_default_tolerance_is_the_issue_requirement():
    assert _config.DEFAULT_MESH_TOLERANCE <= 0.005
    assert _config.DEFAULT_MESH_TOLERANCE <= _config.MAX_MESH_TOLERANCE


def test_min_segments_keep_polygon_area_loss_below_0_3_percent():
    n = _config.MIN_SEGMENTS_PER_TURN
    loss = 1 - n * math.sin(2 * math.pi / n) / (2 * math.pi)
    assert loss < 0.003
    # and the sagitta rule alone at 0.5% of D would allow a much coarser polygon (23 segments)
    assert sagitta(0.04, 2 * math.pi / 23) <= 0.005 * 0.08 < sagitta(0.04, 2 * math.pi / 22)


def test_default_flight_thickness_is_thin_against_the_seed_pitch_range():
    # seed 004 pitches are 75-90 mm: the flight must leave almost the whole pitch free
    assert 0 < _config.DEFAULT_FLIGHT_THICKNESS < 0.05 * 0.075

"""Convex-hull region of a design and extrapolation flags against hand-computed distances."""

import math

import numpy as np
import pandas as pd
import pytest

from screwdoe import surrogate
from screwdoe.surrogate._extrapolation import DesignRegion, extrapolation

SQUARE = [[0, 0], [1, 0], [0, 1], [1, 1]]
# a two-factor inscribed CCD in the factors' coding: factorial runs at +-0.5, axial at +-1
INSCRIBED = [[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [1, 0], [-1, 0], [0, 1], [0, -1]]


def test_distances_to_a_square_are_the_hand_computed_ones():
    region = DesignRegion(SQUARE)
    d = region.distance([[2, 0.5], [2, 2], [0.5, 0.5], [1, 1], [-0.5, 0.5]])
    assert d == pytest.approx([1.0, math.sqrt(2), 0.0, 0.0, 0.5], abs=1e-6)
    assert region.contains([[0.5, 0.5], [1.0, 1.0 + 1e-3]]).tolist() == [True, False]


def test_the_corner_of_an_inscribed_ccd_is_outside_its_hull():
    region = DesignRegion(INSCRIBED)
    # the hull edge from (1, 0) to (0.5, 0.5) lies on x + y = 1: |1 + 1 - 1| / sqrt 2
    assert region.distance([[1, 1]])[0] == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    assert region.contains([[0.6, 0.3], [0.8, 0.3]]).tolist() == [True, False]


def test_points_on_a_line_use_the_linear_programme():
    region = DesignRegion([[0, 0], [1, 1], [2, 2]])  # no 2-D triangulation exists
    assert region.contains([[1, 1], [1, 0]]).tolist() == [True, False]
    assert region.distance([[1, 0], [3, 3]]) == pytest.approx([1 / math.sqrt(2), math.sqrt(2)])


def test_bad_points_are_refused():
    with pytest.raises(ValueError, match="finite \\(n, k\\) array"):
        DesignRegion([[0, np.nan]])
    with pytest.raises(ValueError, match="2 coded columns"):
        DesignRegion(SQUARE).contains([[0, 0, 0]])


def test_extrapolation_flags_the_hull_and_the_observed_range():
    data = pd.DataFrame(INSCRIBED, columns=["a", "b"])
    data["y"] = 1.0 + data["a"] + 2.0 * data["b"] + [0.01, -0.01, -0.01, 0.01, 0, 0, 0, 0]
    rs = surrogate.ResponseSurface("linear").fit(data, "y", ["a", "b"])
    inside = extrapolation(rs, {"a": 0.25, "b": 0.25})
    assert not inside.extrapolated and inside.hull_distance == 0.0
    corner = extrapolation(rs, {"a": 1.0, "b": 1.0})
    # y at the corner: 1 + 1 + 2 = 4; observed maximum 1 + 0 + 2 = 3 at (0, 1)
    assert corner.predicted == pytest.approx(4.0)
    assert corner.observed_max == pytest.approx(3.0) and corner.beyond_range == pytest.approx(1.0)
    assert corner.hull_distance == pytest.approx(1 / math.sqrt(2), abs=1e-6)
    assert corner.extrapolated
    assert (
        "0.707 coded units outside" in corner.statement and "above the observed" in corner.statement
    )

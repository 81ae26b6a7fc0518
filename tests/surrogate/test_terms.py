"""Term names, parsing, grouping and model columns."""

from __future__ import annotations

import numpy as np
import pytest

from screwdoe import doe
from screwdoe.surrogate._terms import (
    build_terms,
    canonical_order,
    evaluate_terms,
    group_of,
    is_subterm,
    parse_term,
    term_name,
)

NAMES = ["speed_rpm", "pitch", "clearance"]


def test_standard_models_follow_doe_and_count():
    for model, count in {"linear": 3, "interaction": 6, "quadratic": 9, "cubic": 19}.items():
        terms = build_terms(NAMES, model)
        assert len(terms) == count  # k, k + C(k,2), 2k + C(k,2), C(k+3,3) - 1
        assert [term_name(t, NAMES) for t in terms] == doe.model_terms(NAMES, model)


def test_names_roundtrip_and_groups():
    assert term_name((1, 1, 0), NAMES) == "speed_rpm*pitch"
    assert parse_term("pitch*speed_rpm", NAMES) == (1, 1, 0)
    assert parse_term("clearance*clearance", NAMES) == (0, 0, 2)
    groups = {(1, 0, 0): "Linear", (2, 0, 0): "Square", (0, 1, 1): "2-Way Interaction",
              (3, 0, 0): "Cubic", (2, 1, 0): "Cubic", (1, 1, 1): "3-Way Interaction"}  # fmt: skip
    for e, g in groups.items():
        assert group_of(e) == g
    with pytest.raises(ValueError, match="term 'speed_rpm\\*flow' must use the factors"):
        parse_term("speed_rpm*flow", NAMES)


def test_explicit_lists_are_grouped_and_checked():
    terms = build_terms(NAMES, ["speed_rpm*pitch", "pitch", "speed_rpm*speed_rpm", "speed_rpm"])
    assert [term_name(t, NAMES) for t in terms] == [
        "pitch", "speed_rpm", "speed_rpm*speed_rpm", "speed_rpm*pitch"]  # fmt: skip
    with pytest.raises(ValueError, match="must be unique"):
        build_terms(NAMES, ["pitch", "pitch"])
    with pytest.raises(ValueError, match="model must be one of"):
        build_terms(NAMES, "quartic")
    with pytest.raises(ValueError, match="at least one term"):
        build_terms(NAMES, ["Constant"])


def test_evaluate_terms_and_hierarchy():
    x = np.array([[2.0, 3.0, 5.0], [-1.0, 0.5, 0.0]])
    terms = [(1, 0, 0), (0, 2, 0), (1, 1, 1), (2, 0, 1)]
    np.testing.assert_allclose(evaluate_terms(x, terms),
                               [[2, 9, 30, 20], [-1, 0.25, 0, 0]])  # fmt: skip
    assert is_subterm((1, 0, 0), (2, 0, 0)) and is_subterm((1, 0, 0), (1, 1, 0))
    assert not is_subterm((1, 0, 0), (1, 0, 0)) and not is_subterm((0, 1, 0), (2, 0, 0))
    shuffled = [(0, 1, 1), (1, 0, 0), (0, 0, 2), (0, 1, 0)]
    assert canonical_order(shuffled) == [(1, 0, 0), (0, 1, 0), (0, 0, 2), (0, 1, 1)]

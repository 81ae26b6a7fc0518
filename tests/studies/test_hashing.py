import numpy as np
import pytest

from screwdoe.studies._hashing import canonical_json, content_key


def test_key_ignores_mapping_order_and_numpy_types():
    a = {"geometry": {"pitch": 0.0825, "screw_diameter": 0.0775}, "seed": 3, "fidelity": "quick"}
    b = {
        "seed": np.int64(3),
        "fidelity": "quick",
        "geometry": {"screw_diameter": np.float64(0.0775), "pitch": 0.0825},
    }
    assert content_key(a) == content_key(b)


def test_key_changes_with_any_input():
    base = {"geometry": {"pitch": 0.0825}, "seed": 3, "solver_version": "0.1.0"}
    keys = {content_key(base)}
    for change in ({"seed": 4}, {"solver_version": "0.1.1"}, {"geometry": {"pitch": 0.0826}}):
        keys.add(content_key({**base, **change}))
    assert len(keys) == 4


def test_float_round_trip_is_exact():
    value = 0.1 + 0.2
    assert canonical_json({"x": value}) == '{"x":0.30000000000000004}'


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), object()])
def test_rejects_values_without_a_stable_encoding(bad):
    with pytest.raises(ValueError, match="point inputs must be"):
        content_key({"x": bad})

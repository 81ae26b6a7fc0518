"""Model term lists against scikit-learn's PolynomialFeatures (an independent implementation)."""

import math

import numpy as np
import pytest
from sklearn.preprocessing import PolynomialFeatures

from screwdoe.doe import model_terms
from screwdoe.doe._model_terms import parse_term, resolve_terms, term_columns


def _sklearn_terms(names, degree, interaction_only=False):
    pf = PolynomialFeatures(degree, interaction_only=interaction_only, include_bias=False)
    pf.fit(np.zeros((1, len(names))))
    out = set()
    for powers in pf.powers_:
        parts = []
        for n, p in zip(names, powers, strict=True):
            parts += [n] * int(p)
        out.add("*".join(parts))
    return out


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_term_sets_match_polynomial_features(k):
    names = [f"f{i}" for i in range(k)]
    assert set(model_terms(names, "linear")) == _sklearn_terms(names, 1)
    assert set(model_terms(names, "interaction")) == _sklearn_terms(names, 2, True)
    assert set(model_terms(names, "quadratic")) == _sklearn_terms(names, 2)
    assert set(model_terms(names, "cubic")) == _sklearn_terms(names, 3)
    assert len(model_terms(names, "cubic")) == math.comb(k + 3, 3) - 1


def test_minitab_names_and_order():
    assert model_terms(["speed_rpm", "pitch"], "quadratic") == [
        "speed_rpm",
        "pitch",
        "speed_rpm*speed_rpm",
        "pitch*pitch",
        "speed_rpm*pitch",
    ]


def test_parse_and_evaluate_terms():
    names = ["a", "b", "c"]
    assert parse_term("a*a*c", names) == (2, 0, 1)
    x = np.array([[2.0, 3.0, 5.0]])
    np.testing.assert_allclose(term_columns(x, names, ["a*a*c", "b", "a*b"]), [[20, 3, 6]])
    assert resolve_terms(names, ["c*a", "b"]) == ["a*c", "b"]


@pytest.mark.parametrize(
    "call,words",
    [
        (lambda: model_terms(["a"], "quadratc"), ["model", "'quadratc'"]),
        (lambda: model_terms(["a", "a"], "linear"), ["unique", "'a'"]),
        (lambda: parse_term("a*d", ["a", "b"]), ["'d'", "a*d"]),
        (lambda: resolve_terms(["a", "b"], ["a", "a"]), ["unique"]),
    ],
)
def test_errors_name_field_and_value(call, words):
    with pytest.raises(ValueError) as info:
        call()
    for w in words:
        assert w in str(info.value)

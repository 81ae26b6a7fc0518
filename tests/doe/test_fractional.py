"""Fractional factorials: pyDOE3 agreement, published resolutions, aliases, minimum aberration."""

import numpy as np
import pytest
from pyDOE3 import fracfact

from screwdoe.doe import Factor, _fractional, fractional_factorial
from screwdoe.doe._aliases import defining_relation, parse_generators, wordlength_pattern


def _multiset(rows):
    return sorted(tuple(r) for r in np.asarray(rows) + 0.0)


@pytest.mark.parametrize(
    "generators,pydoe",
    [
        (["E=ABCD"], "a b c d abcd"),
        (["D=AB", "E=AC", "F=BC", "G=ABC"], "a b c ab ac bc abc"),
        (["E=ABC", "F=-BCD"], "a b c d abc -bcd"),
    ],
)
def test_agrees_with_pydoe3_fracfact(generators, pydoe):
    k = len(pydoe.split())
    d = fractional_factorial(k, generators)
    assert _multiset(d.points()) == _multiset(fracfact(pydoe))


def test_half_fraction_E_ABCD_is_resolution_V_with_textbook_aliases():
    d = fractional_factorial(5, ["E=ABCD"])
    assert d.n_runs == 16 and d.resolution == 5
    assert d.defining_relation == ("ABCDE",)
    a = d.aliases()
    assert a.chain("A") == ("BCDE",)
    assert a.chain("AB") == ("CDE",)
    # resolution V: no main effect or 2fi aliased with another one of order <= 2
    low = d.aliases(max_order=2)
    assert all(len(c) == 1 for c in low.chains)
    assert len(low.chains) == 5 + 10


def test_2_7_4_resolution_III_known_aliases():
    # Montgomery, Design and Analysis of Experiments: 2^(7-4)_III with D=AB, E=AC, F=BC, G=ABC;
    # each main effect is aliased with three two-factor interactions.
    d = fractional_factorial(7, ["D=AB", "E=AC", "F=BC", "G=ABC"])
    assert d.n_runs == 8 and d.resolution == 3
    a = d.aliases(max_order=2)
    expected = {
        "A": {"BD", "CE", "FG"},
        "B": {"AD", "CF", "EG"},
        "C": {"AE", "BF", "DG"},
        "D": {"AB", "CG", "EF"},
        "E": {"AC", "BG", "DF"},
        "F": {"BC", "AG", "DE"},
        "G": {"CD", "BE", "AF"},
    }
    for effect, aliases in expected.items():
        assert set(a.chain(effect)) == aliases
    assert len(d.defining_relation) == 15
    # the same design found by search for 7 factors in 8 runs
    found = fractional_factorial(7, runs=8)
    assert found.generators == ("D=AB", "E=AC", "F=BC", "G=ABC")


def test_alias_chains_agree_with_the_design_columns():
    # every alias pair must be identical columns (up to the sign) over the runs
    d = fractional_factorial(6, ["E=ABC", "F=-BCD"])
    x = d.points()
    letters = "ABCDEF"

    def column(word):
        sign = -1.0 if word.startswith("-") else 1.0
        return sign * np.prod([x[:, letters.index(c)] for c in word.lstrip("-")], axis=0)

    table = d.aliases()
    for chain in table.chains:
        for alias in chain[1:]:
            if alias.lstrip("-") == "I":
                continue
            np.testing.assert_array_equal(column(chain[0]), column(alias))
    assert "-ADEF" in d.defining_relation  # product of ABCE and -BCDF


@pytest.mark.parametrize(
    "k,resolution,runs,wlp4",
    [
        (6, 4, 16, 3),  # 2^(6-2)_IV minimum aberration: I = ABCE = BCDF = ADEF
        (7, 4, 16, 7),  # 2^(7-3)_IV: seven words of length 4
        (8, 4, 16, 14),  # 2^(8-4)_IV: fourteen words of length 4
        (5, 5, 16, 1),  # 2^(5-1)_V (A4 = 0, A5 = 1: see below)
        (6, 5, 32, 0),  # 2^(6-1)_VI
    ],
)
def test_resolution_search_matches_published_designs(k, resolution, runs, wlp4):
    d = fractional_factorial(k, resolution=resolution)
    assert d.n_runs == runs
    assert d.resolution >= resolution
    gens = parse_generators(list(d.generators), k)
    wlp = wordlength_pattern(defining_relation(gens), k)
    if resolution == 4:
        assert wlp[:4] == (0, 0, 0, wlp4)
    if (k, resolution) == (5, 5):
        assert wlp == (0, 0, 0, 0, 1)
    if (k, resolution) == (6, 5):
        assert d.resolution == 6


def test_highest_resolution_for_a_run_count():
    assert fractional_factorial(5, runs=8).resolution == 3
    assert fractional_factorial(8, runs=32).resolution == 4  # 2^(8-3)_IV
    assert fractional_factorial(6, runs=32).resolution == 6


@pytest.mark.parametrize(
    "k,runs,resolution",
    [(6, 16, 5), (5, 8, 4), (9, 16, 4), (16, 16, 3), (7, 32, 5), (9, 64, 5)],
)
def test_resolution_too_high_for_the_runs_is_refused(k, runs, resolution):
    with pytest.raises(ValueError, match="resolution is too high for the runs") as info:
        fractional_factorial(k, resolution=resolution, runs=runs)
    assert f"{runs} runs" in str(info.value) and f"{k} factors" in str(info.value)


@pytest.mark.parametrize("m,k_max", [(4, 5), (5, 6), (6, 8)])
def test_resolution_V_bounds_rederived_by_exhaustive_search(monkeypatch, m, k_max):
    monkeypatch.setattr(_fractional, "_MAX_FACTORS_RES_V", {})
    assert len(_fractional.find_generators(k_max, m, 5)) == k_max - m
    with pytest.raises(ValueError, match="no such fraction exists"):
        _fractional.find_generators(k_max + 1, m, 5)


def test_signed_generator_flips_the_column():
    d = fractional_factorial(5, ["E=-ABCD"])
    x = d.points()
    np.testing.assert_array_equal(x[:, 4], -np.prod(x[:, :4], axis=1))
    assert d.defining_relation == ("-ABCDE",)
    assert d.aliases().chain("A") == ("-BCDE",)


def test_generator_with_explicit_resolution_is_checked():
    with pytest.raises(ValueError, match="resolution must be reachable"):
        fractional_factorial(5, ["D=AB", "E=AC"], resolution=4)


@pytest.mark.parametrize(
    "args,kwargs,words",
    [
        ((["F=ABCDE"],), {}, ["generators[0]", "'F'"]),
        ((["E=ABCDE"],), {}, ["generators[0]", "own factor"]),
        ((["E ABCD"],), {}, ["generators[0]", "'E ABCD'"]),
        ((["E=A"],), {}, ["generators[0]", "'E=A'"]),
        ((["D=AB", "E=AD"],), {}, ["generators[1]", "base"]),
        ((), {"runs": 12}, ["runs", "12"]),
        ((), {}, ["generators, resolution or runs"]),
        ((), {"resolution": 2}, ["resolution", "2"]),
    ],
)
def test_errors_name_field_and_value(args, kwargs, words):
    with pytest.raises(ValueError) as info:
        fractional_factorial(5, *args, **kwargs)
    for w in words:
        assert w in str(info.value)


def test_natural_units_and_centre_points():
    f = [Factor("a", 0, 10), Factor("b", 1, 2), Factor("c", -5, 5), Factor("d", 0, 1)]
    d = fractional_factorial(f, ["D=ABC"], center=3)
    nat = d.natural
    assert d.n_runs == 11
    centre = nat[nat.point_type == "center"]
    assert np.allclose(centre[["a", "b", "c", "d"]].to_numpy(), [5, 1.5, 0, 0.5])
    assert set(nat.a[nat.point_type == "factorial"]) == {0.0, 10.0}

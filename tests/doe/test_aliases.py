"""Generator parsing, defining relations and alias tables against hand-derived algebra."""

import pytest

from screwdoe.doe._aliases import (
    LETTERS,
    alias_table,
    defining_relation,
    letters,
    parse_generators,
    signed_word_text,
    word_str,
)


def test_letters_skip_I_like_minitab():
    assert letters(9) == "ABCDEFGHJ"
    assert "I" not in LETTERS and len(LETTERS) == 25
    with pytest.raises(ValueError, match="at most 25 factors, got 26"):
        letters(26)


def test_defining_relation_is_the_group_generated_by_the_words():
    # 2^(6-2): E = ABC, F = -BCD -> I = ABCE = -BCDF = -ADEF (product ABCE * BCDF = ADEF)
    gens = parse_generators(["E=ABC", "F=-BCD"], 6)
    words = defining_relation(gens)
    assert [signed_word_text(s, m, 6) for s, m in words] == ["ABCE", "-ADEF", "-BCDF"]


def test_sign_on_either_side_and_whitespace():
    a = parse_generators(["-E = ABCD"], 5)[0]
    b = parse_generators(["E=-ABCD"], 5)[0]
    assert a == b and a.sign == -1 and word_str(a.word, 5) == "ABCD"
    assert a.text(5) == "E=-ABCD"


def test_generated_factor_twice_is_refused():
    with pytest.raises(ValueError, match="different factor"):
        parse_generators(["E=ABC", "E=ABD"], 5)


def test_alias_table_of_half_fraction_of_2_3():
    # I = ABC: A = BC, B = AC, C = AB, and ABC is aliased with the mean
    gens = parse_generators(["C=AB"], 3)
    table = alias_table(defining_relation(gens), ["x", "y", "z"], 3)
    assert table.resolution == 3
    assert table.chain("A") == ("BC",)
    assert table.chain("BC") == ("A",)
    assert ("ABC", "I") in table.chains
    frame = table.to_frame()
    assert frame.loc[frame.effect == "A", "aliases"].item() == "+ BC"
    assert str(table).splitlines()[0] == "I = ABC"
    assert table.to_dict()["defining_relation"] == ["ABC"]

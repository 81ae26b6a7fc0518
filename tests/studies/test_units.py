import math

import pytest

from screwdoe.studies._units import parse_length, parse_number, units_per_metre


@pytest.mark.parametrize(
    "text, metres",
    [
        ("80mm", 0.08),
        ("0.08m", 0.08),
        ("0.08", 0.08),
        ("8.6 mm", 0.0086),
        ("1e3um", 1e-3),
        ("2.5cm", 0.025),
        (".5m", 0.5),
    ],
)
def test_lengths_convert_to_metres(text, metres):
    assert math.isclose(parse_length(text, field="pitch"), metres, rel_tol=1e-12)


def test_decimal_millimetres_convert_exactly():
    assert parse_length("700mm", field="length") == 0.7
    assert parse_length("77.5mm", field="screw_diameter") == 0.0775


@pytest.mark.parametrize("text", ["80 inch", "mm", "abc", "", "1.2.3mm"])
def test_bad_lengths_name_the_field(text):
    with pytest.raises(ValueError, match="^pitch"):
        parse_length(text, field="pitch")


def test_unknown_unit_lists_the_known_ones():
    with pytest.raises(ValueError, match="unit must be one of cm, m, mm, um, got 'ft'"):
        units_per_metre("ft")


@pytest.mark.parametrize("text", ["nan", "inf", "x"])
def test_numbers_must_be_finite(text):
    with pytest.raises(ValueError, match="^speed_rpm must be"):
        parse_number(text, field="speed_rpm")


@pytest.mark.parametrize("text, number", [("80", "80"), ("0.08", "0.08"), (" 1e-3 ", "1e-3")])
def test_a_required_unit_refuses_bare_numbers_naming_field_and_value(text, number):
    with pytest.raises(ValueError) as caught:
        parse_length(text, field="screw_diameter", require_unit=True)
    assert str(caught.value) == (
        f"screw_diameter must carry a length unit ({number}mm or {number}m), got {text!r}"
    )


def test_a_required_unit_accepts_every_suffix():
    assert parse_length("80mm", field="d", require_unit=True) == 0.08
    assert parse_length("0.08m", field="d", require_unit=True) == 0.08
    assert math.isclose(parse_length("8cm", field="d", require_unit=True), 0.08, rel_tol=1e-12)

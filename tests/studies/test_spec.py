import math

import pytest
from seed_data import SPEED_CLEARANCE_FACTORS_TOML

from screwdoe.studies._spec import SpecError, parse_spec

VALID = (
    """
name = "demo"
description = "two factors"
fidelity = "smoke"
mode = "periodic"
replicates = 2

[geometry]
screw_diameter = "77.5mm"
shaft_diameter = 0.0275
pitch = "82.5mm"
clearance = "6mm"
length = "330mm"
housing = "tube"

[material]
name = "alumina-abrasive"
[material.overrides]
wall_friction = 0.6

[operating]
speed_rpm = 200
fill_level = 0.5

"""
    + SPEED_CLEARANCE_FACTORS_TOML
    + """
[design]
type = "ccd"
alpha = "face"

[responses]
mass_flow_tph = { unit = "t/h", reduce = true }
shear_intensity = {}

[[goals]]
response = "mass_flow_tph"
goal = "target"
low = 5.0
target = 5.35
high = 5.7

[confirmation]
enabled = true
"""
)


def test_valid_spec_converts_lengths_once():
    spec = parse_spec(VALID)
    assert spec.geometry["screw_diameter"] == pytest.approx(0.0775)
    assert spec.geometry["shaft_diameter"] == 0.0275
    clearance = spec.factors[1]
    assert clearance.section == "geometry" and clearance.target == "clearance"
    assert math.isclose(clearance.to_si(clearance.high), 0.010)
    assert spec.factors[0].to_si(150) == 150
    assert spec.responses[0].reduce is True and spec.responses[1].surrogate == "quadratic"
    assert spec.goals[0].target == 5.35 and spec.confirmation is True
    assert len(spec.spec_hash) == 64


def test_hash_follows_the_text():
    assert parse_spec(VALID).spec_hash != parse_spec(VALID + "\n# edit\n").spec_hash
    assert parse_spec(VALID).with_fidelity("quick").spec_hash != parse_spec(VALID).spec_hash


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            'housing = "tube"',
            'housing = "tube"\ncolour = "red"',
            "unknown key geometry.colour; allowed:",
        ),
        ('unit = "mm"', 'unit = "inch"', r"factors\[1\].unit must be one of cm, m, mm, um"),
        ('unit = "mm"', "", r"factors\[1\].unit is required for the length geometry.clearance"),
        ("low = 2", "low = 20", r"factors\[1\].low must be < high \(10.0\), got 20.0"),
        (
            'field = "geometry.clearance"',
            'field = "geometry.colour"',
            r"factors\[1\].field must be one of",
        ),
        ('type = "ccd"', 'type = "taguchi"', "design.type must be one of ccd, bbd"),
        ('fidelity = "smoke"', 'fidelity = "ultra"', "fidelity must be one of smoke, quick"),
        ("target = 5.35", "target = 6.35", r"goals\[0\].target must lie in \[low, high\]"),
        (
            'response = "mass_flow_tph"',
            'response = "power"',
            r"goals\[0\].response must be one of the \[responses\]",
        ),
        ("shear_intensity = {}", "shear = {}", "responses key 'shear' must be one of"),
        ('clearance = "6mm"', 'clearance = "6 furlong"', "geometry.clearance unit must be"),
        ("replicates = 2", "replicates = -1", "replicates must be >= 0, got -1"),
        (
            "wall_friction = 0.6",
            'wall_friction = "high"',
            "material.overrides.wall_friction must be a number",
        ),
    ],
)
def test_bad_specs_name_key_and_rule(old, new, message):
    assert old in VALID
    with pytest.raises(SpecError, match=message):
        parse_spec(VALID.replace(old, new, 1))


def test_duplicate_factor_names_are_refused():
    text = VALID.replace('name = "clearance"', 'name = "speed_rpm"')
    with pytest.raises(SpecError, match=r"factors\[1\].name must be unique"):
        parse_spec(text)


def test_invalid_toml_is_one_error():
    with pytest.raises(SpecError, match="not valid TOML"):
        parse_spec("name = ")


def test_confirmation_needs_goals():
    text = VALID[: VALID.index("[[goals]]")] + "[confirmation]\nenabled = true\n"
    with pytest.raises(SpecError, match="confirmation.enabled needs at least one"):
        parse_spec(text)


def test_a_response_transform_is_parsed_and_checked():
    spec = parse_spec(
        VALID.replace("shear_intensity = {}", 'shear_intensity = { transform = "log" }')
    )
    assert {r.name: r.transform for r in spec.responses} == {
        "mass_flow_tph": "none",
        "shear_intensity": "log",
    }
    bad = VALID.replace("shear_intensity = {}", 'shear_intensity = { transform = "sqrt" }')
    with pytest.raises(
        SpecError,
        match=r"responses.shear_intensity.transform must be one of none, log, boxcox, "
        r"got 'sqrt'",
    ):
        parse_spec(bad)
    gp = VALID.replace(
        "shear_intensity = {}", 'shear_intensity = { surrogate = "gp", transform = "boxcox" }'
    )
    with pytest.raises(SpecError, match="transform needs a polynomial surrogate"):
        parse_spec(gp)

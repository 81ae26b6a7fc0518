from pathlib import Path

import pytest

from screwdoe.studies._plan import plan_study
from screwdoe.studies._spec import SpecError, load_spec, parse_spec

SPECS = Path(__file__).resolve().parents[2] / "studies" / "specs"


def _ccd_text():
    return (SPECS / "horizontal-ccd.toml").read_text()


def test_seed_004_plan_has_the_table_2_points_in_si():
    plan = plan_study(load_spec(SPECS / "horizontal-ccd.toml"))
    assert len(plan.points) == 29  # Table 2's 27 runs with 3 centre points instead of 1
    assert len({p.key for p in plan.points}) == 29
    # run 2 of Table 2: 214.2 rpm, clearance 4.9 mm, D 75.4, d 25.4, pitch 80.4 (rounded)
    second = plan.inputs[plan.points[1].key]
    assert second["operating"]["speed_rpm"] == pytest.approx(214.2)
    assert second["geometry"]["clearance"] == pytest.approx(4.864e-3)
    assert second["geometry"]["screw_diameter"] == pytest.approx(75.37e-3, abs=1e-6)
    assert second["geometry"]["length"] == pytest.approx(1.0)
    assert second["material"]["name"] == "alumina-abrasive"


def test_replicated_settings_get_distinct_seeds_and_keys():
    text = _ccd_text().replace("replicates = 0", "replicates = 2")
    plan = plan_study(parse_spec(text))
    centre = [p for p in plan.points if p.point_type in ("center", "replicate")]
    assert len(centre) == 5  # the spec's 3 centre points and 2 replicates
    assert sorted(p.seed for p in centre) == [0, 1, 2, 3, 4]
    assert len({p.key for p in centre}) == 5


def test_keys_change_with_fidelity_but_not_with_comments():
    spec = load_spec(SPECS / "horizontal-ccd.toml")
    base = {p.key for p in plan_study(spec).points}
    assert base == {p.key for p in plan_study(parse_spec(_ccd_text() + "\n# note\n")).points}
    assert base.isdisjoint({p.key for p in plan_study(spec.with_fidelity("smoke")).points})


def test_a_range_end_that_breaks_the_geometry_names_the_factor_and_level():
    text = _ccd_text().replace("low = 20\nhigh = 35", "low = 20\nhigh = 95")
    with pytest.raises(SpecError) as caught:
        plan_study(parse_spec(text))
    # the shaft's range also moves the centre to d = 57.5 mm, where the 10 mm clearance is a
    # whole flight height: both broken ends are named
    assert str(caught.value) == (
        "factors[1] (clearance) high = 10 mm: clearance must be < the flight height (D - d) / 2 "
        "(0.01 m), got 0.01; factors[3] (shaft_diameter) high = 95 mm: "
        "shaft_diameter must be < screw_diameter (0.0775 m), got 0.095"
    )


_TWO_FACTOR = """
name = "corner"
fidelity = "smoke"
[geometry]
pitch = "80mm"
clearance = "12mm"
length = "160mm"
[material]
name = "alumina-abrasive"
[operating]
speed_rpm = 100
fill_level = 0.4
[[factors]]
name = "screw_diameter"
field = "geometry.screw_diameter"
low = 60
high = 80
unit = "mm"
[[factors]]
name = "shaft_diameter"
field = "geometry.shaft_diameter"
low = 20
high = 40
unit = "mm"
[design]
type = "ff"
levels = 2
[responses]
mass_flow = {}
"""


def test_a_design_point_that_breaks_a_rule_names_the_point_its_values_and_the_rule():
    """Every range end is fine with the other factor at its centre (flight height 15 mm at
    D 60 / d 30 and at D 70 / d 40); only the corner D 60 / d 40 has a 10 mm flight, less than
    the 12 mm clearance."""
    with pytest.raises(SpecError) as caught:
        plan_study(parse_spec(_TWO_FACTOR))
    message = str(caught.value)
    assert message.startswith("design point ")
    assert "(screw_diameter=60, shaft_diameter=40): " in message
    assert message.endswith("clearance must be < the flight height (D - d) / 2 (0.01 m), got 0.012")


def test_a_valid_corner_design_plans_every_point():
    plan = plan_study(parse_spec(_TWO_FACTOR.replace('clearance = "12mm"', 'clearance = "8mm"')))
    assert len(plan.points) == 4


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            'name = "alumina-abrasive"',
            'name = "sand"',
            "material.name must be one of limestone-powder, concrete, alumina-abrasive, "
            "fine-powder or a material file (*.toml), got 'sand'",
        ),
        (
            'name = "alumina-abrasive"',
            'name = "alumina-abrasive"\n[material.overrides]\nfriction = -0.3',
            "material.overrides: friction must be >= 0, got -0.3",
        ),
        (
            "low = 150\nhigh = 250",
            "low = -50\nhigh = 250",
            "factors[0] (speed_rpm) low = -50 rpm: speed_rpm must be > 0, got -50.0",
        ),
        (
            "low = 2\nhigh = 10",
            "low = 2\nhigh = 30",
            "factors[1] (clearance) high = 30 mm: clearance must be < the flight height "
            "(D - d) / 2 (0.025 m), got 0.03",
        ),
    ],
)
def test_bad_material_and_factor_ranges_are_refused_before_the_design(old, new, message):
    text = _ccd_text().replace(old, new, 1)
    assert text != _ccd_text()
    with pytest.raises(SpecError) as caught:
        plan_study(parse_spec(text))
    assert str(caught.value).startswith(message)


def test_a_centre_that_breaks_a_rule_is_blamed_on_the_centre():
    text = _ccd_text().replace("speed_rpm = 200", "speed_rpm = 200\nfill_level = 1.5")
    with pytest.raises(SpecError) as caught:
        plan_study(parse_spec(text))
    assert str(caught.value).startswith("design centre (speed_rpm=200, clearance=6, ")
    assert str(caught.value).endswith("fill_level must be in (0, 1], got 1.5")


def test_unknown_design_option_is_refused():
    text = _ccd_text().replace("center = 3", "centre = 3")
    assert text != _ccd_text()
    with pytest.raises(SpecError, match="unknown key design.centre for type 'ccd'"):
        plan_study(parse_spec(text))

"""A full-mode study's [inlet]: the hopper by default, its head, and the refusals."""

from __future__ import annotations

import pytest

from screwdoe.studies._evaluate import inlet_options
from screwdoe.studies._plan import point_inputs
from screwdoe.studies._spec import SpecError, load_spec, parse_spec

SPEC = """
name = "inlet-test"
mode = "{mode}"
fidelity = "smoke"
[geometry]
screw_diameter = "77.5mm"
shaft_diameter = "27.5mm"
pitch = "82.5mm"
clearance = "6mm"
length = "1000mm"
[material]
name = "alumina-abrasive"
[operating]
speed_rpm = 200
{extra}
[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 150
high = 250
[design]
type = "ff"
levels = 2
[responses]
mass_flow = {{ unit = "kg/s", surrogate = "linear" }}
"""


def _spec(mode="full", extra=""):
    if mode == "periodic":
        extra = "fill_level = 0.5\n" + extra
    return parse_spec(SPEC.format(mode=mode, extra=extra))


def test_full_mode_studies_run_from_a_hopper_by_default():
    spec = _spec()
    assert spec.inlet == {"kind": "hopper", "head": None}
    inputs = point_inputs(spec, {"speed_rpm": 200.0}, 0)
    assert inputs["inlet"] == {"kind": "hopper", "head": None}
    assert inlet_options(inputs) == {"inlet": "hopper", "hopper": None}


def test_a_hopper_head_reaches_the_simulation_with_its_ledge_left_to_the_run():
    spec = _spec(extra='[inlet]\nkind = "hopper"\nhead = "120mm"\n')
    options = inlet_options(point_inputs(spec, {"speed_rpm": 200.0}, 0))
    assert options["inlet"] == "hopper"
    assert options["hopper"].head == pytest.approx(0.12) and options["hopper"].ledge is None


def test_a_flooded_inlet_is_kept_for_comparison():
    spec = _spec(extra='[inlet]\nkind = "flooded"\n')
    assert inlet_options(point_inputs(spec, {"speed_rpm": 200.0}, 0)) == {
        "inlet": "flooded",
        "hopper": None,
    }


def test_periodic_points_carry_no_inlet():
    spec = _spec(mode="periodic")
    assert spec.inlet is None
    assert "inlet" not in point_inputs(spec, {"speed_rpm": 200.0}, 0)


@pytest.mark.parametrize(
    ("mode", "extra", "message"),
    [
        (
            "periodic",
            '[inlet]\nkind = "hopper"\n',
            "inlet applies only to mode 'full', got mode 'periodic'",
        ),
        ("full", '[inlet]\nkind = "chute"\n', "inlet.kind must be one of"),
        (
            "full",
            '[inlet]\nkind = "flooded"\nhead = "90mm"\n',
            "inlet.head applies only to inlet.kind 'hopper'",
        ),
        ("full", '[inlet]\nwidth = "50mm"\n', "inlet"),
    ],
)
def test_bad_inlets_are_refused(mode, extra, message):
    with pytest.raises(SpecError, match=message):
        _spec(mode=mode, extra=extra)


def test_bundled_full_mode_studies_say_which_inlet_they_use():
    """The multi-fidelity and inclined studies run from the hopper; the README's quick screening
    study keeps the flooded inlet (its spec says why)."""
    for name in ("horizontal-ccd-mf", "inclined-speed"):
        assert load_spec(f"studies/specs/{name}.toml").inlet["kind"] == "hopper"
    text = open("studies/specs/horizontal-ccd.toml").read()
    assert load_spec("studies/specs/horizontal-ccd.toml").inlet["kind"] == "flooded"
    assert "docs/validation.md" in text

"""Calibration files: what is accepted, and every refusal as one message naming the key, the
rule and the value (studies._calibration_spec, studies._calibration_plan); the bundled specs."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from calibration_fixtures import spec_text

from screwdoe.studies._calibration_plan import plan_calibration
from screwdoe.studies._calibration_spec import load_calibration_spec, parse_calibration_spec
from screwdoe.studies._spec import SpecError

BASE = spec_text({"angle_of_repose_deg": 36.4, "bulk_density": 1170.0})
BUNDLED = Path(__file__).parents[2] / "studies" / "specs" / "calibration"


def test_a_valid_spec_is_read_with_its_defaults():
    spec = parse_calibration_spec(BASE)
    assert [t.quantity for t in spec.targets] == ["angle_of_repose_deg", "bulk_density"]
    assert spec.target("bulk_density").uncertainty == 15.0
    assert spec.parameters[1].fields == ("rolling_friction", "wall_rolling_friction")
    assert spec.parameters[1].overrides(0.3) == {"rolling_friction": 0.3,
                                                 "wall_rolling_friction": 0.3}  # fmt: skip
    assert spec.design == {"type": "lhs", "points": 16}
    assert spec.output_name == "limestone-powder-calibrated"
    assert spec.confirmation_runs == 1 and spec.scaling == {"scale": 1.0, "youngs_modulus": 6.5e7}
    assert spec.with_fidelity("quick").spec_hash != spec.spec_hash


@pytest.mark.parametrize(("old", "new", "message"), [
    ('quantity = "angle_of_repose_deg"', 'quantity = "repose"',
     "targets[0].quantity must be one of angle_of_repose_deg, bulk_density, friction_angle_deg, "
     "peak_friction_angle_deg, cohesion, wall_friction_angle_deg, cylinder_repose_deg, "
     "got 'repose'"),
    ("value = 36.4", "value = 95.0",
     "targets[0].value must be in (0, 90) deg for angle_of_repose_deg, got 95"),
    ("uncertainty = 1.0", "uncertainty = -1.0", "targets[0].uncertainty must be > 0 deg, got -1"),
    ("uncertainty = 1.0", 'uncertainty = "1 deg"',
     "targets[0].uncertainty must be a number, got '1 deg'"),
    ('quantity = "bulk_density"', 'quantity = "angle_of_repose_deg"',
     "targets[1].quantity must be unique, got 'angle_of_repose_deg' twice"),
    ('name = "friction"', 'name = "friction"\nfield = "radius"',
     "parameters[0].field must be one of friction, rolling_friction, wall_friction, "
     "wall_rolling_friction, restitution, wall_restitution, surface_energy, adhesion_fraction, "
     "density, got 'radius'"),
    ("low = 0.1\nhigh = 0.9", "low = 0.9\nhigh = 0.1",
     "parameters[0].low must be < high (0.1), got 0.9"),
    ('field = ["rolling_friction", "wall_rolling_friction"]', 'field = ["friction"]',
     "parameters[1].field 'friction' is already set by parameters[0]"),
    ("points = 16", "points = 3",
     "design.points must be >= 5 (a quadratic surrogate in 2 parameters has 6 coefficients, plus "
     "one error degree of freedom, less 2 replicates), got 3"),
    ('type = "lhs"', 'type = "bbd"', "design.type must be one of lhs, ccd, got 'bbd'"),
    ("[scaling]", "[conveyor]\nspeed_rpm = 40\n[scaling]",
     "exactly one of [conveyor] (the conveyor the fidelity is resolved for) and [scaling] (scale "
     "and youngs_modulus) must be given, got both"),
    ("youngs_modulus = 6.5e7", "youngs_modulus = -6.5e7",
     "scaling.youngs_modulus must be > 0 Pa, got -6.5e+07"),
    ('fidelity = "smoke"', 'fidelity = "draft"',
     "fidelity must be one of smoke, quick, fine, paper, got 'draft'"),
    ("seed = 0", "seed = 0\ncolour = 1", "unknown key colour; allowed:"),
    ("seed = 0", "seed = 0\nrefinements = -1", "refinements must be >= 0, got -1"),
    ('[material]\nname = "limestone-powder"', '[material]\nname = "limestone-powder"\n'
     'output = "a/b"', "material.output must be a name without"),
])  # fmt: skip
def test_a_broken_rule_is_refused_by_name(old, new, message):
    assert old in BASE
    with pytest.raises(SpecError) as info:
        parse_calibration_spec(BASE.replace(old, new, 1))
    assert str(info.value).startswith(message)


@pytest.mark.parametrize(("old", "new", "message"), [
    ('name = "limestone-powder"', 'name = "sand"',
     "material.name must be one of limestone-powder, concrete, alumina-abrasive, fine-powder or "
     "a material file (*.toml), got 'sand'"),
    ('name = "friction"\nlow = 0.1\nhigh = 0.9', 'name = "friction"\nfield = "restitution"\n'
     "low = 0.5\nhigh = 1.5",
     "parameters[0] (friction) high = 1.5: restitution must be in (0, 1], got 1.5"),
    ('name = "friction"\nlow = 0.1\nhigh = 0.9', 'name = "friction"\nlow = -0.2\nhigh = 0.9',
     "parameters[0] (friction) low = -0.2: friction must be >= 0, got -0.2"),
])  # fmt: skip
def test_a_value_the_material_refuses_is_named_before_anything_runs(old, new, message):
    assert old in BASE
    with pytest.raises(SpecError) as info:
        plan_calibration(parse_calibration_spec(BASE.replace(old, new, 1)))
    assert str(info.value) == message


def test_a_conveyor_sets_the_bulk_tests_scale_as_a_conveyor_run_resolves_it():
    """[conveyor] resolves the preset for that screw: seed 002's at 40 rpm gives quick's
    12.5 mm limestone parcels (scale 2.08) and E 6.5e7 Pa, as `screwdoe run` resolves them."""
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import _fidelity, materials

    text = BASE.replace('fidelity = "smoke"', 'fidelity = "quick"').replace(
        "[scaling]\nscale = 1.0\nyoungs_modulus = 6.5e7",
        '[conveyor]\nscrew_diameter = "160mm"\nshaft_diameter = "70mm"\npitch = "75mm"\n'
        'clearance = "5mm"\nlength = "75mm"\nspeed_rpm = 40',
    )
    plan = plan_calibration(parse_calibration_spec(text))
    conveyor = ScrewConveyor(screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075,
                             clearance=0.005, length=0.075)  # fmt: skip
    centre = materials.get("limestone-powder").replace(
        friction=0.5, rolling_friction=0.325, wall_rolling_friction=0.325
    )
    resolved = _fidelity.resolve(_fidelity.get("quick"), conveyor, centre, 40.0)
    assert plan.scaling.scale == pytest.approx(resolved.scale)
    assert plan.scaling.youngs_modulus == pytest.approx(resolved.youngs_modulus)
    assert plan.scaling.radius == pytest.approx(6.25e-3)
    inputs = next(iter(plan.inputs.values()))
    assert inputs["scale"] == plan.scaling.scale
    assert inputs["tests"] == {
        "heap": {"batches": 40, "count": 30},
        "bulk_density": {"batches": 30, "count": 40, "points": 200_000},
    }


def test_points_share_the_seed_and_replicates_count_on():
    plan = plan_calibration(parse_calibration_spec(BASE))
    seeds = [p.seed for p in plan.points]
    assert seeds == [0] * 17 + [1]  # the two centre runs: seeds 0 and 1
    assert [p.point_type for p in plan.points[-2:]] == ["replicate", "replicate"]
    assert len({p.key for p in plan.points}) == 18


@pytest.mark.parametrize("name", ["limestone-calibration", "alumina-calibration"])
def test_the_bundled_specs_plan(name):
    path = BUNDLED / f"{name}.toml"
    spec = load_calibration_spec(path)
    plan = plan_calibration(spec)
    assert spec.fidelity == "quick" and spec.conveyor is not None
    assert len(plan.points) == spec.design["points"] + spec.replicates
    assert all(t.source for t in spec.targets)


def test_the_bundled_specs_hold_the_seed_values():
    limestone = load_calibration_spec(BUNDLED / "limestone-calibration.toml")
    assert limestone.target("angle_of_repose_deg").value == 36.4  # seed 002 Table 1
    assert limestone.target("bulk_density").value == 1170.0
    assert {p.name for p in limestone.parameters} == {"friction", "rolling_friction"}
    alumina = load_calibration_spec(BUNDLED / "alumina-calibration.toml")
    assert alumina.target("bulk_density").value == 1780.0  # seed 004 Table 1
    assert "Bolton 1986" in alumina.target("friction_angle_deg").source


def test_the_bundled_specs_are_package_data():
    pyproject = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    assert (
        "specs/calibration/*.toml"
        in pyproject["tool"]["setuptools"]["package-data"]["screwdoe.studies"]
    )


def test_a_ccd_is_face_centred_inside_the_ranges():
    """design.type = "ccd": 4 cube, 4 axial (on the faces) and 3 centre points for two
    parameters, every one inside the ranges (a friction below 0 could not be run)."""
    spec = parse_calibration_spec(BASE.replace('type = "lhs"\npoints = 16', 'type = "ccd"'))
    assert spec.design == {"type": "ccd", "center": 3}
    plan = plan_calibration(spec)
    design = [p for p in plan.points if p.point_type != "replicate"]
    assert len(design) == 11
    for p, parameter in ((p, q) for p in design for q in spec.parameters):
        assert parameter.low <= p.natural[parameter.name] <= parameter.high
    coded = sorted({round(abs(v), 9) for p in design for v in p.coded.values()})
    assert coded == [0.0, 1.0]

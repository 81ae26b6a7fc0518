"""A closed-form stand-in for seed 002's sensitivity runs (importable by worker processes)."""

from screwdoe.studies._runner import PointOutcome

BASE = {"friction": 0.24, "wall_friction": 0.44, "restitution": 0.5, "rolling_friction": 0.05}


def material_factor(overrides, fill):
    """Mass-flow multiplier of a material: falls with wall friction, rises with internal
    friction at high fill, slightly with restitution; particle radius has no effect."""
    return (
        (1.0 - 0.8 * (overrides["wall_friction"] - BASE["wall_friction"]))
        * (1.0 + 0.5 * fill * (overrides["friction"] - BASE["friction"]))
        * (1.0 + 0.01 * (overrides["restitution"] - BASE["restitution"]))
    )


def limestone_point(inputs):
    """mass flow = 0.03 speed fill m(material); power = 0.1 speed fill (1 + wall friction);
    standard errors 1 % and 2 %."""
    overrides = {**BASE, **inputs["material"]["overrides"]}
    speed = inputs["operating"]["speed_rpm"]
    fill = inputs["operating"]["fill_level"]
    mass_flow = 0.03 * speed * fill * material_factor(overrides, fill)
    power = 0.1 * speed * fill * (1.0 + overrides["wall_friction"])
    return PointOutcome(
        responses={"mass_flow": (mass_flow, 0.01 * mass_flow), "power": (power, 0.02 * power)},
        record={},
    )

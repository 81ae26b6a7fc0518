"""DIN 15262 drive power: a published worked example, the analytic structure of each term, the
material classes and band, and bad input."""

from __future__ import annotations

import math

import pytest

from screwdoe.geometry import (
    NO_LOAD_POWER_COEFFICIENT,
    POWER_PLAUSIBILITY_BAND,
    PROGRESS_RESISTANCE_CLASSES,
    StandardPower,
    din15262_power,
)

BASE = dict(mass_flow=1.5, length=1.0, screw_diameter=0.0775, progress_resistance=4.0)


def test_the_alexandrov_worked_example():
    """M. P. Alexandrov, "Materials Handling Equipment", as worked in the Mathcad sheet "Book-II
    Chapter 5, Conveying Systems, Screw Conveyor" (scribd document 361554071): a 300 mm screw,
    pitch 300 mm, 20 rpm, 1.25 t/m3, fill 0.8 conveys 25.447 t/h over L = 5 m; cement class,
    C1 = lambda = 4: shaft power of the horizontal conveyor Q L C1 / 367 = 1.387 kW, and with a
    lift H = 0.3 m, (Q L C1 + Q H) / 367 = 1.408 kW. The sheet has no no-load term, so its
    figures are the material terms P_H and P_H + P_St; 367 = 3600 / g."""
    q = 25.447 / 3.6  # t/h -> kg/s
    lift = 0.3
    g_sheet = 3600.0 / 367.0  # the sheet's constant, as g
    flat = din15262_power(mass_flow=q, length=5.0, screw_diameter=0.3, progress_resistance=4.0,
                          g=g_sheet)  # fmt: skip
    assert flat.progress == pytest.approx(1387.0, abs=0.5)  # printed to 1 W
    assert flat.lift == 0.0
    rising = din15262_power(mass_flow=q, length=5.0, screw_diameter=0.3, progress_resistance=4.0,
                            inclination=math.asin(lift / 5.0), g=g_sheet)  # fmt: skip
    assert rising.material == pytest.approx(1408.0, abs=0.5)
    # standard gravity instead of the sheet's rounded 367 moves the figures by 0.03 %
    standard = din15262_power(mass_flow=q, length=5.0, screw_diameter=0.3, progress_resistance=4.0,
                              inclination=math.asin(lift / 5.0))  # fmt: skip
    assert standard.material == pytest.approx(1408.0, rel=1e-3)
    # DIN 15262's no-load term for this screw: D L / 20 kW = 0.075 kW
    assert standard.no_load == pytest.approx(0.3 * 5.0 / 20.0 * 1e3, rel=1e-12)
    assert standard.total == pytest.approx(1408.0 + 75.0, rel=1e-3)


def test_progress_term_is_linear_in_mass_flow_length_and_lambda():
    one = din15262_power(**BASE)
    assert one.progress == pytest.approx(4.0 * 1.5 * 9.80665 * 1.0, rel=1e-12)
    for key, factor in (("mass_flow", 3.0), ("length", 2.5), ("progress_resistance", 0.3)):
        scaled = din15262_power(**{**BASE, key: BASE[key] * factor})
        assert scaled.progress == pytest.approx(factor * one.progress, rel=1e-12), key
    assert din15262_power(**{**BASE, "mass_flow": 0.0}).progress == 0.0


def test_no_load_term_is_independent_of_the_flow_and_proportional_to_d_and_l():
    flows = [din15262_power(**{**BASE, "mass_flow": q}).no_load for q in (0.0, 0.2, 5.0)]
    assert flows[0] == flows[1] == flows[2]
    assert flows[0] == pytest.approx(NO_LOAD_POWER_COEFFICIENT * 0.0775 * 1.0, rel=1e-12)
    twice = din15262_power(**{**BASE, "screw_diameter": 0.155, "length": 3.0})
    assert twice.no_load == pytest.approx(6.0 * flows[0], rel=1e-12)
    # nor does the material or the inclination change it
    other = din15262_power(**{**BASE, "progress_resistance": 1.2, "inclination": 0.3})
    assert other.no_load == flows[0]


@pytest.mark.parametrize("degrees", [0.0, 10.0, 45.0, 90.0, -20.0])
def test_lift_term_is_the_potential_energy_of_the_flow(degrees):
    theta = math.radians(degrees)
    res = din15262_power(**BASE, inclination=theta)
    assert res.lift == pytest.approx(1.5 * 9.80665 * 1.0 * math.sin(theta), rel=1e-12, abs=1e-12)
    # the progress term does not depend on the inclination
    assert res.progress == din15262_power(**BASE).progress
    assert res.total == pytest.approx(res.progress + res.no_load + res.lift, rel=1e-12)
    assert res.material == pytest.approx(res.progress + res.lift, rel=1e-12)
    if degrees < 0:
        assert res.lift < 0  # a descending conveyor gets the energy back


def test_result_is_plain_data_with_every_term():
    res = din15262_power(**BASE, inclination=0.1)
    assert isinstance(res, StandardPower)
    d = res.to_dict()
    assert d["method"] == "DIN 15262"
    for key in ("progress", "no_load", "lift", "total", "material", "mass_flow", "length",
                "screw_diameter", "progress_resistance", "inclination", "g"):  # fmt: skip
        assert key in d, key
    assert d["total"] == res.total and d["material"] == res.material
    with pytest.raises(AttributeError):
        res.progress = 0.0  # frozen


def test_classes_and_band_are_the_documented_values():
    assert PROGRESS_RESISTANCE_CLASSES == {
        "free-flowing": 1.2, "pulverised-coal": 1.6, "granular": 2.5, "abrasive": 4.0,
    }  # fmt: skip
    low, high = POWER_PLAUSIBILITY_BAND
    values = sorted(PROGRESS_RESISTANCE_CLASSES.values())
    # the band is the spread of the table: easiest over hardest class, and its inverse rounded
    assert low == pytest.approx(values[0] / values[-1], abs=1e-12)
    assert high == pytest.approx(math.floor(values[-1] / values[0]), abs=1e-12)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"mass_flow": -0.1}, "mass_flow must be >= 0, got -0.1"),
        ({"length": 0.0}, "length must be > 0, got 0"),
        ({"screw_diameter": -1.0}, "screw_diameter must be > 0, got -1"),
        ({"progress_resistance": 0.0}, "progress_resistance must be > 0, got 0"),
        ({"progress_resistance": float("nan")}, "progress_resistance must be a finite number"),
        ({"inclination": 2.0}, r"inclination must be in \[-1.5708, 1.5708\], got 2"),
        ({"g": 0.0}, "g must be > 0, got 0"),
        ({"mass_flow": True}, "mass_flow must be a finite number, got True"),
    ],
)
def test_bad_input_is_refused_naming_field_rule_and_value(change, message):
    with pytest.raises(ValueError, match=message):
        din15262_power(**{**BASE, **change})

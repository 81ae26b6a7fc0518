"""The inclined plate (solver.bulk_tests._inclined_plate) against the sliding of a sphere that
cannot roll; slow tests: ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s
tests/solver/test_bulk_inclined_plate.py``.

Reference (the module docstring): a sphere on a plate inclined at theta, with wall friction mu_w
and wall rolling friction mu_r (the rolling torque capped at mu_r R F_n), stays while
tan(theta) <= min(mu_w, mu_r); with mu_r > mu_w it then slides without rolling at
theta = atan(mu_w), with mu_r < mu_w it rolls at atan(mu_r). A monolayer of spheres apart is
that sphere many times over. A trial that held may lie up to ``detection_limit_deg`` above the
onset (a sphere accelerating slower than the detection needs), so the onset lies in
[held_deg - detection_limit_deg, slid_deg]. Below the onset the spheres creep at a steady speed
(the module docstring: the constant-torque rolling model's jitter); a creep is no slide.

A bed on a rigid plate: the plate carries the bed's whole weight, the tangential part
W sin(theta) and the normal W cos(theta), through contacts each with |F_t| <= mu_w F_n, so no
bed holds above atan(mu_w) (it may go earlier by rolling on the plate or shearing inside).

The library limestone coarse-grained twice (6 mm radius) at quick's 6.5e7 Pa, as the heap and
shear box tests run it.
"""

from __future__ import annotations

import json
import math

import pytest
from bulk_runs import on_one_thread

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import InclinedPlateResult, inclined_plate
from screwdoe.solver.bulk_tests._pour import material_of

QUICK_YOUNGS_MODULUS = 6.5e7
SCALE = 2.0


def plate(layers=1, tolerance_deg=0.25, **replace) -> InclinedPlateResult:
    mat = materials.get("limestone-powder").replace(**replace)
    res = on_one_thread(
        inclined_plate,
        mat,
        scale=SCALE,
        youngs_modulus=QUICK_YOUNGS_MODULUS,
        layers=layers,
        tolerance_deg=tolerance_deg,
    )
    print(f"\n{replace}, layers {layers}: {res.wall_friction_angle_deg:.2f} +- "
          f"{res.uncertainty_deg:.2f} deg (held {res.held_deg:.3f}, slid {res.slid_deg:.3f}, "
          f"detection {res.detection_limit_deg:.3f}); base speed ratio "
          f"{res.base_speed_ratio:.2f}, slip ratio {res.slip_ratio:.2f}; creep at held "
          f"{res.creep_speed * 1e3:.2f} mm/s; "
          f"{res.run.n_particles} spheres, {len(res.trials)} trials, "
          f"{res.run.wall_time:.0f} s")  # fmt: skip
    return res


def assert_onset_at(res, angle_deg, tolerance_deg):
    """The onset interval [held - detection, slid] holds angle_deg, and the reported angle lies
    within tolerance_deg of it."""
    assert res.held_deg - res.detection_limit_deg - 1e-9 <= angle_deg <= res.slid_deg + 1e-9
    assert res.wall_friction_angle_deg == pytest.approx(angle_deg, abs=tolerance_deg)


@pytest.fixture(scope="module")
def monolayer_half():
    """A monolayer, mu_w 0.5 and mu_r 1.0, bisected to 1 deg (about 10 s on one thread)."""
    return plate(tolerance_deg=1.0, wall_friction=0.5, wall_rolling_friction=1.0)


def test_a_monolayer_that_cannot_roll_slides_at_the_wall_friction_angle(monolayer_half):
    res = monolayer_half
    # bisection to 1 deg: the midpoint within 0.5 deg plus the detection limit
    assert_onset_at(res, math.degrees(math.atan(0.5)), 0.5 + res.detection_limit_deg)
    assert res.slid_deg - res.held_deg <= 1.0 + 1e-9
    # at the flattest sliding trial the spheres slide (no rolling) and move together
    assert res.slip_ratio == pytest.approx(1.0, abs=0.05)
    assert res.base_speed_ratio == pytest.approx(1.0, abs=0.05)
    # every trial flatter than held_deg held, every steeper one slid
    for t in res.trials:
        assert t.slid == (t.inclination_deg >= res.slid_deg)


def test_the_result_records_its_settings_and_trials(monolayer_half):
    res = monolayer_half
    d = res.to_dict()
    json.dumps(d)  # plain data
    assert d["bracket_deg"] == [0.0, 60.0]
    assert d["layers"] == 1 and d["tolerance_deg"] == 1.0
    assert d["slide_acceleration"] == pytest.approx(1e-3 * 9.81)
    assert d["run"]["scale"] == SCALE and d["run"]["youngs_modulus"] == QUICK_YOUNGS_MODULUS
    frame = res.to_frame()
    assert list(frame["inclination_deg"]) == sorted(t.inclination_deg for t in res.trials)
    assert len(frame) == len(res.trials) == len(d["trials"])
    assert res.wall_friction == pytest.approx(math.tan(math.radians(res.wall_friction_angle_deg)))


def test_a_material_may_be_given_by_name():
    assert material_of("limestone-powder") == materials.get("limestone-powder")


@pytest.mark.parametrize(("change", "message"), [
    ({"layers": 0}, "layers must be an integer >= 1, got 0"),
    ({"layers": 2.0}, "layers must be an integer >= 1, got 2.0"),
    ({"bracket_deg": (30.0, 20.0)}, r"bracket_deg must be \(low, high\) with 0 <= low < high < 90"),
    ({"bracket_deg": (0.0, 90.0)}, r"bracket_deg must be .* got \(0.0, 90.0\)"),
    ({"bracket_deg": 30.0}, "bracket_deg must be"),
    ({"tolerance_deg": 0.0}, "tolerance_deg must be > 0 deg, got 0"),
    ({"scale": -1.0}, "scale"),
    ({"material": "granite"}, "material must be one of"),
    ({"material": 3}, "material must be a screwdoe.solver.materials.BulkMaterial or a material"),
])  # fmt: skip
def test_bad_plate_arguments_are_refused(change, message):
    kwargs = {"material": "limestone-powder", **change}
    with pytest.raises(ValueError, match=message):
        inclined_plate(**kwargs)


@pytest.mark.slow
def test_a_monolayer_slides_at_atan_of_each_wall_friction_and_in_their_order():
    """mu_w 0.3 and 0.6 with mu_r 1.0, bisected to 0.25 deg: each onset within 0.3 deg of
    atan(mu_w) (16.70 and 30.96 deg), sliding without rolling. About 20 s each on one idle
    thread."""
    low = plate(wall_friction=0.3, wall_rolling_friction=1.0)
    high = plate(wall_friction=0.6, wall_rolling_friction=1.0)
    for res, mu in ((low, 0.3), (high, 0.6)):
        assert_onset_at(res, math.degrees(math.atan(mu)), 0.3)
        assert res.slip_ratio > 0.95
    assert high.held_deg > low.slid_deg


@pytest.mark.slow
def test_a_monolayer_that_rolls_goes_at_atan_of_the_rolling_friction():
    """mu_w 0.6, mu_r 0.2: it rolls (slip ratio near 0) at atan(0.2) = 11.31 deg, far below
    atan(0.6) = 30.96 deg."""
    res = plate(wall_friction=0.6, wall_rolling_friction=0.2)
    assert_onset_at(res, math.degrees(math.atan(0.2)), 0.3)
    assert abs(res.slip_ratio) < 0.2


@pytest.mark.slow
def test_a_bed_never_holds_above_the_wall_friction_angle():
    """Beds 4 diameters deep of the library limestone (particle friction 0.5, rolling friction
    0.4 on both pairs) on plates of mu_w 0.3 and 0.6: each slides at or below atan(mu_w) (the
    module docstring's bound) and the rougher plate holds longer. The base speed ratio says how
    each went (printed). About 1-1.5 min each on one idle thread."""
    low = plate(layers=4, wall_friction=0.3)
    high = plate(layers=4, wall_friction=0.6)
    for res, mu in ((low, 0.3), (high, 0.6)):
        assert res.held_deg - res.detection_limit_deg <= math.degrees(math.atan(mu))
    assert high.held_deg > low.slid_deg

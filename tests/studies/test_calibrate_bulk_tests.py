"""The real bulk tests behind a calibration point (studies._calibration_tests): one smoke point
of the limestone spec through the studies' store and runner, and (slow) a smoke calibration of
rolling friction end to end."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numba
import pytest
from calibration_fixtures import CountingPool

from screwdoe.studies._calibration_plan import plan_calibration
from screwdoe.studies._calibration_spec import load_calibration_spec, parse_calibration_spec
from screwdoe.studies._calibration_study import run_calibration
from screwdoe.studies._calibration_tests import bulk_test_point
from screwdoe.studies._runner import PointTask, run_points
from screwdoe.studies._store import RunStore

SPEC = (
    Path(__file__).parents[2] / "studies" / "specs" / "calibration" / "limestone-calibration.toml"
)

# the pours' first impacts overlap a few per cent at the soft smoke modulus
pytestmark = pytest.mark.filterwarnings("ignore:largest overlap:RuntimeWarning")


@pytest.fixture
def one_thread():
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(old)


def _smoke_point(tmp_path, quantity):
    """The bundled limestone spec at smoke with the one target ``quantity``: its first design
    point run by the studies' runner into a store; (plan, stored row, points frame)."""
    spec = load_calibration_spec(SPEC).with_fidelity("smoke")
    spec = dataclasses.replace(spec, targets=(spec.target(quantity),))
    plan = plan_calibration(spec)
    point = plan.points[0]
    with RunStore(tmp_path) as store:
        store.plan([point])
        run_points(store, [PointTask(point.key, plan.inputs[point.key])], bulk_test_point,
                   CountingPool(), progress=False)  # fmt: skip
        return plan, store.point(point.key), store.points_frame("design")


def _ran_as_planned(plan, test: dict, particles: int) -> None:
    assert test["run"]["n_particles"] == particles
    assert test["run"]["scale"] == pytest.approx(plan.scaling.scale)
    assert test["run"]["youngs_modulus"] == pytest.approx(plan.scaling.youngs_modulus)


def test_a_smoke_heap_point_runs_through_the_store(tmp_path, one_thread):
    """A heap of 400 parcels of 12.5 mm (the smoke preset's for seed 002's screw, scale 4.17):
    the stored response is the heap's angle, its standard error half the flank difference.
    About 6 s on an idle core."""
    plan, row, frame = _smoke_point(tmp_path, "angle_of_repose_deg")
    assert plan.scaling.scale == pytest.approx(4.1667, rel=1e-3)
    assert row["status"] == "done", row["error"]
    assert list(row["result"]["tests"]) == ["heap"]
    heap = row["result"]["tests"]["heap"]
    _ran_as_planned(plan, heap, 400)
    angle = frame["angle_of_repose_deg"].iloc[0]
    assert angle == heap["angle_of_repose_deg"]
    assert frame["angle_of_repose_deg_stderr"].iloc[0] == pytest.approx(
        abs(heap["left_deg"] - heap["right_deg"]) / 2
    )
    # friction 0.32 and rolling friction 0.33: between a flat and a steep heap
    assert 15.0 < angle < 50.0


def test_a_smoke_bed_point_runs_through_the_store(tmp_path, one_thread):
    """A bed of 600 parcels: the stored response is the bed's bulk density, a random packing of
    equal spheres (solid fraction 0.55-0.64 of 1980 kg/m3), with no standard error. About 11 s
    on an idle core."""
    plan, row, frame = _smoke_point(tmp_path, "bulk_density")
    assert row["status"] == "done", row["error"]
    bed = row["result"]["tests"]["bulk_density"]
    _ran_as_planned(plan, bed, 600)
    density = frame["bulk_density"].iloc[0]
    assert density == bed["bulk_density"]
    assert 0.55 * 1980 < density < 0.64 * 1980
    assert bed["control_points"] > 1000
    assert frame["bulk_density_stderr"].isna().all()


@pytest.mark.slow
def test_a_smoke_calibration_of_rolling_friction_runs_end_to_end(tmp_path, one_thread):
    """Rolling friction (both pairs) alone on the angle of repose at smoke: 4 points, a centre
    replicate and a confirmation (about 1.5 min of CPU; 33 min of wall time on the loaded
    2-core machine). The heap steepens with rolling friction (the library limestone's 3 mm
    heap stands at 19.8 deg with 0.05 and 37 deg with 0.4, solver/catalogue/limestone-powder.
    toml), and the confirmation heap agrees with the surrogate's prediction within three
    combined standard errors (the fit's residual scatter and its own)."""
    text = SPEC.read_text().replace('fidelity = "quick"', 'fidelity = "smoke"')
    text = text.replace("replicates = 2", "replicates = 1").replace(
        "confirmation_runs = 2", "confirmation_runs = 1"
    )
    text = (
        text.split("[[targets]]")[0]
        + """
[[targets]]
quantity = "angle_of_repose_deg"
value = 30.0
uncertainty = 2.0
surrogate = "linear"

[[parameters]]
name = "rolling_friction"
field = ["rolling_friction", "wall_rolling_friction"]
low = 0.05
high = 0.6

[design]
type = "lhs"
points = 4
"""
    )
    outcome = run_calibration(parse_calibration_spec(text), tmp_path, CountingPool(),
                              progress=False)  # fmt: skip
    solution = outcome.analysis.solution
    model = outcome.analysis.fits["angle_of_repose_deg"].model
    print(
        f"smoke rolling-friction calibration: best {solution.best}, "
        f"{solution.verdict.headline}; slope {model.params_[1]:.3g} deg per half range"
    )
    assert model.params_[1] > 0  # the heap steepens with rolling friction
    if outcome.confirmation is not None:
        row = outcome.confirmation.table.loc["angle_of_repose_deg"]
        combined = math.hypot(model.s_, solution.predictions.loc["angle_of_repose_deg",
                                                                  "predicted_se"])  # fmt: skip
        assert abs(row["measured"] - row["predicted"]) <= 3 * combined
        assert outcome.material_file is not None and outcome.material_file.exists()


def test_each_quantity_is_read_from_its_test_with_its_standard_error():
    """`_measured` on results shaped as the bulk tests return them: the heap's error is half
    its flank difference, the cone's the standard error of its four flanks, the plate's that of
    a value uniform over its bisection interval, the shear box's its locus's."""
    from types import SimpleNamespace as R

    from screwdoe.studies._calibration_tests import QUANTITIES, _measured, tests_for

    heap = R(angle_of_repose_deg=36.0, left_deg=35.0, right_deg=37.0)
    assert _measured("angle_of_repose_deg", heap) == (36.0, 1.0)
    cone = R(angle_of_repose_deg=34.0, flanks_deg=(33.0, 35.0, 33.0, 35.0))
    assert _measured("cylinder_repose_deg", cone) == (34.0, pytest.approx(2 / math.sqrt(3) / 2))
    plate = R(wall_friction_angle_deg=24.0, uncertainty_deg=0.25)
    assert _measured("wall_friction_angle_deg", plate) == (24.0, pytest.approx(0.25 / 3**0.5))
    locus = R(friction_angle_deg=30.0, friction_angle_stderr_deg=math.nan, cohesion=100.0,
              cohesion_stderr=20.0)  # fmt: skip
    box = R(steady=locus, peak=R(friction_angle_deg=33.0, friction_angle_stderr_deg=1.5))
    assert _measured("friction_angle_deg", box) == (30.0, None)  # two stresses: no error
    assert _measured("peak_friction_angle_deg", box) == (33.0, 1.5)
    assert _measured("cohesion", box) == (100.0, 20.0)
    assert _measured("bulk_density", R(bulk_density=1200.0)) == (1200.0, None)
    assert tests_for(QUANTITIES) == ["heap", "bulk_density", "shear", "plate", "cylinder"]
    assert tests_for(["friction_angle_deg", "cohesion", "angle_of_repose_deg"]) == ["heap", "shear"]

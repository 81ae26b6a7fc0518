"""Confirmation runs against seed 004 Table 4 and an end-to-end simulated optimum."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from screwdoe.doe import Factor
from screwdoe.surrogate import Minimize, Target, confirm, optimize


def _table4_optimum():
    # Seed 004 Table 4: optimum N 167 rpm, clearance 8.6 mm, D_screw 80 mm, D_shaft 27 mm,
    # pitch 87 mm; predicted mass flow 5.35 t/h and shear intensity 14 W/m2.
    natural = pd.Series(
        {
            "speed_rpm": 167.0,
            "clearance": 8.6,
            "screw_diameter": 80.0,
            "shaft_diameter": 27.0,
            "pitch": 87.0,
        }
    )
    predictions = pd.DataFrame(
        {"mean": [5.35, 14.0], "lower": [5.2, 13.0], "upper": [5.5, 14.5]},
        index=["mass_flow", "shear_intensity"],
    )
    return SimpleNamespace(natural=natural, predictions=predictions, level=0.95)


def test_seed_004_table_4_errors():
    seen = {}

    def run(settings):
        seen.update(settings)
        return {"mass_flow": 5.31, "shear_intensity": 14.56, "power": 250.0}

    result = confirm(_table4_optimum(), run)
    assert seen["speed_rpm"] == 167.0 and seen["pitch"] == 87.0
    table = result.to_frame()
    assert list(table.index) == ["mass_flow", "shear_intensity"]
    # Table 4 prints 0.75 % and 4 %: relative to the prediction, 0.04 / 5.35 and 0.56 / 14
    assert table.loc["mass_flow", "abs_error"] == pytest.approx(0.04, abs=1e-12)
    assert table.loc["mass_flow", "rel_error_pct"] == pytest.approx(0.747664, abs=1e-6)
    assert round(table.loc["mass_flow", "rel_error_pct"], 2) == 0.75
    assert table.loc["shear_intensity", "rel_error_pct"] == pytest.approx(4.0, abs=1e-9)
    assert table.loc["mass_flow", "error"] == pytest.approx(-0.04)
    assert table.loc["shear_intensity", "error"] == pytest.approx(0.56)
    # 5.31 lies inside [5.2, 5.5]; 14.56 lies above 14.5
    assert bool(table.loc["mass_flow", "inside_interval"]) is True
    assert bool(table.loc["shear_intensity", "inside_interval"]) is False
    assert result.all_inside is False
    assert result.raw["power"] == 250.0  # kept, though it had no goal
    data = json.loads(json.dumps(result.to_dict()))
    assert data["responses"]["shear_intensity"]["simulated"] == 14.56


def test_no_interval_gives_missing_flag_not_false():
    opt = _table4_optimum()
    opt.predictions.loc[:, ["lower", "upper"]] = np.nan
    result = confirm(opt, lambda s: {"mass_flow": 5.31, "shear_intensity": 14.56})
    assert result.to_frame()["inside_interval"].isna().all()
    assert result.all_inside is None


def test_end_to_end_confirmation_at_the_optimum():
    # "Simulation" = the true response plus a known bias; the model is the true response.
    factors = [Factor("speed_rpm", 150, 250), Factor("pitch", 75, 90)]

    def flow(X):
        return 0.025 * np.asarray(X["speed_rpm"]) + 0.02 * (np.asarray(X["pitch"]) - 75)

    def shear(X):
        return 0.06 * np.asarray(X["speed_rpm"]) + 0.1 * (np.asarray(X["pitch"]) - 82.5) ** 2

    goals = {"mass_flow": Target(4.0, 4.5, 5.0), "shear_intensity": Minimize(8.0, 16.0)}
    opt = optimize(
        {"mass_flow": flow, "shear_intensity": shear}, goals, factors, fixed={"pitch": 80.0}
    )

    def run(settings):
        X = pd.DataFrame([settings])
        return {"mass_flow": float(flow(X)[0]) * 0.99, "shear_intensity": float(shear(X)[0]) + 0.5}

    table = confirm(opt, run).to_frame()
    pred = opt.predictions["mean"]
    assert table.loc["mass_flow", "rel_error_pct"] == pytest.approx(1.0, abs=1e-9)
    assert table.loc["shear_intensity", "abs_error"] == pytest.approx(0.5, abs=1e-12)
    assert table.loc["shear_intensity", "rel_error_pct"] == pytest.approx(
        50.0 / pred["shear_intensity"], rel=1e-12
    )
    assert confirm(opt, run).settings["pitch"] == 80.0


def test_run_must_return_every_predicted_response():
    with pytest.raises(ValueError, match=r"missing \['shear_intensity'\]"):
        confirm(_table4_optimum(), lambda s: {"mass_flow": 5.3})
    with pytest.raises(ValueError, match="simulated mass_flow must be a finite number"):
        confirm(_table4_optimum(), lambda s: {"mass_flow": float("nan"), "shear_intensity": 1.0})
    with pytest.raises(ValueError, match="run must return a mapping"):
        confirm(_table4_optimum(), lambda s: [5.3, 14.0])


def test_run_may_return_a_result_object_with_to_dict():
    class Result:  # the shape of screwdoe.solver.ConveyorResult: a to_dict() of named outputs
        def to_dict(self):
            return {"mass_flow": 5.31, "shear_intensity": 14.56, "torque": 3.0}

    table = confirm(_table4_optimum(), lambda s: Result()).to_frame()
    assert table.loc["shear_intensity", "simulated"] == 14.56
    assert table.loc["mass_flow", "rel_error_pct"] == pytest.approx(0.04 / 5.35 * 100)

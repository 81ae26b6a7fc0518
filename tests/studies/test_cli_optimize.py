"""`screwdoe optimize`: model files in, optimum out; goal/constraint spelling; bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from screwdoe import doe
from screwdoe.studies.cli import main
from screwdoe.studies.commands.optimize import parse_constraint, parse_goal
from screwdoe.surrogate import InRange, Maximize, Minimize, ResponseSurface, Target, optimize

FACTORS = [
    doe.Factor("speed_rpm", 150, 250, unit="rpm"),
    doe.Factor("clearance", 2, 10, unit="mm"),
    doe.Factor("pitch", 75, 90, unit="mm"),
]


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """Quadratic surfaces fitted to a rotatable CCD of known responses plus fixed noise."""
    design = doe.central_composite(FACTORS)
    X = design.natural[["speed_rpm", "clearance", "pitch"]].copy()
    rng = np.random.default_rng(4)
    s, c, p = X["speed_rpm"], X["clearance"], X["pitch"]
    X["mass_flow"] = (
        0.025 * s + 0.06 * c + 0.03 * (p - 75) - 1e-5 * (s - 200) ** 2 + rng.normal(0, 0.03, len(X))
    )
    X["shear_intensity"] = (
        0.07 * s - 0.8 * c + 0.02 * (c - 6) ** 2 + 0.1 * (p - 82.5) + rng.normal(0, 0.3, len(X))
    )
    X["power"] = 1.2 * s + 3 * c + rng.normal(0, 2, len(X))
    out = tmp_path_factory.mktemp("models")
    for response in ("mass_flow", "shear_intensity", "power"):
        ResponseSurface("quadratic").fit(X, response, FACTORS).save(out / f"{response}.json")
    return out


def _args(model_dir, *extra):
    return [
        "optimize",
        "--model", str(model_dir / "mass_flow.json"),
        "--model", str(model_dir / "shear_intensity.json"),
        "--goal", "mass_flow=target:5.0:5.35:5.7",
        "--goal", "shear_intensity=min:10:20",
        "--n-starts", "16",
        *extra,
    ]  # fmt: skip


def _run(args, capsys):
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_optimum_matches_the_library_and_the_models(model_dir, tmp_path, capsys):
    out = tmp_path / "opt.json"
    plot = tmp_path / "opt.png"
    # competing goals (both responses rise with speed) so that D < 1 and the optimum is unique
    args = _args(model_dir, "--json", str(out), "--plot", str(plot))
    args[args.index("mass_flow=target:5.0:5.35:5.7")] = "mass_flow=max:5:7"
    args[args.index("shear_intensity=min:10:20")] = "shear_intensity=min:6:12"
    status, stdout, err = _run(args, capsys)
    assert status == 0, err
    data = json.loads(out.read_text())
    models = {
        r: ResponseSurface.load(model_dir / f"{r}.json") for r in ("mass_flow", "shear_intensity")
    }
    goals = {"mass_flow": Maximize(5.0, 7.0), "shear_intensity": Minimize(6.0, 12.0)}
    factors = [m for m in models["mass_flow"].factors_]
    ref = optimize(models, goals, factors, n_starts=16)
    assert data["desirability"] == pytest.approx(ref.desirability, abs=1e-9)
    assert 0 < data["desirability"] < 1
    assert data["natural"] == pytest.approx(ref.natural.to_dict(), abs=1e-6)
    # default bound: the fitted CCD's axial distance (rotatable, 3 factors: 8 ** 0.25)
    assert data["bound"] == pytest.approx(8**0.25, rel=1e-9)
    # printed prediction interval = the model's prediction interval at the optimum
    X = pd.DataFrame([data["natural"]])
    p = models["mass_flow"].predict(X, interval="prediction")
    assert data["predictions"]["mass_flow"]["lower"] == pytest.approx(p.lower[0], rel=1e-9)
    assert f"[{p.lower[0]:.6g}, {p.upper[0]:.6g}]" in stdout
    assert f"D = {ref.desirability:.4f}" in stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_issue_example_with_fixed_factor_and_extra_model(model_dir, tmp_path, capsys):
    out = tmp_path / "opt.json"
    args = _args(
        model_dir,
        "--model", str(model_dir / "power.json"),
        "--fixed", "speed_rpm=200",
        "--json", str(out),
    )  # fmt: skip
    status, stdout, err = _run(args, capsys)
    assert status == 0, err
    data = json.loads(out.read_text())
    assert data["natural"]["speed_rpm"] == 200.0 and data["fixed"] == {"speed_rpm": 200.0}
    assert "(fixed)" in stdout and "(no goal)" in stdout
    # the issue's goals are all met on a region of settings (D = 1 plateau): said so
    assert data["desirability"] == pytest.approx(1.0, abs=1e-9)
    assert "the optimum is not unique" in stdout
    power = ResponseSurface.load(model_dir / "power.json").predict(pd.DataFrame([data["natural"]]))
    assert f"{power.mean[0]:.6g}" in stdout


def test_sphere_region_and_constraint(model_dir, tmp_path, capsys):
    out = tmp_path / "opt.json"
    args = _args(
        model_dir, "--region", "sphere", "--bound", "1.2",
        "--constraint", "speed_rpm + 10*clearance <= 240", "--json", str(out),
    )  # fmt: skip
    status, stdout, err = _run(args, capsys)
    assert status == 0, err
    data = json.loads(out.read_text())
    assert data["region"] == "sphere" and data["bound"] == 1.2
    assert np.linalg.norm(list(data["coded"].values())) <= 1.2 + 1e-7
    nat = data["natural"]
    assert nat["speed_rpm"] + 10 * nat["clearance"] <= 240 + 1e-6
    assert "constraint: speed_rpm + 10*clearance <= 240" in stdout


def test_unreachable_goal_exits_1_with_closest_miss(model_dir, capsys):
    args = _args(model_dir)
    args[args.index("mass_flow=target:5.0:5.35:5.7")] = "mass_flow=max:20:30"
    status, stdout, _ = _run(args, capsys)
    assert status == 1
    assert "NO FEASIBLE POINT" in stdout and "mass_flow: predicted" in stdout


@pytest.mark.parametrize(
    ("goal", "message"),
    [
        ("mass_flow=maximum:1:2", "kind must be one of max, min, target, range"),
        ("mass_flow=target:1:2", "must be target:LOW:TARGET:HIGH"),
        ("mass_flow=max:1:2,scale=2", "options must be weight, importance"),
        ("mass_flow=max:2:1", "Maximize high must be > low"),
        ("mass_flow=max:1:x", "--goal mass_flow value must be a number"),
        ("torque=max:1:2", "--goal response must be one of the models' responses"),
        ("mass_flow", "--goal must be RESPONSE=SPEC"),
    ],
)
def test_bad_goal_exits_2_with_one_line(model_dir, capsys, goal, message):
    args = _args(model_dir)
    args[args.index("mass_flow=target:5.0:5.35:5.7")] = goal
    status, stdout, err = _run(args, capsys)
    assert status == 2 and stdout == ""
    assert err.count("\n") == 1 and message in err


def test_bad_files_and_options_exit_2(model_dir, tmp_path, capsys):
    status, _, err = _run(
        ["optimize", "--model", str(tmp_path / "none.json"), "--goal", "a=max:1:2"], capsys
    )
    assert status == 2 and "file not found" in err
    for extra, message in (
        (["--fixed", "speed=200"], "fixed factor must be one of"),
        (["--fixed", "speed_rpm"], "--fixed must be FACTOR=VALUE"),
        (["--constraint", "speed_rpm < 3"], "--constraint must contain <= or >="),
        (["--bound", "-1"], "bound must be > 0, got -1"),
    ):
        status, _, err = _run(_args(model_dir, *extra), capsys)
        assert status == 2 and message in err and err.count("\n") == 1


def test_goal_spelling_maps_to_the_goal_classes():
    assert parse_goal("mass_flow=target:5.0:5.35:5.7") == ("mass_flow", Target(5.0, 5.35, 5.7))
    assert parse_goal("y=target:0:1:3,weight=2,importance=3") == (
        "y",
        Target(0, 1, 3, weight_low=2, weight_high=2, importance=3),
    )
    assert parse_goal("y=target:0:1:3,weight_high=0.5")[1].weight_high == 0.5
    assert parse_goal("y=max:1:2,weight=3")[1] == Maximize(1, 2, weight=3)
    assert parse_goal("y=min:10:20,importance=2")[1] == Minimize(10, 20, importance=2)
    assert parse_goal("y=range:1:2")[1] == InRange(1, 2)


def test_constraint_spelling():
    con = parse_constraint("speed_rpm + 4*pitch <= 520")
    assert (
        con.coefficients == {"speed_rpm": 1.0, "pitch": 4.0} and con.op == "<=" and con.rhs == 520
    )
    con = parse_constraint("-2.5e-1*speed_rpm - pitch + 3*pitch >= -3")
    assert con.coefficients == {"speed_rpm": -0.25, "pitch": 2.0} and con.op == ">="
    assert con.rhs == -3
    with pytest.raises(ValueError, match="terms must be"):
        parse_constraint("2x <= 1")

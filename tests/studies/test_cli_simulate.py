"""`screwdoe simulate`: the CLI gives the library call's numbers, and bad input exits 2."""

from __future__ import annotations

import json
import warnings

import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.studies.cli import main
from screwdoe.studies.commands import simulate as command

ARGS = [
    "simulate",
    "--material", "limestone-powder",
    "--screw-diameter", "160mm",
    "--shaft-diameter", "70mm",
    "--pitch", "75mm",
    "--clearance", "5mm",
    "--speed-rpm", "120",
    "--fill", "0.4",
    "--mode", "periodic",
    "--fidelity", "smoke",
    "--duration", "0.5",
    "--seed", "2",
    "--no-progress",
]  # fmt: skip


def _run(args, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture(scope="module")
def library_result():
    from screwdoe.solver import materials, simulate_conveyor

    conveyor = ScrewConveyor(screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075,
                             clearance=0.005, length=0.15)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(conveyor, materials.get("limestone-powder"), speed_rpm=120.0,
                                 fill_level=0.4, mode="periodic", fidelity="smoke", seed=2,
                                 duration=0.5)  # fmt: skip


def test_json_output_equals_the_library_call(capsys, library_result, tmp_path):
    status, out, err = _run([*ARGS, "--json", "--vtk", str(tmp_path / "vtk")], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["mass_flow"] == library_result.mass_flow
    assert data["power"] == library_result.power
    assert data["inputs"]["conveyor"]["length"] == pytest.approx(0.15)  # 2 pitches by default
    assert (tmp_path / "vtk" / "result.json").exists()
    assert (tmp_path / "vtk" / "timeseries.csv").exists()


def test_table_prints_the_responses(capsys, library_result):
    status, out, err = _run(ARGS, capsys)
    assert status == 0, err
    assert f"{library_result.mass_flow:.5g}" in out and "kg/s" in out and "t/h" in out
    assert f"{library_result.power:.5g}" in out and "W/m2" in out
    assert "steady                NO" in out  # one revolution cannot be steady
    assert f"DIN 15262 power       {library_result.power_standard:.5g}" in out
    assert f"(DEM / material terms {library_result.power_standard_ratio:.3g})" in out
    pushing = library_result.wall_regions.query("surface == 'pushing_face'")["torque"].sum()
    assert f"pushing face      {pushing:.4g} N m" in out


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (["--fill", "1.5"], "fill_level must be in (0, 1], got 1.5"),
        (["--speed-rpm", "0"], "speed_rpm must be > 0, got 0.0"),
        (["--material", "sand"], "material must be one of"),
        (["--mode", "full"], "length must be given (--length) for mode 'full'"),
        (["--seed", "1.5"], "seed must be an integer"),
    ],
)
def test_bad_input_is_one_line_and_status_2(capsys, change, expected):
    status, _, err = _run([*ARGS, *change], capsys)
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("screwdoe: error:")
    assert expected in err and "Traceback" not in err


def test_choices_match_the_solver():
    from screwdoe.solver import _fidelity, conveyor

    assert command._MODES == conveyor.MODES
    assert command._FIDELITIES == tuple(_fidelity.PRESETS)


def test_simulation_warnings_are_one_line_each(capsys):
    """Half a second cannot reach a steady state: the solver's RuntimeWarning reaches the user
    as one logged line, not as Python's warning output with its source line."""
    status, out, err = _run(ARGS, capsys)
    assert status == 0, err
    lines = err.splitlines()
    assert lines and all(line.startswith("screwdoe: WARNING: ") for line in lines), err
    assert any("no steady state" in line for line in lines)
    assert "RuntimeWarning" not in err and "simulate_conveyor(" not in err
    assert len(lines) == len(set(lines))  # each message once


def test_a_failed_simulation_is_one_line_and_status_1(capsys, monkeypatch):
    # the engine's own error, as a jam raises it (the message is the engine's, first line kept)
    from screwdoe import solver
    from screwdoe.solver import SimulationError

    def jam(*args, **kwargs):
        raise SimulationError("largest overlap 45.00% of the radius passed the limit 45%\nmore")

    monkeypatch.setattr(solver, "simulate_conveyor", jam)
    assert main(ARGS) == 1
    err = capsys.readouterr().err
    first = "largest overlap 45.00% of the radius passed the limit 45%"
    assert err == f"screwdoe: simulation failed: {first}\n"


def test_other_errors_are_not_taken_for_a_failed_simulation(monkeypatch):
    from screwdoe import solver

    def broken(*args, **kwargs):
        raise RuntimeError("a defect")

    monkeypatch.setattr(solver, "simulate_conveyor", broken)
    with pytest.raises(RuntimeError, match="a defect"):
        main(ARGS)

"""`screwdoe geometry`: round trip through main() and the console script, and bad input."""

import json
import math
import shutil
import subprocess
import sys

import pytest
import trimesh

from screwdoe.studies.cli import main
from screwdoe.studies.commands import geometry as command

SEED_ARGS = [
    "geometry",
    "--screw-diameter", "80mm",
    "--shaft-diameter", "27mm",
    "--pitch", "87mm",
    "--clearance", "8.6mm",
    "--length", "348mm",
    "--speed-rpm", "167",
    "--bulk-density", "1780",
]  # fmt: skip
HAND_Q = math.pi / 4 * (0.08**2 - 0.027**2) * 0.087 * 167 / 60 * 1780  # 1.9198 kg/s


def _run(args, capsys):
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_round_trip_writes_meshes_and_summary(tmp_path, capsys):
    out = tmp_path / "geo"
    status, stdout, err = _run([*SEED_ARGS, "--out", str(out)], capsys)
    assert status == 0, err
    data = json.loads((out / "geometry.json").read_text())
    params = data["parameters"]
    assert params["screw_diameter"] == pytest.approx(0.08, rel=1e-12)
    assert params["clearance"] == pytest.approx(0.0086, rel=1e-12)
    assert params["flight_thickness"] == pytest.approx(0.002, rel=1e-12)  # the default
    assert data["housing_inner_diameter"] == pytest.approx(0.0972, rel=1e-12)
    assert data["capacity"]["theoretical_capacity"] == pytest.approx(HAND_Q, rel=1e-12)
    assert data["capacity"]["theoretical_capacity_tph"] == pytest.approx(HAND_Q * 3.6, rel=1e-12)
    # meshes on disk are the geometry the summary describes
    flight = trimesh.load(out / "flight.stl", file_type="stl")
    assert flight.is_watertight
    assert flight.volume == pytest.approx(data["flight_volume"], rel=0.01)
    housing = trimesh.load(out / "housing.stl", file_type="stl")
    assert housing.area == pytest.approx(math.pi * 0.0972 * 0.348, rel=0.01)
    # the printed summary gives capacity in kg/s and t/h, and areas and volumes
    assert "1.9198 kg/s" in stdout and "6.9112 t/h" in stdout
    assert "swept area" in stdout and "free volume per pitch" in stdout
    assert f"{math.pi / 4 * (0.08**2 - 0.027**2) * 1e4:.3f} cm2" in stdout


def test_a_hopper_is_written_and_the_housing_is_open_under_it(tmp_path, capsys):
    out = tmp_path / "geo"
    status, stdout, err = _run(
        [*SEED_ARGS, "--out", str(out), "--hopper-head", "180mm", "--hopper-ledge", "5mm"], capsys
    )
    assert status == 0, err
    housing = trimesh.load(out / "housing.stl", file_type="stl")
    walls = trimesh.load(out / "hopper.stl", file_type="stl")
    # the opening spans the housing's inner diameter over one pitch: the tube's upper half
    r_h, pitch, length = 0.0972 / 2, 0.087, 0.348
    assert housing.area == pytest.approx(2 * math.pi * r_h * length - math.pi * r_h * pitch,
                                         rel=0.01)  # fmt: skip
    # two side walls (head + the drop from the housing's top to the edge at the axis, 5 mm
    # ledges) and two end walls; side walls: pitch x (0.18 + r_h) each
    sides = 2 * pitch * (0.18 + r_h) + 2 * 0.005 * pitch
    assert walls.area > sides
    assert "feed hopper" in stdout and "ledge                         5.00 mm" in stdout
    assert "column volume" in stdout and "hopper" in stdout.split("files")[1]


def test_metres_and_millimetres_agree(tmp_path, capsys):
    metres = [
        "geometry", "--screw-diameter", "0.08m", "--shaft-diameter", "0.027m", "--pitch", "8.7cm",
        "--clearance", "0.0086m", "--length", "0.348m", "--speed-rpm", "167",
        "--bulk-density", "1780", "--out", str(tmp_path / "m"),
    ]  # fmt: skip
    assert _run(metres, capsys)[0] == 0
    assert _run([*SEED_ARGS, "--out", str(tmp_path / "mm")], capsys)[0] == 0
    a = json.loads((tmp_path / "m" / "geometry.json").read_text())
    b = json.loads((tmp_path / "mm" / "geometry.json").read_text())
    assert a["volume_per_pitch"] == pytest.approx(b["volume_per_pitch"], rel=1e-12)
    assert a["capacity"] == pytest.approx(b["capacity"], rel=1e-12)


def test_optional_options_reach_the_geometry(tmp_path, capsys):
    args = [
        *SEED_ARGS, "--out", str(tmp_path / "t"), "--flight-thickness", "3mm",
        "--housing", "u-trough", "--trough-side-height", "60mm", "--inclination-deg", "10",
        "--fill", "0.45",
    ]  # fmt: skip
    status, stdout, err = _run(args, capsys)
    assert status == 0, err
    data = json.loads((tmp_path / "t" / "geometry.json").read_text())
    assert data["parameters"]["housing"] == "u-trough"
    assert data["parameters"]["trough_side_height"] == pytest.approx(0.06)
    rh = 0.0486
    assert data["housing_cross_section_area"] == pytest.approx(
        math.pi * rh**2 / 2 + 2 * rh * 0.06, rel=1e-12
    )
    # C = 0.8 at 10 deg (inclination factor table), fill 0.45
    assert data["capacity"]["theoretical_capacity"] == pytest.approx(HAND_Q * 0.45 * 0.8, rel=1e-12)


@pytest.mark.parametrize(
    "change, expected",
    [
        (["--shaft-diameter", "90mm"], "shaft_diameter must be < screw_diameter"),
        (["--pitch", "1mm"], "pitch must be > flight_thickness"),
        (["--clearance=-1mm"], "clearance must be >= 0, got -0.001"),
        (["--screw-diameter", "80furlong"], "screw_diameter unit must be one of"),
        (["--length", "abc"], "length must be a length such as 80mm"),
        (["--fill", "1.5"], "fill must be in (0, 1]"),
        (["--speed-rpm", "fast"], "speed_rpm must be a number"),
        (["--inclination-deg", "45"], "inclination_deg must be <= 20"),
        (["--housing", "box"], "invalid choice: 'box'"),
        # a bare number is not taken as metres: 80 would be an 80 m screw
        (
            ["--screw-diameter", "80"],
            "screw_diameter must carry a length unit (80mm or 80m), got '80'",
        ),
        (["--hopper-head", "0mm"], "hopper head must be > 0"),
        (
            ["--hopper-head", "180mm", "--hopper-width", "120mm"],
            "hopper width must be <= the housing inner diameter 0.0972 m, got 0.12",
        ),
        (["--hopper-head", "180mm", "--hopper-length", "400mm"], "hopper"),
        (["--hopper-ledge", "5mm"], "--hopper-ledge needs --hopper-head"),
        (["--hopper-head", "180"], "hopper_head must carry a length unit"),
        (
            ["--trough-side-height", "60", "--housing", "u-trough"],
            "trough_side_height must carry a length unit (60mm or 60m), got '60'",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, change, expected):
    out = tmp_path / "bad"
    status, stdout, err = _run([*SEED_ARGS, "--out", str(out), *change], capsys)
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("screwdoe: error:")
    assert expected in err
    assert "Traceback" not in err
    assert not out.exists()  # nothing written for bad input


def test_missing_required_option_is_one_line(capsys):
    status, _, err = _run(["geometry", "--screw-diameter", "80mm"], capsys)
    assert status == 2 and err.count("\n") == 1 and "required" in err


def test_housing_choices_match_the_geometry_literal():
    from screwdoe.geometry import HOUSINGS

    assert command._HOUSINGS == HOUSINGS


def _console_script():
    found = shutil.which("screwdoe")
    if found:
        return [found]
    return [
        sys.executable,
        "-m",
        "screwdoe.studies.cli",
    ]  # pragma: no cover - not installed as script


def test_console_script_round_trip_and_bad_input(tmp_path):
    ok = subprocess.run(
        [*_console_script(), *SEED_ARGS, "--out", str(tmp_path / "cs")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert "1.9198 kg/s" in ok.stdout
    data = json.loads((tmp_path / "cs" / "geometry.json").read_text())
    assert data["capacity"]["theoretical_capacity"] == pytest.approx(HAND_Q, rel=1e-12)
    bad = subprocess.run(
        [*_console_script(), *SEED_ARGS, "--out", str(tmp_path / "x"), "--shaft-diameter", "80mm"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
    assert "shaft_diameter must be < screw_diameter (0.08 m), got 0.08" in bad.stderr


def test_mesh_tolerance_and_explicit_inclination_factor(tmp_path, capsys):
    args = [
        *SEED_ARGS, "--out", str(tmp_path / "f"), "--mesh-tolerance", "0.0005",
        "--inclination-deg", "45", "--inclination-factor", "0.3",
    ]  # fmt: skip
    status, stdout, err = _run(args, capsys)
    assert status == 0, err
    data = json.loads((tmp_path / "f" / "geometry.json").read_text())
    assert data["max_mesh_deviation"] <= 0.0005 * 0.08
    assert data["segments_per_turn"] == 71  # sagitta rule: 2 pi / (2 acos(1 - 0.001)) -> 71
    assert data["capacity"]["theoretical_capacity"] == pytest.approx(0.3 * HAND_Q, rel=1e-12)

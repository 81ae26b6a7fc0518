"""Bad input is refused before anything runs: exit status 2, one line on stderr naming the field,
the rule and the value, no traceback, nothing simulated and nothing written."""

import subprocess
import sys

import pytest

from screwdoe import solver
from screwdoe.studies.cli import main

SPEC = """
name = "bad-input"
fidelity = "smoke"
mode = "periodic"

[geometry]
screw_diameter = "160mm"
shaft_diameter = "70mm"
pitch = "75mm"
clearance = "5mm"
length = "150mm"

[material]
name = "limestone-powder"

[operating]
speed_rpm = 180
fill_level = 0.5

[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 120
high = 240
unit = "rpm"

[[factors]]
name = "clearance"
field = "geometry.clearance"
low = 2
high = 10
unit = "mm"

[design]
type = "ff"
levels = 2

[responses]
mass_flow = { unit = "kg/s", surrogate = "linear" }
"""

SIMULATE = [
    "simulate", "--material", "alumina-abrasive", "--screw-diameter", "77.5mm",
    "--shaft-diameter", "27.5mm", "--pitch", "82.5mm", "--clearance", "6mm",
    "--speed-rpm", "200", "--fill", "0.4", "--fidelity", "smoke", "--no-progress",
]  # fmt: skip
GEOMETRY = [
    "geometry", "--screw-diameter", "80mm", "--shaft-diameter", "27mm", "--pitch", "87mm",
    "--clearance", "8.6mm", "--length", "348mm", "--speed-rpm", "167", "--bulk-density", "1780",
]  # fmt: skip


@pytest.fixture(autouse=True)
def no_simulation(monkeypatch):
    """Any simulation started by a refused command fails the test."""

    def refuse(*args, **kwargs):
        raise AssertionError("a simulation ran for refused input")

    monkeypatch.setattr(solver, "simulate_conveyor", refuse)
    monkeypatch.setattr("screwdoe.studies._evaluate.simulate_point", refuse)


def _refused(capsys, argv) -> str:
    """Run main(argv), assert exit 2 and one clean line on stderr; return that line."""
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 2, captured
    assert captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith("screwdoe: error: ")
    assert "Traceback" not in captured.err and "Warning" not in captured.err
    return captured.err.strip()


def _spec(tmp_path, old="", new=""):
    text = SPEC.replace(old, new, 1)
    assert text != SPEC or not old
    path = tmp_path / "study.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            'name = "limestone-powder"',
            'name = "sand"',
            "material.name must be one of limestone-powder, concrete, alumina-abrasive, "
            "fine-powder or a material file (*.toml), got 'sand'",
        ),
        (
            "low = 120",
            "low = -50",
            "factors[0] (speed_rpm) low = -50 rpm: speed_rpm must be > 0, got -50.0",
        ),
        (
            "low = 2\nhigh = 10",
            "low = 2\nhigh = 60",
            "factors[1] (clearance) high = 60 mm: clearance must be < the flight height "
            "(D - d) / 2 (0.045 m), got 0.06",
        ),
        (
            "fill_level = 0.5",
            "fill_level = 1.5",
            "design centre (speed_rpm=180, clearance=6): fill_level must be in (0, 1], got 1.5",
        ),
        (
            'shaft_diameter = "70mm"',
            'shaft_diameter = "152mm"',
            # a 4 mm flight: already the centre's 6 mm clearance is wider
            "design centre (speed_rpm=180, clearance=6): clearance must be < the flight height "
            "(D - d) / 2 (0.004 m), got 0.006",
        ),
    ],
)
def test_run_refuses_a_bad_study_before_the_first_point(tmp_path, capsys, old, new, message):
    out = tmp_path / "out"
    line = _refused(capsys, ["run", _spec(tmp_path, old, new), "--out", str(out)])
    assert line == f"screwdoe: error: {message}"
    assert not out.exists()  # no store, no report: nothing ran


def test_run_names_the_design_point_that_breaks_a_rule(tmp_path, capsys):
    """The centre (flight height 13 mm, clearance 5 mm) and every range end with the others at
    the centre are fine; the corners with the 148 mm shaft (a 6 mm flight) and the 8 mm
    clearance are not."""
    spec = SPEC.replace(
        "[design]",
        '[[factors]]\nname = "shaft_diameter"\nfield = "geometry.shaft_diameter"\n'
        'low = 120\nhigh = 148\nunit = "mm"\n\n[design]',
    ).replace("low = 2\nhigh = 10", "low = 2\nhigh = 8")
    path = tmp_path / "corner.toml"
    path.write_text(spec)
    out = tmp_path / "out"
    line = _refused(capsys, ["run", str(path), "--out", str(out)])
    assert line.startswith("screwdoe: error: design point ")
    assert "clearance=8, shaft_diameter=148" in line
    assert line.endswith("clearance must be < the flight height (D - d) / 2 (0.006 m), got 0.008")
    assert not out.exists()


def test_run_refuses_an_out_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "results.txt"
    target.write_text("not a directory")
    line = _refused(capsys, ["run", _spec(tmp_path), "--out", str(target)])
    assert line == f"screwdoe: error: --out must be a directory, got the file {str(target)!r}"
    assert target.read_text() == "not a directory"


def test_run_out_below_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "results.txt"
    target.write_text("")
    line = _refused(capsys, ["run", _spec(tmp_path), "--out", str(target / "study")])
    assert line == (
        f"screwdoe: error: --out must be a directory, got {str(target / 'study')!r} "
        f"below the file {str(target)!r}"
    )


def test_export_results_into_a_missing_folder(tmp_path, capsys):
    csv = tmp_path / "missing" / "points.csv"
    line = _refused(capsys, ["export-results", str(tmp_path), "--csv", str(csv)])
    assert line == (
        f"screwdoe: error: --csv must be in an existing directory, got {str(csv)!r} "
        f"(no directory {str(csv.parent)!r})"
    )


@pytest.mark.parametrize(
    "change, message",
    [
        (["--screw-diameter", "80"],
         "screw_diameter must carry a length unit (80mm or 80m), got '80'"),
        (["--clearance", "8.6"], "clearance must carry a length unit (8.6mm or 8.6m), got '8.6'"),
    ],
)  # fmt: skip
def test_geometry_refuses_lengths_without_a_unit(tmp_path, capsys, change, message):
    out = tmp_path / "geo"
    line = _refused(capsys, [*GEOMETRY, "--out", str(out), *change])
    assert line == f"screwdoe: error: {message}"
    assert not out.exists()


def test_geometry_out_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "geo.stl"
    target.write_text("")
    line = _refused(capsys, [*GEOMETRY, "--out", str(target)])
    assert line == f"screwdoe: error: --out must be a directory, got the file {str(target)!r}"


@pytest.mark.parametrize(
    "change, message",
    [
        # seed 004's screw with a 60 mm gap: a bore of 197.5 mm around a 77.5 mm screw
        (["--clearance", "60mm"],
         "clearance must be < the flight height (D - d) / 2 (0.025 m), got 0.06"),
        (["--screw-diameter", "77.5"],
         "screw_diameter must carry a length unit (77.5mm or 77.5m), got '77.5'"),
        (["--speed-rpm", "-100"], "speed_rpm must be > 0, got -100.0"),
        (["--material", "sand"], "material must be one of"),
        (["--hopper-head", "90mm"],
         "hopper_head applies only to --inlet hopper, got inlet 'default'"),
        (["--mode", "full", "--length", "1m", "--inlet", "hopper", "--feed-rate", "0.5"],
         "feed_rate must not be given with inlet 'hopper' (the hopper sets the feed), got "
         "feed_rate 0.5"),
        (["--mode", "full", "--length", "1m", "--inlet", "hopper", "--hopper-head", "0mm"],
         "hopper head must be > 0, got 0"),
        (["--inlet", "hopper"], "inlet and hopper apply only to mode 'full', got mode 'periodic'"),
    ],
)  # fmt: skip
def test_simulate_refuses_before_simulating(capsys, change, message):
    line = _refused(capsys, [*SIMULATE, *change])
    assert message in line


def test_simulate_vtk_that_is_a_file(tmp_path, capsys):
    target = tmp_path / "vtk"
    target.write_text("")
    line = _refused(capsys, [*SIMULATE, "--vtk", str(target)])
    assert line == f"screwdoe: error: --vtk must be a directory, got the file {str(target)!r}"


def test_the_console_script_prints_one_line_for_an_out_that_is_a_file(tmp_path):
    target = tmp_path / "results.txt"
    target.write_text("")
    proc = subprocess.run(
        [sys.executable, "-m", "screwdoe.studies.cli", "run", _spec(tmp_path),
         "--out", str(target)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr == (
        f"screwdoe: error: --out must be a directory, got the file {str(target)!r}\n"
    )


def test_a_file_that_cannot_be_read_is_one_line(tmp_path, capsys):
    """No traceback from the operating system's refusals either: a directory given as the
    model file is 'Is a directory: <path>'."""
    model = tmp_path / "model.json"
    model.mkdir()
    line = _refused(capsys, ["export", str(model), "--format", "c", "--out", str(tmp_path / "m.c")])
    assert line == f"screwdoe: error: Is a directory: {model}"


def test_export_out_into_a_missing_folder(tmp_path, capsys):
    model = tmp_path / "model.json"
    model.write_text("{}")
    out = tmp_path / "nowhere" / "model.c"
    line = _refused(capsys, ["export", str(model), "--format", "c", "--out", str(out)])
    assert line == (
        f"screwdoe: error: --out must be in an existing directory, got {str(out)!r} "
        f"(no directory {str(out.parent)!r})"
    )

"""`screwdoe calibrate` (studies.commands.calibrate) with the analytic stand-in for the bulk
tests: a calibration's output, its exit statuses, refusals as one line with exit status 2, and
the written material accepted by `simulate` and by a study file."""

from __future__ import annotations

import pytest
from calibration_fixtures import CountingPool, analytic_bulk_tests, laws, spec_text

from screwdoe.studies.cli import main

TRUE = laws(0.45, 0.3)
GOOD = spec_text({q: TRUE[q] for q in ("angle_of_repose_deg", "bulk_density")})


@pytest.fixture
def stand_in(monkeypatch):
    """The command's pool runs in this process and its points are the analytic stand-in."""
    monkeypatch.setattr(
        "screwdoe.studies.commands._pool.make_pool", lambda workers, scheduler: CountingPool()
    )
    monkeypatch.setattr("screwdoe.studies._calibration_study._default_evaluate",
                        lambda: analytic_bulk_tests)  # fmt: skip


def _write(tmp_path, text):
    path = tmp_path / "calibration.toml"
    path.write_text(text)
    return path


def test_calibrate_prints_the_verdict_material_and_report(tmp_path, stand_in, capsys):
    out = tmp_path / "out"
    status = main(["calibrate", str(_write(tmp_path, GOOD)), "--out", str(out), "--no-progress"])
    stdout = capsys.readouterr().out
    assert status == 0
    assert (
        "calibration stand-in-calibration: 18 design points and 1 confirmation runs done, 0 failed"
    ) in stdout
    assert "calibrated: friction = " in stdout
    assert "confirmed: the bulk tests at the best set meet every target" in stdout
    material = out / "limestone-powder-calibrated.toml"
    assert f"material: {material}" in stdout
    assert f"report: {out / 'calibration.html'}" in stdout


def test_the_written_material_is_accepted_by_simulate_and_by_a_study(tmp_path, stand_in):
    import argparse

    from screwdoe.solver import materials
    from screwdoe.studies.commands import simulate

    out = tmp_path / "out"
    main(["calibrate", str(_write(tmp_path, GOOD)), "--out", str(out), "--no-progress"])
    path = str(out / "limestone-powder-calibrated.toml")
    args = argparse.Namespace(material=path, batch_time_min=None)
    assert simulate._material(args) == materials.get(path)
    from screwdoe.studies._evaluate import build_material

    tuned = build_material({"name": path, "overrides": {"wall_friction": 0.3}})
    assert tuned.contact("limestone-powder", "steel").friction == 0.3


STUDY = """
name = "on-the-calibrated-material"
fidelity = "smoke"

[geometry]
screw_diameter = "160mm"
shaft_diameter = "70mm"
pitch = "75mm"
clearance = "5mm"
length = "75mm"

[material]
name = "{material}"

[operating]
fill_level = 0.5

[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 20
high = 60
unit = "rpm"

[design]
type = "ff"
levels = 2

[responses]
mass_flow = {{ unit = "kg/s", surrogate = "linear" }}
"""


def test_a_study_plans_on_the_written_material_keyed_by_its_content(tmp_path, stand_in):
    """A study's [material] name may be the material file: every point is checked on it, and
    its content digest enters every key (an edited file is another material)."""
    import hashlib

    from screwdoe.studies._plan import plan_study
    from screwdoe.studies._spec import parse_spec

    out = tmp_path / "out"
    main(["calibrate", str(_write(tmp_path, GOOD)), "--out", str(out), "--no-progress"])
    path = out / "limestone-powder-calibrated.toml"
    plan = plan_study(parse_spec(STUDY.format(material=path)))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    for inputs in plan.inputs.values():
        assert inputs["material"] == {"name": str(path), "overrides": {}, "sha256": digest}
    path.write_text(path.read_text().replace("restitution = 0.5", "restitution = 0.55", 1))
    edited = plan_study(parse_spec(STUDY.format(material=path)))
    assert set(plan.inputs).isdisjoint(edited.inputs)


def test_unreachable_targets_exit_1_naming_the_target(tmp_path, stand_in, capsys):
    text = spec_text({"angle_of_repose_deg": 70.0, "bulk_density": 1150.0})
    status = main(["calibrate", str(_write(tmp_path, text)), "--out", str(tmp_path / "o"),
                   "--no-progress"])  # fmt: skip
    stdout = capsys.readouterr().out
    assert status == 1
    assert "not calibrated: unreachable target angle_of_repose_deg (angle of repose, deg)" in stdout
    assert "70 deg is unreachable" in stdout
    assert "material:" not in stdout


@pytest.mark.parametrize(("old", "new", "message"), [
    ("uncertainty = 1.0", "uncertainty = 0.0", "targets[0].uncertainty must be > 0 deg, got 0"),
    ('name = "limestone-powder"', 'name = "sand"', "material.name must be one of"),
    ("low = 0.1", "low = -0.1", "parameters[0] (friction) low = -0.1: friction must be >= 0"),
    ("points = 16", "points = 1.5", "design.points must be an integer, got 1.5"),
])  # fmt: skip
def test_a_refused_spec_is_one_line_with_exit_status_2(tmp_path, stand_in, capsys, old, new,
                                                        message):  # fmt: skip
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    status = main(["calibrate", str(path), "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith(f"screwdoe: error: {message}")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_missing_spec_file_is_one_line(tmp_path, capsys):
    status = main(["calibrate", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 2 and err == f"screwdoe: error: file not found: {tmp_path / 'none.toml'}\n"

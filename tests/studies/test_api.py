"""screwdoe.studies.run_study / screwdoe.studies.load_results: the pipeline as Python calls.

A three-point stand-in study (seed 002's screw, speed 120 / 180 / 240 rpm, the analytic
conveyor of runner_fixtures instead of the DEM) runs through `run_study` on one local worker;
`load_results` must give back exactly the responses the stand-in computed for each point key,
the linear fit of mass flow in speed, and the optimum at the top speed. Bad arguments are
refused before anything is written, with one message naming the field, the rule and the value.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from runner_fixtures import analytic_conveyor

from screwdoe import studies
from screwdoe.studies import load_results, run_study
from screwdoe.studies._plan import plan_study
from screwdoe.studies._spec import SpecError, load_spec
from screwdoe.studies._store import STORE_FILENAME

SPEC = """
name = "api-check"
description = "seed 002 screw, three speeds, analytic stand-in"
fidelity = "smoke"
mode = "periodic"
seed = 0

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

[design]
type = "ff"
levels = 3

[responses]
mass_flow = { unit = "kg/s", surrogate = "linear" }
power = { unit = "W", surrogate = "linear" }

[[goals]]
response = "mass_flow"
goal = "max"
low = 0.1
high = 10.0

[confirmation]
enabled = true
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("api")
    path = root / "api-check.toml"
    path.write_text(SPEC)
    out = root / "out"
    outcome = run_study(path, out=out, workers=1, evaluate=analytic_conveyor, progress=False)
    return path, out, outcome


def test_run_study_runs_every_point_and_writes_the_report(study):
    _, out, outcome = study
    assert (outcome.done, outcome.failed) == (3 + 1, 0)  # 3 speeds and the confirmation
    assert outcome.out_dir == out and outcome.report == out / "report.html"
    assert outcome.report.is_file() and (out / STORE_FILENAME).is_file()
    assert (out / "surrogates" / "mass_flow.json").is_file()


def test_load_results_gives_back_each_points_responses(study):
    path, out, _ = study
    results = load_results(out)
    assert results.spec.name == "api-check" and results.out_dir == out
    assert results.progress.done == 4 and results.progress.failed == 0
    design = results.points[results.points["role"] == "design"]
    assert sorted(design["speed_rpm"]) == [120.0, 180.0, 240.0]
    plan = plan_study(load_spec(path))
    assert set(design["key"]) == {p.key for p in plan.points}
    for _, row in design.iterrows():
        expected = analytic_conveyor(plan.inputs[row["key"]]).responses
        for name in ("mass_flow", "power", "shear_intensity"):
            value, stderr = expected[name]
            assert row[name] == pytest.approx(value, rel=1e-12)
            assert row[f"{name}_stderr"] == pytest.approx(stderr, rel=1e-12)
    assert (results.points["role"] == "confirmation").sum() == 1


def test_load_results_gives_the_fitted_models_and_the_optimum(study):
    _, out, _ = study
    results = load_results(out)
    design = results.points[results.points["role"] == "design"]
    model = results.models["mass_flow"]
    assert model is results.analysis.fits["mass_flow"].model
    # the stand-in's mass flow is 80 % of the theoretical capacity (linear in speed) with 1 %
    # scatter: the linear fit passes within 2 % of every point
    predicted = model.predict(design[["speed_rpm"]]).mean
    assert predicted == pytest.approx(design["mass_flow"].to_numpy(), rel=0.02)
    # the mass flow rises with speed: maximised at the top of the range
    assert results.analysis.optimum.natural["speed_rpm"] == pytest.approx(240.0, abs=0.5)
    assert "mass_flow" in results.confirmation.table.index
    summary = results.to_dict()
    assert summary["study"] == "api-check" and summary["points"] == 4
    assert summary["models"] == ["mass_flow", "power"]


def test_load_results_without_analysis_reads_the_points_only(study):
    _, out, _ = study
    results = load_results(out, analyse=False)
    assert results.analysis is None and results.confirmation is None and results.models == {}
    assert len(results.points) == 4


def test_a_second_run_resumes_and_runs_nothing(study):
    path, out, _ = study
    before = load_results(out, analyse=False).points.set_index("key")["wall_time"]
    again = run_study(path, out=out, resume=True, evaluate=analytic_conveyor, progress=False)
    assert (again.done, again.failed) == (4, 0)
    after = load_results(out, analyse=False).points.set_index("key")["wall_time"]
    assert after.to_dict() == before.to_dict()  # no point ran again


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"fidelity": "fast"}, SpecError,
         "fidelity must be one of smoke, quick, fine, paper, got 'fast'"),
        ({"workers": 0}, ValueError, "workers must be an integer >= 1, got 0"),
        ({"workers": 1.5}, TypeError, "workers must be an int >= 1, got 1.5"),
        ({"workers": 2, "scheduler": "tcp://127.0.0.1:8786"}, ValueError,
         "workers must not be given with scheduler"),
        ({"scheduler": "127.0.0.1:8786"}, ValueError,
         "scheduler must be an address like tcp://HOST:PORT, got '127.0.0.1:8786'"),
        ({"resume": True}, ValueError, "resume needs an existing study in"),
        ({"evaluate": "analytic_conveyor"}, TypeError,
         "evaluate must be a callable evaluate(inputs) or None, got 'analytic_conveyor'"),
        ({"out": 3}, TypeError, "out must be a path (str or path-like), got 3"),
    ],
)  # fmt: skip
def test_run_study_refuses_bad_arguments_before_writing(tmp_path, kwargs, error, message):
    spec = tmp_path / "api-check.toml"
    spec.write_text(SPEC)
    kwargs = {"out": tmp_path / "out", "evaluate": analytic_conveyor, **kwargs}
    with pytest.raises(error) as caught:
        run_study(spec, progress=False, **kwargs)
    assert message in str(caught.value)
    assert not (tmp_path / "out").exists()


def test_run_study_refuses_a_bad_spec_naming_the_key(tmp_path):
    with pytest.raises(TypeError, match=r"spec must be a study file path or a StudySpec, got 42"):
        run_study(42, out=tmp_path / "out")
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.replace('type = "ff"', 'type = "fff"'))
    with pytest.raises(SpecError, match=r"design.type must be one of .*, got 'fff'"):
        run_study(bad, out=tmp_path / "out")
    with pytest.raises(FileNotFoundError):
        run_study(tmp_path / "missing.toml", out=tmp_path / "out")
    (tmp_path / "file").write_text("")
    good = tmp_path / "good.toml"
    good.write_text(SPEC)
    with pytest.raises(ValueError, match=r"out must be a directory, got the file"):
        run_study(load_spec(good), out=tmp_path / "file")
    assert not (tmp_path / "out").exists()


def test_load_results_refuses_a_directory_without_a_study(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"out_dir must be a study directory holding "):
        load_results(tmp_path / "nothing")
    with pytest.raises(TypeError, match=r"out_dir must be a path \(str or path-like\), got 7"):
        load_results(7)


def test_the_api_is_exported_and_loaded_on_first_use():
    assert studies.run_study is run_study and studies.load_results is load_results
    assert {"run_study", "load_results", "StudyResults"} <= set(dir(studies))
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        studies.nope  # noqa: B018
    assert run_study.__module__ == f"{studies.__name__}.api"
    # importing the package (as the CLI and the workers do) leaves the campaign code unloaded
    package, campaign = studies.__name__, f"{studies.__name__}._campaign"
    code = (
        f"import importlib, sys; importlib.import_module({package!r}); "
        f"print({campaign!r} in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"

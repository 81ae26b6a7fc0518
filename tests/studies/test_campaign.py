import pytest
from runner_fixtures import analytic_conveyor
from seed_data import SPEED_CLEARANCE_FACTORS_TOML

from studies._campaign import rebuild_report, run_study
from studies._runner import LocalPool
from studies._spec import parse_spec
from studies._store import RunStore

SPEC = (
    """
name = "two-factor"
description = "face-centred CCD over speed and clearance <with markup & quotes>"
fidelity = "smoke"
mode = "full"
replicates = 2

[geometry]
screw_diameter = "80mm"
shaft_diameter = "27mm"
pitch = "87mm"
clearance = "6mm"
length = "348mm"

[material]
name = "alumina-abrasive"

[operating]
speed_rpm = 200

"""
    + SPEED_CLEARANCE_FACTORS_TOML
    + """
[design]
type = "ccd"
alpha = "face"
center = 3

[responses]
mass_flow_tph = { unit = "t/h" }
power = { unit = "W" }
shear_intensity = { unit = "W/m2" }

[[goals]]
response = "mass_flow_tph"
goal = "target"
low = 5.5
target = 6.0
high = 6.5

[[goals]]
response = "shear_intensity"
goal = "min"
low = 10.0
high = 40.0

[confirmation]
enabled = true
"""
)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    pool = LocalPool(workers=2)
    try:
        outcome = run_study(parse_spec(SPEC), out, pool, evaluate=analytic_conveyor, progress=False)
    finally:
        pool.close()
    return out, outcome


def test_every_point_runs_and_the_optimum_meets_the_goals(finished):
    out, outcome = finished
    assert outcome.done == 4 + 4 + 3 + 2 + 1  # cube, axial, centre, replicates, confirmation
    assert outcome.failed == 0
    opt = outcome.analysis.optimum
    assert opt.feasible
    # mass flow is linear in speed: the target 6.0 t/h fixes the speed
    mass_flow = outcome.analysis.fits["mass_flow_tph"].model
    predicted = mass_flow.predict(opt.natural.to_frame().T).mean[0]
    assert predicted == pytest.approx(6.0, abs=0.05)
    # at that speed, the optimum clearance minimises the fitted shear intensity (grid check)
    import numpy as np
    import pandas as pd

    shear = outcome.analysis.fits["shear_intensity"].model
    grid = pd.DataFrame(
        {"speed_rpm": opt.natural["speed_rpm"], "clearance": np.linspace(2, 10, 801)}
    )
    best = grid["clearance"].iloc[int(np.argmin(shear.predict(grid).mean))]
    assert opt.natural["clearance"] == pytest.approx(best, abs=0.02)


def test_confirmation_compares_prediction_and_simulation(finished):
    _, outcome = finished
    table = outcome.confirmation.table
    assert set(table.index) == {"mass_flow_tph", "shear_intensity"}
    assert (table["rel_error_pct"] < 5).all()


def test_pure_error_comes_from_the_replicated_centre(finished):
    _, outcome = finished
    anova = outcome.analysis.fits["power"].model.anova()
    assert anova.loc["Pure Error", "DF"] == 4  # 3 centre points + 2 replicates - 1


def test_report_and_surrogates_are_written(finished):
    out, _ = finished
    page = (out / "report.html").read_text()
    for section in (
        "Study summary",
        "Design",
        "Results",
        "Response: mass_flow_tph",
        "Analysis of variance",
        "Optimisation",
        "Confirmation run",
        "Run metadata",
    ):
        assert section in page
    assert "&lt;with markup &amp; quotes&gt;" in page
    for name in ("mass_flow_tph", "power", "shear_intensity"):
        for suffix in (".json", ".c", ".st"):
            assert (out / "surrogates" / f"{name}{suffix}").exists()


def test_rerun_reuses_every_point_and_report_rebuilds(finished):
    out, outcome = finished
    with RunStore(out, readonly=True) as store:
        before = store.points_frame(None).set_index("key")["wall_time"]
    pool = LocalPool(workers=1)
    try:
        again = run_study(parse_spec(SPEC), out, pool, evaluate=analytic_conveyor, progress=False)
    finally:
        pool.close()
    with RunStore(out, readonly=True) as store:
        after = store.points_frame(None).set_index("key")["wall_time"]
    assert before.equals(after)  # nothing was simulated again
    rebuilt = rebuild_report(out)
    assert rebuilt.analysis.optimum.natural.equals(outcome.analysis.optimum.natural)
    assert rebuilt.confirmation.table.equals(again.confirmation.table)


def test_report_loads_in_a_browser(finished):
    from test_html import _require_browser

    _require_browser()
    from browser import probe_page

    out, _ = finished
    result = probe_page(out / "report.html")
    assert result["images"] >= 10 and result["broken"] == 0
    assert result["errors"] == [] and result["console"] == []


def test_status_report_and_export_results_commands(finished, tmp_path, capsys):
    import pandas as pd

    from studies.cli import main

    out, outcome = finished
    assert main(["status", str(out)]) == 0
    assert "study two-factor: 14/14 done, 0 running, 0 pending, 0 failed" in capsys.readouterr().out
    csv = tmp_path / "results.csv"
    assert main(["export-results", str(out), "--csv", str(csv)]) == 0
    table = pd.read_csv(csv)
    assert len(table) == 13 and {"speed_rpm", "clearance", "power", "power_stderr"} <= set(table)
    stamp = (out / "report.html").stat().st_mtime_ns
    assert main(["report", str(out)]) == 0
    assert (out / "report.html").stat().st_mtime_ns > stamp


def test_commands_on_a_directory_without_a_study_exit_2(tmp_path, capsys):
    from studies.cli import main

    assert main(["status", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("screwdoe: error: file not found:") and err.count("\n") == 1


def test_run_refuses_bad_options_before_running(tmp_path, capsys):
    from pathlib import Path

    from studies.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["run", str(spec), "--out", str(tmp_path / "o"), "--resume"]) == 2
    assert "--resume needs an existing study" in capsys.readouterr().err
    assert main(["run", str(spec), "--workers", "0"]) == 2
    assert "--workers must be >= 1, got 0" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.replace("low = 2\n", "low = 12\n"))
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "factors[1].low must be < high (10.0), got 12.0" in capsys.readouterr().err
    assert not Path(tmp_path / "o").exists()  # nothing ran

import pytest
from runner_fixtures import analytic_conveyor
from seed_data import SPEED_CLEARANCE_FACTORS_TOML

from screwdoe.studies._campaign import rebuild_report, run_study
from screwdoe.studies._runner import LocalPool
from screwdoe.studies._spec import parse_spec
from screwdoe.studies._store import RunStore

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
    for width in (1400, 900):
        result = probe_page(out / "report.html", width)
        assert result["images"] >= 10 and result["broken"] == 0
        assert result["errors"] == [] and result["console"] == []
        # nothing makes the page scroll sideways: wide tables scroll in their own box
        assert result["scroll_width"] <= result["width"] == width, result
        assert result["too_wide"] == [], result["too_wide"]


def test_report_screenshots_at_two_widths(finished, tmp_path):
    from test_html import _require_browser

    _require_browser()
    from browser import screenshot
    from matplotlib import image

    out, _ = finished
    for width in (1400, 900):
        png = screenshot(out / "report.html", tmp_path / f"report-{width}.png", width, 1200)
        shot = image.imread(png)
        assert shot.shape[:2] == (1200, width)
        assert shot[..., :3].std() > 0.05  # not a blank page


def test_status_report_and_export_results_commands(finished, tmp_path, capsys):
    import pandas as pd

    from screwdoe.studies.cli import main

    out, outcome = finished
    assert main(["status", str(out)]) == 0
    status = capsys.readouterr().out
    line = "study two-factor: 13/13 design points done, 0 running, 0 pending, 0 failed"
    assert line + "; + 1 confirmation" in status
    # the report counts the same way
    assert "13 of 13 design points, + 1 confirmation" in (out / "report.html").read_text()
    csv = tmp_path / "results.csv"
    assert main(["export-results", str(out), "--csv", str(csv)]) == 0
    table = pd.read_csv(csv)
    assert len(table) == 13 and {"speed_rpm", "clearance", "power", "power_stderr"} <= set(table)
    stamp = (out / "report.html").stat().st_mtime_ns
    assert main(["report", str(out)]) == 0
    assert (out / "report.html").stat().st_mtime_ns > stamp


def test_commands_on_a_directory_without_a_study_exit_2(tmp_path, capsys):
    from screwdoe.studies.cli import main

    assert main(["status", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("screwdoe: error: file not found:") and err.count("\n") == 1


def test_run_refuses_bad_options_before_running(tmp_path, capsys):
    from pathlib import Path

    from screwdoe.studies.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["run", str(spec), "--out", str(tmp_path / "o"), "--resume"]) == 2
    assert "--resume needs an existing study" in capsys.readouterr().err
    assert main(["run", str(spec), "--workers", "0"]) == 2
    assert "--workers must be an integer >= 1, got 0" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.replace("low = 2\n", "low = 12\n"))
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "factors[1].low must be < high (10.0), got 12.0" in capsys.readouterr().err
    assert not Path(tmp_path / "o").exists()  # nothing ran


def _page_tables(out):
    from test_smoke_study import _tables

    return _tables((out / "report.html").read_text())


def test_report_verdicts_are_the_statsmodels_figures_in_minitab_format(finished):
    import numpy as np
    import statsmodels.formula.api as smf

    out, outcome = finished
    tables = _page_tables(out)
    verdicts = next(rows for caption, rows in tables if caption.startswith("Model verdicts"))
    data = outcome.analysis.data
    formula = (
        "{y} ~ speed_rpm + clearance + I(speed_rpm**2) + I(clearance**2) + speed_rpm:clearance"
    )
    for row in verdicts:
        name = {"mass flow [t/h]": "mass_flow_tph", "power [W]": "power"}.get(
            row["response"], "shear_intensity"
        )
        ref = smf.ols(formula.format(y=name), data=data).fit()
        assert row["model p"] == f"{ref.f_pvalue:.3f}"  # p to 3 decimals, as Minitab
        assert row["R-sq (%)"] == f"{100 * ref.rsquared:.2f}"  # R-sq in per cent
        expected = outcome.analysis.fits[name].verdict
        assert (row["verdict"], row["status"]) == (expected.verdict, expected.status)
        # lack of fit against the 4 pure-error DF of the 3 centre points and 2 replicates
        cells = smf.ols(f"{name} ~ C(speed_rpm):C(clearance)", data=data).fit()
        f = ((ref.ssr - cells.ssr) / (ref.df_resid - cells.df_resid)) / (cells.ssr / 4)
        from scipy import stats

        lof_p = stats.f.sf(f, ref.df_resid - cells.df_resid, 4)
        assert row["lack-of-fit p"] == f"{lof_p:.3f}"
        assert np.isfinite(lof_p)
    page = (out / "report.html").read_text()
    assert 'class="verdict ' in page and "Checks behind the verdict" in page
    # headers carry units and factor labels have spaces
    assert "speed [rpm]" in page and "clearance [mm]" in page and "speed_rpm [" not in page


def test_report_states_extrapolation_and_the_confirmation_verdict(finished):
    out, outcome = finished
    tables = _page_tables(out)
    flags = next(rows for caption, rows in tables if caption.startswith("Extrapolation at"))
    # a face-centred CCD's hull is the whole square: the optimum lies inside it
    assert {r["hull distance (coded)"] for r in flags} == {"0"}
    per_goal = {
        r["response"]: r for caption, rows in tables if caption.startswith("Confirmation per goal")
        for r in rows
    }  # fmt: skip
    simulated = outcome.confirmation.table["simulated"]
    # target 6.0 in [5.5, 6.5]; min with high 40: met iff inside the acceptable range
    assert per_goal["mass_flow_tph"]["met"] == str(5.5 <= simulated["mass_flow_tph"] <= 6.5)
    assert per_goal["shear_intensity"]["met"] == str(simulated["shear_intensity"] <= 40.0)


def test_a_missed_confirmation_is_red_says_by_how_much_and_what_to_do(finished, tmp_path):
    from screwdoe import surrogate
    from screwdoe.studies._report import write_report

    out, outcome = finished
    spec = parse_spec(SPEC)
    opt = outcome.analysis.optimum
    missed = surrogate.confirm(opt, lambda _: {"mass_flow_tph": 5.0, "shear_intensity": 45.0})
    with RunStore(out, readonly=True) as store:
        points, study = store.points_frame("design"), store.study()
    write_report(spec, outcome.analysis, points, missed, study, tmp_path)
    page = (tmp_path / "report.html").read_text()
    assert '<div class="verdict fail"><p><strong>Not confirmed (goal(s) missed' in page
    assert "mass_flow_tph 5 misses the limit 5.5 by 0.5" in page
    assert "shear_intensity 45 misses the limit 40 by 5" in page
    assert "Next: " in page


def test_status_estimates_the_time_left_level_by_level():
    """A multi-fidelity store half way: the design level's median times its points left, the
    high level (none finished) at least its longest-running point's elapsed time per pending
    point, and the total says it is a lower bound."""
    import pandas as pd

    from screwdoe.studies.commands.status import time_left

    rows = [("design", "done", 10.0, 0.0), ("design", "done", 30.0, 0.0),
            ("design", "done", 20.0, 0.0), ("design", "pending", None, None),
            ("high", "running", None, 1000.0), ("high", "running", None, 1300.0),
            ("high", "pending", None, None), ("high", "pending", None, None),
            ("high", "pending", None, None)]  # fmt: skip
    frame = pd.DataFrame(rows, columns=["role", "status", "wall_time", "started"])
    lines = time_left(frame, now=1600.0)
    assert lines[0] == ("design points: median 20.0 s per point (3 done); 1 left: about 20 s "
                        "of simulation")  # fmt: skip
    assert lines[1].startswith("high-fidelity points: none finished yet; the longest running "
                               "has run 600 s, so at least 1800 s of simulation for the 3 "
                               "pending")  # fmt: skip
    assert lines[2] == "in all: at least 1820 s of simulation left (one worker)"
    # once a high point finishes, its own median replaces the bound
    frame.loc[4, ["status", "wall_time"]] = ["done", 900.0]
    lines = time_left(frame, now=1600.0)
    assert lines[1] == ("high-fidelity points: median 900.0 s per point (1 done); 4 left: "
                        "about 3600 s of simulation")  # fmt: skip
    assert lines[2] == "in all: about 3620 s of simulation left (one worker)"
    assert time_left(frame.iloc[:0], now=0.0) == []
    # a convergence ladder's levels cost more as they get finer: no estimate from the median
    ladder = pd.DataFrame([("convergence", "done", 60.0, 0.0), ("convergence", "pending", None,
                           None)], columns=frame.columns)  # fmt: skip
    assert time_left(ladder, now=0.0) == [
        "convergence points: 1 done, 1 left; each level is finer and costlier than the last: "
        "no time is estimated"
    ]

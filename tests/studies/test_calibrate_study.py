"""A whole calibration through the studies' store and runner, with the analytic stand-in for the
bulk tests (studies._calibration_study): recovery with a confirmation, the material file and its
provenance, the report, resume after an interruption, bad targets end without a material."""

from __future__ import annotations

import json
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
from calibration_fixtures import CountingPool, analytic_bulk_tests, laws, spec_text

from screwdoe.solver import materials
from screwdoe.studies._calibration_material import code_commit
from screwdoe.studies._calibration_spec import parse_calibration_spec
from screwdoe.studies._calibration_study import run_calibration
from screwdoe.studies._store import RunStore, SpecMismatchError

KNOWN = {"friction": 0.45, "rolling_friction": 0.3}
TRUE = laws(KNOWN["friction"], KNOWN["rolling_friction"])
TARGETS = {q: TRUE[q] for q in ("angle_of_repose_deg", "bulk_density")}
TEXT = spec_text(TARGETS, extra="confirmation_runs = 2")


def calibrate(out: Path, text: str = TEXT, pool=None):
    pool = pool or CountingPool()
    outcome = run_calibration(parse_calibration_spec(text), out, pool,
                              evaluate=analytic_bulk_tests, progress=False)  # fmt: skip
    return outcome, pool


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    out = tmp_path_factory.mktemp("calibration")
    outcome, pool = calibrate(out)
    return out, outcome, pool


def test_synthetic_recovery_is_confirmed(calibrated):
    """The known set is inside the consistent region; the bulk tests (the stand-in) at the best
    set reproduce every target within its uncertainty."""
    out, outcome, pool = calibrated
    assert outcome.calibrated and outcome.failed == 0
    problem = outcome.analysis.problem
    assert problem.consistent([[KNOWN["friction"], KNOWN["rolling_friction"]]])[0]
    table = outcome.confirmation.table
    for q, value in TARGETS.items():
        assert abs(table.loc[q, "measured"] - value) <= table.loc[q, "uncertainty"]
        assert table.loc[q, "measured"] == pytest.approx(table.loc[q, "predicted"], abs=0.5 *
                                                         table.loc[q, "uncertainty"])  # fmt: skip
    # two confirmation runs (seeds 0 and 1) averaged: their standard error is the stand-in's noise
    assert table.loc["angle_of_repose_deg", "measured_se"] < 0.2
    assert len(pool.submitted) == 16 + 2 + 2


def test_material_file_loads_with_the_best_set_and_its_provenance(calibrated):
    out, outcome, _ = calibrated
    path = outcome.material_file
    assert path == out / "limestone-powder-calibrated.toml"
    material = materials.get(str(path))
    best = outcome.analysis.solution.best
    pp = material.contact("limestone-powder", "limestone-powder")
    pw = material.contact("limestone-powder", "steel")
    assert pp.friction == best["friction"]
    assert pp.rolling_friction == pw.rolling_friction == best["rolling_friction"]
    base = materials.get("limestone-powder")
    expected = base.replace(friction=best["friction"], rolling_friction=best["rolling_friction"],
                            wall_rolling_friction=best["rolling_friction"])  # fmt: skip
    assert material.phases == expected.phases and material.wall == expected.wall
    assert material.contacts == expected.contacts
    assert material.to_engine(2.0).radii == {"limestone-powder": 6e-3}
    record = tomllib.loads(path.read_text())["calibration"]
    git = subprocess.run(["git", "-C", str(Path(__file__).parent), "rev-parse", "HEAD"],
                         capture_output=True, text=True)  # fmt: skip
    assert record["commit"] == code_commit()
    if git.returncode == 0:  # a git checkout: the commit of the code that ran
        assert record["commit"].startswith(git.stdout.strip())
    assert record["fidelity"] == "smoke" and record["confirmed"] is True
    assert record["parameters"] == best
    by_quantity = {t["quantity"]: t for t in record["targets"]}
    for q, value in TARGETS.items():
        t = by_quantity[q]
        assert t["value"] == value and t["within"] is True
        assert t["confirmation"] == outcome.confirmation.table.loc[q, "measured"]


def test_report_and_record_hold_the_results(calibrated):
    out, outcome, _ = calibrated
    page = (out / "calibration.html").read_text()
    for section in ("Targets against the confirmation", "Best set and consistent ranges",
                    "Consistent region", "Sensitivities at the best set", "Surrogate fit quality",
                    "Bulk-test points", "Run metadata"):  # fmt: skip
        assert section in page, section
    assert page.count("data:image/png;base64,") == 3
    record = json.loads((out / "calibration.json").read_text())
    assert record["solution"]["best"] == outcome.analysis.solution.best
    assert record["confirmation"]["confirmed"] is True
    consistent = np.loadtxt(out / "consistent.csv", delimiter=",", skiprows=1)
    assert len(consistent) == len(outcome.analysis.solution.consistent)


def test_a_finished_calibration_runs_nothing_again(calibrated):
    out, outcome, _ = calibrated
    again, pool = calibrate(out)
    assert pool.submitted == []
    assert again.analysis.solution.best == outcome.analysis.solution.best
    assert again.material_file.read_text().split("[calibration]")[0] == \
        outcome.material_file.read_text().split("[calibration]")[0]  # fmt: skip


def test_resume_after_an_interruption_loses_nothing(tmp_path, calibrated):
    """Ctrl-C after 5 points keeps those 5; the resumed run computes only the rest and ends
    with the same best set as the uninterrupted run."""
    with pytest.raises(KeyboardInterrupt):
        calibrate(tmp_path, pool=CountingPool(interrupt_after=5))
    with RunStore(tmp_path, readonly=True) as store:
        counts = store.progress()
        done = set(store.keys(status="done"))
    assert (counts.done, counts.running, counts.failed) == (5, 0, 0)
    outcome, pool = calibrate(tmp_path)
    assert len(pool.submitted) == 16 + 2 - 5 + 2
    rerun_keys = {k for k in outcome.analysis.data["key"]}
    assert done <= rerun_keys
    assert outcome.analysis.solution.best == calibrated[1].analysis.solution.best


def test_another_calibration_in_the_same_directory_is_refused(calibrated, tmp_path):
    out, _, _ = calibrated
    other = TEXT.replace('name = "stand-in-calibration"', 'name = "other"')
    with pytest.raises(SpecMismatchError, match="holds study 'stand-in-calibration'"):
        calibrate(out, other)


def test_unreachable_target_ends_without_confirmation_or_material(tmp_path):
    outcome, pool = calibrate(tmp_path, spec_text({"angle_of_repose_deg": 70.0,
                                                   "bulk_density": 1150.0}))  # fmt: skip
    assert not outcome.calibrated
    assert outcome.analysis.solution.verdict.unreachable == ("angle_of_repose_deg",)
    assert outcome.confirmation is None and outcome.material_file is None
    assert len(pool.submitted) == 18  # no confirmation run
    assert not list(tmp_path.glob("*.toml"))
    page = (tmp_path / "calibration.html").read_text()
    assert "unreachable target angle_of_repose_deg" in page


def test_a_material_file_as_the_base_enters_the_keys_by_content(calibrated, tmp_path):
    """A calibration may start from a material file; editing the file changes every key."""
    from screwdoe.studies._calibration_plan import plan_calibration

    _, outcome, _ = calibrated
    base = tmp_path / "base.toml"
    base.write_bytes(outcome.material_file.read_bytes())
    text = TEXT.replace('name = "limestone-powder"', f'name = "{base}"')
    first = {p.key for p in plan_calibration(parse_calibration_spec(text)).points}
    base.write_text(base.read_text().replace("restitution = 0.5", "restitution = 0.6", 1))
    second = {p.key for p in plan_calibration(parse_calibration_spec(text)).points}
    assert first.isdisjoint(second)


#: Parameter sets (friction, rolling friction) of the design, set by the test.
DESIGN_SETS: set = set()


def biased_off_the_design(inputs):
    """The stand-in with the angle 3 deg higher at every parameter set outside the design:
    surrogates fitted on the design cannot see it, so every confirmation misses."""
    outcome = analytic_bulk_tests(inputs)
    o = inputs["material"]["overrides"]
    if (o["friction"], o["rolling_friction"]) not in DESIGN_SETS:
        angle, se = outcome.responses["angle_of_repose_deg"]
        outcome.responses["angle_of_repose_deg"] = (angle + 3.0, se)
    return outcome


def test_a_missed_confirmation_is_refined_with_its_own_runs_and_resumes_the_same(tmp_path):
    """Each refinement fits again with the missed confirmation's runs added and confirms the
    new best set, up to `refinements` rounds; a second run replays the same rounds without
    running anything; a confirmed first round runs no refinement."""
    from screwdoe.studies._calibration_plan import plan_calibration

    spec = parse_calibration_spec(
        spec_text(TARGETS, extra="confirmation_runs = 2\nrefinements = 2")
    )
    plan = plan_calibration(spec)
    DESIGN_SETS.clear()
    DESIGN_SETS.update((p.natural["friction"], p.natural["rolling_friction"]) for p in plan.points)
    pool = CountingPool()
    outcome = run_calibration(spec, tmp_path / "refined", pool, evaluate=biased_off_the_design,
                              progress=False)  # fmt: skip
    rounds = outcome.rounds
    assert len(rounds) == 3 and not outcome.calibrated
    for before, after in zip(rounds, rounds[1:], strict=False):
        assert not before.confirmation.confirmed
        assert after.points == before.points + 2  # the confirmation runs joined the fit
        assert after.best != before.best
    assert rounds[0].confirmation.table.loc["angle_of_repose_deg", "deviation"] > 2.0
    assert outcome.confirmation is rounds[-1].confirmation
    assert outcome.analysis.solution.best == rounds[-1].best
    assert len(outcome.analysis.data) == 18 + 4
    assert len(pool.submitted) == 16 + 2 + 2 * 3
    record = json.loads((tmp_path / "refined" / "calibration.json").read_text())
    assert [r["round"] for r in record["rounds"]] == [0, 1, 2]
    assert "Refinement rounds" in (tmp_path / "refined" / "calibration.html").read_text()
    again = CountingPool()
    resumed = run_calibration(spec, tmp_path / "refined", again, evaluate=biased_off_the_design,
                              progress=False)  # fmt: skip
    assert again.submitted == []
    assert [r.best for r in resumed.rounds] == [r.best for r in rounds]
    # the plain stand-in confirms at once: no refinement runs
    smooth = CountingPool()
    confirmed = run_calibration(spec, tmp_path / "smooth", smooth, evaluate=analytic_bulk_tests,
                                progress=False)  # fmt: skip
    assert confirmed.calibrated and len(confirmed.rounds) == 1
    assert len(smooth.submitted) == 16 + 2 + 2

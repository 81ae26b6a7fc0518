"""Re-running a study: the kernel warm-up before the pool starts, the report kept when nothing
changed, redrawn when anything it is made of changed, and a store of other code refused."""

import os
import time

import pytest
from runner_fixtures import analytic_conveyor
from seed_data import SPEED_CLEARANCE_FACTORS_TOML

import screwdoe.studies._campaign as campaign
import screwdoe.studies._warmup as warmup
from screwdoe.studies._campaign import (
    REPORT_KEY_FILENAME,
    analysis_cache_path,
    rebuild_report,
    report_key,
    run_study,
)
from screwdoe.studies._runner import LocalPool
from screwdoe.studies._spec import parse_spec
from screwdoe.studies._store import RunStore

SPEC = (
    """
name = "rerun"
fidelity = "smoke"
mode = "full"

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
type = "ff"
levels = 2
center = 2

[responses]
mass_flow_tph = { unit = "t/h", surrogate = "linear" }
shear_intensity = { unit = "W/m2", surrogate = "linear" }

[[goals]]
response = "shear_intensity"
goal = "min"
low = 10.0
high = 40.0

[confirmation]
enabled = true
"""
)


def _run(out, evaluate=analytic_conveyor):
    pool = LocalPool(workers=1)
    try:
        return run_study(parse_spec(SPEC), out, pool, evaluate=evaluate, progress=False)
    finally:
        pool.close()


class _Refuse:
    """Stands in for the report writer where it must not be called."""

    def __init__(self):
        self.calls = 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        raise AssertionError("the report was drawn again")


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """The kept analyses go to this test's directory, not the user's cache."""
    monkeypatch.setenv("SCREWDOE_CACHE_DIR", str(tmp_path / "user-cache"))
    return tmp_path / "user-cache"


@pytest.fixture()
def finished(tmp_path):
    out = tmp_path / "study"
    first = _run(out)
    assert first.done == 7 and first.failed == 0  # 4 corners, 2 centres, the confirmation
    return out, first


def test_a_finished_study_keeps_its_analysis_report_and_surrogates(
    finished, own_cache, monkeypatch
):
    out, first = finished
    kept = analysis_cache_path(out)
    assert kept.exists() and kept.is_relative_to(own_cache / "analysis")
    assert not list(out.rglob("*.pickle"))  # nothing executable in the results directory
    report = out / "report.html"
    surrogate_files = sorted((out / "surrogates").iterdir())
    before = {p: p.stat().st_mtime_ns for p in [report, *surrogate_files]}
    key = (out / REPORT_KEY_FILENAME).read_text().strip()
    with RunStore(out, readonly=True) as store:
        assert key == report_key(parse_spec(SPEC), store)
    monkeypatch.setattr(campaign, "analyse", _Refuse())
    monkeypatch.setattr(campaign, "write_report", _Refuse())
    monkeypatch.setattr(campaign, "export_surrogates", _Refuse())
    started = time.perf_counter()
    again = _run(out)
    print(f"re-run of a finished 7-point study: {time.perf_counter() - started:.1f} s")
    assert {p: p.stat().st_mtime_ns for p in before} == before  # not one file rewritten
    assert again.report == report
    assert again.done == first.done and again.failed == 0
    assert again.analysis.optimum.to_dict() == first.analysis.optimum.to_dict()
    assert (out / REPORT_KEY_FILENAME).read_text().strip() == key


def test_a_changed_store_redraws_the_report(finished):
    out, _ = finished
    spec = parse_spec(SPEC)
    with RunStore(out) as store:
        old_key = report_key(spec, store)
        row = store.points_frame("design").iloc[0]
        store.record_success(
            row["key"],
            {"mass_flow_tph": (row["mass_flow_tph"] * 1.5, 0.01), "shear_intensity": (20.0, 0.1)},
            {},
            host="elsewhere",
            started=time.time(),
            finished=time.time(),
        )
        new_key = report_key(spec, store)
    assert new_key != old_key
    before = (out / "report.html").stat().st_mtime_ns
    again = _run(out)
    assert (out / "report.html").stat().st_mtime_ns != before
    with RunStore(out, readonly=True) as store:
        assert (out / REPORT_KEY_FILENAME).read_text().strip() == report_key(spec, store)
        confirmations = store.points_frame("confirmation")
    # the changed point moved the optimum: a second confirmation run, reported as the current one
    assert list(confirmations["design_index"]) == [0, 1]
    assert (confirmations["status"] == "done").all()
    current = confirmations.iloc[1]
    optimum = again.analysis.optimum.natural
    assert current["speed_rpm"] == pytest.approx(optimum["speed_rpm"])
    assert current["clearance"] == pytest.approx(optimum["clearance"])


def test_changed_analysis_code_or_a_lost_report_redraws_it(finished, monkeypatch):
    out, _ = finished
    (out / "report.html").unlink()
    _run(out)
    assert (out / "report.html").exists()
    key = (out / REPORT_KEY_FILENAME).read_text().strip()
    monkeypatch.setattr(campaign, "analysis_source_digest", lambda: "edited-code")
    _run(out)
    assert (out / REPORT_KEY_FILENAME).read_text().strip() != key


def test_the_report_command_always_redraws(finished):
    out, _ = finished
    before = (out / "report.html").stat().st_mtime_ns
    rebuild_report(out)
    assert (out / "report.html").stat().st_mtime_ns != before


def test_a_store_of_other_solver_code_is_refused_in_one_line(finished, monkeypatch):
    out, _ = finished
    import screwdoe.studies._plan as plan

    monkeypatch.setattr(plan, "solver_version", lambda: "0+other-code")
    with pytest.raises(ValueError) as caught:
        _run(out)
    assert str(caught.value) == (
        f"{out} holds this study's results from another version of the solver or geometry "
        "code (6 of 6 design points have other keys); run it into a new --out directory"
    )


def test_the_kernels_are_warmed_once_in_the_parent_before_any_point(tmp_path, monkeypatch):
    """The real solver's path (evaluate=None): the warm-up runs here, in this process, with
    the first point's inputs, before the first point starts; a finished study skips it."""
    calls = []

    def recorder(inputs, announce):
        calls.append((os.getpid(), time.time(), inputs))
        return warmup.WarmUp(compiled=True, wall_time=0.0)

    monkeypatch.setattr(warmup, "warm_kernels", recorder)
    monkeypatch.setattr(campaign, "_default_evaluate", lambda: analytic_conveyor)
    out = tmp_path / "warm"
    _run(out, evaluate=None)
    assert len(calls) == 1
    pid, when, inputs = calls[0]
    assert pid == os.getpid()
    with RunStore(out, readonly=True) as store:
        started = [store.point(key)["started"] for key in store.keys()]
        first = store.points_frame("design").sort_values("design_index").iloc[0]
    assert when < min(started)
    assert inputs["geometry"]["clearance"] == pytest.approx(first["clearance"] / 1e3)
    assert inputs["operating"]["speed_rpm"] == pytest.approx(first["speed_rpm"])
    _run(out, evaluate=None)
    assert len(calls) == 1  # nothing to run: no warm-up


def test_stand_in_evaluations_are_not_warmed(tmp_path, monkeypatch):
    monkeypatch.setattr(warmup, "warm_kernels", _Refuse())
    _run(tmp_path / "stand-in")  # evaluate given: no solver kernels involved


def test_the_warm_up_point_is_the_same_point_at_smoke():
    inputs = {"geometry": {"pitch": 0.08}, "fidelity": "quick", "seed": 3, "mode": "full"}
    assert warmup.warmup_inputs(inputs) == {**inputs, "fidelity": "smoke"}


def test_a_warm_cache_runs_no_simulation(monkeypatch):
    monkeypatch.setattr(warmup, "kernel_cache_state", lambda: warmup.KernelCacheState(41, 0))
    import screwdoe.studies._evaluate as evaluate

    monkeypatch.setattr(evaluate, "simulate_point", _Refuse())
    done = warmup.warm_kernels({"fidelity": "quick"}, announce=False)
    assert done.compiled is False and done.error is None
    # the call the campaign makes, through the pool (positional arguments only)
    pool = LocalPool(workers=1)
    try:
        (through_pool,) = pool.warm_up(warmup.warm_kernels, {"fidelity": "quick"}, False)
    finally:
        pool.close()
    assert through_pool.compiled is False


@pytest.mark.parametrize(
    "fresh, stale, warm", [(0, 0, False), (41, 0, True), (41, 1, False), (0, 3, False)]
)
def test_the_cache_is_warm_only_with_fresh_entries_and_none_stale(fresh, stale, warm):
    assert warmup.KernelCacheState(fresh, stale).warm is warm


_CACHE_SCRIPT = """
from screwdoe.studies._warmup import kernel_cache_state
before = kernel_cache_state()
from screwdoe.solver._law import jkr_normal
jkr_normal(1e8, 1e-3, 0.1, 1e-4)  # compiles one small kernel into the cache
after = kernel_cache_state()
print(before.fresh, before.stale, after.fresh, after.stale)
"""


def test_kernel_cache_state_reads_numbas_index_in_the_configured_directory(tmp_path):
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["SCREWDOE_CACHE_DIR"] = str(tmp_path / "cache")

    def counts():
        proc = subprocess.run(
            [sys.executable, "-c", _CACHE_SCRIPT], capture_output=True, text=True, env=env,
            timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        return [int(v) for v in proc.stdout.split()]

    assert counts() == [0, 0, 1, 0]  # an empty cache is cold; one compiled kernel is fresh
    assert counts() == [1, 0, 1, 0]  # a new process finds it (and loads, not compiles, it)

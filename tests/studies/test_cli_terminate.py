"""SIGTERM (a scheduler's or `kill`'s stop) stops `screwdoe run` as Ctrl-C does: its workers
stop at once, the finished points stay in the store, the running one is pending again, and the
exit status is 143."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
from test_campaign import SPEC

from screwdoe.studies._store import RunStore

# `screwdoe run` with the slow stand-in for the simulation (runner_fixtures.sleeping_conveyor)
_SCRIPT = """
import functools, sys
import screwdoe.studies._campaign as campaign
from runner_fixtures import sleeping_conveyor
from screwdoe.studies.cli import main
campaign.run_study = functools.partial(campaign.run_study, evaluate=sleeping_conveyor)
sys.exit(main(sys.argv[1:]))
"""


def _statuses(out: Path) -> dict:
    with RunStore(out, readonly=True) as store:
        return store.progress().to_dict()


def test_sigterm_stops_the_workers_and_keeps_the_finished_points(tmp_path):
    spec, out = tmp_path / "study.toml", tmp_path / "out"
    spec.write_text(SPEC)
    env = {**os.environ, "SCREWDOE_TEST_MARKER": str(tmp_path / "first-point-done")}
    tests = str(Path(__file__).parent)
    env["PYTHONPATH"] = os.pathsep.join([tests, env.get("PYTHONPATH", "")])
    command = [sys.executable, "-c", _SCRIPT, "run", str(spec), "--out", str(out),
               "--workers", "1", "--no-progress"]  # fmt: skip
    process = subprocess.Popen(command, env=env, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            if (out / "campaign.sqlite").exists() and _statuses(out).get("done", 0) >= 1:
                break
            time.sleep(0.5)
        else:
            raise AssertionError("the first point did not finish within 120 s")
        time.sleep(1.0)  # the second point is running: its worker sleeps
        workers = psutil.Process(process.pid).children(recursive=True)
        assert workers
        start = time.monotonic()
        process.send_signal(signal.SIGTERM)
        status = process.wait(timeout=30.0)
        stopped = time.monotonic() - start
    finally:
        if process.poll() is None:
            process.kill()
    _, alive = psutil.wait_procs(workers, timeout=10.0)
    assert status == 143 and stopped < 30.0
    assert "interrupted; finished work is kept" in process.stderr.read()
    assert not alive  # no worker left running its point
    counts = _statuses(out)
    assert counts["done"] == 1 and counts["running"] == 0 and counts["pending"] >= 1

import multiprocessing.connection
import os
import re
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from runner_fixtures import plan_grid, quadratic_point

from screwdoe.studies._runner import LocalPool, run_points
from screwdoe.studies._store import RunStore


def _values(store):
    frame = store.points_frame().set_index("key")
    return frame[["status", "y", "y_stderr", "z"]]


def test_local_pool_runs_every_point_once(tmp_path):
    with RunStore(tmp_path) as store:
        tasks = plan_grid(store, 8)
        pool = LocalPool(workers=2)
        try:
            outcome = run_points(store, tasks, quadratic_point, pool, progress=False)
        finally:
            pool.close()
        assert outcome.done == 8 and outcome.failed == 0
        values = _values(store)
        assert (values["status"] == "done").all()
        for task in tasks:
            a, b, seed = task.inputs["a"], task.inputs["b"], task.inputs["seed"]
            assert values.loc[task.key, "y"] == pytest.approx(
                3 + 2 * a - b + 0.5 * a * b + seed / 1000
            )
        # a second run finds nothing to do and changes nothing
        pool = LocalPool(workers=1)
        try:
            again = run_points(store, tasks, quadratic_point, pool, progress=False)
        finally:
            pool.close()
        assert again.done == 0 and again.skipped == 8


def test_failing_point_is_retried_once_then_recorded(tmp_path):
    with RunStore(tmp_path) as store:
        tasks = plan_grid(store, 3, fail_marker=str(tmp_path / "failed-once"))
        tasks += plan_grid_always_failing(store)
        pool = LocalPool(workers=1)
        try:
            outcome = run_points(store, tasks, quadratic_point, pool, progress=False)
        finally:
            pool.close()
        assert outcome.done == 3 and outcome.failed == 1
        bad = store.point("bad")
        assert bad["status"] == "failed" and bad["attempts"] == 2
        assert bad["error"] == "RuntimeError: solver diverged: NaN in positions"


def plan_grid_always_failing(store):
    from screwdoe.studies._runner import PointTask
    from screwdoe.studies._store import PlannedPoint

    store.plan(
        [PlannedPoint(key="bad", design_index=99, role="design", coded={}, natural={}, seed=0)]
    )
    return [PointTask(key="bad", inputs={"a": 0.0, "b": 0.0, "seed": 0, "always_fail": True})]


_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from runner_fixtures import plan_grid, quadratic_point
    from screwdoe.studies._runner import LocalPool, run_points
    from screwdoe.studies._store import RunStore

    store = RunStore({out!r})
    tasks = plan_grid(store, 12, delay={delay})
    pool = LocalPool(workers=2)
    run_points(store, tasks, quadratic_point, pool, progress=False)
    pool.close()
""")


def _run_campaign(out, delay):
    here = os.path.dirname(__file__)
    return subprocess.Popen(
        [sys.executable, "-c", _SCRIPT.format(here=here, out=str(out), delay=delay)],
        start_new_session=True,
    )


def test_sigkill_mid_campaign_then_resume_matches_an_uninterrupted_run(tmp_path):
    reference = _run_campaign(tmp_path / "reference", 0.0)
    assert reference.wait(120) == 0

    victim = _run_campaign(tmp_path / "killed", 0.4)
    deadline = time.time() + 120
    while time.time() < deadline:
        time.sleep(0.2)
        try:
            with RunStore(tmp_path / "killed", readonly=True) as reader:
                if reader.progress().done >= 4:
                    break
        except Exception:  # noqa: BLE001 - store not created yet
            continue
    os.killpg(victim.pid, signal.SIGKILL)  # the runner and its workers, no clean-up
    victim.wait(30)
    with RunStore(tmp_path / "killed", readonly=True) as reader:
        progress = reader.progress()
    assert 4 <= progress.done < 12 and progress.total == 12

    resumed = _run_campaign(tmp_path / "killed", 0.0)
    assert resumed.wait(120) == 0
    with (
        RunStore(tmp_path / "killed", readonly=True) as killed,
        RunStore(tmp_path / "reference", readonly=True) as ref,
    ):
        got, want = _values(killed), _values(ref)
        frame = killed.points_frame()
    assert frame["key"].is_unique and len(frame) == 12
    assert (got["status"] == "done").all()
    assert got.sort_index().equals(want.sort_index())


def test_dask_local_cluster_matches_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    from screwdoe.studies._runner import DaskPool

    with RunStore(tmp_path / "local") as store:
        tasks = plan_grid(store, 6)
        pool = LocalPool(workers=1)
        try:
            run_points(store, tasks, quadratic_point, pool, progress=False)
        finally:
            pool.close()
        want = _values(store)
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
        RunStore(tmp_path / "dask") as store,
    ):
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        client.upload_file(os.path.join(os.path.dirname(__file__), "runner_fixtures.py"))
        tasks = plan_grid(store, 6)
        outcome = run_points(store, tasks, quadratic_point, DaskPool(client=client), progress=False)
        assert outcome.done == 6
        got = _values(store)
    assert got.sort_index().equals(want.sort_index())


_PROGRESS_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from runner_fixtures import plan_grid, quadratic_point
    from screwdoe.studies._runner import LocalPool, PointTask, run_points
    from screwdoe.studies._store import PlannedPoint, RunStore

    store = RunStore({out!r})
    tasks = plan_grid(store, 5, delay=0.2)
    store.plan([PlannedPoint(key="bad", design_index=9, role="design", coded={{}}, natural={{}},
                             seed=0)])
    tasks.append(PointTask("bad", {{"a": 0.0, "b": 0.0, "seed": 0, "always_fail": True}}))
    pool = LocalPool(workers=2)
    run_points(store, tasks, quadratic_point, pool, progress=True, label="design points")
    pool.close()
""")


def test_progress_off_a_terminal_is_one_line_per_finished_point(tmp_path):
    """stderr into a pipe (CI, nohup): one line per finished point, counts that add up, an ETA
    on every line, no bar; a retried attempt is not a finished point."""
    here = os.path.dirname(__file__)
    script = _PROGRESS_SCRIPT.format(here=here, out=str(tmp_path / "p"))
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    pattern = re.compile(
        r"^screwdoe: design points (\d)/6 \(done (\d), failed (\d), running (\d)\), "
        r"\S+ elapsed, ETA (\S+)$"
    )
    lines = [m for m in map(pattern.match, proc.stderr.splitlines()) if m]
    assert "\r" not in proc.stderr
    assert [int(m[1]) for m in lines] == [1, 2, 3, 4, 5, 6]  # one per finished point, in order
    for m in lines:
        assert int(m[1]) == int(m[2]) + int(m[3])  # finished = done + failed
        assert int(m[4]) <= 2  # never more running than the two workers
    last = lines[-1]
    assert (int(last[2]), int(last[3]), int(last[4]), last[5]) == (5, 1, 0, "0s")
    assert all(re.fullmatch(r"\d+s|\d+m\d\ds", m[5]) for m in lines)  # never "unknown"


def test_dask_warm_up_runs_once_per_host_on_one_of_its_workers():
    """Two worker processes on one host share its kernel cache: the warm-up runs once, in one
    of them (not in this process), and the pool's own warm-up runs here."""
    distributed = pytest.importorskip("distributed")
    from screwdoe.studies._runner import DaskPool

    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        worker_pids = set(client.run(os.getpid).values())
        results = DaskPool(client=client).warm_up(os.getpid)
    assert len(worker_pids) == 2
    assert len(results) == 1 and results[0] in worker_pids
    pool = LocalPool(workers=2)
    try:
        assert pool.warm_up(os.getpid) == [os.getpid()]
    finally:
        pool.close()


def test_cancelled_local_pool_stops_its_running_points():
    """A cancel (an interrupt of the main process alone) stops a point that would run for
    minutes instead of waiting for it, so the command exits at once."""
    from runner_fixtures import sleep_for

    pool = LocalPool(workers=1, threads_per_worker=1)
    future = pool.submit(sleep_for, 300.0)
    time.sleep(2.0)  # the worker has started the point
    processes = list(pool._pool._processes.values())
    assert processes and all(p.is_alive() for p in processes)
    start = time.monotonic()
    pool.close(cancel=True)
    pool.close()  # the command's own close afterwards must not wait either
    # each worker's sentinel becomes ready when it exits. Process.join/is_alive are not used:
    # the executor's own thread reaps the same processes, and a waitpid lost to it leaves
    # is_alive() True for a process that is gone
    running = [p.sentinel for p in processes]
    while running and time.monotonic() - start < 10.0:
        for ready in multiprocessing.connection.wait(running, timeout=0.5):
            running.remove(ready)
    assert time.monotonic() - start < 10.0
    assert not running, f"{len(running)} worker(s) still running 10 s after the cancel"
    assert not future.done() or future.exception() is not None  # it never finished its sleep

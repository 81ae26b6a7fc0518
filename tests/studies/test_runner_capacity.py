"""The runner keeps no more points in flight than the pool can run, so the store's 'running'
count is what is executing; every planned point names its numba thread count (part of its key)."""

from __future__ import annotations

from concurrent.futures import Future

from runner_fixtures import plan_grid, quadratic_point

from screwdoe.studies._runner import run_points
from screwdoe.studies._store import RunStore


class _CountingPool:
    """Runs each task when it is collected, recording how many were in flight and how many
    the store said were running at each submission."""

    def __init__(self, store, capacity):
        self.store, self._capacity = store, capacity
        self.pending, self.max_in_flight, self.max_running = [], 0, 0

    def capacity(self):
        return self._capacity

    def submit(self, fn, *args):
        future = Future()
        self.pending.append((future, fn, args))
        self.max_in_flight = max(self.max_in_flight, len(self.pending))
        self.max_running = max(self.max_running, self.store.progress().running)
        return future

    def as_completed(self, futures):
        wanted = set(map(id, futures))
        for item in list(self.pending):
            future, fn, args = item
            if id(future) in wanted:
                self.pending.remove(item)
                future.set_result(fn(*args))
                yield future

    def close(self, cancel=False):
        pass


def test_no_more_points_in_flight_than_the_pool_can_run(tmp_path):
    with RunStore(tmp_path) as store:
        tasks = plan_grid(store, 7)
        pool = _CountingPool(store, capacity=2)
        outcome = run_points(store, tasks, quadratic_point, pool, progress=False)
        assert outcome.done == 7
        assert pool.max_in_flight == 2
        assert pool.max_running == 2
        assert store.progress().done == 7 and store.progress().running == 0


def test_planned_points_run_on_one_numba_thread_and_the_key_says_so():
    from screwdoe.studies import _plan
    from screwdoe.studies._spec import parse_spec

    spec_text = (
        __import__("pathlib").Path(__file__).parents[2] / "studies/specs/horizontal-ccd.toml"
    ).read_text()
    plan = _plan.plan_study(parse_spec(spec_text))
    from screwdoe.studies._hashing import content_key

    for key, inputs in plan.inputs.items():
        assert inputs["numba_threads"] == _plan.POINT_THREADS == 1
        assert key == content_key(inputs)  # the thread count is hashed with the rest


def test_point_keys_follow_the_solver_source_not_only_the_version(monkeypatch):
    import pathlib
    import re

    from screwdoe.studies import _plan

    version = _plan.solver_version()
    assert re.fullmatch(r".+\+src\.[0-9a-f]{12}", version)
    original = pathlib.Path.read_bytes

    def edited(path):
        data = original(path)
        return data + b"#" if path.name == "_law.py" else data

    monkeypatch.setattr(pathlib.Path, "read_bytes", edited)
    assert _plan._source_digest.__wrapped__() != version.rsplit(".", 1)[1]

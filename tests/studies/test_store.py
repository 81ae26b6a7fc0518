import multiprocessing
import sqlite3

import pytest

from screwdoe.studies._store import PlannedPoint, RunStore, SpecMismatchError


def _points(n):
    return [
        PlannedPoint(
            key=f"k{i}",
            design_index=i,
            role="design",
            coded={"a": float(i)},
            natural={"a": 10.0 * i},
            seed=i,
            run_order=i + 1,
            point_type="cube",
        )
        for i in range(n)
    ]


def test_plan_is_idempotent_and_keeps_finished_points(tmp_path):
    with RunStore(tmp_path) as store:
        store.bind_study("s", "spec", "h1", {"screwdoe": "0"})
        store.plan(_points(3))
        store.mark_running("k1", "host")
        store.record_success(
            "k1",
            {"mass_flow": (1.5, 0.1)},
            {"mass_flow": 1.5},
            host="host",
            started=1.0,
            finished=3.0,
        )
        store.plan(_points(3))  # planning again must not reset k1
        assert store.progress().to_dict() == {
            "pending": 2,
            "running": 0,
            "done": 1,
            "failed": 0,
            "total": 3,
        }
        frame = store.points_frame()
        row = frame.set_index("key").loc["k1"]
        assert row["mass_flow"] == 1.5 and row["mass_flow_stderr"] == 0.1
        assert row["wall_time"] == 2.0 and row["a"] == 10.0


def test_interrupted_points_return_to_pending(tmp_path):
    with RunStore(tmp_path) as store:
        store.plan(_points(2))
        store.mark_running("k0", "host")
        assert store.recover_interrupted() == 1
        assert store.point("k0")["status"] == "pending"
        assert store.point("k0")["attempts"] == 1


def test_failure_is_retried_then_final(tmp_path):
    with RunStore(tmp_path) as store:
        store.plan(_points(1))
        store.record_failure("k0", "boom", final=False, host="h", started=0.0, finished=1.0)
        assert store.point("k0")["status"] == "pending"
        store.record_failure("k0", "boom again", final=True, host="h", started=1.0, finished=2.0)
        point = store.point("k0")
        assert point["status"] == "failed" and point["error"] == "boom again"


def test_a_different_study_is_refused(tmp_path):
    with RunStore(tmp_path) as store:
        assert store.bind_study("s", "spec", "h1", {}) is True
        assert store.bind_study("s", "spec", "h1", {}) is False
        with pytest.raises(SpecMismatchError, match="holds study 's' with spec hash h1"):
            store.bind_study("s", "spec2", "h2", {})


def test_readonly_store_needs_an_existing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        RunStore(tmp_path / "missing", readonly=True)


def _writer(path, n):
    with RunStore(path) as store:
        for i in range(n):
            store.record_success(
                f"w{i}", {"y": (float(i), None)}, {}, host="h", started=0.0, finished=0.0
            )


def test_reader_sees_consistent_progress_while_a_writer_commits(tmp_path):
    with RunStore(tmp_path) as store:
        store.plan(
            [
                PlannedPoint(
                    key=f"w{i}", design_index=i, role="design", coded={}, natural={}, seed=i
                )
                for i in range(200)
            ]
        )
    proc = multiprocessing.get_context("spawn").Process(target=_writer, args=(tmp_path, 200))
    proc.start()
    seen = []
    try:
        while proc.is_alive():
            try:
                with RunStore(tmp_path, readonly=True) as reader:
                    progress = reader.progress()
                    # every committed point is done with its response: never half a point
                    frame = reader.points_frame()
            except sqlite3.OperationalError as exc:  # pragma: no cover - would be a defect
                pytest.fail(f"reader blocked by writer: {exc}")
            assert progress.total == 200
            done = frame[frame["status"] == "done"]
            if "y" in frame:
                # a point is done exactly when its response is there: never half a point
                assert done["y"].notna().all()
                assert frame.loc[frame["status"] != "done", "y"].isna().all()
            seen.append(progress.done)
    finally:
        proc.join(60)
    assert proc.exitcode == 0
    with RunStore(tmp_path, readonly=True) as reader:
        assert reader.progress().done == 200
    assert seen == sorted(seen)

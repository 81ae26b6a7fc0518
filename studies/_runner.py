"""Run design points on a local process pool or a Dask cluster, committing each as it finishes.

The runner is the single writer of the store: workers only compute and return. A point is
`running` while submitted (never more at once than the pool can run), `done` once its result is
committed (one transaction), retried once on failure and then `failed` with its error. A killed
runner leaves `running` rows behind; the next run returns them to `pending` and runs them again,
so nothing finished is lost and nothing is counted twice.
"""

from __future__ import annotations

import logging
import os
import socket
import time
import traceback
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as _futures_as_completed
from dataclasses import dataclass
from multiprocessing import get_context

import screwdoe._validation as _validate
from screwdoe.studies._progress import PointProgress
from screwdoe.studies._store import RunStore

log = logging.getLogger("screwdoe.runner")

Evaluate = Callable[[Mapping], "PointOutcome"]


@dataclass(frozen=True)
class PointTask:
    """One point to evaluate: its store key and the (picklable) inputs for `evaluate`."""

    key: str
    inputs: Mapping


@dataclass(frozen=True)
class PointOutcome:
    """What a worker returns for one point.

    responses : {name: (value, standard error or None)}
    record    : the full result record (JSON-able), stored with the point
    """

    responses: Mapping[str, tuple[float, float | None]]
    record: Mapping


@dataclass(frozen=True)
class CampaignProgress:
    """Counts at the end of a `run_points` call."""

    done: int
    failed: int
    skipped: int
    wall_time: float

    def to_dict(self) -> dict:
        return {
            "done": self.done,
            "failed": self.failed,
            "skipped": self.skipped,
            "wall_time": self.wall_time,
        }


def _timed_evaluate(evaluate: Evaluate, task: PointTask) -> tuple:
    """Worker side: evaluate one task and time it (runs in the worker process).

    The outcome's record gains ``cpu_time``: the worker process's CPU time for the point, s
    (all its threads; a point runs on one numba thread, so on a loaded machine this is the
    point's cost where the wall time is not)."""
    started, cpu = time.time(), time.process_time()
    outcome = evaluate(task.inputs)
    record = {**outcome.record, "cpu_time": time.process_time() - cpu}
    outcome = PointOutcome(responses=outcome.responses, record=record)
    return outcome, socket.gethostname(), started, time.time()


def _limit_numba_threads(threads: int) -> None:
    """Pool initializer: cap numba's threads so that workers x threads <= cores."""
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    try:
        import numba

        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    except ImportError:  # pragma: no cover - numba is a dependency
        pass


class LocalPool:
    """A process pool on this machine.

    Parameters
    ----------
    workers : int, optional
        Worker processes; default: the machine's cores.
    threads_per_worker : int, optional
        numba threads each worker may use; default 1 (a design point runs on one thread,
        screwdoe.studies._evaluate). workers x threads_per_worker should not exceed the cores.
    """

    def __init__(self, workers: int | None = None, threads_per_worker: int | None = None):
        cores = os.cpu_count() or 1
        workers = _validate.positive_int("workers", cores if workers is None else workers)
        threads = 1 if threads_per_worker is None else threads_per_worker
        threads = _validate.positive_int("threads_per_worker", threads)
        self.workers, self.threads_per_worker = workers, threads
        self._pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=get_context("spawn"),
            initializer=_limit_numba_threads,
            initargs=(threads,),
        )

    def capacity(self) -> int:
        """Points that can run at once."""
        return self.workers

    def warm_up(self, fn, *args) -> list:
        """Run `fn(*args)` once for this machine, here, before any worker starts.

        The pool's workers start at the first `submit` and share this machine's numba cache,
        so a kernel compiled here is loaded by every one of them instead of compiled by each.

        Returns
        -------
        list
            ``[fn(*args)]``, one result for the one machine.
        """
        return [fn(*args)]

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def as_completed(self, futures):
        return _futures_as_completed(futures)

    def close(self, cancel: bool = False) -> None:
        """Shut the pool down; with ``cancel``, also stop the workers' running points (they
        would otherwise run to their end, an hour for a fine point, before the pool can close;
        the store marks them interrupted and a resume runs them again)."""
        if cancel:
            for process in list((self._pool._processes or {}).values()):
                process.terminate()
        self._pool.shutdown(wait=not cancel, cancel_futures=cancel)

    def describe(self) -> str:
        return f"local pool: {self.workers} workers x {self.threads_per_worker} threads"


class DaskPool:
    """An existing Dask distributed cluster, reached at `address` (tcp://HOST:PORT), or a
    `distributed.Client` given directly."""

    def __init__(self, address=None, *, client=None):
        import distributed

        self._distributed = distributed
        self._own_client = client is None
        self._client = client if client is not None else distributed.Client(address)

    def capacity(self) -> int:
        """Points that can run at once: the cluster's worker threads now (at least 1)."""
        return max(1, sum(self._client.nthreads().values()))

    def warm_up(self, fn, *args) -> list:
        """Run `fn(*args)` on one worker of each host of the cluster and wait for all of them.

        Workers on the same host share its numba cache: one warm-up per host compiles the
        kernels once there, before the points are sent to all its workers.

        Returns
        -------
        list
            One result per host, in the order of the hosts' first workers.
        """
        first_by_host: dict[str, str] = {}
        for address, info in self._client.scheduler_info()["workers"].items():
            first_by_host.setdefault(info.get("host", address), address)
        futures = [
            self._client.submit(fn, *args, workers=[address], allow_other_workers=False, pure=False)
            for address in first_by_host.values()
        ]
        return self._client.gather(futures)

    def submit(self, fn, *args):
        return self._client.submit(fn, *args, pure=False)

    def as_completed(self, futures):
        return self._distributed.as_completed(futures)

    def close(self, cancel: bool = False) -> None:
        if self._own_client:
            self._client.close()

    def describe(self) -> str:
        return f"dask cluster at {self._client.scheduler.address}"


def run_points(
    store: RunStore,
    tasks: Iterable[PointTask],
    evaluate: Evaluate,
    pool,
    *,
    retries: int = 1,
    progress: bool = True,
    label: str = "points",
) -> CampaignProgress:
    """Evaluate every task not yet done in `store`, committing each result as it arrives.

    Parameters
    ----------
    store : RunStore
        Holds the planned points (by key); finished ones are skipped.
    tasks : iterable of PointTask
    evaluate : callable
        `evaluate(inputs) -> PointOutcome`; must be importable by workers (a module-level
        function).
    pool : LocalPool or DaskPool
    retries : int
        Extra attempts for a failing point before it is recorded as failed.
    progress : bool
        Show the progress (done / running / failed, ETA) on stderr: a bar on a terminal, one
        line per finished point otherwise (`screwdoe.studies._progress.PointProgress`).
    label : str
        What the points are, in the progress output.

    Returns
    -------
    CampaignProgress
    """
    start = time.time()
    store.recover_interrupted()
    todo = [t for t in tasks if store.point(t.key)["status"] != "done"]
    skipped = sum(1 for _ in store.keys(status="done"))
    bar = PointProgress(len(todo), label) if progress and todo else None
    futures: dict = {}
    done = failed = 0

    def submit(task: PointTask) -> None:
        store.mark_running(task.key, "")
        futures[pool.submit(_timed_evaluate, evaluate, task)] = task

    queue = list(reversed(todo))  # pop() takes them in design order

    def top_up() -> None:
        # only as many in flight as can run: 'running' in the store means running
        limit = pool.capacity() if hasattr(pool, "capacity") else len(queue)
        while queue and len(futures) < limit:
            submit(queue.pop())

    try:
        top_up()
        while futures:
            for future in pool.as_completed(list(futures)):
                task = futures.pop(future)
                try:
                    outcome, host, started, finished = future.result()
                except Exception as exc:  # noqa: BLE001 - a point's failure is data
                    attempts = store.point(task.key)["attempts"]
                    final = attempts > retries
                    message = _one_line(exc)
                    log.warning(
                        "point %s failed (attempt %d): %s", task.key[:12], attempts, message
                    )
                    store.record_failure(
                        task.key,
                        message,
                        final=final,
                        host="",
                        started=time.time(),
                        finished=time.time(),
                    )
                    if final:
                        failed += 1
                    else:
                        queue.append(task)  # retried next
                    top_up()
                    _advance(bar, done, failed, len(futures))
                    break  # futures changed: restart as_completed over the new set
                store.record_success(
                    task.key,
                    outcome.responses,
                    outcome.record,
                    host=host,
                    started=started,
                    finished=finished,
                )
                done += 1
                top_up()
                _advance(bar, done, failed, len(futures))
                break  # futures changed: restart as_completed over the new set
    except BaseException:
        pool.close(cancel=True)
        store.recover_interrupted()
        raise
    finally:
        if bar is not None:
            bar.close()
    return CampaignProgress(
        done=done, failed=failed, skipped=skipped, wall_time=time.time() - start
    )


def _one_line(exc: BaseException) -> str:
    text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return text.splitlines()[-1] if text else type(exc).__name__


def _advance(bar: PointProgress | None, done: int, failed: int, running: int) -> None:
    if bar is not None:
        bar.update(done, failed, running)

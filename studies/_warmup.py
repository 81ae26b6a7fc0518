"""Compile the solver's kernels once per machine before worker processes start.

numba compiles a kernel the first time it runs and caches the machine code on disk. When a
study starts on a cold cache, every worker process of the pool compiles the same kernels at the
same time (two workers took 254 s of CPU each on the project's 2-core machine, sharing its
cores), then all of them write the same cache entries. `warm_kernels` does it once instead: it
runs a smoke-sized simulation of the study's first point in the calling process when the cache
is cold, so that the workers started afterwards load the compiled kernels from the cache.

The cache counts as warm when at least one of the solver's cached kernels has an entry for this
machine (numba's index for the current source file and CPU) and no kernel has an index that is
stale (its source changed since, or written on another CPU). A kernel never run has no index
and is not counted either way.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger("screwdoe.warmup")

#: fidelity of the warm-up simulation: the smallest preset, which runs every kernel a point runs
WARMUP_FIDELITY = "smoke"


@dataclass(frozen=True)
class KernelCacheState:
    """What numba's cache holds for the solver's kernels on this machine.

    fresh : kernels with a cache entry for this machine and their current source
    stale : kernels whose cache index exists but holds no entry usable here
    """

    fresh: int
    stale: int

    @property
    def warm(self) -> bool:
        """Whether worker processes would load (not compile) the kernels."""
        return self.fresh > 0 and self.stale == 0

    def to_dict(self) -> dict:
        return {"fresh": self.fresh, "stale": self.stale, "warm": self.warm}


@dataclass(frozen=True)
class WarmUp:
    """What `warm_kernels` did: compiled (the cache was cold) or not, and its wall time, s."""

    compiled: bool
    wall_time: float
    error: str | None = None

    def to_dict(self) -> dict:
        return {"compiled": self.compiled, "wall_time": self.wall_time, "error": self.error}


def _solver_dispatchers() -> list:
    """Every numba dispatcher with an on-disk cache in the solver's modules (imports them)."""
    import importlib
    import pkgutil

    from numba.core.dispatcher import Dispatcher

    from screwdoe import solver

    found = {}
    for info in pkgutil.walk_packages(solver.__path__, prefix="screwdoe.solver."):
        try:
            module = importlib.import_module(info.name)
        except ImportError:  # an optional dependency missing: no kernels of ours there
            continue
        for obj in vars(module).values():
            if isinstance(obj, Dispatcher) and getattr(obj, "_cache", None) is not None:
                if hasattr(obj._cache, "_cache_file"):  # a real cache, not numba's NullCache
                    found[id(obj)] = obj
    return list(found.values())


def kernel_cache_state() -> KernelCacheState:
    """Count the solver's kernels with a fresh and with a stale cache entry on this machine.

    Returns
    -------
    KernelCacheState
    """
    fresh = stale = 0
    for dispatcher in _solver_dispatchers():
        cache_file = dispatcher._cache._cache_file
        if not Path(cache_file._index_path).exists():
            continue  # never compiled here: not evidence either way
        magic = dispatcher.targetctx.codegen().magic_tuple()
        index = cache_file._load_index()  # {} when the source changed since
        if any(key[1] == magic for key in index):
            fresh += 1
        else:
            stale += 1
    return KernelCacheState(fresh=fresh, stale=stale)


def warmup_inputs(inputs: Mapping) -> dict:
    """A point's inputs at the warm-up fidelity (same geometry, material, mode and threads)."""
    return {**inputs, "fidelity": WARMUP_FIDELITY}


def warm_kernels(inputs: Mapping, announce: bool = True, run=None) -> WarmUp:
    """Compile the solver's kernels here if the cache is cold, by simulating `inputs` at smoke.

    Parameters
    ----------
    inputs : mapping
        A design point's simulation inputs (`screwdoe.studies._plan.point_inputs`); it is run at
        `WARMUP_FIDELITY`, its result discarded.
    announce : bool
        Say on stderr that the kernels are being compiled (minutes) and how long it took.
    run : callable, optional
        ``run(inputs)`` compiles them instead (a point of another kind, e.g. a calibration's
        bulk tests, `screwdoe.studies._calibration_tests.warmup_bulk_tests`).

    Returns
    -------
    WarmUp
        ``compiled`` False (and no simulation) when the cache was warm. A warm-up simulation
        that fails is not an error of the study (its points report their own failures): its
        message is in ``error`` and the kernels it compiled before failing stay cached.
    """
    started = time.perf_counter()
    try:
        state = kernel_cache_state()
    except Exception as exc:  # noqa: BLE001 - numba internals moved: compile to be safe
        log.debug("kernel cache state unknown (%s); warming up", exc)
        state = KernelCacheState(fresh=0, stale=0)
    if state.warm:
        return WarmUp(compiled=False, wall_time=time.perf_counter() - started)
    if announce:
        print(
            "screwdoe: compiling the solver's kernels once before the workers start "
            "(cold kernel cache; minutes, once per machine)",
            file=sys.stderr,
            flush=True,
        )
    from screwdoe.studies._evaluate import simulate_point

    error = None
    try:
        if run is None:
            simulate_point(warmup_inputs(inputs))
        else:
            run(inputs)
    except Exception as exc:  # noqa: BLE001 - reported, the study goes on
        error = f"{type(exc).__name__}: {exc}".splitlines()[0]
        log.warning("kernel warm-up simulation failed (%s); workers compile what is missing", error)
    wall = time.perf_counter() - started
    if announce:
        print(f"screwdoe: kernels compiled in {wall:.0f} s", file=sys.stderr, flush=True)
    return WarmUp(compiled=True, wall_time=wall, error=error)

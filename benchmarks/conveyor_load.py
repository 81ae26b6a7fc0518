"""Conveyor-load throughput: the engine on the work it exists for, phase by phase.

The case is the seed 004 centre point -- D 77.5 mm, d 27.5 mm, pitch 82.5 mm, clearance 6 mm,
1 m long, alumina abrasive, 200 rpm, full mode with the hopper inlet kept full -- at ``fine``
resolution (``--fidelity``). The start state (the fill and ``--warm-revolutions`` turning
revolutions) is built once and saved as a pickle under ``--state-dir``, keyed by the case, so
that runs at 1 and 2 threads, and before and after a change of the engine, start from the same
state (``--rebuild-state`` makes it anew; the output names the solver digest it was built with
and the current one). From it
the benchmark runs ``--chunks`` feed chunks as ``simulate_conveyor`` does (eight per
revolution: top up the inlet and the hopper, then step with the sampling callback), after one
untimed chunk that loads the kernels and lays out the buffers for the thread count.

It prints one JSON line with:

* ``particle_steps_per_s`` over the timed chunks' wall time (everything: stepping, rebuilds,
  insertion, the sampling callback);
* ``outside_compiled_share``: the share of that wall time not spent inside compiled kernels
  (the stepping loop, the neighbour-list and buffer kernels, the forces after an insertion);
* ``rebuilds_per_1000_steps``;
* ``phases``: exclusive wall seconds of each Python-level phase of the timed chunks;
* ``step_phases_ms``: one step split into its compiled parts, each timed alone on the state
  after the timed chunks (``--repeats`` calls): all contact forces, particle pairs alone, plane
  walls alone, mesh walls alone, integration, mesh motion; ``other`` is the stepping loop's
  measured time per step minus the forces, the integration and the mesh motion (the serial
  reductions between the parallel passes).

With ``--bed`` it then runs ``benchmarks.bed``'s dense bed at the same thread count in a fresh
process (``--bed-settle`` untimed steps, 5,000 timed) and prints the conveyor's particle-steps/s
over the bed's (issue targets: at least 0.8 at 1 thread, 0.7 at 2).

Usage: python -m benchmarks.conveyor_load [--threads N] [--fidelity fine] [--chunks K] [--bed]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pickle
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

SPEED_RPM = 200.0


def seed_004_centre(length: float = 1.0):
    """The seed 004 centre point's screw (m)."""
    from screwdoe.geometry import ScrewConveyor

    return ScrewConveyor(
        screw_diameter=0.0775,
        shaft_diameter=0.0275,
        pitch=0.0825,
        clearance=0.006,
        length=length,
        inclination_deg=0.0,
    )


def new_run(fidelity: str, seed: int):
    """The conveyor run ``simulate_conveyor(..., mode="full", inlet="hopper")`` would make."""
    from screwdoe.solver import conveyor as cv

    conveyor = seed_004_centre()
    material, speed, fill, preset = cv._check_inputs(
        conveyor, "alumina-abrasive", SPEED_RPM, None, "full", fidelity, seed, None, None, 2, None
    )
    inlet, hopper = cv.check_inlet_inputs(
        conveyor, material, speed, preset, "full", None, "hopper", None
    )
    return cv._ConveyorRun(
        conveyor, material, speed, fill, "full", preset, seed, None, None, 2, None, False,
        inlet, hopper, True,
    )  # fmt: skip


def start_state(
    fidelity: str, seed: int, warm_revolutions: int, state_dir: Path, *, rebuild: bool = False
):
    """The run after its fill and ``warm_revolutions`` turning revolutions: from the pickle of an
    earlier call with the same case (so that code changes are timed from one state), else built
    and saved. Returns (run, path, build seconds, solver digest of the state's build)."""
    from screwdoe.solver._kernel_cache import kernel_source_digest

    path = state_dir / f"seed004-centre-{fidelity}-seed{seed}-warm{warm_revolutions}.pickle"
    if path.exists() and not rebuild:
        with path.open("rb") as f:
            saved = pickle.load(f)
        return saved["run"], path, 0.0, saved["solver_digest"]
    t0 = time.perf_counter()
    run = new_run(fidelity, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run._fill()
        run.spin_start = run.sim.time
        run.sim.reset_wall_fields(run.screw)
        run.sim.reset_wall_fields(run.housing)
        run.samples = []
        for _ in range(warm_revolutions):
            run._revolution()
    seconds = time.perf_counter() - t0
    state_dir.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with tmp.open("wb") as f:
        pickle.dump({"run": run, "solver_digest": kernel_source_digest()}, f,
                    protocol=pickle.HIGHEST_PROTOCOL)  # fmt: skip
    tmp.replace(path)
    return run, path, seconds, kernel_source_digest()


class PhaseClock:
    """Exclusive wall time of wrapped callables: a phase's time excludes the wrapped phases it
    calls."""

    def __init__(self):
        self.exclusive = {}
        self._stack = []

    def wrap(self, owner, attribute: str, phase: str):
        """Replace ``owner.attribute`` by a timed version booked to ``phase``."""
        inner = getattr(owner, attribute)
        own = isinstance(owner, type) or attribute in vars(owner)

        def timed(*args, **kwargs):
            self._stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                total = time.perf_counter() - t0
                children = self._stack.pop()
                self.exclusive[phase] = self.exclusive.get(phase, 0.0) + total - children
                if self._stack:
                    self._stack[-1] += total

        setattr(owner, attribute, timed)
        return inner if own else None


def _phases(run):
    """The timed phases: (owner, attribute, phase, compiled?)."""
    from screwdoe.solver import _mesh_kernels, _neighbors, _step

    sim = run.sim
    meshes = sim._meshes
    return [
        (run, "_feed", "insertion (placing particles, Python)", False),
        (run, "_sample", "sampling callback (Python)", False),
        (sim, "_check_initial_overlaps", "overlap check of new particles", False),
        (sim, "_forces_only", "forces after a change (compiled)", True),
        (sim, "_advance", "stepping loop (compiled)", True),
        (sim, "_rebuild", "neighbour rebuild, Python glue", False),
        (sim, "_count_exits", "outlet counting", False),
        (sim, "_remove_exits", "outlet deletion", False),
        (meshes, "on_rebuild", "mesh bins and lists at a rebuild, Python glue", False),
        (_mesh_kernels, "_list_pass", "mesh neighbour lists (compiled)", True),
        (meshes, "before_advance", "mesh speed tables (Python)", False),
        (_neighbors, "make_grid", "neighbour rebuild (compiled)", True),
        (_neighbors, "sort_by_cell", "neighbour rebuild (compiled)", True),
        (_neighbors, "build_half_list", "neighbour rebuild (compiled)", True),
        (_neighbors, "build_half_list_serial", "neighbour rebuild (compiled)", True),
        (_neighbors, "carry_history", "neighbour rebuild (compiled)", True),
        (_neighbors, "carry_history_serial", "neighbour rebuild (compiled)", True),
        (_step, "spill_layout", "neighbour rebuild (compiled)", True),
    ]


def timed_chunks(run, chunks: int) -> dict:
    """Run ``chunks`` feed chunks as the conveyor does, with every phase timed."""
    sim = run.sim
    clock = PhaseClock()
    compiled = set()
    originals = []
    for owner, attribute, phase, is_compiled in _phases(run):
        originals.append((owner, attribute, clock.wrap(owner, attribute, phase)))
        if is_compiled:
            compiled.add(phase)
    n_steps = [0]
    particle_steps = [0]
    advance = sim._advance  # the timed one

    def counted(nsteps, *args):
        n = sim._pos.shape[0]
        steps, code = advance(nsteps, *args)
        n_steps[0] += steps
        particle_steps[0] += n * steps
        return steps, code

    sim._advance = counted
    chunk_time = run.steps_per_chunk * run.dt
    rebuilds0 = sim.rebuild_count
    inserted0 = run.inserted_count
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for _ in range(chunks):
                run._feed(chunk_time)
                run._run(chunk_time, callback=run._sample)
    finally:
        wall = time.perf_counter() - t0
        for owner, attribute, inner in reversed(originals):
            if inner is None:
                delattr(owner, attribute)  # the class's method shows again
            else:
                setattr(owner, attribute, inner)
    inside = sum(clock.exclusive.get(p, 0.0) for p in compiled)
    phases = dict(sorted(clock.exclusive.items(), key=lambda kv: -kv[1]))
    phases["everything else (Python)"] = wall - sum(clock.exclusive.values())
    steps = n_steps[0]
    return {
        "wall_seconds": wall,
        "steps": steps,
        "particles_end": int(sim.n_particles),
        "mean_particles": particle_steps[0] / steps if steps else 0.0,
        "particle_steps": particle_steps[0],
        "particle_steps_per_s": particle_steps[0] / wall,
        "outside_compiled_share": (wall - inside) / wall,
        "rebuilds": sim.rebuild_count - rebuilds0,
        "rebuilds_per_1000_steps": 1000.0 * (sim.rebuild_count - rebuilds0) / max(steps, 1),
        "inserted": run.inserted_count - inserted0,
        "phases": phases,
        "stepping_seconds_per_step": clock.exclusive.get("stepping loop (compiled)", 0.0)
        / max(steps, 1),
    }


def _part_kernels(rolling: int, cohesion: int):
    """Parallel passes over the chunks: all of ``_step.compute_forces``, and each of its three
    parts alone, for the law slots ``rolling``, ``cohesion`` (compile-time constants here)."""
    from numba import njit, prange

    from screwdoe.solver._mesh_kernels import mesh_walls_chunk
    from screwdoe.solver._step import _pair_forces_chunk, compute_forces
    from screwdoe.solver._walls import walls_chunk

    @njit(parallel=False)
    def forces(prm, state, nbl, walls, ms, tri, hits, fields, wall_hist, bufs, bounds, period,
               dt, g_mag, extra, cap):  # fmt: skip
        compute_forces(rolling, cohesion, prm, state, nbl, walls, ms, tri, hits, fields,
                       wall_hist, bufs, bounds, period, dt, g_mag, extra, cap)  # fmt: skip

    @njit(parallel=True)
    def pairs(prm, state, nbl, bufs, bounds, period, dt, g_mag, extra, cap):
        pos, vel, omg, rad, mass, inertia, mat = state
        start, nbr, hist = nbl
        fb, tb, spill, spill_base = bufs.force, bufs.torque, bufs.spill, bufs.spill_base
        for t in prange(bounds.shape[0] - 1):
            lo = bounds[t]
            hi = bounds[t + 1]
            fb[t, lo:hi, :] = 0.0
            tb[t, lo:hi, :] = 0.0
            spill[spill_base[t] : spill_base[t + 1], :] = 0.0
            _pair_forces_chunk(
                rolling, cohesion, prm, pos, vel, omg, rad, mass, inertia, mat, start, nbr,
                hist, period, fb, tb, spill, spill_base[t], t, lo, hi, dt, g_mag, extra, cap,
            )  # fmt: skip

    @njit(parallel=True)
    def planes(prm, walls, state, wall_hist, bufs, bounds, dt, g_mag, cap):
        n_slots = wall_hist.key.shape[0] // max(state.pos.shape[0], 1)
        for t in prange(bounds.shape[0] - 1):
            walls_chunk(
                rolling, cohesion, prm, walls, state, wall_hist, n_slots, bufs, t, bounds[t],
                bounds[t + 1], dt, g_mag, cap,
            )  # fmt: skip

    @njit(parallel=True)
    def meshes(prm, walls, ms, tri, hits, fields, state, wall_hist, bufs, bounds, dt, g_mag,
               cap):  # fmt: skip
        n_slots = wall_hist.key.shape[0] // max(state.pos.shape[0], 1)
        for t in prange(bounds.shape[0] - 1):
            mesh_walls_chunk(
                rolling, cohesion, prm, walls, ms, tri, hits, fields, state, wall_hist,
                n_slots, bufs, t, bounds[t], bounds[t + 1], dt, g_mag, cap,
            )  # fmt: skip

    return forces, pairs, planes, meshes


def _per_call_ms(fn, repeats: int) -> float:
    fn()  # compile or load
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return 1e3 * (time.perf_counter() - t0) / repeats


def step_phases(run, repeats: int, stepping_seconds_per_step: float) -> dict:
    """One step's compiled parts, each timed alone on the current state (ms per call). The
    state is changed (integrated ``repeats`` times): call this last."""
    from screwdoe.solver import _step
    from screwdoe.solver._mesh_kernels import advance_meshes

    sim = run.sim
    dt = sim.dt
    g = sim.gravity
    g_mag = float(np.linalg.norm(g))
    cap = sim._cap_ratio()
    rolling, cohesion = sim._codes
    state, nbl, walls, mesh_walls, wh = sim._args_common()
    ms, tri, hits, fields = mesh_walls
    bufs, bounds, period, prm = sim._bufs, sim._bounds, sim._period, sim._prm
    forces, pairs, planes, meshes = _part_kernels(rolling, cohesion)
    n_chunks = bounds.shape[0] - 1
    disp2 = np.zeros(n_chunks)
    outlet = np.zeros(n_chunks, dtype=np.int64)
    extra = sim._range_extra
    inv_mass, inv_inertia, frc, trq, xref = (
        sim._inv_mass, sim._inv_inertia, sim._frc, sim._trq, sim._xref
    )  # fmt: skip
    out_kind, out_data, exited = sim._out_kind, sim._out_data, sim._exit
    surfaces = sim._surfaces.data()

    def all_forces():
        forces(prm, state, nbl, walls, ms, tri, hits, fields, wh, bufs, bounds, period, dt,
               g_mag, extra, cap)  # fmt: skip

    def pairs_alone():
        pairs(prm, state, nbl, bufs, bounds, period, dt, g_mag, extra, cap)

    def planes_alone():
        planes(prm, walls, state, wh, bufs, bounds, dt, g_mag, cap)

    def meshes_alone():
        meshes(prm, walls, ms, tri, hits, fields, state, wh, bufs, bounds, dt, g_mag, cap)

    def integration():
        _step.finish_and_drift(state, inv_mass, inv_inertia, frc, trq, xref, bufs, bounds,
                               period, g, dt, True, out_kind, out_data, exited, surfaces,
                               disp2, outlet)  # fmt: skip

    def mesh_motion():
        advance_meshes(walls, ms, 0, dt)

    out = {
        "all contact forces": _per_call_ms(all_forces, repeats),
        "particle pairs alone": _per_call_ms(pairs_alone, repeats),
        "plane walls alone": _per_call_ms(planes_alone, repeats),
        "mesh walls alone": _per_call_ms(meshes_alone, repeats),
        "integration": _per_call_ms(integration, repeats),
        "mesh motion": _per_call_ms(mesh_motion, repeats),
    }
    parts = out["all contact forces"] + out["integration"] + out["mesh motion"]
    out["stepping loop, measured"] = 1e3 * stepping_seconds_per_step
    out["other (reductions, serial parts)"] = out["stepping loop, measured"] - parts
    return out


def bed_figure(threads: int, settle: int) -> dict:
    """``python -m benchmarks.bed`` at ``threads`` in a fresh process, right after the conveyor
    (its JSON line). In this process the conveyor's state would still be in memory: the bed
    ran at 4.19 M particle-steps/s on 2 threads there, against 6.03 M on its own."""
    cmd = [sys.executable, "-m", "benchmarks.bed", "--threads", str(threads)]
    cmd += ["--settle", str(settle)]
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.conveyor_load", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--threads", type=int, default=1, help="numba threads (1)")
    parser.add_argument("--fidelity", default="fine", help="resolution preset (fine)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--warm-revolutions", type=int, default=1, help="in the start state (1)")
    parser.add_argument("--chunks", type=int, default=2, help="timed feed chunks, 8 a rev (2)")
    parser.add_argument("--repeats", type=int, default=30, help="calls per step phase (30)")
    parser.add_argument("--state-dir", type=Path, default=Path("benchmarks/.state"),
                        help="where start states are kept (benchmarks/.state)")  # fmt: skip
    parser.add_argument("--rebuild-state", action="store_true", help="build the start anew")
    parser.add_argument("--bed", action="store_true", help="then the dense bed, same threads")
    parser.add_argument("--bed-settle", type=int, default=20000, help="bed's untimed steps")
    args = parser.parse_args(argv)
    for name in ("threads", "chunks", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    import numba

    from screwdoe.solver._kernel_cache import kernel_source_digest

    numba.set_num_threads(args.threads)
    run, path, build_seconds, digest = start_state(
        args.fidelity, args.seed, args.warm_revolutions, args.state_dir,
        rebuild=args.rebuild_state,
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chunk_time = run.steps_per_chunk * run.dt
        run._feed(chunk_time)
        run._run(chunk_time, callback=run._sample)  # untimed: kernels and buffers
    timed = timed_chunks(run, args.chunks)
    out = {
        "case": "seed 004 centre, 200 rpm, full, hopper",
        "fidelity": run.preset.name,
        "threads": numba.get_num_threads(),
        "dt": run.dt,
        "steps_per_chunk": run.steps_per_chunk,
        "start_state": str(path),
        "start_state_build_seconds": build_seconds,
        "start_state_solver_digest": digest,
        "solver_digest": kernel_source_digest(),
        "load_average": float(Path("/proc/loadavg").read_text().split()[0]),
        **timed,
    }
    out["step_phases_ms"] = step_phases(run, args.repeats, timed["stepping_seconds_per_step"])
    if args.bed:
        out["bed"] = bed_figure(numba.get_num_threads(), args.bed_settle)
        out["conveyor_over_bed"] = out["particle_steps_per_s"] / out["bed"]["particle_steps_per_s"]
    print(json.dumps(out, default=_plain))
    return 0


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())

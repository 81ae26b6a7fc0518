"""Dense-bed throughput benchmark, the same scenario as ../shared/peers/lammps-bed/run.sh.

18,900 spheres (d 2 mm, rho 2500, E 1e7, nu 0.3) start on a simple-cubic lattice of spacing
2.05 mm (30 x 30 sites in a 61.5 mm periodic x/y box, 21 layers with z in [1.1, 45] mm) with
Gaussian velocities (sd 0.1 m/s per component, zero net momentum) and settle on a floor plane
at z = 0 under gravity: Hertz-Mindlin with restitution 0.3, friction 0.5, rolling friction 0.1
with the EPSD rolling model set to LAMMPS' ``rolling sds 1e3 50 0.1`` (a linear rolling spring
k and dashpot gamma on the rolling displacement R* theta, i.e. k_r = k R*^2 and C_r = gamma R*^2,
capped at mu_r R* |F_n|), dt = 1e-5 s; SETTLE steps untimed, then MEASURE steps timed.

Usage: python -m benchmarks.bed [--threads N] [--settle S] [--measure M] [--sites-xy K]
Prints one JSON line: engine, threads, particles, steps, seconds, particle_steps_per_s,
contacts_per_particle (plus compile_seconds, peak RSS and engine bytes per particle).
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time

import numpy as np

SPACING = 2.05e-3
RADIUS = 1e-3
K_ROLL, GAMMA_ROLL, MU_ROLL = 1e3, 50.0, 0.1


def lattice(sites_xy: int) -> np.ndarray:
    """Simple-cubic lattice sites: k * 2.05 mm in x, y (k < sites_xy) and z in [1.1, 45] mm."""
    k = np.arange(sites_xy) * SPACING
    kz = np.arange(1, 200) * SPACING
    kz = kz[(kz >= 1.1e-3) & (kz <= 45e-3 + 1e-12)]
    x, y, z = np.meshgrid(k, k, kz, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def build(sites_xy: int = 30, seed: int = 12345):
    """The benchmark Simulation (not yet run)."""
    from screwdoe.solver import Interaction, Material, Simulation

    bead = Material("bead", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    floor = Material("floor", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    r_pair = RADIUS / 2.0  # R* of two beads
    r_wall = RADIUS  # R* of a bead on the floor

    def inter(r_eff):
        return Interaction(
            restitution=0.3,
            friction=0.5,
            rolling_friction=MU_ROLL,
            rolling_stiffness=K_ROLL * r_eff**2,
            rolling_damping=GAMMA_ROLL * r_eff**2,
        )

    period = sites_xy * SPACING
    sim = Simulation(
        [bead, floor],
        {("bead", "bead"): inter(r_pair), ("bead", "floor"): inter(r_wall)},
        gravity=(0.0, 0.0, -9.81),
        dt=1e-5,
        periodic={"x": (0.0, period), "y": (0.0, period)},
        rolling_model="epsd",
    )
    pos = lattice(sites_xy)
    rng = np.random.default_rng(seed)
    vel = rng.normal(0.0, 0.1, pos.shape)
    vel -= vel.mean(axis=0)
    sim.add_particles(pos, RADIUS, "bead", velocities=vel)
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "floor")
    return sim


def engine_bytes(sim) -> int:
    """Bytes the engine's per-particle, neighbour and history arrays touch.

    The per-thread force and torque buffers (T, n, 3) count once per particle: thread t only
    ever writes rows of its own chunk, the other rows stay untouched, non-resident pages.
    """
    total = 0
    for name, value in vars(sim).items():
        if name == "_bufs":
            arrays = [v for v in value if isinstance(v, np.ndarray)]
            total += sum(a.nbytes // a.shape[0] for a in arrays[:2])
            total += sum(a.nbytes for a in arrays[2:])
        elif name in ("_meshes", "_flux"):  # components: mesh walls, flux planes
            total += sum(_nbytes(v) for v in vars(value).values())
        else:
            total += _nbytes(value)
    return total


def _nbytes(value) -> int:
    """Bytes of the arrays in ``value``: an array or a (named, nested) tuple of them."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, tuple):
        return sum(_nbytes(v) for v in value)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.bed", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--threads", type=int, default=1, help="numba threads (default 1)")
    parser.add_argument("--settle", type=int, default=20000, help="untimed steps (default 20000)")
    parser.add_argument("--measure", type=int, default=5000, help="timed steps (default 5000)")
    parser.add_argument("--sites-xy", type=int, default=30, help="lattice sites along x and y (30)")
    args = parser.parse_args(argv)
    import warnings

    import numba

    from screwdoe.solver._simulation import COMPILE_SECONDS

    numba.set_num_threads(args.threads)
    warnings.simplefilter("ignore", RuntimeWarning)  # the 1 % overlap notice while the bed lands
    warm = build(3)  # compile or load the kernels first, so RSS growth is the engine's data
    warm.run(10 * warm.dt)
    del warm
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    sim = build(args.sites_xy)
    t0 = time.perf_counter()
    report = sim.run(args.settle * sim.dt)
    settle_seconds = time.perf_counter() - t0
    cpu0 = time.process_time()
    report = sim.run(args.measure * sim.dt)
    cpu = time.process_time() - cpu0
    n = sim.n_particles
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    out = {
        "engine": "screwdoe",
        "threads": args.threads,
        "particles": n,
        "steps": report.steps,
        "seconds": report.wall_seconds,
        "particle_steps_per_s": n * report.steps / report.wall_seconds,
        "contacts_per_particle": sim.contacts_per_particle,
        "cpu_seconds": cpu,
        "load_average": float(open("/proc/loadavg").read().split()[0]),
        "settle_steps": args.settle,
        "settle_seconds": settle_seconds,
        "compile_seconds": sum(COMPILE_SECONDS.values()),
        "rebuilds_timed": report.rebuilds,
        "peak_rss_bytes": rss,
        "rss_growth_per_particle": (rss - rss0) / n,
        "engine_bytes_per_particle": engine_bytes(sim) / n,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

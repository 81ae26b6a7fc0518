"""Mesh-floor throughput benchmark: the dense bed of benchmarks.bed on a triangle-mesh floor.

The same 18,900-sphere bed (benchmarks.bed: periodic x/y, Hertz-Mindlin with EPSD rolling,
dt 1e-5 s) settles on a floor made of a flat triangle mesh (32 x 34 squares, 2,176 triangles,
spanning the x period and one cell beyond the box in y) instead of the analytic plane; the plane
version runs in the same process, one after the other, with the same settle and timed steps.

Usage: python -m benchmarks.mesh [--threads N] [--settle S] [--measure M] [--sites-xy K]
Prints one JSON line per floor (``"floor": "plane"`` / ``"mesh"``) and a last line with the
mesh/plane throughput ratio.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from benchmarks import bed


def floor_mesh(period: float, cells: int = 32):
    """Flat floor z = 0: x in [0, period] (cells squares), y one cell beyond [0, period]."""
    h = period / cells
    x = np.linspace(0.0, period, cells + 1)
    y = np.linspace(-h, period + h, cells + 3)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    ny = len(y)
    faces = []
    for i in range(cells):
        for j in range(ny - 1):
            a, b = i * ny + j, (i + 1) * ny + j
            faces += [[a, b, b + 1], [a, b + 1, a + 1]]
    return v, np.array(faces, dtype=np.int64)


def build(sites_xy: int, floor: str, seed: int = 12345):
    """The bed of benchmarks.bed.build with a plane or a mesh floor (not yet run)."""
    from screwdoe.solver import Interaction, Material, Simulation

    bead = Material("bead", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    ground = Material("floor", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)

    def inter(r_eff):
        return Interaction(
            restitution=0.3,
            friction=0.5,
            rolling_friction=bed.MU_ROLL,
            rolling_stiffness=bed.K_ROLL * r_eff**2,
            rolling_damping=bed.GAMMA_ROLL * r_eff**2,
        )

    period = sites_xy * bed.SPACING
    sim = Simulation(
        [bead, ground],
        {("bead", "bead"): inter(bed.RADIUS / 2.0), ("bead", "floor"): inter(bed.RADIUS)},
        gravity=(0.0, 0.0, -9.81),
        dt=1e-5,
        periodic={"x": (0.0, period), "y": (0.0, period)},
        rolling_model="epsd",
    )
    pos = bed.lattice(sites_xy)
    rng = np.random.default_rng(seed)
    vel = rng.normal(0.0, 0.1, pos.shape)
    vel -= vel.mean(axis=0)
    sim.add_particles(pos, bed.RADIUS, "bead", velocities=vel)
    if floor == "mesh":
        sim.add_mesh(floor_mesh(period), "floor", name="floor")
    else:
        sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "floor", name="floor")
    return sim


def measure(sites_xy, floor, settle, steps):
    sim = build(sites_xy, floor)
    t0 = time.perf_counter()
    sim.run(settle * sim.dt)
    settle_seconds = time.perf_counter() - t0
    report = sim.run(steps * sim.dt)
    n = sim.n_particles
    return {
        "engine": "screwdoe",
        "floor": floor,
        "threads": report.threads,
        "particles": n,
        "steps": report.steps,
        "seconds": report.wall_seconds,
        "particle_steps_per_s": n * report.steps / report.wall_seconds,
        "contacts_per_particle": sim.contacts_per_particle,
        "wall_contacts": sim.wall_contact_count,
        "settle_steps": settle,
        "settle_seconds": settle_seconds,
        "floor_force_z": float(sim.wall_force(sim.walls[-1])[2]),
        "bed_weight": float(sim.masses.sum() * 9.81),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.mesh", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--threads", type=int, default=1, help="numba threads (default 1)")
    parser.add_argument("--settle", type=int, default=20000, help="untimed steps (default 20000)")
    parser.add_argument("--measure", type=int, default=5000, help="timed steps (default 5000)")
    parser.add_argument("--sites-xy", type=int, default=30, help="lattice sites along x and y (30)")
    args = parser.parse_args(argv)
    import warnings

    import numba

    numba.set_num_threads(args.threads)
    warnings.simplefilter("ignore", RuntimeWarning)  # the 1 % overlap notice while the bed lands
    for floor in ("plane", "mesh"):  # compile / load both variants before timing
        warm = build(3, floor)
        warm.run(10 * warm.dt)
    rows = []
    for floor in ("plane", "mesh"):
        rows.append(measure(args.sites_xy, floor, args.settle, args.measure))
        print(json.dumps(rows[-1]), flush=True)
    ratio = rows[1]["particle_steps_per_s"] / rows[0]["particle_steps_per_s"]
    print(json.dumps({"mesh_over_plane_throughput": ratio}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

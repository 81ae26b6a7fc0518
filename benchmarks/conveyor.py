"""Conveyor benchmark: wall time of one design point, and quick vs a stiffer, finer-step variant.

``python -m benchmarks.conveyor`` runs the ``quick`` budget case -- the seed 004 screw (D 77.5 mm,
d 27.5 mm, pitch 82.5 mm, clearance 6 mm, 1000 mm, alumina abrasive) at 200 rpm, full mode,
``quick`` fidelity -- on one numba thread and prints one JSON line: wall time (total, engine,
compile/cache load, setup), steps, particles, mass flow and power with their errors.

``python -m benchmarks.conveyor --truncation`` runs the preset as it is (full mode: at most
``max_pitches`` pitches simulated, torque and power scaled to the length) and the same preset
over the whole length, and prints both and their difference in standard errors.

``python -m benchmarks.conveyor --stiffness`` runs one case twice with the particles of
``--fidelity``: that preset's stiffness and time step, and the paper preset's stiffness (Lommen:
shear modulus 1e8 Pa) and time step (10 % of the Rayleigh time), and prints both results and
their difference in standard errors.

Options: ``--length``, ``--speed-rpm``, ``--mode``, ``--fidelity``, ``--threads``, ``--seed``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
import warnings


def _case(args):
    from screwdoe.geometry import ScrewConveyor

    return ScrewConveyor(
        screw_diameter=0.0775,
        shaft_diameter=0.0275,
        pitch=0.0825,
        clearance=0.006,
        length=args.length,
        inclination_deg=0.0,
    )


def _run(conveyor, fidelity, args, **extra):
    from screwdoe.solver import materials, simulate_conveyor

    t0 = time.perf_counter()
    c0 = time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = simulate_conveyor(
            conveyor,
            materials.get("alumina-abrasive"),
            speed_rpm=args.speed_rpm,
            mode=args.mode,
            fidelity=fidelity,
            seed=args.seed,
            **extra,
        )
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    d = res.details
    return {
        "fidelity": res.fidelity,
        "mode": res.mode,
        "length_m": conveyor.length,
        "speed_rpm": args.speed_rpm,
        "threads": res.parameters["threads"],
        "wall_seconds": wall,
        "cpu_seconds": cpu,
        "engine_seconds": d["engine_wall_seconds"],
        "compile_seconds": d["compile_seconds"],
        "steps": d["steps"],
        "particles": res.n_particles,
        "particle_radius_m": max(res.parameters["radii"].values()),
        "youngs_modulus": res.parameters["youngs_modulus"],
        "dt": res.parameters["dt"],
        "revolutions": d["revolutions_run"],
        "steady": res.steady,
        "mass_flow": res.mass_flow,
        "mass_flow_stderr": res.mass_flow_stderr,
        "mass_flow_tph": res.mass_flow_tph,
        "volumetric_efficiency": res.volumetric_efficiency,
        "power": res.power,
        "power_stderr": res.power_stderr,
        "shear_intensity": res.shear_intensity,
        "shear_intensity_stderr": res.shear_intensity_stderr,
        "simulated_length_m": res.parameters["simulated_length"],
        "fill_fraction": res.fill_fraction,
        "max_overlap_ratio": d["max_overlap_ratio"],
        "warnings": sorted({str(w.message).split(":")[0] for w in caught}),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=float, default=1.0, help="conveyor length, m (1.0)")
    parser.add_argument("--speed-rpm", type=float, default=200.0)
    parser.add_argument("--mode", default="full", choices=("periodic", "full"))
    parser.add_argument("--fidelity", default="quick")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fill", type=float, default=None, help="fill level (periodic: 0.5)")
    parser.add_argument("--stiffness", action="store_true", help="quick vs paper stiffness")
    parser.add_argument(
        "--truncation", action="store_true", help="the preset vs the same preset at full length"
    )
    args = parser.parse_args(argv)

    import numba

    numba.set_num_threads(args.threads)
    conveyor = _case(args)
    extra = {}
    if args.fill is not None or args.mode == "periodic":
        extra["fill_level"] = 0.5 if args.fill is None else args.fill
    if not (args.stiffness or args.truncation):
        print(json.dumps(_run(conveyor, args.fidelity, args, **extra)))
        return 0
    from screwdoe.solver import _fidelity

    quick = _fidelity.get(args.fidelity)
    paper = _fidelity.get("paper")
    if args.stiffness:
        label = "paper_stiffness"
        other = dataclasses.replace(
            quick,
            name=f"{args.fidelity}-paper-stiffness",
            overlap_ratio=paper.overlap_ratio,
            shear_modulus=paper.shear_modulus,
            rayleigh_fraction=paper.rayleigh_fraction,
        )
    else:
        label = "full_length"
        other = dataclasses.replace(quick, name=f"{args.fidelity}-full-length", max_pitches=None)
    a = _run(conveyor, quick, args, **extra)
    b = _run(conveyor, other, args, **extra)
    out = {args.fidelity: a, label: b}
    for key in ("mass_flow", "power", "shear_intensity"):
        err = math.hypot(a[f"{key}_stderr"], b[f"{key}_stderr"])
        out[f"{key}_relative_difference"] = (a[key] - b[key]) / b[key]
        out[f"{key}_difference_in_stderr"] = (a[key] - b[key]) / err if err > 0 else None
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

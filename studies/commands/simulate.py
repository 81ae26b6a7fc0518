"""`screwdoe simulate`: one screw-conveyor design point through the DEM solver, as a table."""

from __future__ import annotations

import argparse
import json
import logging
import sys

from screwdoe.studies._units import parse_length, parse_number

NAME = "simulate"
HELP = "simulate one screw conveyor operating point (DEM) and print mass flow, power and wear"

log = logging.getLogger(__name__)

# kept equal to the solver's choices by a test (no heavy import here)
_MODES = ("periodic", "full")
_FIDELITIES = ("smoke", "quick", "fine", "paper")
_HOUSINGS = ("tube", "u-trough")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe simulate`; lengths need a unit: m, mm, cm or um."""
    length = "length with its unit, e.g. 80mm or 0.08m"
    parser.add_argument("--material", required=True, help="library material, e.g. limestone-powder")
    parser.add_argument(
        "--batch-time-min", default=None, metavar="MIN", help="concrete: batch time in minutes"
    )
    parser.add_argument("--screw-diameter", required=True, metavar="LEN", help=f"D: {length}")
    parser.add_argument("--shaft-diameter", required=True, metavar="LEN", help=f"d: {length}")
    parser.add_argument("--pitch", required=True, metavar="LEN", help=length)
    parser.add_argument("--clearance", required=True, metavar="LEN", help=f"radial gap: {length}")
    parser.add_argument(
        "--length",
        default=None,
        metavar="LEN",
        help="conveyor length (required for --mode full; periodic default: pitches x pitch)",
    )
    parser.add_argument(
        "--flight-thickness", default="2mm", metavar="LEN", help="axial flight thickness (2mm)"
    )
    parser.add_argument("--housing", default="tube", choices=_HOUSINGS, help="housing (tube)")
    parser.add_argument("--inclination-deg", default="0", metavar="DEG", help="inclination (0)")
    parser.add_argument("--speed-rpm", required=True, metavar="RPM", help="screw speed, rev/min")
    parser.add_argument(
        "--fill",
        default=None,
        metavar="F",
        help="fill level in (0, 1] of the free volume (periodic: required; full: initial, 0.45)",
    )
    parser.add_argument(
        "--feed-rate", default=None, metavar="KG_S", help="full mode: feed rate (default flooded)"
    )
    parser.add_argument(
        "--inlet", default=None, choices=("hopper", "flooded", "fed"),
        help="full mode: hopper column over the inlet, flooded inlet pitch, or fed at --feed-rate "
        "(default: fed with --feed-rate, else flooded)",
    )  # fmt: skip
    parser.add_argument(
        "--hopper-head", default=None, metavar="LEN",
        help=f"inlet hopper: head above the housing, {length} (default 2 housing diameters)",
    )  # fmt: skip
    parser.add_argument("--mode", default="periodic", choices=_MODES, help="periodic or full")
    parser.add_argument("--fidelity", default="quick", choices=_FIDELITIES, help="preset (quick)")
    parser.add_argument("--seed", default="0", metavar="N", help="packing seed (0)")
    parser.add_argument(
        "--duration", default=None, metavar="S", help="measured simulated time, s (default: steady)"
    )
    parser.add_argument("--pitches", default="2", metavar="N", help="periodic: pitches (2)")
    parser.add_argument("--json", action="store_true", help="print the full result as JSON")
    parser.add_argument(
        "--vtk", default=None, metavar="DIR", help="write VTK files, time series and result here"
    )
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )


def _integer(text: str, field: str) -> int:
    value = parse_number(text, field=field)
    if value != int(value):
        raise ValueError(f"{field} must be an integer, got {text!r}")
    return int(value)


def _inputs(args):
    from screwdoe.geometry import ScrewConveyor

    pitch = parse_length(args.pitch, field="pitch", require_unit=True)
    pitches = _integer(args.pitches, "pitches")
    if args.length is None:
        if args.mode == "full":
            raise ValueError("length must be given (--length) for mode 'full', got none")
        length = pitches * pitch
    else:
        length = parse_length(args.length, field="length", require_unit=True)
    conveyor = ScrewConveyor(
        screw_diameter=parse_length(args.screw_diameter, field="screw_diameter", require_unit=True),
        shaft_diameter=parse_length(args.shaft_diameter, field="shaft_diameter", require_unit=True),
        pitch=pitch,
        clearance=parse_length(args.clearance, field="clearance", require_unit=True),
        length=length,
        flight_thickness=parse_length(
            args.flight_thickness, field="flight_thickness", require_unit=True
        ),
        housing=args.housing,
        inclination_deg=parse_number(args.inclination_deg, field="inclination_deg"),
    )
    options = {
        "speed_rpm": parse_number(args.speed_rpm, field="speed_rpm"),
        "mode": args.mode,
        "fidelity": args.fidelity,
        "seed": _integer(args.seed, "seed"),
        "pitches": pitches,
    }
    if args.fill is not None:
        options["fill_level"] = parse_number(args.fill, field="fill")
    if args.feed_rate is not None:
        options["feed_rate"] = parse_number(args.feed_rate, field="feed_rate")
    if args.duration is not None:
        options["duration"] = parse_number(args.duration, field="duration")
    if args.inlet is not None:
        options["inlet"] = args.inlet
    if args.hopper_head is not None:
        if args.inlet != "hopper":
            raise ValueError(
                f"hopper_head applies only to --inlet hopper, got inlet {args.inlet or 'default'!r}"
            )
        from screwdoe.geometry import Hopper

        head = parse_length(args.hopper_head, field="hopper_head", require_unit=True)
        options["hopper"] = Hopper(head=head, ledge=None)
    return conveyor, options


def _material(args):
    from screwdoe.solver import materials

    if args.batch_time_min is not None:
        if args.material != "concrete":
            raise ValueError(
                f"batch_time_min applies only to material 'concrete', got {args.material!r}"
            )
        return materials.concrete(batch_time_min=parse_number(args.batch_time_min,
                                                              field="batch_time_min"))  # fmt: skip
    return materials.get(args.material)


def _pm(value, error, fmt):
    if error is None or error != error:  # NaN
        return f"{value:{fmt}}"
    return f"{value:{fmt}} +- {error:{fmt}}"


def _inlet_rows(details) -> list[str]:
    """A full-mode run's inlet line (the hopper's head, ledge and column mass)."""
    inlet = details.get("inlet")
    if inlet is None:
        return []
    if details.get("hopper") is None:
        return [f"  inlet                 {inlet}"]
    hop = details["hopper"]
    return [
        f"  inlet                 hopper, head {1e3 * (hop['top'] - hop['base']):.4g} mm, ledge "
        f"{1e3 * hop['ledge']:.3g} mm, column {details['hopper_column_mass']:.4g} of "
        f"{details['hopper_column_target_mass']:.4g} kg at bulk density"
    ]


def format_result(result) -> str:
    """Readable table of a `screwdoe.solver.ConveyorResult`."""
    p = result.parameters
    d = result.details
    radii = ", ".join(f"{1e3 * r:.3g}" for r in p["radii"].values())
    eff = _pm(result.volumetric_efficiency, result.volumetric_efficiency_stderr, ".4f")
    spec = _pm(result.specific_energy, result.specific_energy_stderr, ".5g")
    shear = _pm(result.shear_intensity, result.shear_intensity_stderr, ".5g")
    tph = _pm(result.mass_flow_tph, 3.6 * result.mass_flow_stderr, ".5g")
    rows = [
        f"screw conveyor, mode {result.mode}, fidelity {result.fidelity}, seed {result.seed}",
        f"  mass flow             {_pm(result.mass_flow, result.mass_flow_stderr, '.5g')} kg/s",
        f"                        {tph} t/h",
        f"  volumetric efficiency {eff}  (theoretical capacity "
        f"{d['theoretical_capacity']:.5g} kg/s at fill 1)",
        f"  drive torque          {_pm(result.torque, result.torque_stderr, '.5g')} N m",
        f"  drive power           {_pm(result.power, result.power_stderr, '.5g')} W",
        f"  DIN 15262 power       {_din(result)}",
        f"  specific energy       {spec} J/kg",
        f"  shear intensity       {shear} W/m2 (flight)",
        f"  wear rate (Archard)   {_pm(result.wear_rate, result.wear_rate_stderr, '.4g')} m3/s",
        f"  fill fraction         {result.fill_fraction:.4f}",
        *_inlet_rows(d),
        f"  bed axial speed       "
        f"{_pm(d['axial_speed_ratio'], d['axial_speed_ratio_stderr'], '.3f')} of p n",
        f"  bed co-rotation       "
        f"{_pm(d['corotation'], d['corotation_stderr'], '.3f')} of the screw's rotation",
        f"  steady                {'yes' if result.steady else 'NO'} (window "
        f"{d['n_batches']} of {d['revolutions_run']} revolutions)",
        f"  particles             {result.n_particles} (radius {radii} mm, scale "
        f"{p['scale']:.3g}, E {p['youngs_modulus']:.3g} Pa, dt {p['dt']:.3g} s)",
        f"  simulated time        {result.simulated_time:.4g} s",
        f"  wall time             {result.wall_time:.4g} s",
        *_torque_by_surface(result),
    ]  # fmt: skip
    return "\n".join(rows)


def _din(result) -> str:
    """The standard's estimate and the DEM power's ratio to its material terms."""
    if result.power_standard != result.power_standard:  # NaN: no flow, no estimate
        return "no estimate (no mass flow)"
    return (
        f"{_pm(result.power_standard, result.power_standard_stderr, '.5g')} W "
        f"(DEM / material terms {result.power_standard_ratio:.3g})"
    )


def _torque_by_surface(result) -> list[str]:
    """One row per screw surface class: its share of the simulated section's torque."""
    table = result.wall_regions
    if table is None or not len(table):
        return []
    by_surface = table.groupby("surface", sort=False)[["torque", "shear_power", "area"]].sum()
    total = by_surface["torque"].sum()
    rows = ["  screw torque by surface (simulated section):"]
    for surface, row in by_surface.iterrows():
        share = row["torque"] / total if total else float("nan")
        rows.append(
            f"    {surface.replace('_', ' '):<18}{row['torque']:.4g} N m ({share:.0%}), "
            f"shear {row['shear_power'] / row['area']:.4g} W/m2"
        )
    return rows


def run(args: argparse.Namespace) -> int:
    """Check, simulate and print; ValueError on bad input (exit status 2 via the CLI).

    The inputs are checked as a study checks its points (`studies._checks.check_simulation`)
    before anything runs; the simulation's warnings (not steady, fill shortfall, ...) are
    logged as one line each instead of Python's two-line warning output.
    """
    import warnings

    from screwdoe.studies._checks import check_simulation
    from screwdoe.studies._paths import output_directory

    conveyor, options = _inputs(args)
    material = _material(args)
    if args.vtk is not None:
        output_directory(args.vtk, option="--vtk")
    check_simulation(
        conveyor,
        material,
        options,
        mode=options["mode"],
        fidelity=options["fidelity"],
        seed=options["seed"],
        pitches=options["pitches"],
    )
    from screwdoe.solver import simulate_conveyor

    progress = sys.stderr.isatty() if args.progress is None else args.progress
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_conveyor(
            conveyor, material, output_dir=args.vtk, progress=progress, **options
        )
    for message in dict.fromkeys(" ".join(str(w.message).split()) for w in caught):
        log.warning("%s", message)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_result(result))
    if args.vtk is not None:
        log.info("wrote VTK files, time series and result.json to %s", args.vtk)
    return 0

"""`screwdoe geometry`: build a screw conveyor, write its meshes and summary, print the summary."""

from __future__ import annotations

import argparse
import logging

from screwdoe.studies._paths import output_directory
from screwdoe.studies._units import parse_length, parse_number

NAME = "geometry"
HELP = "build the parametric screw conveyor, write STL meshes and a JSON summary, print it"

log = logging.getLogger(__name__)

_HOUSINGS = ("tube", "u-trough")  # kept equal to geometry.HOUSINGS by a test (no heavy import)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `screwdoe geometry`; lengths need a unit: m, mm, cm or um."""
    length = "length with its unit, e.g. 80mm or 0.08m"
    parser.add_argument("--screw-diameter", required=True, metavar="LEN", help=f"D: {length}")
    parser.add_argument("--shaft-diameter", required=True, metavar="LEN", help=f"d: {length}")
    parser.add_argument("--pitch", required=True, metavar="LEN", help=length)
    parser.add_argument("--clearance", required=True, metavar="LEN", help=f"radial gap: {length}")
    parser.add_argument("--length", required=True, metavar="LEN", help=f"conveyor {length}")
    parser.add_argument(
        "--flight-thickness", default="2mm", metavar="LEN", help="axial flight thickness (2mm)"
    )
    parser.add_argument("--housing", default="tube", choices=_HOUSINGS, help="housing (tube)")
    parser.add_argument(
        "--trough-side-height",
        default=None,
        metavar="LEN",
        help="u-trough side height above the axis (default: the housing radius)",
    )
    parser.add_argument("--inclination-deg", default="0", metavar="DEG", help="inclination (0)")
    parser.add_argument("--speed-rpm", required=True, metavar="RPM", help="screw speed, rev/min")
    parser.add_argument("--bulk-density", required=True, metavar="KG_M3", help="bulk density")
    parser.add_argument("--fill", default="1.0", help="filling degree in (0, 1] (1.0)")
    parser.add_argument(
        "--inclination-factor",
        default=None,
        metavar="C",
        help="capacity factor C in (0, 1] (default: from the inclination table)",
    )
    parser.add_argument(
        "--mesh-tolerance",
        default=None,
        metavar="FRAC",
        help="max mesh deviation as a fraction of D (default 0.005)",
    )
    parser.add_argument(
        "--hopper-head",
        default=None,
        metavar="LEN",
        help="add a rectangular feed hopper over the inlet, its walls LEN above the housing: "
        "writes hopper.stl and cuts the housing open under it",
    )
    parser.add_argument(
        "--hopper-length", default=None, metavar="LEN", help="hopper opening along the axis "
        "(default: one pitch)",
    )  # fmt: skip
    parser.add_argument(
        "--hopper-width", default=None, metavar="LEN", help="hopper opening across the axis "
        "(default: the housing's inner diameter)",
    )  # fmt: skip
    parser.add_argument(
        "--hopper-ledge", default=None, metavar="LEN", help="tube: ledge between each opening "
        "edge and its side wall (default 0)",
    )  # fmt: skip
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")


_HOPPER_OPTIONS = ("length", "width", "ledge")


def _hopper_from(args, conveyor):
    """The `screwdoe.geometry.Hopper` the options ask for (None without --hopper-head), checked on
    `conveyor` so that nothing is written for a hopper that does not fit."""
    from screwdoe.geometry import Hopper

    given = {k: getattr(args, f"hopper_{k}") for k in _HOPPER_OPTIONS}
    if args.hopper_head is None:
        extra = [f"--hopper-{k}" for k, v in given.items() if v is not None]
        if extra:
            raise ValueError(f"{extra[0]} needs --hopper-head (the hopper's head), got no head")
        return None
    lengths = {
        k: parse_length(v, field=f"hopper_{k}", require_unit=True)
        for k, v in given.items()
        if v is not None
    }
    head = parse_length(args.hopper_head, field="hopper_head", require_unit=True)
    hopper = Hopper(head=head, **lengths)
    hopper.resolved(conveyor)
    return hopper


def hopper_lines(hopper) -> list[str]:
    """Summary lines of a `screwdoe.geometry.ResolvedHopper`."""
    mm = 1e3
    return [
        "feed hopper",
        f"  opening                 {hopper.start * mm:10.2f} to {hopper.end * mm:.2f} mm "
        f"along the axis, {hopper.width * mm:.2f} mm wide",
        f"  walls                   {hopper.base * mm:10.2f} to {hopper.top * mm:.2f} mm "
        "above the axis",
        f"  ledge                   {hopper.ledge * mm:10.2f} mm",
        f"  column volume           {hopper.column_volume() * 1e6:10.2f} cm3",
    ]


def _conveyor_from(args):
    from screwdoe.geometry import ScrewConveyor

    options = {}
    if args.trough_side_height is not None:
        options["trough_side_height"] = parse_length(
            args.trough_side_height, field="trough_side_height", require_unit=True
        )
    if args.mesh_tolerance is not None:
        options["mesh_tolerance"] = parse_number(args.mesh_tolerance, field="mesh_tolerance")
    return ScrewConveyor(
        screw_diameter=parse_length(args.screw_diameter, field="screw_diameter", require_unit=True),
        shaft_diameter=parse_length(args.shaft_diameter, field="shaft_diameter", require_unit=True),
        pitch=parse_length(args.pitch, field="pitch", require_unit=True),
        clearance=parse_length(args.clearance, field="clearance", require_unit=True),
        length=parse_length(args.length, field="length", require_unit=True),
        flight_thickness=parse_length(
            args.flight_thickness, field="flight_thickness", require_unit=True
        ),
        housing=args.housing,
        inclination_deg=parse_number(args.inclination_deg, field="inclination_deg"),
        **options,
    )


def format_summary(summary, files) -> str:
    """Readable text of a `screwdoe.geometry.GeometrySummary` and the files written."""
    p = summary.parameters
    mm = 1e3
    lines = [
        "screw conveyor",
        f"  screw diameter D        {p['screw_diameter'] * mm:10.2f} mm",
        f"  shaft diameter d        {p['shaft_diameter'] * mm:10.2f} mm",
        f"  pitch                   {p['pitch'] * mm:10.2f} mm",
        f"  flight thickness        {p['flight_thickness'] * mm:10.2f} mm (axial)",
        f"  clearance               {p['clearance'] * mm:10.2f} mm",
        f"  length                  {p['length'] * mm:10.2f} mm ({summary.turns:.3f} turns)",
        f"  housing                 {p['housing']:>10s}"
        + (
            f", sides {summary.side_height * mm:.2f} mm above the axis"
            if summary.side_height
            else ""
        ),
        f"  inclination             {p['inclination_deg']:10.2f} deg",
        "areas and volumes",
        f"  housing inner diameter  {summary.housing_inner_diameter * mm:10.2f} mm",
        f"  swept area              {summary.swept_area * 1e4:10.3f} cm2  pi/4 (D^2 - d^2)",
        f"  housing cross-section   {summary.housing_cross_section_area * 1e4:10.3f} cm2",
        f"  free cross-section      {summary.free_cross_section_area * 1e4:10.3f} cm2",
        f"  free volume per pitch   {summary.volume_per_pitch * 1e6:10.2f} cm3",
        f"  flight volume           {summary.flight_volume * 1e6:10.2f} cm3 "
        f"(mesh {summary.flight_volume_mesh * 1e6:.2f})",
        f"  flight surface area     {summary.flight_area * 1e4:10.2f} cm2 "
        f"(mesh {summary.flight_area_mesh * 1e4:.2f})",
        f"  shaft volume            {summary.shaft_volume * 1e6:10.2f} cm3 "
        f"(mesh {summary.shaft_volume_mesh * 1e6:.2f})",
        f"  mesh deviation bound    {summary.max_mesh_deviation * mm:10.3f} mm "
        f"({summary.segments_per_turn} segments per turn)",
    ]
    cap = summary.capacity
    if cap:
        lines += [
            "theoretical capacity  Q = swept area * pitch * n * rho_bulk * fill * C",
            f"  speed                   {cap['speed_rpm']:10.2f} rpm",
            f"  bulk density            {cap['bulk_density']:10.1f} kg/m3",
            f"  fill                    {cap['fill']:10.3f}",
            f"  inclination factor C    {cap['inclination_factor']:10.3f}",
            f"  capacity                {cap['theoretical_capacity']:10.4f} kg/s",
            f"                          {cap['theoretical_capacity_tph']:10.4f} t/h",
        ]
    lines.append("files")
    lines += [f"  {part:<8s} {path}" for part, path in files.items()]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Build, export and print; ValueError on bad input (exit status 2 via the CLI)."""
    output_directory(args.out, option="--out")
    conveyor = _conveyor_from(args)
    speed = parse_number(args.speed_rpm, field="speed_rpm")
    density = parse_number(args.bulk_density, field="bulk_density")
    fill = parse_number(args.fill, field="fill")
    factor = None
    if args.inclination_factor is not None:
        factor = parse_number(args.inclination_factor, field="inclination_factor")
    # check the operating point and the hopper before any file is written
    conveyor.theoretical_capacity(speed, density, fill, factor)
    hopper = _hopper_from(args, conveyor)
    log.info("meshing with %s", conveyor.mesh_resolution)
    exported = conveyor.export(
        args.out, speed_rpm=speed, bulk_density=density, fill=fill, inclination_factor=factor,
        hopper=hopper,
    )  # fmt: skip
    log.info("wrote %d files to %s", len(exported.files), exported.directory)
    text = format_summary(exported.summary, exported.files)
    if hopper is not None:
        text += "\n" + "\n".join(hopper_lines(hopper.resolved(conveyor)))
    print(text)
    return 0

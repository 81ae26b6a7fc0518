"""Checks of one simulation's inputs before it runs, shared by `screwdoe simulate` and the planner.

A study checks every design point with these before its first simulation, and `simulate`
checks its one point, so that bad input ends with one message (field, rule, value) instead of a
run of failures. The rules are the solver's own input checks (`screwdoe.solver.simulate_conveyor`
validates the same way when it starts) plus one plausibility rule of the scenario:

- the clearance must be smaller than the flight height (R - r, the radial depth of the flight).
  A wider gap is a housing whose annulus around the flight is deeper than the channel the flight
  conveys in: the screw then stirs a drum of material rather than conveying it, which is not
  the machine the scenario and its reduction (mass flow per flight channel, shear intensity on
  the flight) describe. Every bundled study has a clearance of at most 0.6 of it (seed 004:
  10 mm on 17.5 mm at the smallest screw and largest shaft).
"""

from __future__ import annotations

from collections.abc import Mapping


def check_clearance(conveyor) -> None:
    """Refuse a clearance that is not smaller than the flight height.

    Parameters
    ----------
    conveyor : screwdoe.geometry.ScrewConveyor

    Raises
    ------
    ValueError
        "clearance must be < the flight height (D - d) / 2 (... m), got ..." when the radial
        gap is at least the flight's radial depth.
    """
    flight_height = conveyor.screw_radius - conveyor.shaft_radius
    if conveyor.clearance >= flight_height:
        raise ValueError(
            f"clearance must be < the flight height (D - d) / 2 ({flight_height:g} m), "
            f"got {conveyor.clearance:g}"
        )


def check_simulation(conveyor, material, operating: Mapping, *, mode: str, fidelity,
                     seed: int = 0, pitches: int = 2) -> None:  # fmt: skip
    """Everything `screwdoe.solver.simulate_conveyor` would refuse at its start, without running it.

    Parameters
    ----------
    conveyor : screwdoe.geometry.ScrewConveyor
    material : screwdoe.solver.materials.BulkMaterial or str
        The bulk material, or a library name.
    operating : mapping
        ``speed_rpm`` (rev/min) and optionally ``fill_level`` (fraction of the free volume),
        ``feed_rate`` (kg/s), ``duration`` (s), ``inlet`` and ``hopper`` (geometry.Hopper), as
        `simulate_conveyor` takes them.
    mode : {"periodic", "full"}
    fidelity : str or screwdoe.solver._fidelity.Fidelity
        Preset name, or a derived preset.
    seed : int
        Packing seed, >= 0.
    pitches : int
        Periodic mode: pitches in the section.

    Raises
    ------
    ValueError
        Naming the field, the rule and the value.
    """
    # the solver's own input checks (one set of rules, the one simulate_conveyor applies)
    from screwdoe.solver.conveyor import _check_inputs, check_inlet_inputs

    check_clearance(conveyor)
    material, speed, _, preset = _check_inputs(
        conveyor,
        material,
        operating.get("speed_rpm"),
        operating.get("fill_level"),
        mode,
        fidelity,
        seed,
        operating.get("duration"),
        operating.get("feed_rate"),
        pitches,
        None,
    )
    check_inlet_inputs(
        conveyor, material, speed, preset, mode, operating.get("feed_rate"),
        operating.get("inlet"), operating.get("hopper"),
    )  # fmt: skip

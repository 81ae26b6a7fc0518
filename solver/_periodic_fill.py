"""The initial bed of a periodic screw section (``simulate_conveyor(mode="periodic")``).

``fill_level`` f asks for the mass ``f * V_free * rho_bulk`` (the material's bulk density). Two
procedures put it in:

``"pour"`` (default)
    A pour with the material's own friction while the screw stands still, as the pour test
    (tests/solver/test_limestone_calibration.py) builds the bed whose bulk density the material
    is checked against: clouds of parcels on random free lattice sites
    (solver._conveyor_fill.place) are released downwards at ``release_speed``, one each time
    the previous one has crossed the housing, at the pour test's deposition rate ``POUR_RATE``
    per unit area of the bed's surface (its width at the level the bed has reached,
    :func:`surface_width`). When no free site is left the bed settles for the preset's
    ``settle_time`` and the pour resumes, at most ``fill_rounds`` times; then (or once the mass
    is in) one more ``settle_time``, and the screw starts.
``"frictionless"``
    A frictionless settle: the bed is placed bottom-up on the loose lattice and
    settled without sliding and rolling friction (cohesion and restitution kept) in up to
    ``fill_rounds`` rounds, the screw turning, and the material's friction returns for one more
    ``settle_time``. A frictionless bed packs denser than a poured one and takes more mass into
    a narrow channel (seed 002 at fill 0.95: 19-29 N m against 3.2 N m for a bed settled with
    friction, docs/validation.md). Kept as the second set-up of the set-up independence check.

Either way the bed is measured at the start of measurement (:mod:`screwdoe.solver._bed_packing`: the
solid fraction in the free space at least one parcel radius from every wall and one diameter
below the bed's top), and a RuntimeWarning says so when the mass asked did not fit (the fill
reached is in the result) or when the bed's bulk density is more than ``DENSITY_TOLERANCE`` from
the material's measured bulk density.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from screwdoe.solver import _bed_packing

FillProcedure = Literal["pour", "frictionless"]

#: The periodic fill procedures (module docstring); the first is the default.
FILL_PROCEDURES: tuple[str, ...] = ("pour", "frictionless")

#: Deposition rate of the pour: parcels per largest-parcel diameter squared of the bed's surface
#: per time sqrt(d / g). The pour test drops 40 spheres onto 8 x 8 diameters every 0.07 s at
#: d = 6 mm: 0.625 per d2 per 2.83 sqrt(d / g). Set in these units, the pour scales with the
#: parcel (Froude), as the release speed does. The rate matters: at this rate over the whole
#: housing width (faster onto the narrower surface of a bed in a tube) a quick seed 002 bed
#: packed at a solid fraction of 0.572, at half of it 0.585.
POUR_RATE = 0.22

#: Release speed of a pour cloud: that of a free fall over this many largest-parcel diameters.
#: The pour test releases its spheres 23-33 diameters above the floor at 0.5 m/s onto a bed that
#: grows to 16 diameters (a fall of about 20); its coarse-grained copy, heights scaled with the
#: parcel, pours at the same density (docs/validation.md, "Periodic fill"), so the drop is set
#: in diameters (Froude scaling). The speed matters: clouds of 5 % of the free sites released at
#: 0.5 m/s packed a quick seed 002 bed at a solid fraction of 0.56, at 2 m/s at 0.60.
POUR_DROP_DIAMETERS = 20.0

#: Largest relative difference between the bed's bulk density at the start of measurement and
#: the material's measured bulk density before a RuntimeWarning (3 %, the band docs/validation.md
#: holds the periodic bed to).
DENSITY_TOLERANCE = 0.03

#: Fewest largest-parcel diameters across the channel depth (housing radius - shaft radius) for
#: the density check: with two across (smoke), every point one radius from the walls lies
#: between the two ordered wall layers and the measure has no bulk to read (a poured smoke bed
#: read +1 % at fill 0.5 and +4 % at fill 0.65).
DENSITY_CHECK_DIAMETERS = 3.0

#: Margins of the packing's control volume (screwdoe.solver._bed_packing), in largest-parcel radii.
WALL_MARGIN_RADII = 1.0
SURFACE_MARGIN_RADII = 2.0


@dataclass(frozen=True)
class FillRecord:
    """How the periodic bed was made and how it packs at the start of measurement.

    Attributes
    ----------
    procedure : str
        One of ``FILL_PROCEDURES``.
    fill_target, fill_reached : float
        ``fill_level`` asked and the fill the placed mass makes (mass / (V_free rho_bulk)).
    target_mass, mass : float
        kg.
    batches : int
        Pour clouds released (pour) or lattice rounds placed (frictionless).
    settle_rounds : int
        Pour: settles for want of a free site.
    fill_time : float
        Simulated time of the fill, s.
    kinetic_energy : float
        The bed's kinetic energy per unit mass at the start of measurement, J/kg.
    release_speed : float
        Pour: speed of the released clouds, m/s (NaN for frictionless).
    packing : screwdoe.solver._bed_packing.BedPacking
    bulk_density_reference : float
        The material's bulk density the packing is compared with, kg/m3.
    density_checked : bool
        Whether the density check applied (a measured bulk density, at least
        ``DENSITY_CHECK_DIAMETERS`` parcels across the channel).
    """

    procedure: str
    fill_target: float
    fill_reached: float
    target_mass: float
    mass: float
    batches: int
    settle_rounds: int
    fill_time: float
    kinetic_energy: float
    release_speed: float
    packing: _bed_packing.BedPacking
    bulk_density_reference: float
    density_checked: bool

    @property
    def density_ratio(self) -> float:
        """The bed's bulk density over the material's."""
        return self.packing.bulk_density / self.bulk_density_reference

    def details(self) -> dict:
        """Flat entries for ``ConveyorResult.details`` (the masses are there already)."""
        return {
            "fill_procedure": self.procedure,
            "fill_target": self.fill_target,
            "fill_reached": self.fill_reached,
            "fill_batches": self.batches,
            "fill_settle_rounds": self.settle_rounds,
            "fill_time": self.fill_time,
            "fill_release_speed": self.release_speed,
            "bed_kinetic_energy": self.kinetic_energy,
            **{f"bed_{k}": v for k, v in self.packing.to_dict().items()},
            "bed_density_ratio": self.density_ratio,
            "bed_density_checked": self.density_checked,
        }


def check_procedure(procedure, mode: str) -> str | None:
    """The procedure a run uses: ``procedure`` (default ``"pour"``) in periodic mode, None in
    full mode (whose bed comes from the inlet).

    Raises
    ------
    ValueError
        An unknown procedure, or one given in full mode.
    """
    if procedure is not None and procedure not in FILL_PROCEDURES:
        raise ValueError(
            f"fill_procedure must be one of {', '.join(FILL_PROCEDURES)}, got {procedure!r}"
        )
    if mode != "periodic":
        if procedure is not None:
            raise ValueError(f"fill_procedure applies only to mode 'periodic', got mode {mode!r}")
        return None
    return FILL_PROCEDURES[0] if procedure is None else procedure


def release_speed(diameter: float, gravity: float) -> float:
    """Speed of a pour cloud, m/s: a fall of ``POUR_DROP_DIAMETERS`` diameters (m) at
    ``gravity`` (m/s2)."""
    return math.sqrt(2.0 * gravity * POUR_DROP_DIAMETERS * diameter)


def cloud_size(width: float, length: float, diameter: float, interval: float,
               gravity: float) -> int:  # fmt: skip
    """Parcels in one pour cloud: ``POUR_RATE`` onto a surface ``width`` x ``length`` (m) for
    ``interval`` (s), with parcels of ``diameter`` (m), at ``gravity`` (m/s2)."""
    area = width * length / diameter**2
    return max(1, math.ceil(POUR_RATE * area * interval / math.sqrt(diameter / gravity)))


def surface_width(conveyor, fill: float) -> float:
    """Width of the free cross-section (housing minus shaft) at the level below which it holds
    ``fill`` of its area: the width of a level bed's surface at that fill, m."""
    big_r, shaft = conveyor.housing_radius, conveyor.shaft_radius
    top = big_r if conveyor.housing == "tube" else conveyor.side_height
    h = np.linspace(-big_r, top, 4001)
    width = 2.0 * np.sqrt(np.clip(big_r**2 - h**2, 0.0, None))
    if conveyor.housing != "tube":
        width = np.where(h > 0.0, 2.0 * big_r, width)
    width -= 2.0 * np.sqrt(np.clip(shaft**2 - h**2, 0.0, None))
    area = np.concatenate([[0.0], np.cumsum(0.5 * (width[1:] + width[:-1]) * np.diff(h))])
    level = min(int(np.searchsorted(area, fill * area[-1])), h.size - 1)
    return float(width[level])


def crossing_time(speed: float, height: float, gravity: float) -> float:
    """Time for a parcel released at ``speed`` (m/s) to fall ``height`` (m), s."""
    return (math.sqrt(speed**2 + 2.0 * gravity * height) - speed) / gravity


def without_friction(interactions: dict) -> dict:
    """The interaction table with sliding and rolling friction set to zero (settling)."""
    return {
        pair: dataclasses.replace(inter, friction=0.0, rolling_friction=0.0)
        for pair, inter in interactions.items()
    }


def fill(run, procedure: str) -> FillRecord:
    """Fill ``run`` (a screwdoe.solver.conveyor._ConveyorRun in periodic mode) to its
    ``fill_target_mass`` by ``procedure``, measure the bed and warn (module docstring)."""
    start = run.sim.time
    speed = math.nan
    if procedure == "pour":
        speed = release_speed(2.0 * run.r_max, float(np.linalg.norm(run.gravity)))
        batches, rounds = _pour(run, speed)
    else:
        batches, rounds = _frictionless(run), 0
    sim = run.sim
    masses, radii = sim.masses, sim.radii
    r = run.r_max
    packing = _bed_packing.measure(
        sim.positions, radii, masses / (4.0 / 3.0 * math.pi * radii**3), run.conveyor,
        angle=run._angle(), period=run.length, gravity=run.gravity,
        wall_margin=WALL_MARGIN_RADII * r, surface_margin=SURFACE_MARGIN_RADII * r,
        column=2.0 * r, seed=run.seed,
    )  # fmt: skip
    mass = float(masses.sum())
    across = (run.conveyor.housing_radius - run.conveyor.shaft_radius) / (2.0 * r)
    record = FillRecord(
        procedure=procedure,
        fill_target=run.fill,
        fill_reached=run._fill_of(mass),
        target_mass=run.fill_target_mass,
        mass=mass,
        batches=batches,
        settle_rounds=rounds,
        fill_time=sim.time - start,
        kinetic_energy=sim.kinetic_energy() / mass if mass > 0 else math.nan,
        release_speed=speed,
        packing=packing,
        bulk_density_reference=run.bulk_density,
        density_checked=run.bulk_density_source == "material" and across >= DENSITY_CHECK_DIAMETERS,
    )
    _warn(record, run)
    return record


def _whole(run, duration: float) -> float:
    """``duration`` rounded up to whole sample intervals (samples stay on revolution
    boundaries), s."""
    sample_time = run.sample_every * run.dt
    return max(1, math.ceil(duration / sample_time - 1e-9)) * sample_time


def _remaining(run) -> int:
    return int(math.floor((run.fill_target_mass - run.inserted_mass) / run.mean_mass + 1e-9))


def _pour(run, speed: float) -> tuple[int, int]:
    conveyor = run.conveyor
    top = conveyor.housing_radius if conveyor.housing == "tube" else conveyor.side_height
    g = float(np.linalg.norm(run.gravity))
    interval = _whole(run, crossing_time(speed, conveyor.housing_radius + top, g))
    d = 2.0 * run.r_max
    settle = _whole(run, run.preset.settle_time)
    batches = rounds = 0
    while (count := _remaining(run)) > 0:
        width = max(surface_width(conveyor, run._fill_of(run.inserted_mass)), d)
        cloud = cloud_size(width, run.length, d, interval, g)
        placed = run._insert(min(count, cloud), (0.0, run.length), order="random", speed=speed)
        if placed > 0.0:
            batches += 1
            run._run(interval)
            continue
        if rounds == run.preset.fill_rounds:
            break
        rounds += 1  # no free site: the bed settles and the pour looks again
        run._run(settle)
    run._run(settle)
    return batches, rounds


def _frictionless(run) -> int:
    settle = _whole(run, run.preset.settle_time)
    run.sim.set_interactions(without_friction(run.eng.interactions))
    rounds = 0
    for _ in range(run.preset.fill_rounds):
        count = _remaining(run)
        if count <= 0:
            break
        if run._insert(count, (0.0, run.length)) == 0.0:
            break
        rounds += 1
        run._run(settle)
    run.sim.set_interactions(run.eng.interactions)
    run._run(settle)
    return rounds


def _warn(record: FillRecord, run) -> None:
    import warnings

    how = {"pour": "a pour with the material's friction",
           "frictionless": "the frictionless settle"}[record.procedure]  # fmt: skip
    if record.target_mass - record.mass >= run.mean_mass:
        warnings.warn(
            f"fill_level {record.fill_target:.3g} asked, {record.fill_reached:.3g} reached "
            f"({record.mass:.4g} of {record.target_mass:.4g} kg at the bulk density "
            f"{run.bulk_density:.4g} kg/m3): {how} of {2e3 * run.r_max:.3g} mm parcels "
            f"(fidelity {run.preset.name!r}) puts no more into this channel; results are for "
            "the fill reached (fill_fraction)",
            RuntimeWarning,
            stacklevel=6,
        )
    ratio = record.density_ratio
    if record.density_checked and abs(ratio - 1.0) > DENSITY_TOLERANCE:
        p = record.packing
        warnings.warn(
            f"the bed's bulk density at the start of measurement, {p.bulk_density:.4g} kg/m3 "
            f"(solid fraction {p.solid_fraction:.3f} at least {1e3 * p.wall_margin:.3g} mm from "
            f"the walls), is {ratio - 1.0:+.1%} from the material's bulk density "
            f"{record.bulk_density_reference:.4g} kg/m3 (tolerance {DENSITY_TOLERANCE:.0%}): "
            f"the {record.procedure} fill does not pack like the poured bulk",
            RuntimeWarning,
            stacklevel=6,
        )

"""The screw-conveyor scenario: one conveyor, one material, one operating point, simulated to a
steady state and reduced to the responses the studies fit (:func:`simulate_conveyor`).

Modes
-----
``periodic`` (seeds 002, 000)
    ``pitches`` whole pitches with periodic x (the open screw surface of
    ``ScrewConveyor.periodic_screw_surface``: no end caps at the seam), filled to ``fill_level``
    of the free volume; mass flow is the signed mass through the section x = period / 2.
``full`` (seeds 003, 004)
    The whole ``length``: the first pitch is the inlet, kept flooded (topped up to the bulk
    density of the material, as under a full hopper) or fed at ``feed_rate``, between a feed-end
    plate at x = 0 and the open outlet at x = length, where particles whose centre passes the
    screw's end are deleted and counted; gravity is turned by ``inclination_deg``. The conveyor
    starts filled to ``fill_level`` (default ``FULL_MODE_INITIAL_FILL``) to shorten the start-up;
    the inlet then sets the steady fill. Mass flow is the signed mass through the control
    section one pitch before the outlet. Mass is conserved
    exactly: inserted = in the domain + deleted at the outlet (counted in the result).

Fill level and bulk density: ``fill_level`` f asks for the mass ``f * V_free * rho_bulk`` (the
material's bulk density, or ``DEFAULT_SOLID_FRACTION`` times the solid density where no bulk
density is known). Coarse particles in a narrow channel may not reach it (wall porosity); the
achieved value is ``fill_fraction``. In periodic mode the bed is poured with the material's
friction while the screw stands still (``fill_procedure="pour"``; or settled without friction,
``"frictionless"``, the procedure of earlier versions) and its packing is measured at the start
of measurement as the pour test measures a poured bed (:mod:`screwdoe.solver._periodic_fill`,
``details["bed_bulk_density"]``); a RuntimeWarning says when the mass asked does not fit.

Steady state and errors: mass flow, torque and (full mode) the hold-up are reduced to one value
per screw revolution; the start-up transient is cut by MSER truncation of those batch means
(:mod:`solver._steady_state`; the windowed means stop drifting, and in full mode the hold-up no
longer grows or shrinks by more than 3 % of the mass conveyed per revolution), every response is
averaged over the common steady window and its standard error is the batch-means error. When the
duration runs out first, ``steady`` is False and a RuntimeWarning says so.

Signs: ``torque`` is the drive torque about the screw axis, ``power = torque * omega`` the drive
power (both positive when the screw does work on the material).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd

from screwdoe.solver import (
    _conveyor_fill,
    _conveyor_inlet,
    _conveyor_measure,
    _fidelity,
    _periodic_fill,
    _wall_regions,
)

MODES = ("periodic", "full")

#: Solid fraction of a settled bed used for the target mass when the material has no measured
#: bulk density (random loose packing of frictional spheres is 0.55-0.60).
DEFAULT_SOLID_FRACTION = 0.58

#: Verlet skin of conveyor runs, fraction of the largest radius (the engine's default 0.1 rebuilt
#: the lists every 8 steps in a quick seed 004 run; see benchmarks/README.md, "Conveyor").
SKIN_FRACTION = 0.3

#: Largest overlap / radius before a conveyor run stops. The engine's default 0.2 stopped quick
#: seed 004 design points when a coarse parcel was wedged for a moment between the kinematic
#: flight and the bed or housing; such events pass (the parcel squeezes through) and the largest
#: overlap is reported and warned about.
OVERLAP_STOP = 0.45

#: What a run does beyond OVERLAP_STOP: "cap" evaluates the contact at that overlap, so the
#: force stops growing, and the run goes on (the engine warns once; details["capped_chunks"]
#: counts the feed chunks in which it happened). quick's 12.9 mm parcels at seed 004's 6 mm
#: clearance are pinched between the flight rim and the bed at the hopper's opening edge: of ten
#: 40-revolution hopper runs of its centre point (4, 8 and 12 pitches) three stopped at 45 %
#: overlap under "stop"; one of them, run again under "cap", peaked at 49 % and went on, the
#: revolution of the event at 2.8 N m against 2.0-2.2 N m around it (docs/validation.md,
#: "Session 13").
OVERLAP_POLICY = "cap"

#: Warn when the placed fill falls below this fraction of the requested fill_level.
FILL_SHORTFALL_WARNING = 0.9

#: Initial fill of the whole conveyor in full mode when no fill_level is given. Not 1: a tube
#: filled completely is a confined plug whose wall friction the kinematic flight cannot
#: overcome (a 1 m run at fill 1 jammed coarse, soft particles to 20 % overlap); 0.45 leaves a
#: free surface and is near the steady fill of a flooded horizontal screw.
FULL_MODE_INITIAL_FILL = 0.45

#: Wall contacts one particle may have at once with a hopper: in a corner where a side wall,
#: a ledge, an end wall and the tube's edge meet a coarse particle touches up to six features.
HOPPER_WALL_HISTORY_SLOTS = 8

#: Feeding steps per revolution in full mode (the inlet is topped up between them): eight keeps
#: the inlet pitch within a few per cent of flooded at every speed.
FEED_CHUNKS_PER_REVOLUTION = 8

#: Region codes of the flight in geometry meshes (face_plus_x, face_minus_x, rim).
_FLIGHT_REGIONS = ("face_plus_x", "face_minus_x", "rim")
#: Their surface classes (indices into `_wall_regions.SURFACES`).
_FLIGHT_SURFACES = tuple(
    _wall_regions.SURFACES.index(_wall_regions.SURFACE_OF_REGION[r]) for r in _FLIGHT_REGIONS
)

#: Bed-kinematics signals sampled with the responses (see _conveyor_measure.bed_kinematics).
_BED_KINEMATICS = ("axial_speed_ratio", "corotation")

#: A truncated run whose first conveying pitch carries more than this fraction above the second
#: one's torque has no level stretch to extend (warned; details["torque_developing_ratio"]).
DEVELOPING_TOLERANCE = 0.2

#: Fields of to_dict() that are not plain data.
_TABLE_FIELDS = ("timeseries", "revolutions", "wall_regions")


@dataclass(frozen=True)
class ConveyorResult:
    """Responses of one simulated design point (see :func:`simulate_conveyor`).

    Attributes
    ----------
    mass_flow, mass_flow_stderr : float
        Steady mass flow through the measuring section and its batch-means error, kg/s.
    mass_flow_tph : float
        Mass flow, t/h.
    torque, torque_stderr : float
        Drive torque about the screw axis, N m.
    power, power_stderr : float
        Drive power, W.
    shear_intensity, shear_intensity_stderr : float
        Shear work rate per unit area on the flight (seed 004 eq. 4), W/m2.
    wear_rate, wear_rate_stderr : float
        Archard wear volume rate of screw and housing (k W_shear / H per second), m3/s.
    volumetric_efficiency, volumetric_efficiency_stderr : float
        mass_flow / theoretical capacity at fill 1 (bulk density ``bulk_density``).
    specific_energy, specific_energy_stderr : float
        power / mass_flow, J/kg (seed 003's power per mass flow).
    power_standard, power_standard_stderr : float
        The standard's drive power at this run's mass flow, W: DIN 15262's
        P = P_H + P_N + P_St (``geometry.din15262_power``) over the length the DEM power stands
        for (the whole ``length`` in full mode, also when a truncated section is simulated; the
        simulated ``pitches * pitch`` in periodic mode), the inclination and the material's
        ``progress_resistance``; the error from the mass flow's. NaN when the mass flow is not
        > 0. The terms are in ``details["power_standard"]``.
    power_standard_ratio : float
        power / (P_H + P_St): the DEM power over the standard's material terms (a DEM of the
        bulk has no bearings or seals, the no-load term P_N). Outside
        ``screwdoe.geometry.POWER_PLAUSIBILITY_BAND`` (0.3 to 3) a RuntimeWarning says so: a
        plausibility flag, not a tuning target.
    fill_fraction : float
        Mass in the domain / (free volume * bulk density) (steady-window mean in full mode).
    steady : bool
        Whether a steady window was found before the duration ran out.
    simulated_time, wall_time : float
        s.
    n_particles : int
        Particles in the domain at the end.
    timeseries : pandas.DataFrame
        One row per sample: t, mass_flow, torque and power (the engine's instantaneous screw
        load on the simulated section, not scaled to the length), kinetic_energy, holdup_mass
        (and holdup_pitch_<k>, the mass whose centres lie in pitch k), n_particles,
        max_overlap_ratio, axial_speed_ratio and corotation (the bed's mean axial speed
        over the flight's p n, and its rotation about the axis over the screw's:
        ``volumetric_efficiency`` falls short of the fill by these), mass_flow_<tag> per
        tracer tag (plus mass_flow_momentum in periodic mode, outlet_mass and inserted_mass
        in full mode).
    revolutions : pandas.DataFrame
        One row per revolution: the batch values the responses are averaged from, with
        ``length_factor`` (whole-length over simulated torque: the pitches beyond the
        simulated ones at the first conveying pitch's torque), the screw torque of each surface
        class (``torque_<surface>``, N m, simulated section) and of each pitch
        (``torque_pitch_<k>``, N m: a steady window can be chosen from these and the hold-ups).
    wall_regions : pandas.DataFrame
        The steady window's screw loads per pitch and surface class (pushing face, trailing
        face, rim, root, shaft, end; `solver._wall_regions.region_table`): torque, drive power
        and shear intensity with their batch-means errors, over the simulated section (also
        in ``details["wall_regions"]`` as records).
    inputs : dict
        Conveyor, material, speed, fill level, feed rate, mode, fidelity, seed, duration.
    parameters : dict
        The resolved fidelity (coarse graining, stiffness, dt, limits, window) and engine setup.
    details : dict
        Everything else: theoretical capacity, steady window, mass balance, overlaps
        (``max_overlap_ratio``; ``capped_chunks``: feed chunks in which a contact reached
        ``OVERLAP_STOP`` and was evaluated there, see ``OVERLAP_POLICY``), timing,
        the steady means (with ``_stderr``) of axial_speed_ratio and corotation,
        ``pitch_fill`` and ``pitch_fill_stderr`` (each simulated pitch's fill, pitch 0 at the
        feed end; a short last pitch of its own shorter free volume),
        ``torque_developing_ratio`` (the first two conveying pitches' torque ratio,
        `screwdoe.solver._wall_regions.developing_ratio`; a truncated run above 1 +
        ``DEVELOPING_TOLERANCE`` warns), and
        ``power_standard``: the DIN 15262 terms (``progress``, ``no_load``, ``lift``,
        ``total``, ``material``, and their inputs) with the ``band`` (None without an
        estimate). In periodic mode also the fill and the bed's packing at the start of
        measurement (``fill_procedure``, ``fill_target``, ``fill_reached``,
        ``bed_solid_fraction``, ``bed_bulk_density``, ``bed_density_ratio``, ...:
        ``screwdoe.solver._periodic_fill.FillRecord.details``).
    """

    mass_flow: float
    mass_flow_stderr: float
    mass_flow_tph: float
    torque: float
    torque_stderr: float
    power: float
    power_stderr: float
    shear_intensity: float
    shear_intensity_stderr: float
    wear_rate: float
    wear_rate_stderr: float
    volumetric_efficiency: float
    volumetric_efficiency_stderr: float
    specific_energy: float
    specific_energy_stderr: float
    power_standard: float
    power_standard_stderr: float
    power_standard_ratio: float
    fill_fraction: float
    steady: bool
    simulated_time: float
    wall_time: float
    n_particles: int
    mode: str
    fidelity: str
    seed: int
    timeseries: pd.DataFrame = field(repr=False)
    revolutions: pd.DataFrame = field(repr=False)
    wall_regions: pd.DataFrame = field(repr=False)
    inputs: dict = field(repr=False)
    parameters: dict = field(repr=False)
    details: dict = field(repr=False)

    def to_dict(self) -> dict:
        """Every field except the tables, as JSON-able plain data."""
        return {
            f.name: _plain(getattr(self, f.name))
            for f in fields(self)
            if f.name not in _TABLE_FIELDS
        }

    def to_frame(self) -> pd.DataFrame:
        """The scalar responses as a one-row DataFrame."""
        scalars = {
            k: v
            for k, v in self.to_dict().items()
            if not isinstance(v, (dict, list)) and k not in _TABLE_FIELDS
        }
        return pd.DataFrame([scalars])


def _plain(value):
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None if math.isnan(v) else v
    return value


# --------------------------------------------------------------------------- validation


def _check_inputs(conveyor, material, speed_rpm, fill_level, mode, fidelity, seed, duration,
                  feed_rate, pitches, tags):  # fmt: skip
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import materials as _materials

    if not isinstance(conveyor, ScrewConveyor):
        raise ValueError(f"conveyor must be a geometry.ScrewConveyor, got {type(conveyor)!r}")
    if isinstance(material, str):
        material = _materials.get(material)
    if not isinstance(material, _materials.BulkMaterial):
        raise ValueError(
            "material must be a screwdoe.solver.materials.BulkMaterial or a library name, "
            f"got {material!r}"
        )
    try:
        speed = float(speed_rpm)
    except (TypeError, ValueError):
        raise ValueError(f"speed_rpm must be a number > 0, got {speed_rpm!r}") from None
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f"speed_rpm must be > 0, got {speed_rpm!r}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    preset = fidelity if isinstance(fidelity, _fidelity.Fidelity) else _fidelity.get(fidelity)
    if preset.max_pitches is not None and (
        isinstance(preset.max_pitches, bool) or int(preset.max_pitches) != preset.max_pitches
        or preset.max_pitches < 3
    ):  # fmt: skip
        raise ValueError(
            f"fidelity.max_pitches must be an integer >= 3 (inlet pitch, conveying pitch, "
            f"control section) or None, got {preset.max_pitches!r}"
        )
    if fill_level is None:
        if mode == "periodic":
            raise ValueError("fill_level must be given in (0, 1] for mode 'periodic', got None")
        fill = FULL_MODE_INITIAL_FILL
    else:
        try:
            fill = float(fill_level)
        except (TypeError, ValueError):
            raise ValueError(f"fill_level must be in (0, 1], got {fill_level!r}") from None
        if not (math.isfinite(fill) and 0.0 < fill <= 1.0):
            raise ValueError(f"fill_level must be in (0, 1], got {fill_level!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if duration is not None:
        d = float(duration)
        period = 60.0 / speed
        if not (math.isfinite(d) and d >= period * (1.0 - 1e-9)):
            raise ValueError(
                f"duration must be >= one revolution ({period:.4g} s at {speed:g} rpm) or None, "
                f"got {duration!r}"
            )
    if feed_rate is not None:
        if mode != "full":
            raise ValueError(f"feed_rate applies only to mode 'full', got mode {mode!r}")
        fr = float(feed_rate)
        if not (math.isfinite(fr) and fr > 0.0):
            raise ValueError(f"feed_rate must be > 0 kg/s, got {feed_rate!r}")
    if isinstance(pitches, bool) or not isinstance(pitches, (int, np.integer)) or pitches < 1:
        raise ValueError(f"pitches must be an integer >= 1, got {pitches!r}")
    if mode == "full" and conveyor.length < 3.0 * conveyor.pitch * (1.0 - 1e-9):
        raise ValueError(
            f"length must be >= 3 pitches ({3 * conveyor.pitch:g} m) for mode 'full' (inlet "
            f"pitch, conveying pitch, control section before the outlet), got {conveyor.length:g}"
        )
    if tags is not None and not isinstance(tags, Mapping):
        if isinstance(tags, bool) or not isinstance(tags, (int, np.integer)) or tags < 1:
            raise ValueError(
                f"tags must be None, an integer >= 1 (bands across y) or a mapping name -> "
                f"region, got {tags!r}"
            )
    return material, speed, fill, preset


def check_inlet_inputs(conveyor, material, speed, preset, mode, feed_rate, inlet, hopper):
    """The inlet name and the hopper a run uses (None unless inlet "hopper"), checked: inlet
    inputs that contradict each other, a hopper that does not fit the simulated conveyor.

    ``material``, ``speed`` (rev/min) and ``preset`` are those `_check_inputs` returns; they
    fix the parcel size a hopper's default ledge is set for.
    """
    inlet = _conveyor_inlet.check_inlet(inlet, feed_rate, hopper, mode)
    if inlet != "hopper":
        return inlet, None
    parcel = _fidelity.resolve(preset, conveyor, material, speed).parcel_diameter
    hopper = _conveyor_inlet.run_hopper(hopper, conveyor, parcel)
    hopper.resolved(conveyor)
    if preset.max_pitches is not None:
        simulated = min(conveyor.length, preset.max_pitches * conveyor.pitch)
        hopper.resolved(dataclasses.replace(conveyor, length=simulated))
    return inlet, hopper


def _bulk_density(material) -> tuple[float, str]:
    if material.bulk_density is not None:
        return float(material.bulk_density), "material"
    fractions = material.mass_fractions
    # mass-weighted harmonic mean of the solid densities = solid density of the mixture
    inv = sum(fractions[p.name] / p.density for p in material.phases)
    return DEFAULT_SOLID_FRACTION / inv, f"{DEFAULT_SOLID_FRACTION} x solid density"


# --------------------------------------------------------------------------- the run


class _Tagger:
    """Tracer tag of every particle id (by the region its centre starts in)."""

    def __init__(self, tags, conveyor):
        self.conveyor = conveyor
        if tags is None:
            self.names = ["all"]
        elif isinstance(tags, Mapping):
            self.names = [str(k) for k in tags] + ["other"]
        else:
            self.names = [f"band{i}" for i in range(int(tags))]
        self.spec = tags
        self.of_id = np.zeros(0, dtype=np.int64)

    def assign(self, ids, positions):
        ids = np.asarray(ids, dtype=np.int64)
        if self.spec is None:
            tag = np.zeros(ids.size, dtype=np.int64)
        elif isinstance(self.spec, Mapping):
            from screwdoe.solver.regions import contains

            tag = np.full(ids.size, len(self.names) - 1, dtype=np.int64)
            for k, region in reversed(list(enumerate(self.spec.values()))):
                tag[contains(region, positions)] = k
        else:
            tag = _conveyor_fill.band_tags(positions, self.conveyor, int(self.spec))
        top = int(ids.max()) + 1 if ids.size else 0
        if top > self.of_id.size:
            self.of_id = np.concatenate([self.of_id, np.zeros(top - self.of_id.size, np.int64)])
        self.of_id[ids] = tag


def simulate_conveyor(
    conveyor,
    material,
    *,
    speed_rpm,
    fill_level=None,
    mode="periodic",
    fidelity="quick",
    seed=0,
    duration=None,
    output_dir=None,
    progress=False,
    feed_rate=None,
    pitches=2,
    tags=None,
    fill_procedure=None,
    inlet=None,
    hopper=None,
    hopper_refill=True,
) -> ConveyorResult:
    """Simulate a screw conveyor at one operating point until steady and reduce the responses.

    Parameters
    ----------
    conveyor : screwdoe.geometry.ScrewConveyor
        Geometry; its inclination turns gravity.
    material : screwdoe.solver.materials.BulkMaterial or str
        Bulk material (or a library name for ``screwdoe.solver.materials.get``).
    speed_rpm : float
        Screw speed, rev/min, > 0 (the screw turns in the sense that conveys towards +x).
    fill_level : float, optional
        Fraction of the free volume filled with bulk material, in (0, 1]. Required in periodic
        mode; in full mode the initial fill (default ``FULL_MODE_INITIAL_FILL`` = 0.45).
    mode : {"periodic", "full"}
    fidelity : {"smoke", "quick", "fine", "paper"} or screwdoe.solver._fidelity.Fidelity
        Preset of coarse graining, stiffness, time step, duration and averaging
        (:mod:`screwdoe.solver._fidelity`); a ``Fidelity`` instance runs a custom variant (numerics
        studies such as ``benchmarks/conveyor.py --stiffness``).
    seed : int
        Seed of the particle placement; the same seed (and numba thread count) gives the same
        result.
    duration : float, optional
        Measured simulated time after filling, s (whole revolutions, at least one); None lets
        the preset stop at the steady state.
    output_dir : str or Path, optional
        Writes ``timeseries.csv``, ``revolutions.csv``, ``result.json`` and VTK files there.
    progress : bool
        Progress bar on stderr (revolutions).
    feed_rate : float, optional
        Full mode, inlet "fed": feed the inlet pitch at this rate, kg/s.
    pitches : int
        Periodic mode: pitches in the periodic section (2, as seed 002).
    tags : None, int or mapping
        Tracer tags by start region: an int n tags n bands across the housing width (y, as seed
        001's hopper bands); a mapping ``name -> region`` (``solver.regions`` Box, Cylinder,
        Annulus) tags by the first region holding the start position. The time series then
        carries ``mass_flow_<tag>``.
    fill_procedure : {"pour", "frictionless"}, optional
        Periodic mode: how the bed is made (:mod:`screwdoe.solver._periodic_fill`). ``"pour"``
        (default): poured with the material's friction while the screw stands still;
        ``"frictionless"``: settled without friction, the screw turning, friction back for the
        last settle (earlier versions). The bed's packing at the start of measurement is in
        ``details`` (``bed_solid_fraction``, ``bed_bulk_density``, ``fill_reached``).
    inlet : {"hopper", "flooded", "fed"}, optional
        Full mode: a hopper column over the inlet kept full to its head, the inlet pitch kept
        full without overburden, or fed at ``feed_rate`` (:mod:`screwdoe.solver._conveyor_inlet`).
        Default: "fed" with a feed_rate, else "flooded".
    hopper : screwdoe.geometry.Hopper, optional
        The hopper of inlet "hopper"; default one pitch long, the housing's width, a head of
        ``_conveyor_inlet.DEFAULT_HEAD_DIAMETERS`` housing diameters and the ledge
        ``_conveyor_inlet.default_ledge`` for the run's parcels.
    hopper_refill : bool
        Inlet "hopper": keep the column topped up (True), or fill it once and let it empty (a
        draw-down, as seed 001; give ``duration``, the run is transient).

    Returns
    -------
    ConveyorResult

    Raises
    ------
    ValueError
        Bad input: fill_level outside (0, 1], speed <= 0, unknown material, fidelity or mode, a
        mode the geometry cannot support (full mode needs >= 3 pitches of length; a periodic
        section must be at least two neighbour cells long), inlet inputs that contradict each
        other, a hopper that does not fit the conveyor.
    screwdoe.solver.SimulationError
        A numerical failure of the engine (with its advice).

    Warns
    -----
    UserWarning
        When the particles are larger than the clearance (they cannot enter the gap).
    RuntimeWarning
        When no steady state was reached (``steady`` False), overlaps exceed twice the
        preset's design overlap, or the power is outside the plausibility band of the
        standard's estimate (``power_standard_ratio``).
    """
    wall_start = time.perf_counter()
    procedure = _periodic_fill.check_procedure(fill_procedure, mode)
    material, speed, fill, preset = _check_inputs(
        conveyor, material, speed_rpm, fill_level, mode, fidelity, seed, duration, feed_rate,
        pitches, tags,
    )  # fmt: skip
    inlet, hopper = check_inlet_inputs(
        conveyor, material, speed, preset, mode, feed_rate, inlet, hopper
    )
    run = _ConveyorRun(
        conveyor, material, speed, fill, mode, preset, int(seed), duration, feed_rate,
        int(pitches), tags, progress, inlet, hopper, bool(hopper_refill),
    )  # fmt: skip
    run.fill_procedure = procedure
    from screwdoe.solver import SimulationError

    try:
        result = run.execute(wall_start)
    except SimulationError as exc:
        d, c = 2.0 * run.r_max, conveyor.clearance
        if "overlap" in str(exc) and c < d < 2.0 * c:
            raise SimulationError(
                f"{exc}. The particle diameter {1e3 * d:.3g} mm (fidelity {preset.name!r}) lies "
                f"between the clearance {1e3 * c:.3g} mm and twice it: particles can be trapped "
                "between the flight rim and the housing and driven into the housing by the "
                "kinematic screw; use a fidelity whose particles are smaller than the clearance "
                "or larger than twice it"
            ) from exc
        raise
    if output_dir is not None:
        _write_outputs(result, run, Path(output_dir))
    return result


class _ConveyorRun:
    """State of one simulate_conveyor call (setup, feeding, sampling, reduction)."""

    def __init__(self, conveyor, material, speed, fill, mode, preset, seed, duration,
                 feed_rate, pitches, tags, progress, inlet="flooded", hopper=None,
                 refill=True):  # fmt: skip
        from screwdoe.solver import Simulation
        from screwdoe.solver.regions import Box

        self.conveyor, self.material, self.speed, self.fill = conveyor, material, speed, fill
        self.mode, self.preset, self.seed, self.duration = mode, preset, seed, duration
        self.feed_rate, self.pitches, self.progress = feed_rate, pitches, progress
        self.inlet, self.hopper = inlet, hopper
        self.rng = np.random.default_rng(seed)
        # periodic mode's fill procedure (simulate_conveyor sets the one asked); a poured bed is
        # made with the screw at rest, which starts at the start of measurement (spin_start)
        self.fill_procedure = "pour" if mode == "periodic" else None
        self.spin_start = None
        self.fid = _fidelity.resolve(preset, conveyor, material, speed)
        youngs = self.fid.youngs_modulus if self.fid.softened else None
        self.eng = material.to_engine(scale=self.fid.scale, youngs_modulus=youngs)
        self.phases = list(self.eng.phase_names)
        self.radii = np.array([self.eng.radii[p] for p in self.phases])
        self.fractions = np.array([self.eng.count_fractions[p] for p in self.phases])
        self.r_max = float(self.radii.max())
        masses = np.array(
            [self.eng.material.phase(p).particle_mass for p in self.phases], dtype=float
        )
        self.mean_mass = float(np.dot(self.fractions, masses))
        if 2.0 * self.r_max > conveyor.clearance:
            warnings.warn(
                f"particle diameter {2e3 * self.r_max:.3g} mm (fidelity {preset.name!r}, scale "
                f"{self.fid.scale:.3g}) is larger than the clearance {1e3 * conveyor.clearance:.3g}"
                " mm: particles cannot enter the gap between flight and housing",
                UserWarning,
                stacklevel=3,
            )
        # time step: whole steps per revolution, samples (and feed chunks) on step boundaries
        self.period = 60.0 / speed
        chunks = FEED_CHUNKS_PER_REVOLUTION if mode == "full" else 1
        every = max(1, int(round(self.period / (preset.samples_per_revolution * self.fid.dt))))
        per_chunk = max(1, math.ceil(self.period / (self.fid.dt * every * chunks)))
        self.sample_every = every
        self.chunks = chunks
        self.steps_per_chunk = per_chunk * every
        self.steps_per_rev = self.steps_per_chunk * chunks
        self.dt = self.period / self.steps_per_rev
        self.omega = float(conveyor.conveying_angular_velocity(speed)[0])
        self.gravity = conveyor.gravity()
        self.bulk_density, self.bulk_density_source = _bulk_density(material)
        vpp = conveyor.free_space.volume_per_pitch
        # full mode at a preset with max_pitches: a shorter copy of the conveyor is simulated and
        # the length-proportional responses are scaled to the whole length
        self.simulated = conveyor
        if mode == "full" and preset.max_pitches is not None:
            short = preset.max_pitches * conveyor.pitch
            if short < conveyor.length:
                self.simulated = dataclasses.replace(conveyor, length=short)
        self.length_scale = conveyor.length / self.simulated.length if mode == "full" else 1.0
        meshed = _fidelity.mesh_conveyor(self.simulated, self.fid.mesh_segments_per_turn)
        if mode == "periodic":
            self.length = pitches * conveyor.pitch
            self.free_volume = vpp * pitches
            cell = 2.0 * (2.0 * self.r_max * 1.25)  # the engine's minimum-image bound, padded
            if self.length < cell:
                raise ValueError(
                    f"pitches * pitch must be >= {cell:.4g} m for a periodic section with "
                    f"particles of radius {self.r_max:.4g} m, got {self.length:.4g} m; use more "
                    "pitches or a finer fidelity"
                )
            periodic = {"x": (0.0, self.length)}
            screw_mesh = meshed.periodic_screw_surface(pitches)
            housing_mesh = meshed.periodic_housing_surface(pitches)
        else:
            self.length = self.simulated.length
            self.free_volume = vpp * self.length / conveyor.pitch
            periodic = None
            screw_mesh = meshed.screw_mesh
            housing_mesh = meshed.housing_mesh
        self.column = None
        if self.hopper is not None:
            from screwdoe.geometry import hopper_walls, housing_with_opening

            self.column = self.hopper.resolved(meshed)
            housing_mesh = housing_with_opening(meshed, self.hopper)
            # the feed-end plane at x = 0 closes a hopper that starts there
            hopper_mesh = hopper_walls(meshed, self.hopper, feed_end_wall=self.column.start > 0)
        self.screw_mesh = screw_mesh
        self.regions = _wall_regions.ScrewRegions.from_mesh(screw_mesh, conveyor.pitch, self.length)
        self.region_batches = []
        self.sim = Simulation(
            self.eng.materials,
            self.eng.interactions,
            gravity=self.gravity,
            dt=self.dt,
            periodic=periodic,
            rolling_model=self.eng.rolling_model,
            cohesion_model=self.eng.cohesion_model,
            skin_fraction=SKIN_FRACTION,
            overlap_stop=OVERLAP_STOP,
            overlap_policy=OVERLAP_POLICY,
            wall_history_slots=None if self.column is None else HOPPER_WALL_HISTORY_SLOTS,
        )
        wall = self.eng.wall_name
        wear = {
            "wear_coefficient": material.wall.archard_wear_coefficient,
            "hardness": material.wall.hardness,
        }
        self.screw = self.sim.add_mesh(
            screw_mesh, material=wall, name="screw", axis=(1.0, 0.0, 0.0),
            origin=(0.0, 0.0, 0.0),
            angular_velocity=self._screw_speed if mode == "periodic" else self.omega, **wear,
        )  # fmt: skip
        self.housing = self.sim.add_mesh(housing_mesh, material=wall, name="housing", **wear)
        if self.column is not None:
            self.sim.add_mesh(hopper_mesh, material=wall, name="hopper")
        from screwdoe.geometry import REGIONS

        regions = np.asarray(screw_mesh.face_attributes["region"])
        self.flight_mask = np.isin(regions, [REGIONS[r] for r in _FLIGHT_REGIONS])
        if mode == "full":
            # seed 004's shear-intensity region: the conveying flight between the inlet pitch
            # and the control section, where the flow is developed (not the flooded inlet, not
            # the discharging last pitch)
            x = np.asarray(screw_mesh.triangles_center)[:, 0]
            self.flight_mask &= (x >= conveyor.pitch) & (x <= self.length - conveyor.pitch)
        self.flight_area = float(np.asarray(screw_mesh.area_faces)[self.flight_mask].sum())
        self.tagger = _Tagger(tags, conveyor)
        if mode == "full":
            self.sim.add_plane((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), wall, name="feed-end")
            far = 10.0 * (self.length + conveyor.housing_inner_diameter)
            # particles are deleted once their centre passes the screw's end: a particle the end
            # face pushes sits at x = length + r and would never pass a plane further out
            self.outlet = self.sim.add_outlet(
                Box((self.length, -far, -far), (self.length + far, far, far))
            )
            self.inlet_length = conveyor.pitch
            self.inlet_target = vpp * self.bulk_density  # flooded: the inlet pitch at fill 1
            column_target = 0.0
            if self.column is not None:
                column_target = self.column.column_volume() * self.bulk_density
            self.feed = _conveyor_inlet.InletFeed(
                self.inlet, self.inlet_target, column_target, feed_rate, refill=refill
            )
            self.section_x = self.length - conveyor.pitch
            self.counter = _conveyor_measure.SectionCounter(self.section_x, len(self.tagger.names))
        else:
            self.section_x = 0.5 * self.length
            self.counter = _conveyor_measure.SectionCounter(
                self.section_x, len(self.tagger.names), period=self.length
            )
        self.inserted_mass = 0.0
        self.inserted_count = 0
        self.fed_mass = 0.0
        self.samples = []
        self.max_overlap = 0.0
        self.capped_chunks = 0  # run() calls whose largest overlap reached OVERLAP_STOP
        self.compile_seconds = 0.0
        self.engine_wall_seconds = 0.0
        self.steps = 0
        self.bar = None

    # ------------------------------------------------------------------ particles
    def _still(self) -> bool:
        """Whether the screw stands still (during a pour, before measurement)."""
        return self.fill_procedure == "pour" and self.spin_start is None

    def _screw_speed(self, t) -> float:
        """The screw's angular velocity at time t (s), rad/s."""
        return 0.0 if self._still() else self.omega

    def _angle(self) -> float:
        """The screw's rotation since t = 0, rad."""
        if self.fill_procedure != "pour":
            return self.omega * self.sim.time
        return 0.0 if self.spin_start is None else self.omega * (self.sim.time - self.spin_start)

    def _insert(self, count, x_range, column=False, *, order="lowest", speed=0.0):
        """Place up to `count` particles in x_range (in the hopper column with ``column``),
        moving at ``speed`` (m/s) along gravity, sites taken in ``order`` (see
        ``_conveyor_fill.place``). Returns the mass inserted."""
        if count <= 0:
            return 0.0
        n = self.sim.n_particles
        existing = self.sim.positions if n else np.zeros((0, 3))
        existing_r = self.sim.radii if n else np.zeros(0)
        if self.mode == "full" and n:
            near = existing[:, 0] < x_range[1] + 2.5 * self.r_max
            existing, existing_r = existing[near], existing_r[near]
        period = self.length if self.mode == "periodic" else None
        if column:
            pos, phase = _conveyor_inlet.place_in_column(
                self.simulated, self.column, int(count), self.radii, self.fractions,
                angle=self._angle(), rng=self.rng, existing_positions=existing,
                existing_radii=existing_r,
            )  # fmt: skip
        else:
            pos, phase = _conveyor_fill.place(
                self.conveyor, int(count), self.radii, self.fractions, angle=self._angle(),
                gravity=self.gravity, rng=self.rng, x_range=x_range,
                existing_positions=existing, existing_radii=existing_r, period_x=period,
                order=order,
            )  # fmt: skip
        down = self.gravity / np.linalg.norm(self.gravity)
        mass = 0.0
        for k, name in enumerate(self.phases):
            sel = phase == k
            if not sel.any():
                continue
            velocities = np.tile(speed * down, (int(sel.sum()), 1)) if speed else None
            ids = self.sim.add_particles(pos[sel], self.radii[k], name, velocities=velocities)
            self.tagger.assign(ids, pos[sel])
            mass += float(sel.sum()) * self.eng.material.phase(name).particle_mass
            self.inserted_count += int(sel.sum())
        self.inserted_mass += mass
        return mass

    def _run(self, duration, callback=None):
        with warnings.catch_warnings():
            if self.fid.design_overlap_ratio > 0.01:
                # the preset softens on purpose; its overlaps are recorded and checked below
                warnings.filterwarnings(
                    "ignore", message="largest overlap", category=RuntimeWarning
                )
            report = self.sim.run(duration, callback=callback, every=self.sample_every)
        self.max_overlap = max(self.max_overlap, report.max_overlap_ratio)
        if report.max_overlap_ratio >= OVERLAP_STOP:
            self.capped_chunks += 1
        self.compile_seconds += report.compile_seconds
        self.engine_wall_seconds += report.wall_seconds
        self.steps += report.steps
        return report

    def _fill_of(self, mass: float) -> float:
        """Fill fraction of the simulated free volume that ``mass`` (kg) makes at bulk density."""
        return mass / (self.free_volume * self.bulk_density)

    def _pitch_fill(self, window_values: dict) -> list[float]:
        """Each simulated pitch's fill fraction (of its share of the free volume, in proportion
        to its length: the last pitch region of a length that is no whole number of pitches is
        short; at bulk density) from the window's means or standard errors of
        ``holdup_pitch_k``."""
        n = self.regions.n_pitches
        pitch = self.conveyor.pitch
        shares = [min(pitch, self.length - k * pitch) / self.length for k in range(n)]
        return [self._fill_of(window_values[f"holdup_pitch_{k}"]) / shares[k] for k in range(n)]

    def _fill(self):
        """Place the target mass: in periodic mode by the fill procedure
        (:func:`solver._periodic_fill.fill`, which measures the bed and warns); in full mode in
        rounds on the loose lattice, each settled with friction for the preset's
        ``settle_time`` (the initial fill only shortens the start-up: the inlet sets the
        steady fill).
        """
        target = self.fill * self.free_volume * self.bulk_density
        self.fill_target_mass = target
        if self.mode == "periodic":
            self.fill_record = _periodic_fill.fill(self, self.fill_procedure)
            return
        sample_time = self.sample_every * self.dt
        settle = max(1, math.ceil(self.preset.settle_time / sample_time)) * sample_time
        for _ in range(self.preset.fill_rounds):
            count = int(math.floor((target - self.inserted_mass) / self.mean_mass + 1e-9))
            if count <= 0:
                break
            if self._insert(count, (0.0, self.length)) == 0.0:
                break
            self._run(settle)  # whole sample intervals: samples stay on revolution boundaries
        reached = self._fill_of(self.inserted_mass)
        if reached < FILL_SHORTFALL_WARNING * self.fill:
            warnings.warn(
                f"fill reached {reached:.3g} of the free volume at bulk density, not the "
                f"requested {self.fill:.3g}: {2e3 * self.r_max:.3g} mm parcels (fidelity "
                f"{self.preset.name!r}) do not pack to the material's bulk density in this "
                "channel; results are for the fill reached (fill_fraction)",
                RuntimeWarning,
                stacklevel=4,
            )

    def _pitch_holdup(self, x, masses) -> np.ndarray:
        """(n_pitches,) mass (kg) whose centres lie in each simulated pitch (pitch k holds
        ``k p <= x < (k + 1) p``; a centre beyond either end counts in the end pitch)."""
        n = self.regions.n_pitches
        index = np.clip(np.floor(x / self.conveyor.pitch).astype(int), 0, n - 1)
        return np.bincount(index, weights=masses, minlength=n)

    def _in_column(self, positions) -> np.ndarray:
        if self.column is None:
            return np.zeros(positions.shape[0], dtype=bool)
        return self.column.contains(positions)

    def _feed(self, chunk_time):
        """Top the inlet up between two run chunks (screwdoe.solver._conveyor_inlet.InletFeed)."""
        pos = self.sim.positions
        masses = self.sim.masses
        column = self._in_column(pos)
        in_pitch = (pos[:, 0] < self.inlet_length) & ~column
        pitch_mass, column_mass = self.feed.wanted(
            float(masses[in_pitch].sum()), float(masses[column].sum()), chunk_time
        )
        mass = self._insert(int(math.floor(pitch_mass / self.mean_mass)), (0.0, self.inlet_length))
        self.feed.delivered(mass)
        count = int(math.floor(column_mass / self.mean_mass))
        if count > 0:
            mass += self._insert(count, (self.column.start, self.column.end), column=True)
        self.fed_mass += mass

    # ------------------------------------------------------------------ sampling
    def _sample(self, sim):
        ids = sim.ids
        pos = sim.positions
        vel = sim.velocities
        masses = sim.masses
        self.counter.update(ids, pos[:, 0], masses, self.tagger.of_id[ids])
        torque_on_screw = sim.wall_torque(self.screw)
        drive_torque = -float(torque_on_screw[0]) * math.copysign(1.0, self.omega)
        overlap = sim.max_overlap_ratio
        self.max_overlap = max(self.max_overlap, overlap)
        axial, corotation = _conveyor_measure.bed_kinematics(
            pos, vel, masses, self.omega, self.conveyor.pitch
        )
        in_screw = ~self._in_column(pos)
        pitch_mass = self._pitch_holdup(pos[in_screw, 0], masses[in_screw])
        row = {
            "t": sim.time,
            "section_mass": self.counter.total_mass,
            "torque": drive_torque,
            "power": drive_torque * abs(self.omega),
            "kinetic_energy": sim.kinetic_energy(),
            "holdup_mass": float(pitch_mass.sum()),
            **{f"holdup_pitch_{k}": float(m) for k, m in enumerate(pitch_mass)},
            "n_particles": int(ids.size),
            "max_overlap_ratio": overlap,
            "axial_speed_ratio": axial,
            "corotation": corotation,
        }
        for k, name in enumerate(self.tagger.names):
            row[f"section_mass_{name}"] = float(self.counter.mass[k])
        if self.mode == "periodic":
            row["mass_flow_momentum"] = float(masses @ vel[:, 0]) / self.length
        else:
            row["outlet_mass"] = sim.outlet_mass(self.outlet)
            row["inserted_mass"] = self.inserted_mass
        self.samples.append(row)
        if self.bar is not None:
            self.bar.update(self.sample_every / self.steps_per_rev)

    def _revolution(self):
        """Run one revolution (feeding between chunks in full mode); its wall-field batch."""
        chunk_time = self.steps_per_chunk * self.dt
        for _ in range(self.chunks):
            if self.mode == "full":
                self._feed(chunk_time)
            self._run(chunk_time, callback=self._sample)
        fields_screw = self.sim.wall_fields(self.screw)
        fields_housing = self.sim.wall_fields(self.housing)
        shear_screw = np.asarray(fields_screw["shear_work"], dtype=float)
        shear_housing = np.asarray(fields_housing["shear_work"], dtype=float)
        self.sim.reset_wall_fields(self.screw)
        self.sim.reset_wall_fields(self.housing)
        moment = fields_screw["mean_moment_x"].to_numpy()
        loads = self.regions.revolution_loads(moment, shear_screw, self.period, self.omega)
        self.region_batches.append(loads)
        torque_factor, shear_factor = self._length_factors(loads)
        k_over_h = self.material.wall.wear_coefficient_per_hardness
        return {
            "length_factor": torque_factor,
            "region_torque": float(loads[..., 0].sum()),
            "shear_intensity": self._shear_intensity(shear_screw, loads),
            "wear_rate": k_over_h
            * float(shear_screw.sum() * shear_factor + shear_housing.sum() * self.length_scale)
            / self.period,
            "wear_rate_engine": float(
                np.asarray(fields_screw["archard_wear"]).sum()
                + np.asarray(fields_housing["archard_wear"]).sum()
            )
            * self.length_scale
            / self.period,
        }

    # ------------------------------------------------------------------ main loop
    def execute(self, wall_start) -> ConveyorResult:
        self._fill()
        self.spin_start = self.sim.time  # a screw that stood still for the pour starts now
        ids = self.sim.ids
        self.counter.update(ids, self.sim.positions[:, 0], self.sim.masses, self.tagger.of_id[ids])
        self.sim.reset_wall_fields(self.screw)
        self.sim.reset_wall_fields(self.housing)
        self.t_measure = self.sim.time
        self.samples = []
        self._sample_start()
        if self.duration is not None:
            n_requested = max(1, int(math.floor(self.duration / self.period + 1e-9)))
            limit = n_requested
        else:
            n_requested = None
            limit = self.preset.max_revolutions
            if math.isfinite(self.preset.max_simulated_time):
                limit = max(1, min(limit, int(self.preset.max_simulated_time // self.period)))
        if self.progress:
            from tqdm import tqdm

            self.bar = tqdm(
                total=float(limit), unit="rev", file=sys.stderr, leave=False,
                desc=f"{self.mode}/{self.preset.name} {self.speed:g} rpm",
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} rev [{elapsed}<{remaining}]",
            )  # fmt: skip
        wall_batches = []
        window = None
        try:
            while len(wall_batches) < limit:
                wall_batches.append(self._revolution())
                n = len(wall_batches)
                if n_requested is None and n >= min(self.preset.min_revolutions, limit):
                    batches = self._batches(wall_batches)
                    window = self._window(batches)
                    if window.steady and window.n_batches >= self.preset.window_revolutions:
                        break
        finally:
            if self.bar is not None:
                self.bar.close()
        batches = self._batches(wall_batches)
        window = self._window(batches)
        steady = window.steady
        if n_requested is None:
            steady &= window.n_batches >= min(self.preset.window_revolutions, limit)
        if not steady:
            warnings.warn(
                f"no steady state after {len(wall_batches)} revolutions "
                f"({len(wall_batches) * self.period:.3g} s) at {self.speed:g} rpm, mode "
                f"{self.mode!r}, fidelity {self.preset.name!r}: responses are averaged over the "
                f"last {window.n_batches} revolutions; run longer (duration=...)",
                RuntimeWarning,
                stacklevel=3,
            )
        if self.max_overlap > 2.0 * max(self.fid.design_overlap_ratio, 0.01):
            warnings.warn(
                f"largest overlap {self.max_overlap:.2%} of the radius exceeds twice the "
                f"preset's design overlap {self.fid.design_overlap_ratio:.2%}",
                RuntimeWarning,
                stacklevel=3,
            )
        return self._result(batches, window, bool(steady), wall_start)

    def _length_factors(self, loads) -> tuple[float, float]:
        """Whole-length over simulated torque and screw shear work of one revolution: only the
        developed pitches are scaled (`_wall_regions.developed_length_factor`); 1 when the run
        is not truncated."""
        if self.length_scale == 1.0:
            return 1.0, 1.0
        full = self.conveyor.length / self.conveyor.pitch
        n = self.regions.n_pitches
        per_pitch = loads.sum(axis=1)
        return (
            _wall_regions.developed_length_factor(per_pitch[:, 0], n, full),
            _wall_regions.developed_length_factor(per_pitch[:, 1], n, full),
        )

    def _shear_intensity(self, shear_screw, loads) -> float:
        """Shear intensity of one revolution on the conveying flight, W/m2: over the simulated
        flight between the inlet pitch and the last pitch; for a truncated run, over the whole
        conveyor's by the developed-length rule (`_wall_regions.developed_conveying_intensity`:
        the inlet's still-decaying pitches would otherwise stand for the whole length)."""
        if self.length_scale == 1.0:
            return float(shear_screw[self.flight_mask].sum()) / (self.flight_area * self.period)
        flight = list(_FLIGHT_SURFACES)
        return _wall_regions.developed_conveying_intensity(
            loads[:, flight, 1].sum(axis=1), self.regions.cell_areas()[:, flight].sum(axis=1),
            self.regions.n_pitches, self.conveyor.length / self.conveyor.pitch,
        )  # fmt: skip

    def _developing_ratio(self, pitch_torques) -> float:
        """The first two conveying pitches' window torque ratio (`_wall_regions.
        developing_ratio`; pitch_torques: revolutions x pitches, N m); warns when a truncated
        run's torque falls from pitch 1 to pitch 2 by more than ``DEVELOPING_TOLERANCE`` and 2
        standard errors."""
        mean = pitch_torques.mean(axis=0)
        ratio = _wall_regions.developing_ratio(mean)
        if self.length_scale == 1.0 or not math.isfinite(ratio):
            return ratio
        drop = pitch_torques[:, 1] - pitch_torques[:, 2]
        stderr = drop.std(ddof=1) / math.sqrt(drop.size) if drop.size > 1 else 0.0
        if ratio > 1.0 + DEVELOPING_TOLERANCE and drop.mean() > 2.0 * stderr:
            warnings.warn(
                f"the torque falls from the first conveying pitch ({mean[1]:.3g} N m) to the "
                f"second ({mean[2]:.3g} N m) of the {len(mean)} simulated pitches: they hold no "
                "level (developed) stretch, and the pitches beyond them, taken at the first "
                "one's torque, may be off by 15 % or more either way; simulate more pitches "
                "(fidelity max_pitches) or the whole length for the whole screw's power",
                RuntimeWarning,
                stacklevel=4,
            )
        return ratio

    def _sample_start(self):
        self._sample(self.sim)
        if self.bar is not None:
            self.bar.n = 0

    def _window(self, batches: dict):
        """The steady window: mass flow and torque steer it; in full mode the hold-up does too,
        and it must balance against the mass conveyed."""
        if self.mode == "full":
            return _conveyor_measure.reduce_window(
                batches, ("mass_flow", "torque", "holdup_mass"),
                balance=("holdup_mass", "mass_flow", self.period),
            )  # fmt: skip
        return _conveyor_measure.reduce_window(batches, ("mass_flow", "torque"))

    def _batches(self, wall_batches) -> dict:
        frame = pd.DataFrame(self.samples)
        n = len(wall_batches)
        per = self.steps_per_rev // self.sample_every
        out = {k: np.array([b[k] for b in wall_batches]) for k in wall_batches[0]}
        section = frame["section_mass"].to_numpy()
        out["mass_flow"] = np.diff(section[::per][: n + 1]) / self.period
        for name in self.tagger.names:
            col = frame[f"section_mass_{name}"].to_numpy()
            out[f"mass_flow_{name}"] = np.diff(col[::per][: n + 1]) / self.period
        pitch_keys = [f"holdup_pitch_{k}" for k in range(self.regions.n_pitches)]
        for key in ("torque", "kinetic_energy", "holdup_mass", *pitch_keys, *_BED_KINEMATICS):
            values = frame[key].to_numpy()[1 : n * per + 1].reshape(n, per)
            out[key] = values.mean(axis=1)
        # torque and power: the screw's wall moment integrated over every step of the revolution
        # (region_torque; the 60-odd samples are kept as torque_sampled), to the whole length
        out["torque_sampled"] = out["torque"] * out["length_factor"]
        out["torque"] = out["region_torque"] * out["length_factor"]
        out["power"] = out["torque"] * abs(self.omega)
        if self.mode == "periodic":
            values = frame["mass_flow_momentum"].to_numpy()[1 : n * per + 1].reshape(n, per)
            out["mass_flow_momentum"] = values.mean(axis=1)
        else:
            outlet = frame["outlet_mass"].to_numpy()
            out["outlet_mass_flow"] = np.diff(outlet[::per][: n + 1]) / self.period
        return out

    def _result(self, batches, window, steady, wall_start) -> ConveyorResult:
        conveyor, material = self.conveyor, self.material
        capacity = conveyor.theoretical_capacity(
            self.speed, self.bulk_density, fill=1.0, inclination_factor=1.0
        )
        m, e = window.means, window.stderrs
        specific, specific_err = window.ratio("power", "mass_flow", batches)
        if not m["mass_flow"] > 0.0:
            specific, specific_err = float("nan"), float("nan")
        if self.mode == "full":
            fill_fraction = self._fill_of(m["holdup_mass"])
        else:
            fill_fraction = self._fill_of(self.inserted_mass)
        comparison = _conveyor_measure.compare_power_with_standard(
            m["power"], m["mass_flow"], e["mass_flow"],
            length=self.length * self.length_scale, screw_diameter=conveyor.screw_diameter,
            inclination=math.radians(conveyor.inclination_deg),
            progress_resistance=material.progress_resistance,
        )  # fmt: skip
        if comparison.outside:
            warnings.warn(comparison.message(m["power"]), RuntimeWarning, stacklevel=4)
        standard = comparison.standard
        frame = pd.DataFrame(self.samples)
        frame["t"] = frame["t"] - self.t_measure
        dtime = np.diff(frame["t"].to_numpy(), prepend=np.nan)
        frame["mass_flow"] = np.diff(frame["section_mass"].to_numpy(), prepend=np.nan) / dtime
        for name in self.tagger.names:
            frame[f"mass_flow_{name}"] = (
                np.diff(frame[f"section_mass_{name}"].to_numpy(), prepend=np.nan) / dtime
            )
        revolutions = pd.DataFrame(batches)
        revolutions.insert(0, "t_start", np.arange(len(revolutions)) * self.period)
        revolutions["steady"] = np.arange(len(revolutions)) >= window.start
        loads = np.stack(self.region_batches)  # (revolutions, pitches, surfaces, 2)
        for s_index, surface in enumerate(_wall_regions.SURFACES):
            revolutions[f"torque_{surface}"] = loads[:, :, s_index, 0].sum(axis=1)
        for k in range(loads.shape[1]):
            revolutions[f"torque_pitch_{k}"] = loads[:, k, :, 0].sum(axis=1)
        steady_loads = loads[window.start :]
        n_steady = steady_loads.shape[0]
        region_errors = (
            steady_loads.std(axis=0, ddof=1) / math.sqrt(n_steady)
            if n_steady > 1
            else np.full(steady_loads.shape[1:], np.nan)
        )
        wall_regions = _wall_regions.region_table(
            self.regions, steady_loads.mean(axis=0), region_errors, self.omega
        )
        developing = self._developing_ratio(steady_loads[:, :, :, 0].sum(axis=2))
        sim = self.sim
        details = {
            "theoretical_capacity": capacity,
            "bulk_density": self.bulk_density,
            "bulk_density_source": self.bulk_density_source,
            "free_volume": self.free_volume,
            "section_x": self.section_x,
            "torque_developing_ratio": developing,
            "pitch_fill": self._pitch_fill(m),
            "pitch_fill_stderr": self._pitch_fill(e),
            "steady_start_time": window.start * self.period,
            "n_batches": window.n_batches,
            "revolutions_run": len(revolutions),
            "revolution_period": self.period,
            "window_means": window.means,
            "window_stderrs": window.stderrs,
            "max_overlap_ratio": self.max_overlap,
            "capped_chunks": self.capped_chunks,
            "inserted_mass": self.inserted_mass,
            "inserted_count": self.inserted_count,
            "domain_mass": float(sim.masses.sum()),
            "domain_count": sim.n_particles,
            "fill_target_mass": self.fill_target_mass,
            "tags": list(self.tagger.names),
            "mass_flow_per_tag": {n: m[f"mass_flow_{n}"] for n in self.tagger.names},
            "steps": self.steps,
            "engine_wall_seconds": self.engine_wall_seconds,
            "compile_seconds": self.compile_seconds,
            "measure_start_time": self.t_measure,
            **{k: m[k] for k in _BED_KINEMATICS},
            **{f"{k}_stderr": e[k] for k in _BED_KINEMATICS},
            "wall_regions": wall_regions.to_dict(orient="records"),
            "power_standard": None
            if standard is None
            else {**standard.to_dict(), "band": list(comparison.band)},
        }
        if self.mode == "full":
            details.update(
                outlet_mass=sim.outlet_mass(self.outlet),
                outlet_count=sim.outlet_count(self.outlet),
                fed_mass=self.fed_mass,
                outlet_mass_flow=m["outlet_mass_flow"],
                feed_deficit_mass=self.feed.owed,
                inlet=self.inlet,
                hopper=None if self.column is None else dataclasses.asdict(self.column),
                hopper_column_target_mass=self.feed.column_target,
                hopper_column_mass=float(sim.masses[self._in_column(sim.positions)].sum()),
            )
        else:
            details["mass_flow_momentum"] = m["mass_flow_momentum"]
            details.update(self.fill_record.details())
            details["mass_flow_momentum_stderr"] = e["mass_flow_momentum"]
        import numba

        parameters = {
            **self.fid.to_dict(),
            "dt": self.dt,
            "steps_per_revolution": self.steps_per_rev,
            "sample_every": self.sample_every,
            "engine": self.eng.to_dict(),
            "threads": numba.get_num_threads(),
            "placement_gap": _conveyor_fill.PLACEMENT_GAP,
            "pitches": self.pitches if self.mode == "periodic" else None,
            "simulated_length": self.length,
            "length_scale": self.length_scale,
            "feed_chunks_per_revolution": self.chunks if self.mode == "full" else None,
        }
        inputs = {
            "conveyor": conveyor.to_dict(),
            "material": material.to_dict(),
            "speed_rpm": self.speed,
            "fill_level": self.fill,
            "feed_rate": self.feed_rate,
            "inlet": self.inlet if self.mode == "full" else None,
            "hopper": None if self.hopper is None else self.hopper.to_dict(),
            "hopper_refill": self.feed.refill if self.hopper is not None else None,
            "mode": self.mode,
            "fidelity": self.preset.name,
            "seed": self.seed,
            "duration": self.duration,
            "tags": None if self.tagger.spec is None else list(self.tagger.names),
        }
        return ConveyorResult(
            mass_flow=m["mass_flow"],
            mass_flow_stderr=e["mass_flow"],
            mass_flow_tph=3.6 * m["mass_flow"],
            torque=m["torque"],
            torque_stderr=e["torque"],
            power=m["power"],
            power_stderr=e["power"],
            shear_intensity=m["shear_intensity"],
            shear_intensity_stderr=e["shear_intensity"],
            wear_rate=m["wear_rate"],
            wear_rate_stderr=e["wear_rate"],
            volumetric_efficiency=m["mass_flow"] / capacity,
            volumetric_efficiency_stderr=e["mass_flow"] / capacity,
            specific_energy=specific,
            specific_energy_stderr=specific_err,
            power_standard=float("nan") if standard is None else standard.total,
            power_standard_stderr=comparison.material_stderr,
            power_standard_ratio=comparison.ratio,
            fill_fraction=float(fill_fraction),
            steady=steady,
            simulated_time=float(sim.time),
            wall_time=time.perf_counter() - wall_start,
            n_particles=int(sim.n_particles),
            mode=self.mode,
            fidelity=self.preset.name,
            seed=self.seed,
            timeseries=frame,
            revolutions=revolutions,
            wall_regions=wall_regions,
            inputs=inputs,
            parameters=parameters,
            details=details,
        )


def _write_outputs(result: ConveyorResult, run: _ConveyorRun, directory: Path) -> None:
    import json

    directory.mkdir(parents=True, exist_ok=True)
    result.timeseries.to_csv(directory / "timeseries.csv", index=False)
    result.revolutions.to_csv(directory / "revolutions.csv", index=False)
    (directory / "result.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    result.wall_regions.to_csv(directory / "wall_regions.csv", index=False)
    run.sim.write_vtk(directory / "vtk")
    _write_region_vtk(result, run, directory / "vtk" / "screw_regions.vtu")


def _write_region_vtk(result: ConveyorResult, run: _ConveyorRun, path: Path) -> Path:
    """The screw mesh (body frame, as at t = 0) with each triangle's pitch, surface class and
    its cell's steady-window torque (N m), power (W) and shear intensity (W/m2)."""
    from screwdoe.solver.vtk import write_mesh

    regions = run.regions
    n_surfaces = len(_wall_regions.SURFACES)
    fields = {name: np.zeros(regions.n_pitches * n_surfaces) for name in
              ("cell_torque", "cell_power", "cell_shear_intensity")}  # fmt: skip
    for row in result.wall_regions.itertuples():
        cell = row.pitch * n_surfaces + _wall_regions.SURFACES.index(row.surface)
        fields["cell_torque"][cell] = row.torque
        fields["cell_power"][cell] = row.power
        fields["cell_shear_intensity"][cell] = row.shear_intensity
    cell_of_triangle = regions.pitch * n_surfaces + regions.surface
    cell_data = {"pitch": regions.pitch, "surface_class": regions.surface}
    cell_data.update({name: values[cell_of_triangle] for name, values in fields.items()})
    mesh = run.screw_mesh
    return write_mesh(path, np.asarray(mesh.vertices), np.asarray(mesh.faces), cell_data=cell_data)

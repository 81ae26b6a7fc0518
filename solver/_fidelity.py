"""Fidelity presets of the screw-conveyor scenario, the resolution ladder smoke < quick < fine
< paper.

A preset fixes every numerical choice of a conveyor run by written rules, and :func:`resolve`
turns it into the numbers for one conveyor, material and speed (recorded with every result).
The table of the four presets and their measured cost is in docs/validation.md ("Resolution
ladder").

Resolution (coarse graining; Bierwisch et al. 2009, the energy-density-preserving scaling of
seeds 003/004, :meth:`solver.materials.BulkMaterial.scaled`). The largest parcel diameter d is
the smallest of:

* ``h / diameters_across``, with ``h = housing radius - shaft radius`` the channel depth;
* ``pitch / min_diameters_per_pitch`` (at least that many parcels along a pitch: a frictional
  bulk of 3.6 parcels per pitch jams between the flight faces, docs/validation.md);
* ``clearance_fraction * clearance`` (parcels that enter the flight-housing gap), taken only
  while the estimated particle count stays at or under ``max_particles``; otherwise this rule is
  dropped for that point and the result records ``clearance_resolved = False``;
* or exactly ``parcel_diameter`` when a preset fixes it (:func:`derive`, custom ladders).

d is never finer than the material's own DEM particles (scale >= 1), except a size fixed by
the caller: that may go below them down to the real particles (:func:`finest_scale`). Unless
the size was fixed,
it is then moved out of the flight-rim entrapment band (clearance, 2 clearance) by
:func:`clear_of_entrapment`: a parcel in that band is caught between the rim and the housing
and driven into the housing by the kinematic screw. Where a coarse parcel takes the coarser way
out of the band, it no longer follows the pitch rule exactly (recorded per point,
``parameters.radii``). ``paper`` keeps the material's own particles.

Stiffness, never above the material's own modulus: ``paper`` follows Lommen et al. as seed 004
applied it (particle shear modulus 1e8 Pa, the softest that left bulk resistance unchanged).
The other presets soften to the modulus whose Hertz peak overlap in a particle-particle impact
at the characteristic velocity ``v_c = max(omega R, sqrt(2 g h))`` is ``overlap_ratio`` of the
radius (:func:`screwdoe.solver._scaling.reduced_youngs_modulus`).

Time step: ``rayleigh_fraction`` of the Rayleigh time of the scaled, softened particles. At the
engine's 15 % restitution comes out about 2 % low, so ``paper`` takes 10 %; the others take
20-25 % and accept a few per cent.

Duration: whole revolutions, at least ``min_revolutions``; the run stops as soon as mass flow
and torque are steady (MSER truncation of per-revolution batch means and a trend test,
:mod:`screwdoe.solver._steady_state`; in full mode the hold-up too, which must also balance
against the mass conveyed) with ``window_revolutions`` in the steady window, and at
``max_revolutions`` or ``max_simulated_time`` at the latest (flagged not steady). Samples:
``samples_per_revolution``.

Filling: in periodic mode the bed is poured with the material's friction (solver._periodic_fill);
when no free site is left it settles for ``settle_time`` and the pour resumes, at most
``fill_rounds`` times (the ``"frictionless"`` procedure: lattice rounds settled without friction,
friction back for one more ``settle_time``). In full mode particles are placed on a jittered
lattice from the bottom up, settled with friction for ``settle_time`` and topped up, at most
``fill_rounds`` times (screwdoe.solver.conveyor).

Meshes: all presets but ``paper`` use DEM-resolution copies of the screw and housing meshes
(:func:`mesh_conveyor`: a helix segment about ``mesh_edge_diameters`` parcel diameters long,
at least ``MIN_DEM_SEGMENTS_PER_TURN`` per turn): the mesh-wall cost grows with the triangles
per cell.

Length: in full mode a preset with ``max_pitches`` simulates at most that many pitches (inlet
pitch, conveying pitches, the control section one pitch before the outlet) and scales torque,
power and wear rate to the whole length: the pitches beyond the simulated ones carry the first
conveying pitch's load (:func:`solver._wall_regions.developed_length_factor`; warned where the
simulated pitches hold no level stretch, as 4 pitches at seed 004's centre point do). Mass flow
is not scaled; the shear intensity is the conveying flight's by the same rule. The truncation
is recorded (``simulated_length``, ``length_scale``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Literal

from screwdoe.solver import _scaling

FidelityName = Literal["smoke", "quick", "fine", "paper"]

#: Shear modulus ``paper`` softens to (Lommen et al. 2014 via seed 004: above about 1e8 Pa the
#: bulk resistance was unchanged).
PAPER_SHEAR_MODULUS = _scaling.LOMMEN_MIN_SHEAR_MODULUS

#: Fewest helix segments per turn of a DEM-resolution mesh: at 16 the flight faces deviate from
#: the true helicoid by about 1 % of the screw diameter, under a quick particle's radius.
MIN_DEM_SEGMENTS_PER_TURN = 16

#: Half-width added to the flight-rim entrapment band (clearance, 2 clearance) on each side, as
#: a fraction of the clearance (see :func:`clear_of_entrapment`).
ENTRAPMENT_MARGIN = 0.1

#: Fewest largest-particle diameters across the channel depth that the entrapment rule may
#: coarsen to: smoke's resolution, at which all 27 seed 004 design points ran. (At 2.2 the
#: seed 004 factorial points with c = 7.136 mm took the finer way out, 6.4 mm parcels: about
#: 16 times the cost of a 12.9 mm point.)
MIN_DIAMETERS_ACROSS = 2.0

#: Solid fraction used to estimate a run's particle count for the cost cap of the clearance rule
#: (a poured bed of near-monodisperse spheres packs at 0.58-0.62).
ESTIMATE_SOLID_FRACTION = 0.6

#: Pitches used for the particle-count estimate of a preset without ``max_pitches``.
ESTIMATE_PITCHES = 4

#: Gravity used for the characteristic impact velocity, m/s2.
STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class Fidelity:
    """One fidelity preset (numbers independent of the conveyor; see the module docstring).

    Attributes
    ----------
    name : str
    diameters_across : float or None
        Largest-particle diameters across the channel depth; None keeps the material's particles.
    overlap_ratio : float or None
        Target Hertz peak overlap / radius at the characteristic impact velocity; None: soften
        to ``shear_modulus`` instead.
    shear_modulus : float or None
        Particle shear modulus to soften to when ``overlap_ratio`` is None, Pa.
    rayleigh_fraction : float
        Time step / Rayleigh time.
    min_revolutions, max_revolutions, window_revolutions : int
        Duration limits and the smallest steady averaging window, in revolutions.
    max_simulated_time : float
        Upper limit of the simulated time, s (inf: none).
    samples_per_revolution : int
        Time-series samples per revolution.
    fill_rounds : int
        Fill/settle rounds when the target mass does not fit at once (the pour: settles for
        want of a free site).
    settle_time : float
        Settling time between fill rounds and after the last, s.
    mesh_edge_diameters : float or None
        Build the screw and housing meshes at DEM resolution: helix segments per turn such that
        a segment along the flight tip is about this many largest-particle diameters long
        (between ``MIN_DEM_SEGMENTS_PER_TURN`` and the geometry's default), at the geometry's
        coarsest allowed tolerance. None: the conveyor's own meshes.
    max_pitches : int or None
        Full mode only: simulate at most this many pitches of the conveyor (inlet pitch
        included); length-proportional responses (torque, power, wear rate) are scaled to the
        conveyor's length. None: the whole length.
    min_diameters_per_pitch : float or None
        At least this many largest-particle diameters along one pitch (the coarse graining is
        refined until they fit, unless the entrapment rule then coarsens it again or the
        material's own particles are coarser); None: no pitch rule.
    clearance_fraction : float or None
        Largest-particle diameter at most this fraction of the flight-housing clearance, so that
        parcels enter the gap; None: no clearance rule.
    max_particles : int or None
        Cost cap of the clearance rule: the rule is dropped for a point whose estimated particle
        count at the gap-resolving size exceeds this. None: no cap.
    parcel_diameter : float or None
        Largest-particle diameter fixed by the caller, m (custom ladders, :func:`derive`); it
        replaces the resolution rules and is not moved out of the entrapment band.
    """

    name: str
    diameters_across: float | None
    overlap_ratio: float | None
    shear_modulus: float | None
    rayleigh_fraction: float
    min_revolutions: int
    max_revolutions: int
    window_revolutions: int
    max_simulated_time: float
    samples_per_revolution: int
    fill_rounds: int
    settle_time: float
    mesh_edge_diameters: float | None = None
    max_pitches: int | None = None
    min_diameters_per_pitch: float | None = None
    clearance_fraction: float | None = None
    max_particles: int | None = None
    parcel_diameter: float | None = None

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


_QUICK = Fidelity(
    name="quick",
    diameters_across=2.4,
    overlap_ratio=0.03,
    shear_modulus=None,
    rayleigh_fraction=0.2,
    min_revolutions=4,
    max_revolutions=12,
    window_revolutions=3,
    max_simulated_time=30.0,
    samples_per_revolution=60,
    fill_rounds=8,
    settle_time=0.1,
    mesh_edge_diameters=1.0,
    max_pitches=4,
    min_diameters_per_pitch=6.0,
)

#: The presets (rules in the module docstring). smoke is set for its time budget
#: (benchmarks/README.md, "Conveyor"); quick and fine run up to 12 revolutions, because a
#: hopper-fed screw takes about 8 to fill (docs/validation.md, "Session 12"); fine puts parcels into
#: the flight-housing gap wherever that costs at most ``max_particles`` (about 15 min per seed
#: 004 point on 2 cores at 6 revolutions, up to twice that at 12); paper keeps the material's
#: own particles.
PRESETS: dict[str, Fidelity] = {
    "smoke": Fidelity(
        name="smoke",
        diameters_across=2.0,
        overlap_ratio=0.05,
        shear_modulus=None,
        rayleigh_fraction=0.25,
        min_revolutions=3,
        max_revolutions=4,
        window_revolutions=3,
        max_simulated_time=8.0,
        samples_per_revolution=40,
        fill_rounds=2,
        settle_time=0.1,
        mesh_edge_diameters=1.0,
        max_pitches=4,
    ),
    "quick": _QUICK,
    "fine": dataclasses.replace(
        _QUICK,
        name="fine",
        diameters_across=4.0,
        clearance_fraction=0.8,
        max_particles=20000,
    ),
    "paper": Fidelity(
        name="paper",
        diameters_across=None,
        overlap_ratio=None,
        shear_modulus=PAPER_SHEAR_MODULUS,
        rayleigh_fraction=0.1,
        min_revolutions=6,
        max_revolutions=30,
        window_revolutions=5,
        max_simulated_time=math.inf,
        samples_per_revolution=200,
        fill_rounds=5,
        settle_time=0.15,
    ),
}


def get(name: str) -> Fidelity:
    """The preset called ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not a preset.
    """
    try:
        return PRESETS[name]
    except (KeyError, TypeError):
        raise ValueError(f"fidelity must be one of {', '.join(PRESETS)}, got {name!r}") from None


def derive(preset: Fidelity | str, *, parcel_diameter: float, name: str | None = None) -> Fidelity:
    """A preset's numerics with the largest parcel diameter fixed (a rung of a custom ladder).

    Parameters
    ----------
    preset : Fidelity or str
        The preset whose stiffness, time-step, duration, filling and mesh rules are kept.
    parcel_diameter : float
        Largest-particle diameter, m, > 0 (:func:`resolve` keeps it at or above the real
        particles, :func:`finest_scale`).
    name : str, optional
        Defaults to ``"<preset>@<diameter in mm>mm"``.

    Raises
    ------
    ValueError
        If ``parcel_diameter`` is not a positive finite number.
    """
    base = preset if isinstance(preset, Fidelity) else get(preset)
    if (
        isinstance(parcel_diameter, bool)
        or not isinstance(parcel_diameter, int | float)
        or not math.isfinite(parcel_diameter)
        or parcel_diameter <= 0.0
    ):
        raise ValueError(f"parcel_diameter must be a number > 0 m, got {parcel_diameter!r}")
    label = name if name is not None else f"{base.name}@{1e3 * parcel_diameter:.4g}mm"
    return dataclasses.replace(base, name=label, parcel_diameter=float(parcel_diameter))


@dataclass(frozen=True)
class ResolvedFidelity:
    """A preset resolved for one conveyor, material and speed (recorded with the result).

    Attributes
    ----------
    preset : Fidelity
    scale : float
        Coarse-graining factor applied on top of the material's DEM radii.
    particles_per_parcel : float
        Original DEM particles one simulated particle stands for (scale**3).
    radii : dict
        Phase -> simulated radius, m.
    channel_depth : float
        Housing radius - shaft radius, m.
    impact_velocity : float
        Characteristic impact velocity v_c, m/s.
    youngs_modulus : float
        Particle Young's modulus used (all phases), Pa.
    material_youngs_modulus : float
        The material's own (smallest) particle Young's modulus, Pa.
    softened : bool
        Whether the modulus was reduced.
    design_overlap_ratio : float
        Hertz peak overlap / radius of a particle-particle impact at v_c with that modulus.
    rayleigh_time : float
        s, of the scaled, softened smallest particle.
    dt : float
        Time step, s.
    revolution_period : float
        s.
    min_revolutions, max_revolutions, window_revolutions : int
    max_simulated_time : float
        s.
    samples_per_revolution : int
    sample_every : int
        Steps between samples.
    mesh_segments_per_turn : int or None
        Helix segments per turn of the DEM-resolution meshes (None: the conveyor's own).
    parcel_diameter : float
        Largest simulated particle diameter, m.
    clearance_resolved : bool
        Whether that diameter is smaller than the flight-housing clearance (parcels can enter
        the gap, so the clearance can act on power, shear intensity and leakage).
    estimated_particles : int
        Particle count estimate at solid fraction ``ESTIMATE_SOLID_FRACTION`` over the simulated
        pitches (``max_pitches``, or ``ESTIMATE_PITCHES``), for the cost cap.
    """

    preset: Fidelity
    scale: float
    particles_per_parcel: float
    radii: dict
    channel_depth: float
    impact_velocity: float
    youngs_modulus: float
    material_youngs_modulus: float
    softened: bool
    design_overlap_ratio: float
    rayleigh_time: float
    dt: float
    revolution_period: float
    min_revolutions: int
    max_revolutions: int
    window_revolutions: int
    max_simulated_time: float
    samples_per_revolution: int
    sample_every: int
    mesh_segments_per_turn: int | None = None
    parcel_diameter: float = math.nan
    clearance_resolved: bool = False
    estimated_particles: int = 0

    def to_dict(self) -> dict:
        """Plain data (the preset nested under "preset")."""
        out = asdict(self)
        out["preset"] = self.preset.to_dict()
        return out


def _in_entrapment_band(diameter: float, clearance: float) -> bool:
    lo = (1.0 - ENTRAPMENT_MARGIN) * clearance
    hi = (2.0 + ENTRAPMENT_MARGIN) * clearance
    return lo < diameter < hi


def clear_of_entrapment(scale: float, material, clearance: float, depth: float) -> float:
    """Coarse-graining factor keeping every particle diameter out of the entrapment band.

    A particle whose diameter d lies between the clearance c and 2 c is caught between the
    flight rim and the housing: the rim touches it on the far side of its centre and wedges it
    into the housing, and the kinematic screw drives the overlap up without bound. The band is
    widened by ``ENTRAPMENT_MARGIN`` c on both sides. When ``scale`` puts a phase in the band,
    the coarser way out (smallest diameter just above the band) is taken if the largest particle
    still fits ``MIN_DIAMETERS_ACROSS`` times across the channel ``depth``; otherwise the finer
    way out (largest diameter just below the band), never below the material's own particles
    (scale 1). Returns ``scale`` itself when no phase is in the band.
    """
    d_min = 2.0 * material.min_radius
    d_max = 2.0 * material.max_radius
    if not any(_in_entrapment_band(2.0 * p.radius * scale, clearance) for p in material.phases):
        return scale
    coarser = (2.0 + ENTRAPMENT_MARGIN) * clearance / d_min * (1.0 + 1e-9)
    if depth / (d_max * coarser) >= MIN_DIAMETERS_ACROSS:
        return coarser
    finer = (1.0 - ENTRAPMENT_MARGIN) * clearance / d_max * (1.0 - 1e-9)
    return max(1.0, finer)


def channel_depth(conveyor) -> float:
    """Radial depth of the conveying channel, housing radius - shaft radius, m."""
    return conveyor.housing_radius - conveyor.shaft_radius


def dem_segments_per_turn(preset: Fidelity, conveyor, diameter: float) -> int | None:
    """Helix segments per turn of the preset's DEM-resolution meshes (None: the conveyor's own).

    A segment along the flight tip (chord of the screw radius) is about
    ``preset.mesh_edge_diameters * diameter`` long, clamped between
    ``MIN_DEM_SEGMENTS_PER_TURN`` and the conveyor's own resolution.
    """
    if preset.mesh_edge_diameters is None:
        return None
    finest = conveyor.mesh_resolution.segments_per_turn
    edge = preset.mesh_edge_diameters * diameter
    n = math.ceil(2.0 * math.pi * conveyor.screw_radius / edge)
    return int(min(finest, max(MIN_DEM_SEGMENTS_PER_TURN, n)))


def mesh_conveyor(conveyor, segments_per_turn: int | None):
    """The conveyor whose meshes the engine uses: a DEM-resolution copy or itself."""
    if segments_per_turn is None or segments_per_turn >= conveyor.mesh_resolution.segments_per_turn:
        return conveyor
    from screwdoe.geometry import _config

    return dataclasses.replace(
        conveyor, mesh_tolerance=_config.MAX_MESH_TOLERANCE, segments_per_turn=segments_per_turn
    )


def impact_velocity(conveyor, speed_rpm: float, g: float = STANDARD_GRAVITY) -> float:
    """Characteristic impact velocity ``max(omega R, sqrt(2 g h))``, m/s."""
    omega = 2.0 * math.pi * speed_rpm / 60.0
    return max(omega * conveyor.screw_radius, math.sqrt(2.0 * g * channel_depth(conveyor)))


def peak_overlap_ratio(radius, density, youngs_modulus, poisson_ratio, velocity) -> float:
    """Hertz peak overlap / radius of two identical spheres colliding at ``velocity``."""
    mass = _scaling.sphere_mass(radius, density)
    e_star = youngs_modulus / (2.0 * (1.0 - poisson_ratio**2))
    r_star, m_star = radius / 2.0, mass / 2.0
    delta = (15.0 * m_star * velocity**2 / (16.0 * e_star * math.sqrt(r_star))) ** 0.4
    return delta / radius


def resolve(preset: Fidelity, conveyor, material, speed_rpm: float) -> ResolvedFidelity:
    """Resolve ``preset`` for a conveyor, a BulkMaterial and a speed.

    Parameters
    ----------
    preset : Fidelity
    conveyor : screwdoe.geometry.ScrewConveyor
    material : screwdoe.solver.materials.BulkMaterial
    speed_rpm : float
        > 0.

    Returns
    -------
    ResolvedFidelity
    """
    h = channel_depth(conveyor)
    scale = _coarse_graining(preset, conveyor, material, h)
    velocity = impact_velocity(conveyor, speed_rpm)
    # Softening: the most demanding phase (stiffest result) so that no phase overlaps more.
    scaled = material.scaled(scale)
    e_material = min(p.youngs_modulus for p in scaled.phases)
    e_target = 0.0
    for p in scaled.phases:
        if preset.overlap_ratio is None:
            e_phase = 2.0 * preset.shear_modulus * (1.0 + p.poisson_ratio)
        else:
            e_phase = _scaling.reduced_youngs_modulus(
                p.radius,
                p.density,
                p.poisson_ratio,
                velocity,
                target_overlap_ratio=preset.overlap_ratio,
            ).youngs_modulus
        e_target = max(e_target, e_phase)
    youngs = min(e_material, e_target)
    softened = youngs < max(p.youngs_modulus for p in scaled.phases)
    final = material.scaled(scale, youngs_modulus=youngs)
    overlap = max(
        peak_overlap_ratio(p.radius, p.density, youngs, p.poisson_ratio, velocity)
        for p in final.phases
    )
    rayleigh = final.rayleigh_time()
    dt = preset.rayleigh_fraction * rayleigh
    period = 60.0 / speed_rpm
    every = max(1, int(round(period / (preset.samples_per_revolution * dt))))
    return ResolvedFidelity(
        preset=preset,
        scale=float(scale),
        particles_per_parcel=float(scale**3),
        radii={p.name: p.radius for p in final.phases},
        channel_depth=h,
        impact_velocity=velocity,
        youngs_modulus=float(youngs),
        material_youngs_modulus=float(e_material),
        softened=bool(softened),
        design_overlap_ratio=float(overlap),
        rayleigh_time=float(rayleigh),
        dt=float(dt),
        revolution_period=period,
        min_revolutions=preset.min_revolutions,
        max_revolutions=preset.max_revolutions,
        window_revolutions=preset.window_revolutions,
        max_simulated_time=preset.max_simulated_time,
        samples_per_revolution=preset.samples_per_revolution,
        sample_every=every,
        mesh_segments_per_turn=dem_segments_per_turn(preset, conveyor, 2.0 * final.max_radius),
        parcel_diameter=2.0 * final.max_radius,
        clearance_resolved=bool(2.0 * final.max_radius < conveyor.clearance),
        estimated_particles=estimated_particles(preset, conveyor, material, scale),
    )


def estimated_particles(preset: Fidelity, conveyor, material, scale: float) -> int:
    """Particles of a bed of solid fraction ``ESTIMATE_SOLID_FRACTION`` filling the simulated
    pitches (``preset.max_pitches`` or ``ESTIMATE_PITCHES``, at most the conveyor's length) at
    coarse-graining ``scale``, with the material's count fractions."""
    pitches = preset.max_pitches if preset.max_pitches is not None else ESTIMATE_PITCHES
    pitches = min(float(pitches), conveyor.length / conveyor.pitch)
    solid = ESTIMATE_SOLID_FRACTION * conveyor.free_space.volume_per_pitch * pitches
    mean_volume = sum(
        p.count_fraction * 4.0 / 3.0 * math.pi * (p.radius * scale) ** 3 for p in material.phases
    )
    return int(round(solid / mean_volume))


def finest_scale(material) -> float:
    """Smallest coarse-graining factor a caller-fixed parcel size may reach.

    The material's DEM particles stand for ``coarse_graining`` real particles across; a ladder
    may refine down to the real particles (``1 / coarse_graining``, 1 where the DEM particles
    are the real ones). A material whose DEM particles are not a defined coarse graining of the
    real grain (``coarse_graining`` None: seed 002's 6 mm spheres for a 1-20 um powder) has no
    floor here beyond the parcel size itself.
    """
    if material.coarse_graining is None:
        return 0.0
    return min(1.0, 1.0 / material.coarse_graining)


def _coarse_graining(preset: Fidelity, conveyor, material, depth: float) -> float:
    """The coarse-graining factor by the resolution rules of the module docstring."""
    own = 2.0 * material.max_radius
    if preset.parcel_diameter is not None:
        return max(finest_scale(material), preset.parcel_diameter / own)
    if preset.diameters_across is None:
        return 1.0
    diameter = depth / preset.diameters_across
    if preset.min_diameters_per_pitch is not None:
        diameter = min(diameter, conveyor.pitch / preset.min_diameters_per_pitch)
    if preset.clearance_fraction is not None:
        in_gap = preset.clearance_fraction * conveyor.clearance
        if in_gap < diameter:
            gap_scale = max(1.0, in_gap / own)
            count = estimated_particles(preset, conveyor, material, gap_scale)
            if preset.max_particles is None or count <= preset.max_particles:
                diameter = in_gap
    scale = max(1.0, diameter / own)
    return clear_of_entrapment(scale, material, conveyor.clearance, depth)

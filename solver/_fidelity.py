"""Fidelity presets of the screw-conveyor scenario: smoke, quick, paper.

A preset fixes every numerical choice of a conveyor run, and :func:`resolve` turns it into the
numbers for one conveyor, material and speed (recorded with every result):

* coarse graining: particles are enlarged (Bierwisch et al. 2009, the energy-density-preserving
  scaling of seeds 003/004, :meth:`solver.materials.BulkMaterial.scaled`) until the radial
  channel depth ``h = housing radius - shaft radius`` holds ``diameters_across`` diameters of the
  largest particle; never finer than the material's own DEM particles (scale >= 1). ``paper``
  keeps the material's own (seed) particles.
* stiffness reduction, never above the material's own modulus: ``paper`` follows Lommen et al.
  as seed 004 applied it -- particle shear modulus 1e8 Pa (seed 004's alumina, E 2.8e8 Pa,
  nu 0.4, is exactly that), the softest that left bulk resistance unchanged. ``quick`` and
  ``smoke`` go softer: the modulus whose Hertz peak overlap in a particle-particle impact at
  the characteristic velocity ``v_c`` is ``overlap_ratio`` of the radius
  (:func:`solver._scaling.reduced_youngs_modulus`). ``v_c = max(omega R, sqrt(2 g h))``: the
  flight tip speed, or the speed of a particle falling through the channel depth, whichever is
  larger (a conservative bound: in the dense bed most impacts are much slower). The overlap at
  ``v_c`` of the modulus used is recorded for every preset.
* time step: ``rayleigh_fraction`` of the Rayleigh time of the scaled, softened particles.
  The engine's own default is 15 %; at that step restitution comes out about 2 % low (the
  materials author measured 0.4318 for 0.44), so ``paper`` takes 10 %. ``quick`` and ``smoke``
  take 20 % and 25 % (still inside the engine's 40 % limit) and accept a few per cent.
* duration: whole revolutions, at least ``min_revolutions``; the run stops as soon as the
  mass flow and torque are steady (MSER truncation of per-revolution batch means,
  :mod:`solver._steady_state`) with at least ``window_revolutions`` revolutions in the steady
  window, and at ``max_revolutions`` or ``max_simulated_time`` at the latest (then the result
  is flagged not steady).
* sampling: torque, power, kinetic energy and the section flux are sampled
  ``samples_per_revolution`` times per revolution.
* filling: particles are placed on a jittered lattice in the free space from the bottom up; if
  the target mass does not fit at once, the bed settles for ``settle_time`` (in periodic mode
  without friction) and the free space is topped up, at most ``fill_rounds`` times; in periodic
  mode the material's friction then returns for one more ``settle_time`` (solver.conveyor).

Resolution: ``quick`` puts 2.4 particle diameters across the channel and at least 6 along a
pitch, whichever is finer (never finer than the material's own particles), moved out of the
flight-rim entrapment band (clearance, 2 clearance) by :func:`clear_of_entrapment`: a parcel in
that band is caught between the rim and the housing and driven into the housing by the
kinematic screw. Session-1 runs at 4 and 2.5 across on the seed 004 screw (7.75 and 12.4 mm
parcels, clearance 6 mm: both inside the widened band) stopped at the engine's 20 % overlap
limit; at 2.4 across (12.9 mm, just above the band) a 1 m run at 200 rpm ran 10 revolutions with
a largest overlap of 13 %. Seed 002's own particles are 8.3 diameters across its channel
(``paper``).

The pitch rule (session 5): seed 002's screw has a short pitch for its channel (75 mm against
50 mm), and 2.4 across left 3.6 parcels of 20.8 mm along a pitch. A bulk as frictional as
its limestone (friction 0.5, rolling 0.4) then jammed between the flight faces: at 40 rpm and
fill 0.95 it conveyed at 0.33 of the capacity, against 0.53-0.56 at 4 across (12.5 mm, 6 per
pitch) and 0.66 with the seed's own 3 mm particles; the trend in friction reversed
(docs/validation.md, "Conveyor"). 6 per pitch gives seed 002's screw 12.5 mm parcels and leaves
the seed 004 screw (12.9 mm parcels, 6.4 per pitch) as it was. The entrapment rule comes after
the pitch rule and wins: where its coarser way out is taken, a point can end below 6 per pitch
(the horizontal CCD's points with clearance 7.14 mm: 15 mm parcels, 5.4-5.7 per pitch), and
the parcel size then also moves with the pitch and screw-diameter factors (recorded per point,
``parameters.radii``).

Meshes: ``quick`` and ``smoke`` use DEM-resolution copies of the screw and housing meshes
(:func:`mesh_conveyor`: helix segment about one parcel diameter, at least
``MIN_DEM_SEGMENTS_PER_TURN`` per turn). The mesh-wall cost per particle grows with the
triangles per cell: the seed 002 screw at 24 instead of 48 segments per turn (2,784 instead of
10,560 triangles per two pitches) took 48 s instead of 88 s for the same quick run (same mass
flow within its error).

Length: in full mode ``quick`` and ``smoke`` simulate at most ``max_pitches`` = 4 pitches (the
inlet pitch and three conveying pitches, the control section one pitch before the outlet) and scale
torque, power and wear rate by length / simulated length -- seed 004's own premise that the
material fills the whole length, so the drive load per metre is uniform. Mass flow and shear
intensity are not scaled. The truncation is recorded (``simulated_length``,
``length_scale``) and its effect measured in benchmarks/README.md.

Filling: ``quick`` tops up 8 times (3 reached a fill of 0.39 of seed 002's free volume when 0.95
was asked, 8 reached 0.61, with 20.8 mm parcels settling with friction; coarse parcels do not
pack to the bulk density, and a shortfall is warned about). With the frictionless settling and
12.5 mm parcels the calibrated limestone reaches 0.86.

Design overlaps: ``quick`` 3 % at ``v_c`` (dt 4.8e-5 s for the seed 004 point; a 5 % run
reached 19 % overlap, close to the engine's limit). ``smoke`` keeps 5 % for its short test
screws.

The quick preset's coarse particles and soft contacts are chosen for its time budget (one seed
004 point in <= 20 s on one core); what they do to mass flow and power against ``paper`` is
measured in benchmarks/README.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Literal

from solver import _scaling

FidelityName = Literal["smoke", "quick", "paper"]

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
        Fill/settle rounds when the target mass does not fit at once.
    settle_time : float
        Settling time between fill rounds, s.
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

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


#: The presets. Why these numbers: see the module docstring; the quick ones were set for the
#: time budget of issue 5 and measured (benchmarks/README.md, "Conveyor").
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
    "quick": Fidelity(
        name="quick",
        diameters_across=2.4,
        overlap_ratio=0.03,
        shear_modulus=None,
        rayleigh_fraction=0.2,
        min_revolutions=4,
        max_revolutions=8,
        window_revolutions=3,
        max_simulated_time=30.0,
        samples_per_revolution=60,
        fill_rounds=8,
        settle_time=0.1,
        mesh_edge_diameters=1.0,
        max_pitches=4,
        min_diameters_per_pitch=6.0,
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
    from geometry import _config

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
    conveyor : geometry.ScrewConveyor
    material : solver.materials.BulkMaterial
    speed_rpm : float
        > 0.

    Returns
    -------
    ResolvedFidelity
    """
    h = channel_depth(conveyor)
    if preset.diameters_across is None:
        scale = 1.0
    else:
        diameter = h / preset.diameters_across
        if preset.min_diameters_per_pitch is not None:
            diameter = min(diameter, conveyor.pitch / preset.min_diameters_per_pitch)
        scale = max(1.0, diameter / (2.0 * material.max_radius))
        scale = clear_of_entrapment(scale, material, conveyor.clearance, h)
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
    )

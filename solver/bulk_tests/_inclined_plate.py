"""Inclined plate: the wall friction angle, the inclination at which a bed slides on the wall.

The plate is the material's wall (a plane at z = 0) under a bed that is periodic in x and y,
``SIDE_DIAMETERS`` largest diameters square: an infinite plate and an infinite bed, with no
edges for the bed to spill over. Tilting a rigid infinite plate by theta about y is the same as
turning gravity the other way, ``g = 9.81 (sin theta, 0, -cos theta)`` in the plate's frame, and
that is what the test does (the engine's walls cannot tilt; its gravity is an attribute the
kernels read at every advance). The bed, made once:

* ``layers = 1``: a monolayer, spheres dropped at random (random sequential addition) onto the
  plate covering ``MONOLAYER_COVERAGE`` of it, apart from each other;
* ``layers >= 2``: a bed about ``layers`` diameters deep (solid fraction about 0.6), poured in
  batches from above (:func:`screwdoe.solver.bulk_tests.pour`) and settled.

Each trial inclination starts from that bed at rest: a new Simulation with its spheres (their
contact history starts afresh), settled for ``RESETTLE`` s under vertical gravity, gravity then
turned from vertical to theta over ``RAMP`` s and held for ``HOLD`` s (times for
REFERENCE_RADIUS spheres, Froude-scaled). The bed slid when its centre of mass accelerates down
the slope: its velocity, sampled ``CHECKS`` times over the hold, has grown at
``SLIDE_ACCELERATION`` g or more over the latest half of the samples. The inclination is bisected
inside ``bracket_deg`` until the interval between the steepest trial that held and the flattest
that slid is at most ``tolerance_deg`` wide; the wall friction angle is its midpoint, its
uncertainty half its width.

Sliding is acceleration, not displacement: below the onset the engine's spheres creep down the
plate at a steady speed when the rolling model is the constant torque. Measured on the monolayer
below, mu_w 0.3 (onset 16.70 deg): 0.11 mm/s at 10 deg, 0.34 at 15, 1.9 at 16, 4.8 at 16.64,
steady; none with the EPSD rolling spring (at 16.5 and 16.64 deg). The likely mechanism, not
instrumented: the constant torque acts on the spin of the step before, so the spin jitters from
step to step, and the jitter's contact-point velocity, through the tangential dashpot, lifts the
tangential force over the Coulomb cap once the spring is near it, truncating the spring each
time. The result records that speed at ``held_deg`` (``creep_speed``).

Reference (the physics check). One sphere on a plate at inclination theta, with wall friction
mu_w and wall rolling friction mu_r (this engine's rolling torque at a wall is capped at
mu_r R F_n, R the sphere's radius): at rest, friction must carry m g sin theta (possible while
tan theta <= mu_w) and the rolling torque the couple of that friction about the centre,
m g sin theta R (possible while tan theta <= mu_r). With mu_r > mu_w it holds up to
theta = atan(mu_w) and then slides without rolling (the sliding friction's couple
mu_w m g cos theta R stays below the rolling cap). A monolayer of such spheres is that sphere
many times over (equal accelerations: they do not press on each other). A sphere that slides
accelerates at a = g (sin theta - mu_w cos theta), da/dtheta = g / cos(theta_w) at the onset,
so a trial less than ``SLIDE_ACCELERATION cos(theta_w)`` rad above the onset holds:
``detection_limit_deg``, the most a trial that held can lie above the onset.

A deeper bed slides on the plate as a block, rolls on it, or shears inside (a cohesionless bed
where the wall friction exceeds the internal friction); the result's ``base_speed_ratio`` and
``slip_ratio`` of the flattest sliding trial tell which.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

import screwdoe._validation as validate
from screwdoe.solver import Box

from . import _pour

#: The bed's side, in largest particle diameters (as the poured bulk density's box).
SIDE_DIAMETERS = 8.0
#: Plate area the spheres of a monolayer cover (random sequential addition jams near 0.547).
MONOLAYER_COVERAGE = 0.4
#: Solid fraction the deeper bed's count is sized for (a poured bed settles near 0.6).
_BED_FRACTION = 0.6
#: The deeper bed is poured in batches of about this many diameters of bed each.
_BATCH_LAYERS = 1.5
#: The bed slid when its centre of mass accelerates down the slope at this many g or more: a
#: sliding sphere 0.055 deg above the onset at 17 deg (module docstring); the creep below the
#: onset keeps its speed within 1e-4 m/s2.
SLIDE_ACCELERATION = 1e-3
#: Phases of a trial for REFERENCE_RADIUS spheres, s (Froude-scaled): re-settling at rest,
#: turning gravity, holding the inclination; and the pour's batch interval and settle.
RESETTLE = 0.05
RAMP = 0.1
HOLD = 0.5
_INTERVAL = 0.07
_SETTLE = 0.5
#: Steps between the callbacks that turn gravity and sum the bed's downslope displacement.
_EVERY = 20
#: Samples of the bed's velocity over the hold; a trial checks for sliding (and stops early
#: when it slid) at each from the second on.
CHECKS = 10
#: A sphere touches the plate when its gap is below this fraction of its radius.
_CONTACT_GAP = 0.05


@dataclass(frozen=True)
class PlateTrial:
    """One inclination of the plate (:func:`inclined_plate`).

    Attributes
    ----------
    inclination_deg : float
    slid : bool
        The centre of mass accelerated down the slope (module docstring).
    acceleration : float
        Its downslope acceleration over the latest half of the samples, m/s2.
    displacement : float
        Downslope displacement of the bed's centre of mass over the trial, m.
    velocity : float
        Its downslope velocity at the end, m/s (a steady creep where the bed held).
    base_speed_ratio : float
        Mean downslope velocity of the spheres touching the plate over the bed's (1: the bed
        moves as a block; below 1: it shears inside), at the end; NaN when the bed is at rest.
    slip_ratio : float
        Mean slip velocity at the plate of the spheres touching it over their mean velocity (1:
        they slide, 0: they roll), at the end; NaN when they are at rest.
    simulated_time : float
        s.
    """

    inclination_deg: float
    slid: bool
    acceleration: float
    displacement: float
    velocity: float
    base_speed_ratio: float
    slip_ratio: float
    simulated_time: float

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True)
class InclinedPlateResult:
    """The wall friction angle from an inclined plate (:func:`inclined_plate`).

    Attributes
    ----------
    wall_friction_angle_deg : float
        Midpoint of [held_deg, slid_deg], deg; NaN when the bracket did not enclose the onset.
    uncertainty_deg : float
        Half of slid_deg - held_deg, deg.
    held_deg : float
        Steepest inclination at which the bed held, deg (NaN: it slid at every one).
    slid_deg : float
        Flattest inclination at which it slid, deg (NaN: it held at every one).
    detection_limit_deg : float
        How far above the onset a sliding sphere's trial can hold (module docstring), deg.
    base_speed_ratio, slip_ratio : float
        Of the trial at slid_deg (:class:`PlateTrial`): how the bed moved there.
    creep_speed : float
        Downslope speed at the end of the trial at held_deg, m/s (module docstring).
    layers : int
        1: a monolayer; more: the bed's depth in diameters.
    bracket_deg : tuple of float
        The inclinations bisected between, deg.
    tolerance_deg : float
        Widest accepted [held_deg, slid_deg], deg.
    hold_time, ramp_time : float
        Of each trial, s.
    slide_acceleration : float
        Acceleration that counts as sliding, m/s2.
    trials : tuple of PlateTrial
        In the order run.
    run : RunRecord
        Particles, scale, modulus; the kinetic energy and simulated time are the last trial's,
        the wall time the whole test's (bed included).
    """

    wall_friction_angle_deg: float
    uncertainty_deg: float
    held_deg: float
    slid_deg: float
    detection_limit_deg: float
    base_speed_ratio: float
    slip_ratio: float
    creep_speed: float
    layers: int
    bracket_deg: tuple
    tolerance_deg: float
    hold_time: float
    ramp_time: float
    slide_acceleration: float
    trials: tuple
    run: _pour.RunRecord

    @property
    def wall_friction(self) -> float:
        """tan(wall_friction_angle_deg): the bed's effective friction coefficient on the wall."""
        return math.tan(math.radians(self.wall_friction_angle_deg))

    def to_dict(self) -> dict:
        """All fields as plain data (the trials as a list of dicts)."""
        d = {k: v for k, v in asdict(self).items() if k not in ("trials", "run")}
        d.update(bracket_deg=list(self.bracket_deg), trials=[t.to_dict() for t in self.trials],
                 run=self.run.to_dict())  # fmt: skip
        return d

    def to_frame(self) -> pd.DataFrame:
        """One row per trial, sorted by inclination."""
        frame = pd.DataFrame([t.to_dict() for t in self.trials])
        return frame.sort_values("inclination_deg", ignore_index=True)


def inclined_plate(material, *, scale: float = 1.0, youngs_modulus: float | None = None,
                   layers: int = 4, bracket_deg=(0.0, 60.0), tolerance_deg: float = 0.25,
                   seed: int = 0) -> InclinedPlateResult:  # fmt: skip
    """The inclination at which a bed of ``material`` slides on its wall (module docstring).

    Parameters
    ----------
    material : screwdoe.solver.materials.BulkMaterial or str
        A material or a name :func:`screwdoe.solver.materials.get` knows.
    scale : float
        Coarse-graining factor on the material's DEM radii (1: its own particles).
    youngs_modulus : float, optional
        Particle Young's modulus, Pa (default the material's own).
    layers : int
        1: a monolayer of spheres apart from each other; >= 2: a poured bed this many largest
        diameters deep.
    bracket_deg : (float, float)
        Inclinations to bisect between, deg (0 <= low < high < 90).
    tolerance_deg : float
        Widest accepted interval between the trial that held and the one that slid, deg (> 0).
    seed : int
        Seed of the bed's placement.

    Returns
    -------
    InclinedPlateResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus, layers, bracket or tolerance.
    """
    mat = _pour.material_of(material)
    layers = validate.positive_int("layers", layers)
    try:
        lo, hi = (float(b) for b in bracket_deg)
    except (TypeError, ValueError):
        lo = hi = math.nan
    if not (0.0 <= lo < hi < 90.0):
        raise ValueError(
            f"bracket_deg must be (low, high) with 0 <= low < high < 90 deg, got {bracket_deg!r}"
        )
    tolerance = validate.positive("tolerance_deg", tolerance_deg, unit="deg")
    tm = _pour.scaled_material(mat, scale, youngs_modulus)
    start = time.perf_counter()
    bed = _make_bed(tm, layers, seed)
    kt = tm.time_factor
    g = _pour.STANDARD_GRAVITY
    trial = _Trial(tm, bed, RESETTLE * kt, RAMP * kt, HOLD * kt, SLIDE_ACCELERATION * g)
    trials = []

    def run(theta):
        result, sim = trial(theta)
        trials.append(result)
        return result.slid, sim

    sim = None
    held = slid = math.nan
    top_slid, sim = run(hi)
    bottom_slid = False
    if lo > 0.0 and top_slid:
        bottom_slid, sim = run(lo)
    if top_slid and not bottom_slid:
        held, slid = lo, hi
        while slid - held > tolerance * (1 + 1e-9):
            mid = 0.5 * (held + slid)
            went, sim = run(mid)
            if went:
                slid = mid
            else:
                held = mid
    elif not top_slid:
        held = hi
    else:
        slid = lo
    at = next((t for t in trials if t.inclination_deg == slid), None)
    below = next((t for t in trials if t.inclination_deg == held), None)
    onset = math.radians(0.5 * (held + slid)) if math.isfinite(held + slid) else math.radians(hi)
    limit = SLIDE_ACCELERATION * math.cos(onset)
    return InclinedPlateResult(
        wall_friction_angle_deg=0.5 * (held + slid),
        uncertainty_deg=0.5 * (slid - held),
        held_deg=held,
        slid_deg=slid,
        detection_limit_deg=math.degrees(limit),
        base_speed_ratio=at.base_speed_ratio if at else math.nan,
        slip_ratio=at.slip_ratio if at else math.nan,
        creep_speed=below.velocity if below else math.nan,
        layers=layers,
        bracket_deg=(lo, hi),
        tolerance_deg=tolerance,
        hold_time=trial.hold,
        ramp_time=trial.ramp,
        slide_acceleration=trial.slide,
        trials=tuple(trials),
        run=_pour.run_record(sim, tm, start, seed),
    )


@dataclass(frozen=True)
class _Bed:
    """The settled bed every trial starts from: its spheres by phase and the period."""

    positions: dict
    radii: dict
    side: float


def _make_bed(tm, layers, seed) -> _Bed:
    r = tm.radius
    d = 2.0 * r
    side = SIDE_DIAMETERS * d
    periodic = {"x": (0.0, side), "y": (0.0, side)}
    sim = _pour.simulation(tm, periodic=periodic)
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tm.engine.wall_name)
    phases = _pour.phases_of(tm)
    if layers == 1:
        # spheres placed apart just above the plate (centres at most 0.1 radius above a touch)
        area = sum(f * math.pi * rp**2 for rp, f in phases.values())
        count = max(1, int(round(MONOLAYER_COVERAGE * side**2 / area)))
        ids = {}
        for k, (name, (rp, f)) in enumerate(sorted(phases.items(), key=lambda kv: -kv[1][0])):
            ids[name] = sim.fill(Box((0.0, 0.0, 0.0), (side, side, 2.2 * rp)), rp,
                                 name, count=int(round(f * count)), seed=seed * 31 + k)  # fmt: skip
        sim.run(_SETTLE * tm.time_factor)
    else:
        volume = sum(f * 4.0 / 3.0 * math.pi * rp**3 for rp, f in phases.values())
        batches = max(1, int(math.ceil(layers / _BATCH_LAYERS)))
        count = int(round(_BED_FRACTION * side**2 * layers * d / volume / batches))
        z0 = (layers + 2.0) * d
        region = Box((0.0, 0.0, z0), (side, side, z0 + 4.0 * _BATCH_LAYERS * d))
        kt = tm.time_factor
        ids = _pour.pour(sim, region, None, phases, batches=batches, count=count,
                         interval=_INTERVAL * kt, settle=_SETTLE * kt, first_seed=seed,
                         speed=_pour.POUR_SPEED * kt)  # fmt: skip
    order = sim.ids
    pos, rad = sim.positions, sim.radii
    at = {name: np.searchsorted(order, i) for name, i in ids.items() if len(i)}
    return _Bed({n: pos[k] for n, k in at.items()}, {n: rad[k] for n, k in at.items()}, side)


class _Trial:
    """Runs one inclination from the bed at rest: ``trial(theta_deg) -> (PlateTrial, sim)``."""

    def __init__(self, tm, bed, resettle, ramp, hold, slide):
        self.tm, self.bed = tm, bed
        self.resettle, self.ramp, self.hold, self.slide = resettle, ramp, hold, slide

    def __call__(self, theta_deg):
        tm, bed = self.tm, self.bed
        periodic = {"x": (0.0, bed.side), "y": (0.0, bed.side)}
        sim = _pour.simulation(tm, periodic=periodic, skin_fraction=0.3)
        sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tm.engine.wall_name)
        for name, pos in bed.positions.items():
            sim.add_particles(pos, bed.radii[name], name)
        sim.run(self.resettle)
        tilt = _Tilt(sim, math.radians(theta_deg), self.ramp)
        sim.run(self.ramp, callback=tilt, every=_EVERY)
        times, speeds = [sim.time], [_motion(sim)[0]]
        acceleration, slid = math.nan, False
        for k in range(1, CHECKS + 1):
            sim.run(self.hold / CHECKS, callback=tilt, every=_EVERY)
            times.append(sim.time)
            speeds.append(_motion(sim)[0])
            if k >= 2:
                j = k // 2
                acceleration = (speeds[k] - speeds[j]) / (times[k] - times[j])
                if acceleration >= self.slide:
                    slid = True
                    break
        v, base, slip = _motion(sim)
        trial = PlateTrial(
            inclination_deg=float(theta_deg),
            slid=slid,
            acceleration=float(acceleration),
            displacement=float(tilt.displacement),
            velocity=v,
            base_speed_ratio=base,
            slip_ratio=slip,
            simulated_time=float(sim.time),
        )
        return trial, sim


class _Tilt:
    """A ``run`` callback: turns gravity to ``theta`` over ``ramp`` s and sums the bed's
    downslope displacement (its centre of mass's velocity over each callback interval)."""

    def __init__(self, sim, theta, ramp):
        self.theta, self.ramp = theta, ramp
        self.t0 = sim.time
        self.masses = sim.masses
        self.mass = float(self.masses.sum())
        self.displacement = 0.0
        self.g = float(np.linalg.norm(sim.gravity))

    def __call__(self, sim):
        vx = float(self.masses @ sim.velocities[:, 0]) / self.mass
        self.displacement += vx * _EVERY * sim.dt
        angle = self.theta * min(1.0, (sim.time - self.t0) / self.ramp)
        sim.gravity = np.array([self.g * math.sin(angle), 0.0, -self.g * math.cos(angle)])


def _motion(sim):
    """(centre-of-mass downslope velocity, base_speed_ratio, slip_ratio) of ``sim``'s bed."""
    m, v, w = sim.masses, sim.velocities, sim.angular_velocities
    rad, z = sim.radii, sim.positions[:, 2]
    vx = float(m @ v[:, 0]) / float(m.sum())
    touching = z - rad < _CONTACT_GAP * rad
    base = slip = math.nan
    if touching.any():
        vb = float(v[touching, 0].mean())
        # contact point at -r z: its velocity v + w x (-r z) along x is v_x - r w_y
        vc = float((v[touching, 0] - rad[touching] * w[touching, 1]).mean())
        scale = 1e-6 * math.sqrt(abs(float(np.linalg.norm(sim.gravity))) * float(rad.max()))
        if abs(vx) > scale:
            base = vb / vx
        if abs(vb) > scale:
            slip = vc / vb
    return vx, base, slip

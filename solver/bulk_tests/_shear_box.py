"""Direct shear box (Casagrande; 60 x 60 mm as in seed 004) and the Mohr-Coulomb yield locus.

The box is square, ``box_length`` wide, in two halves of ``HALF_HEIGHT_DIAMETERS`` particle
diameters each (ASTM D3080 asks for a box at least 10 and a sample at least 6 largest
diameters). The lower half (floor and walls) moves along +x at the shear velocity while the
upper half stays, as in seed 004 section 2.3 ("the lower part of the shear box was moving at a
constant speed of 0.001 m/s, while the upper part remained stationary"). Both halves carry
horizontal flanges at the shear plane (``GAP_RADII`` radii apart) that close the strip each
half uncovers as it moves. A loading lid rests on the sample. For each normal stress a fresh
sample is made the same way:

1. the box is filled at random (the same seed each time) and settles under gravity;
2. the lid comes down and holds the normal stress on the shear plane (the lid's stress plus the
   weight of the upper half's material per area) with a servo: every ``SERVO_EVERY`` steps the
   lid's speed is set to ``-SERVO_SPEED`` times the relative stress error (clipped to +-1),
   until the stress has held within ``CONSOLIDATION_TOLERANCE`` for ``CONSOLIDATION_HOLD``;
3. the lower half moves ``displacement`` (default ``TRAVEL`` = 25 % of the box) at
   ``shear_velocity`` with the servo on. A real box's 10 % travel is tens of grains; in a box
   ten grains wide it is one, and the loose samples were still hardening at its end (the
   library limestone's traction at 15 kPa rose from 6.3 to 8.7 kPa over the last third, seed
   0). 25 %, the most the flanges allow, is 2.5 grains: at 10 and 15 kPa the traction then
   levels off after about 15 % and fluctuates by some 15 %; at 5 kPa it still rises.

What is measured. The shear and normal stresses are the traction the material carries across
the shear plane: the force of the particle-particle contacts whose branch vectors cross the
horizontal plane in the middle of the gap between the halves (:func:`contact_traction`), over
the box's area. No part of the box crosses that plane, so the traction is the shear strength of
the material itself. The walls' reaction (the x force on the still upper half and lid) is
recorded beside it (``wall_shear_stress``, with the lid's ``lid_normal_stress``), but it is not
the material's strength in a box ten particles wide: the top edge of the moving half's trailing
wall ploughs through the particles just above the shear plane, and that force does not scale
with the normal stress (measured: an x force of 1070, 1040 and 1080 Pa on that flange at 5, 10
and 15 kPa at 10 % travel, three quarters of the walls' locus's 1440 Pa intercept;
docs/validation.md). In a real box the edge acts on a strip one grain wide along a perimeter
hundreds of grains long.

The peak shear stress is the largest of the traction curve smoothed over 5 % of the travel
(with the normal traction at the same point); the steady one its mean over the last third
(standard error from 4 batch means), with the normal traction's mean over the same records. The
two yield loci are straight lines fitted through (normal, peak) and (normal, steady) points
(:func:`fit_yield_locus`).

Shear rate. The seed's 0.001 m/s is quasi-static by a wide margin; seed 004 also found no
difference in the shear results below 0.1 m/s. The measure of how far a granular flow is from
quasi-static is the inertial number ``I = gamma_dot d sqrt(rho_s / sigma)`` (GDR MiDi, Eur.
Phys. J. E 14 (2004) 341-365: quasi-static for I below about 1e-3, where mu(I) has risen by
less than 1e-3 * (mu_2 - mu_s) / I_0 ~ 0.1 % over mu_s). The result records ``I`` with
``gamma_dot = shear_velocity / sample height`` (the shear zone of a box this small spans the
sample) so a faster, cheaper velocity can be checked: the tests shear at 0.01 m/s, I = 8.8e-4
at 5 kPa and 5.3e-4 at 15 kPa for 6 mm limestone spheres (at the bound, not far below it).

Missing in the engine (so emulated here): walls translating at a prescribed speed, and a
servo-controlled wall. Both are mesh walls rotating about an axis 1 km away
(:mod:`screwdoe.solver.bulk_tests._box`), the lid's speed set from a ``run`` callback.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from screwdoe.solver import Box

from . import _box, _pour
from ._yield_locus import YieldLocus, fit_yield_locus

#: Seed 004 section 2.3's box, m, and its shear velocity, m/s.
BOX_LENGTH = 0.06
SHEAR_VELOCITY = 0.001

#: Default travel of the lower half, a fraction of the box (module docstring).
TRAVEL = 0.25
#: Each half of the sample, in largest particle diameters (ASTM D3080: a sample >= 6 d tall).
HALF_HEIGHT_DIAMETERS = 3.0
#: Vertical gap between the two halves' flanks, in particle radii (narrow enough that no sphere
#: escapes, wide enough that the flanges never touch one sphere from both sides at once).
GAP_RADII = 0.2
#: Solid fraction of random sequential addition the fill region is sized for (it jams near 0.38).
_FILL_FRACTION = 0.25
#: Servo: steps between lid updates, and the lid's speed at a 100 % stress error for
#: REFERENCE_RADIUS spheres, m/s (Froude-scaled). Stable for the soft moduli of the presets
#: (a bed's constrained modulus of a few MPa): the lid's correction over SERVO_EVERY steps is a
#: fraction of the error.
SERVO_EVERY = 20
SERVO_SPEED = 0.06
#: Consolidation ends when the normal stress's running mean has stayed within this relative
#: tolerance for CONSOLIDATION_HOLD s (REFERENCE_RADIUS spheres), or after CONSOLIDATION_MAX s.
CONSOLIDATION_TOLERANCE = 0.03
CONSOLIDATION_HOLD = 0.03
CONSOLIDATION_MAX = 0.6
#: Settling time of the filled box before the lid comes down, s (REFERENCE_RADIUS spheres).
_SETTLE = 0.25
#: Records of the shear curve over the travel.
_RECORDS = 100


@dataclass(frozen=True)
class ShearTest:
    """One sample sheared at one normal stress (:func:`direct_shear`).

    Attributes
    ----------
    target_normal_stress : float
        Pa.
    normal_stress : float
        Normal contact traction on the shear plane, mean over the last third of the travel, Pa
        (module docstring).
    peak_normal_stress, peak_shear_stress : float
        Normal and shear contact traction at the peak of the smoothed shear curve, Pa.
    peak_displacement : float
        Travel at the peak, m.
    steady_shear_stress, steady_shear_stress_stderr : float
        Shear contact traction: mean over the last third of the travel and its standard error,
        Pa.
    wall_shear_stress : float
        The walls' reaction over the same records: x force on the upper half and the lid over
        the box's area, Pa (not the material's strength: module docstring).
    lid_normal_stress : float
        The servo's normal stress (lid plus the upper half's weight), mean over the travel, Pa.
    dilation : float
        Rise of the lid over the travel, m (negative: the sample compacted).
    sample_height : float
        Lid height at the end of consolidation, m.
    consolidated_bulk_density : float
        Sample mass over box area times sample height, kg/m3.
    inertial_number : float
        ``shear_velocity / sample_height * d * sqrt(rho_s / lid_normal_stress)`` (module
        docstring).
    max_overlap_ratio : float
        Largest overlap / radius at the last step.
    n_particles : int
    curve : pandas.DataFrame
        ``displacement`` (m); ``shear_stress``, ``normal_stress`` (the contact traction),
        ``wall_shear_stress``, ``lid_normal_stress`` (Pa); ``lid_height`` (m).
    wall_time : float
        s.
    """

    target_normal_stress: float
    normal_stress: float
    peak_normal_stress: float
    peak_shear_stress: float
    peak_displacement: float
    steady_shear_stress: float
    steady_shear_stress_stderr: float
    wall_shear_stress: float
    lid_normal_stress: float
    dilation: float
    sample_height: float
    consolidated_bulk_density: float
    inertial_number: float
    max_overlap_ratio: float
    n_particles: int
    curve: pd.DataFrame
    wall_time: float

    def to_dict(self) -> dict:
        """The scalars as a plain dict, the curve as lists."""
        d = {k: v for k, v in asdict(self).items() if k != "curve"}
        d["curve"] = self.curve.to_dict(orient="list")
        return d


@dataclass(frozen=True)
class ShearBoxResult:
    """Direct shear tests at several normal stresses and their yield loci.

    Attributes
    ----------
    tests : tuple of ShearTest
        In the order of the normal stresses.
    peak, steady : YieldLocus
        Fitted through (normal_stress, peak_shear_stress) and (normal_stress,
        steady_shear_stress): the peak and the steady (critical-state) friction angle and
        cohesion with their standard errors.
    shear_velocity : float
        m/s.
    box_length : float
        m.
    displacement : float
        Travel of the lower half, m.
    run : RunRecord
        Particles, scale and modulus; the final kinetic energy and the simulated time are the
        last sample's, the wall time all samples'.
    """

    tests: tuple
    peak: YieldLocus
    steady: YieldLocus
    shear_velocity: float
    box_length: float
    displacement: float
    run: _pour.RunRecord

    @property
    def friction_angle_deg(self) -> float:
        """The steady internal friction angle, deg."""
        return self.steady.friction_angle_deg

    def to_dict(self) -> dict:
        """All fields as plain data."""
        d = {k: getattr(self, k) for k in ("shear_velocity", "box_length", "displacement")}
        d.update(tests=[t.to_dict() for t in self.tests], peak=self.peak.to_dict(),
                 steady=self.steady.to_dict(), run=self.run.to_dict())  # fmt: skip
        return d

    def to_frame(self) -> pd.DataFrame:
        """One row per normal stress (the scalars of each ShearTest)."""
        return pd.DataFrame([{k: v for k, v in t.to_dict().items() if k != "curve"}
                             for t in self.tests])  # fmt: skip


def direct_shear(material, normal_stresses=(3e3, 6e3, 9e3), *, scale: float = 1.0,
                 youngs_modulus: float | None = None, shear_velocity: float = SHEAR_VELOCITY,
                 box_length: float = BOX_LENGTH, displacement: float | None = None,
                 seed: int = 0) -> ShearBoxResult:  # fmt: skip
    """Shear ``material`` in a direct shear box at each normal stress (module docstring).

    Parameters
    ----------
    material : screwdoe.solver.materials.BulkMaterial
    normal_stresses : sequence of float
        Normal stresses on the shear plane, Pa (>= 2 distinct values, each > 0).
    scale : float
        Coarse-graining factor on the material's DEM radii (1: its own particles).
    youngs_modulus : float, optional
        Particle Young's modulus, Pa (default the material's own).
    shear_velocity : float
        Speed of the lower half, m/s (> 0; seed 004: 0.001).
    box_length : float
        Side of the square box, m (>= 10 largest particle diameters).
    displacement : float, optional
        Travel of the lower half, m (default ``TRAVEL`` of the box; > 0 and <= 25 % of it).
    seed : int
        Seed of the fill (the same for every normal stress).

    Returns
    -------
    ShearBoxResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus, stresses, velocity, box or displacement.
    """
    tm = _pour.scaled_material(material, scale, youngs_modulus)
    sigmas = [float(s) for s in np.atleast_1d(np.asarray(normal_stresses, dtype=float))]
    if len(set(sigmas)) < 2 or not all(math.isfinite(s) and s > 0 for s in sigmas):
        raise ValueError(
            f"normal_stresses must hold >= 2 distinct stresses > 0 Pa, got {normal_stresses!r}"
        )
    if not (math.isfinite(shear_velocity) and shear_velocity > 0):
        raise ValueError(f"shear_velocity must be > 0 m/s, got {shear_velocity!r}")
    d = 2.0 * tm.radius
    if not (math.isfinite(box_length) and box_length >= 10.0 * d * (1 - 1e-9)):
        raise ValueError(
            f"box_length must be >= 10 particle diameters ({10 * d:.4g} m), got {box_length!r}"
        )
    travel = TRAVEL * box_length if displacement is None else float(displacement)
    if not (math.isfinite(travel) and 0 < travel <= 0.25 * box_length):
        raise ValueError(
            f"displacement must be in (0, {0.25 * box_length:.4g}] m (25 % of the box), got "
            f"{displacement!r}"
        )
    start = time.perf_counter()
    runs = [_shear_one(tm, material, s, shear_velocity, box_length, travel, seed) for s in sigmas]
    tests = tuple(t for t, _ in runs)
    normal = [t.normal_stress for t in tests]
    return ShearBoxResult(
        tests=tests,
        peak=fit_yield_locus(
            [t.peak_normal_stress for t in tests], [t.peak_shear_stress for t in tests]
        ),  # fmt: skip
        steady=fit_yield_locus(
            normal,
            [t.steady_shear_stress for t in tests],
            [t.steady_shear_stress_stderr for t in tests],
        ),  # fmt: skip
        shear_velocity=float(shear_velocity),
        box_length=float(box_length),
        displacement=travel,
        run=_pour.run_record(runs[-1][1], tm, start, seed),
    )


def contact_traction(sim, planes):
    """Force of the particles below each horizontal plane on those above it, from the
    particle-particle contacts whose branch vector crosses it: (len(planes), 3) float, N.

    Read from the engine's state after a step: the Hertz force of each overlap and the Mindlin
    spring kept in the contact history (the dashpots, which vanish in quasi-static shear, are
    left out). Wall contacts are not counted: this is the traction the material itself carries
    across the plane, whatever the box's walls, flanges and gap do.
    """
    pos, rad, mat = sim._pos, sim._rad, sim._mat
    start, nbr, hist = sim._start, sim._nbr, sim._hist
    out = np.zeros((len(planes), 3))
    if nbr.size == 0:
        return out
    i = np.repeat(np.arange(pos.shape[0]), np.diff(start))
    j = nbr.astype(np.int64)
    zi, zj = pos[i, 2], pos[j, 2]
    lo, hi = np.minimum(zi, zj), np.maximum(zi, zj)
    cross = np.zeros(i.size, dtype=bool)
    for z in planes:
        cross |= (lo < z) & (hi >= z)
    e = np.flatnonzero(cross)
    i, j, lo, hi = i[e], j[e], lo[e], hi[e]
    branch = pos[i] - pos[j]
    period = sim._period  # minimum image along periodic axes (0: not periodic)
    wrap = period > 0
    branch[:, wrap] -= period[wrap] * np.round(branch[:, wrap] / period[wrap])
    dist = np.linalg.norm(branch, axis=1)
    rsum = rad[i] + rad[j]
    delta = rsum - dist
    touch = delta > 0.0
    e, i, j, branch, dist, delta = e[touch], i[touch], j[touch], branch[touch], dist[touch], \
        delta[touch]  # fmt: skip
    lo, hi = lo[touch], hi[touch]
    p = sim._prm[mat[i], mat[j]]
    r_eff = rad[i] * rad[j] / (rad[i] + rad[j])
    a = np.sqrt(r_eff * delta)
    n = branch / dist[:, None]
    force = (4.0 / 3.0 * p["e_star"] * a * delta)[:, None] * n
    force -= (8.0 * p["g_star"] * a)[:, None] * hist[e, :3]
    # on the particle above: i's force if i is the upper one, else j's (the opposite)
    up = np.where(pos[i, 2] > pos[j, 2], 1.0, -1.0)[:, None] * force
    for k, z in enumerate(planes):
        m = (lo < z) & (hi >= z)
        out[k] = up[m].sum(axis=0)
    return out


def _smoothed(x):
    """``x`` averaged over 5 records (the ends kept as they are)."""
    out = np.convolve(x, np.ones(5) / 5.0, mode="same")
    out[:2], out[-2:] = x[:2], x[-2:]
    return out


def _box_meshes(half, z_shear, gap, z_top, flange):
    lower = _box.quads([_box.rectangle((-half, half), (-half, half), 0.0)]
                       + _box.side_walls(half, (0.0, z_shear))
                       + _box.flange(half, flange, z_shear))  # fmt: skip
    upper = _box.quads(_box.side_walls(half, (z_shear + gap, z_top))
                       + _box.flange(half, flange, z_shear + gap))  # fmt: skip
    return lower, upper


class _Servo:
    """The lid's servo and the running sums of the stresses (a ``run`` callback).

    ``plane`` (m, set for the shear) is the height of the shear plane: the traction of the
    contacts crossing it (:func:`contact_traction`) is summed with the walls' reaction.
    """

    def __init__(self, sim, lid, drive, area, target, weight_stress, speed, every):
        self.sim, self.lid, self.drive = sim, lid, drive
        self.area, self.target, self.weight = area, target, weight_stress
        self.speed, self.every = speed, every
        self.lid_height = 0.0
        self.walls = ()
        self.plane = None
        self.reset()

    def reset(self):
        self.n, self.sigma, self.tau_wall = 0, 0.0, 0.0
        self.traction = np.zeros(3)

    def __call__(self, sim):
        # the lid moved at the drive's speed over the last `every` steps
        self.lid_height += self.drive.speed * self.every * sim.dt
        sigma = sim.wall_force(self.lid)[2] / self.area + self.weight
        error = (self.target - sigma) / self.target
        self.drive.speed = -self.speed * min(1.0, max(-1.0, error))
        self.n += 1
        self.sigma += sigma
        self.tau_wall += sum(sim.wall_force(w)[0] for w in self.walls) / self.area
        if self.plane is not None:
            self.traction += contact_traction(sim, [self.plane])[0] / self.area


def _shear_one(tm, material, sigma, velocity, length, travel, seed):
    """(ShearTest, its Simulation) of one sample at normal stress ``sigma`` (Pa)."""
    t0 = time.perf_counter()
    eng, r, kt = tm.engine, tm.radius, tm.time_factor
    d = 2.0 * r
    half = 0.5 * length
    height = 2.0 * HALF_HEIGHT_DIAMETERS * d
    phases = _pour.phases_of(tm)
    volume = sum(f * 4.0 / 3.0 * math.pi * rp**3 for rp, f in phases.values())
    solid_density = sum(f * p.density for (_, f), p in zip(phases.values(), eng.material.phases,
                                                           strict=True))  # fmt: skip
    fraction = material.bulk_density / solid_density
    count = int(round(fraction * length**2 * height / volume))
    fill_top = height * fraction / _FILL_FRACTION
    z_top = fill_top + 2.0 * d
    sim = _pour.simulation(tm, skin_fraction=0.3, wall_history_slots=8)
    lower_drive = _box.Drive()
    lower_mesh, upper_mesh = _box_meshes(half, 0.5 * height, GAP_RADII * r, z_top, travel + 2 * d)
    _box.translating_mesh(sim, lower_mesh, eng.wall_name, "x", lower_drive, "lower box",
                          at=(0.0, 0.0, 0.5 * height))  # fmt: skip
    upper = sim.add_mesh(upper_mesh, eng.wall_name, name="upper box")
    region = Box((-half + r, -half + r, r), (half - r, half - r, fill_top))
    for k, (name, (rp, f)) in enumerate(sorted(phases.items(), key=lambda kv: -kv[1][0])):
        sim.fill(region, rp, name, count=int(round(f * count)), seed=seed * 31 + k)
    sim.run(_SETTLE * kt)
    top = float((sim.positions[:, 2] + sim.radii).max())
    lid_drive = _box.Drive()
    lid_z = top + 0.25 * r
    plate = _box.quads([_box.rectangle((-half, half), (-half, half), lid_z)])
    lid = _box.translating_mesh(sim, plate, eng.wall_name, "z", lid_drive, "lid",
                                at=(0.0, 0.0, lid_z))  # fmt: skip
    area = length**2
    above = sim.positions[:, 2] > 0.5 * height
    weight = float(sim.masses[above].sum()) * abs(sim.gravity[2]) / area
    servo = _Servo(sim, lid, lid_drive, area, sigma, weight, SERVO_SPEED * kt, SERVO_EVERY)
    servo.lid_height = lid_z
    # consolidate
    chunk = CONSOLIDATION_HOLD * kt / 3.0
    held, spent = 0, 0.0
    while spent < CONSOLIDATION_MAX * kt and held < 3:
        servo.reset()
        sim.run(chunk, callback=servo, every=SERVO_EVERY)
        spent += chunk
        mean = servo.sigma / max(servo.n, 1)
        held = held + 1 if abs(mean - sigma) < CONSOLIDATION_TOLERANCE * sigma else 0
    sample_height = servo.lid_height
    density = float(sim.masses.sum()) / (area * sample_height)
    # shear
    servo.walls = (upper, lid)
    servo.plane = 0.5 * height + 0.5 * GAP_RADII * r  # the middle of the gap
    lower_drive.speed = float(velocity)
    rows = []
    step_travel = travel / _RECORDS
    for i in range(_RECORDS):
        servo.reset()
        sim.run(step_travel / velocity, callback=servo, every=SERVO_EVERY)
        n = max(servo.n, 1)
        rows.append(((i + 1) * step_travel, servo.traction[0] / n, servo.traction[2] / n,
                     servo.tau_wall / n, servo.sigma / n, servo.lid_height))  # fmt: skip
    lower_drive.speed = 0.0
    curve = pd.DataFrame(rows, columns=["displacement", "shear_stress", "normal_stress",
                                        "wall_shear_stress", "lid_normal_stress",
                                        "lid_height"])  # fmt: skip
    tau = curve["shear_stress"].to_numpy()
    sig = curve["normal_stress"].to_numpy()
    smooth_tau = _smoothed(tau)
    k_peak = int(np.argmax(smooth_tau))
    tail = slice(_RECORDS - _RECORDS // 3, None)
    batches = np.array([b.mean() for b in np.array_split(tau[tail], 4)])
    lid_sigma = float(curve["lid_normal_stress"].mean())
    test = ShearTest(
        target_normal_stress=float(sigma),
        normal_stress=float(sig[tail].mean()),
        peak_normal_stress=float(_smoothed(sig)[k_peak]),
        peak_shear_stress=float(smooth_tau[k_peak]),
        peak_displacement=float(curve["displacement"].iloc[k_peak]),
        steady_shear_stress=float(tau[tail].mean()),
        steady_shear_stress_stderr=float(batches.std(ddof=1) / math.sqrt(batches.size)),
        wall_shear_stress=float(curve["wall_shear_stress"].to_numpy()[tail].mean()),
        lid_normal_stress=lid_sigma,
        dilation=float(curve["lid_height"].iloc[-1] - sample_height),
        sample_height=sample_height,
        consolidated_bulk_density=density,
        inertial_number=velocity / sample_height * d * math.sqrt(solid_density / lid_sigma),
        max_overlap_ratio=float(sim.max_overlap_ratio),
        n_particles=sim.n_particles,
        curve=curve,
        wall_time=time.perf_counter() - t0,
    )
    return test, sim

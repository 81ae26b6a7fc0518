"""Orifice discharge: the mass flow out of a flat-bottomed bin, against Beverloo's correlation.

The bin is a vertical tube of the material's wall ``bin_diameters`` largest particle diameters
across (:mod:`solver.bulk_tests._bin`), on a flat floor of the wall with a central circular orifice
``orifice_diameters`` across (both meshes ``_bin.SEGMENTS``-sided, circumscribed about their
circles). A square gate ``GATE_GAP_RADII`` radii under the floor closes the orifice while ``count``
spheres are poured in and settle; it then drops away at ``GATE_SPEED`` (faster than the grains can
follow) and the spheres leaving the orifice are deleted ``OUTLET_DIAMETERS`` below it, their mass
counted. The discharged mass is recorded every ``RECORD`` s until ``END_FRACTION`` of the fill has
left (or ``MAX_TIME`` s have passed, when the spheres arch); the mass flow is the slope of a
straight line through the records between ``START_FRACTION`` and ``END_FRACTION`` of the fill (clear
of the start-up and of the last, shallow bed), its standard error from the slopes of ``BATCHES``
consecutive parts of that window. Lengths are in particle diameters, times and speeds written for
REFERENCE_RADIUS spheres and Froude-scaled (:mod:`screwdoe.solver.bulk_tests._pour`).

Beverloo, Leniger & van de Velde (Chem. Eng. Sci. 15 (1961) 260-269) for a flat-bottomed bin with a
circular orifice of diameter D0 and particles of diameter d:

    W = C rho_b sqrt(g) (D0 - k d)^2.5,

rho_b the bulk density, C about 0.58 and k between about 1.4 and 2.9 over the materials measured (k
near 1.5 is often quoted for spheres; Nedderman, Statics and Kinematics of Granular Materials, 1992,
gives C 0.55-0.65). The result gives the band of W between k = 2.9 and k = 1.4 at C = 0.58, a
plausibility band, not a target, and the k that C = 0.58 would need for the measured flow. rho_b is
the bin's own: the mass of the sphere centres in a cylinder ``2`` diameters clear of the tube, the
floor and the bed's top, over its volume (centre counting, a few per cent from the boundaries). The
correlation asks for a bin wider than about 2.5 D0 and a bed deeper than about D0 over the measured
window; the result records both ratios.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

import screwdoe._validation as validate
from screwdoe.solver import Box

from . import _bin, _box, _pour

#: Beverloo's C and the band of k (module docstring).
BEVERLOO_C = 0.58
BEVERLOO_K = (1.4, 2.9)
#: The gate: its gap under the floor in radii (below any overlap of a settled bed, far below a
#: sphere's size), and its speed once opened for REFERENCE_RADIUS spheres, m/s (Froude-scaled;
#: a sphere falling after it takes 2 GATE_SPEED / g to catch up, well past the outlet).
GATE_GAP_RADII = 0.05
GATE_SPEED = 1.0
#: Spheres are deleted this many diameters below the floor.
OUTLET_DIAMETERS = 3.0
#: Records of the discharged mass, s (REFERENCE_RADIUS spheres), and the longest discharge.
RECORD = 0.01
MAX_TIME = 10.0
#: The window of the fill's mass the flow is measured over, and its parts for the error.
START_FRACTION = 0.1
END_FRACTION = 0.4
BATCHES = 4
#: Margin of the bulk density's control volume from the tube, floor and top, in diameters.
_DENSITY_MARGIN = 2.0


@dataclass(frozen=True)
class DischargeResult:
    """The mass flow out of a bin's orifice (:func:`orifice_discharge`).

    Attributes
    ----------
    mass_flow, mass_flow_stderr : float
        kg/s.
    beverloo_low, beverloo_high : float
        Beverloo's W at C = 0.58 and k = 2.9 and 1.4, kg/s (a plausibility band).
    beverloo_k : float
        The k that C = 0.58 needs for the measured flow (NaN for no flow).
    bulk_density : float
        Of the settled bin, kg/m3.
    orifice_diameter, particle_diameter, bin_diameter : float
        m.
    fill_height : float
        Top of the settled bed before the discharge (highest sphere top), m.
    fill_mass : float
        kg.
    window : tuple of float
        Times from the opening between which the flow was measured, s.
    discharged_fraction : float
        Share of the fill discharged when the run stopped (below END_FRACTION: the spheres
        arched over the orifice, and the flow is NaN unless the window held enough records).
    min_depth_over_orifice : float
        The bed's mean depth at the window's end over D0 (Beverloo: about 1 or more).
    bin_over_orifice : float
        Bin diameter over D0 (Beverloo: about 2.5 or more).
    curve : pandas.DataFrame
        ``time`` from the opening (s), ``discharged`` mass (kg).
    run : RunRecord
        Particles left, scale, modulus, the kinetic energy at the end and the cost.
    """

    mass_flow: float
    mass_flow_stderr: float
    beverloo_low: float
    beverloo_high: float
    beverloo_k: float
    bulk_density: float
    orifice_diameter: float
    particle_diameter: float
    bin_diameter: float
    fill_height: float
    fill_mass: float
    window: tuple
    discharged_fraction: float
    min_depth_over_orifice: float
    bin_over_orifice: float
    curve: pd.DataFrame
    run: _pour.RunRecord

    def to_dict(self) -> dict:
        """All fields as plain data (the curve as lists)."""
        d = {k: v for k, v in asdict(self).items() if k not in ("curve", "run")}
        d.update(window=list(self.window), curve=self.curve.to_dict(orient="list"),
                 run=self.run.to_dict())  # fmt: skip
        return d


def beverloo(bulk_density: float, orifice_diameter: float, particle_diameter: float,
             k: float, c: float = BEVERLOO_C) -> float:  # fmt: skip
    """Beverloo's ``c rho_b sqrt(g) (D0 - k d)^2.5``, kg/s (0 when D0 <= k d)."""
    free = max(orifice_diameter - k * particle_diameter, 0.0)
    return c * bulk_density * math.sqrt(_pour.STANDARD_GRAVITY) * free**2.5


def orifice_discharge(material, *, scale: float = 1.0, youngs_modulus: float | None = None,
                      orifice_diameters: float = 6.0, bin_diameters: float = 16.0,
                      count: int = 3000, batches: int = 6,
                      seed: int = 0) -> DischargeResult:  # fmt: skip
    """Discharge a flat-bottomed bin of ``material`` through its orifice (module docstring).

    Parameters
    ----------
    material : screwdoe.solver.materials.BulkMaterial or str
        A material or a name :func:`screwdoe.solver.materials.get` knows.
    scale : float
        Coarse-graining factor on the material's DEM radii (1: its own particles).
    youngs_modulus : float, optional
        Particle Young's modulus, Pa (default the material's own).
    orifice_diameters : float
        Orifice diameter D0 in largest particle diameters (>= 3; below about 5 spheres arch
        over it at random, and the flow may stop: ``discharged_fraction``).
    bin_diameters : float
        Bin diameter in largest particle diameters (> orifice_diameters + 2).
    count : int
        Spheres to pour (>= 100; rounded up to a multiple of ``batches``).
    batches : int
        Batches they are poured in (>= 1).
    seed : int
        First batch's placement seed.

    Returns
    -------
    DischargeResult

    Raises
    ------
    ValueError
        Bad material, scale, modulus, diameters or counts.
    """
    mat = _pour.material_of(material)
    orifice = validate.in_range("orifice_diameters", orifice_diameters, 3.0, math.inf)
    diameters = validate.finite("bin_diameters", bin_diameters)
    if not diameters > orifice + 2.0:
        raise ValueError(
            f"bin_diameters must be > orifice_diameters + 2 ({orifice + 2.0:g}), got "
            f"{bin_diameters!r}"
        )
    count = validate.positive_int("count", count, minimum=100)
    batches = validate.positive_int("batches", batches)
    tm = _pour.scaled_material(mat, scale, youngs_modulus)
    kt, r = tm.time_factor, tm.radius
    d = 2.0 * r
    radius, hole = 0.5 * diameters * d, 0.5 * orifice * d
    plan = _bin.tube_pour(tm, radius, count, batches)
    sim = _pour.simulation(tm)
    wall = tm.engine.wall_name
    n = _bin.SEGMENTS
    sim.add_mesh(_box.quads(_box.tube(radius, (0.0, plan.top), n)), wall, name="bin")
    sim.add_mesh(_box.quads(_box.annulus(hole, radius, 0.0, n)), wall, name="floor")
    gate_z = -GATE_GAP_RADII * r
    half = hole / math.cos(math.pi / n) + r
    gate = _box.quads([_box.rectangle((-half, half), (-half, half), gate_z)])
    drive = _box.Drive()
    _box.translating_mesh(sim, gate, wall, "z", drive, "gate", at=(0.0, 0.0, gate_z))
    far = 10.0 * (radius + plan.top)
    outlet = sim.add_outlet(Box((-far, -far, -far), (far, far, -OUTLET_DIAMETERS * d)))
    start = time.perf_counter()
    fill_height = _bin.pour_into_tube(sim, tm, plan, batches, seed)
    fill_mass = float(sim.masses.sum())
    density = _bin_density(sim.positions, sim.masses, radius, fill_height, d)
    # open: the gate drops away
    drive.speed = -GATE_SPEED * kt
    t_open, record = sim.time, RECORD * kt
    rows = [(0.0, 0.0)]
    while rows[-1][1] < END_FRACTION * fill_mass and rows[-1][0] < MAX_TIME * kt:
        sim.run(record)
        rows.append((sim.time - t_open, sim.outlet_mass(outlet)))
    curve = pd.DataFrame(rows, columns=["time", "discharged"])
    t, m = curve["time"].to_numpy(), curve["discharged"].to_numpy()
    inside = (m >= START_FRACTION * fill_mass) & (m <= END_FRACTION * fill_mass)
    flow = stderr = implied_k = depth = math.nan
    window = (math.nan, math.nan)
    if inside.sum() >= 2 * BATCHES:
        flow = float(np.polyfit(t[inside], m[inside], 1)[0])
        parts = [np.polyfit(t[p], m[p], 1)[0]
                 for p in np.array_split(np.flatnonzero(inside), BATCHES)]  # fmt: skip
        stderr = float(np.std(parts, ddof=1) / math.sqrt(BATCHES))
        c_rho = BEVERLOO_C * density * math.sqrt(_pour.STANDARD_GRAVITY)
        implied_k = (2.0 * hole - (flow / c_rho) ** 0.4) / d if flow > 0 else math.nan
        depth = (fill_mass - float(m[inside][-1])) / (density * math.pi * radius**2)
        window = (float(t[inside][0]), float(t[inside][-1]))
    return DischargeResult(
        mass_flow=flow,
        mass_flow_stderr=stderr,
        beverloo_low=beverloo(density, 2.0 * hole, d, BEVERLOO_K[1]),
        beverloo_high=beverloo(density, 2.0 * hole, d, BEVERLOO_K[0]),
        beverloo_k=implied_k,
        bulk_density=density,
        orifice_diameter=2.0 * hole,
        particle_diameter=d,
        bin_diameter=2.0 * radius,
        fill_height=fill_height,
        fill_mass=fill_mass,
        window=window,
        discharged_fraction=float(m[-1]) / fill_mass,
        min_depth_over_orifice=depth / (2.0 * hole),
        bin_over_orifice=radius / hole,
        curve=curve,
        run=_pour.run_record(sim, tm, start, seed),
    )


def _bin_density(positions, masses, radius, top, d) -> float:
    """Mass of the centres inside the bin's control volume over its volume, kg/m3."""
    margin = _DENSITY_MARGIN * d
    inner, low, high = radius - margin, margin, top - margin
    if inner <= 0 or high <= low:
        return math.nan
    rho = np.hypot(positions[:, 0], positions[:, 1])
    inside = (rho < inner) & (positions[:, 2] > low) & (positions[:, 2] < high)
    return float(masses[inside].sum()) / (math.pi * inner**2 * (high - low))

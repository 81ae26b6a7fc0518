"""Setting up a bulk test: the engine objects of a material and a pour from a region above.

Every bulk test runs a :class:`screwdoe.solver.materials.BulkMaterial` at its own particles or
coarse-grained by ``scale`` with the particle Young's modulus ``youngs_modulus``, the same two
numbers a fidelity preset resolves for a conveyor (``solver._fidelity.resolve(...).scale`` and
``.youngs_modulus``), and built the same way (:meth:`BulkMaterial.to_engine`). Lengths of a test
are written for ``REFERENCE_RADIUS`` spheres and scaled by ``R / REFERENCE_RADIUS``, its times
and speeds Froude-scaled by the square root of that, so a coarse-grained test is the same test,
geometrically similar, with the same particle count.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from screwdoe.solver import Simulation
from screwdoe.solver.materials import BulkMaterial

#: m/s2, along -z in every bulk test.
STANDARD_GRAVITY = 9.81

#: m: the tests' geometry and times are written for spheres of this radius (the library
#: limestone's, on which the heap and pour tests were first calibrated) and scaled from it.
REFERENCE_RADIUS = 3.0e-3

#: Falling speed of each poured batch at placement for REFERENCE_RADIUS spheres, m/s (a gentle
#: pour: the grains meet the bed at about the speed of their fall from the region, not thrown).
POUR_SPEED = 0.5


@dataclass(frozen=True)
class ScaledMaterial:
    """The engine's view of one bulk test's material.

    Attributes
    ----------
    engine : screwdoe.solver.materials.EngineMaterials
        Materials, interactions and models for :class:`screwdoe.solver.Simulation`.
    radius : float
        Largest particle radius after scaling, m (the test's unit of length).
    scale : float
        Coarse-graining factor on the material's DEM radii.
    youngs_modulus : float
        Particle Young's modulus used, Pa.
    """

    engine: object
    radius: float
    scale: float
    youngs_modulus: float

    @property
    def length_factor(self) -> float:
        """radius / REFERENCE_RADIUS: a test's lengths scale by it."""
        return self.radius / REFERENCE_RADIUS

    @property
    def time_factor(self) -> float:
        """sqrt(length_factor): a test's times and speeds scale by it (Froude similarity)."""
        return math.sqrt(self.length_factor)


def material_of(material) -> BulkMaterial:
    """``material`` itself, or the catalogue material (or material file) of that name.

    Raises
    ------
    ValueError
        Neither a BulkMaterial nor a name :func:`screwdoe.solver.materials.get` knows.
    """
    if isinstance(material, str):
        from screwdoe.solver import materials

        return materials.get(material)
    if not isinstance(material, BulkMaterial):
        raise ValueError(
            "material must be a screwdoe.solver.materials.BulkMaterial or a material name, "
            f"got {material!r}"
        )
    return material


def scaled_material(material, scale: float = 1.0, youngs_modulus: float | None = None):
    """The material's engine objects at ``scale`` and ``youngs_modulus`` (see module doc).

    Raises
    ------
    ValueError
        ``material`` is not a BulkMaterial, or a bad ``scale`` or ``youngs_modulus``.
    """
    if not isinstance(material, BulkMaterial):
        raise ValueError(
            f"material must be a screwdoe.solver.materials.BulkMaterial, got {material!r}"
        )
    eng = material.to_engine(scale, youngs_modulus=youngs_modulus)
    moduli = {p.youngs_modulus for p in eng.material.phases}
    return ScaledMaterial(
        engine=eng,
        radius=max(eng.radii.values()),
        scale=float(scale),
        youngs_modulus=float(max(moduli)),
    )


def simulation(tm: ScaledMaterial, *, periodic=None, skin_fraction: float = 0.5,
               **options) -> Simulation:  # fmt: skip
    """A Simulation of the test material under standard gravity along -z.

    The wide default skin suits pours (grains falling at up to 2 m/s rebuild a 10 % skin's
    list every few steps); ``options`` go to :class:`screwdoe.solver.Simulation`.
    """
    eng = tm.engine
    return Simulation(
        eng.materials, eng.interactions, gravity=(0.0, 0.0, -STANDARD_GRAVITY), periodic=periodic,
        rolling_model=eng.rolling_model, cohesion_model=eng.cohesion_model,
        skin_fraction=skin_fraction, **options,
    )  # fmt: skip


def pour(sim, region, radius, material, *, batches, count, interval, settle, first_seed=0,
         speed=0.5):  # fmt: skip
    """Pour ``batches`` batches of ``count`` spheres into ``region``, falling at ``speed``.

    Each batch is placed by ``Simulation.fill`` (seed ``first_seed + batch``) and falls for
    ``interval`` s; the bed then settles for ``settle`` s.

    Parameters
    ----------
    sim : screwdoe.solver.Simulation
    region : screwdoe.solver.Box, screwdoe.solver.Cylinder or screwdoe.solver.Annulus
    radius : float or (float, float)
        A radius or a (min, max) range, m.
    material : str or dict
        A particle material name, or ``{name: (radius, share of count)}`` for several phases
        (each batch gets ``round(share * count)`` spheres of each, largest first).
    batches, count : int
    interval, settle : float
        s.
    first_seed : int
    speed : float
        Downward speed at placement, m/s.

    Returns
    -------
    dict
        ``{material name: (k,) int64}``: the ids of the spheres poured, by material.
    """
    phases = material if isinstance(material, dict) else {material: (radius, 1.0)}
    order = sorted(phases.items(), key=lambda kv: -np.max(kv[1][0]))
    ids = {name: [] for name, _ in order}
    for batch in range(batches):
        for k, (name, (r, share)) in enumerate(order):
            n = int(round(share * count))
            if n:
                ids[name].append(sim.fill(region, r, name, count=n,
                                          seed=(first_seed + batch) * len(order) + k,
                                          velocities=(0.0, 0.0, -speed)))  # fmt: skip
        sim.run(interval)
    sim.run(settle)
    return {name: np.concatenate(v) if v else np.zeros(0, np.int64) for name, v in ids.items()}


def phases_of(tm: ScaledMaterial) -> dict:
    """``{phase: (radius, count fraction)}`` for :func:`pour`."""
    eng = tm.engine
    return {p: (eng.radii[p], eng.count_fractions[p]) for p in eng.phase_names}


@dataclass(frozen=True)
class RunRecord:
    """How one bulk test ran: the particles, the numerics and the cost.

    Attributes
    ----------
    n_particles : int
        Particles in the test at the end.
    radius : float
        Largest particle radius, m.
    scale : float
        Coarse-graining factor on the material's radii.
    youngs_modulus : float
        Particle Young's modulus, Pa.
    kinetic_energy : float
        At the end, J.
    simulated_time, wall_time : float
        s.
    seed : int
    """

    n_particles: int
    radius: float
    scale: float
    youngs_modulus: float
    kinetic_energy: float
    simulated_time: float
    wall_time: float
    seed: int

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def run_record(sim, tm: ScaledMaterial, started: float, seed: int) -> RunRecord:
    """The record of ``sim``'s test, ``started`` at this ``time.perf_counter()`` value."""
    return RunRecord(
        n_particles=sim.n_particles,
        radius=tm.radius,
        scale=tm.scale,
        youngs_modulus=tm.youngs_modulus,
        kinetic_energy=float(sim.kinetic_energy()),
        simulated_time=float(sim.time),
        wall_time=time.perf_counter() - started,
        seed=int(seed),
    )

"""Shared test scene: spheres held by a frictionless fence on a plate turning about z.

Four spheres (r 1 mm) at x = 30, 34, 38, 42 mm on y = 0 rest on an annular plate (r 20-50 mm,
a mesh wall in z = 0) turning at ``omega`` about +z; a fence plane at y = r keeps them from
moving with it, so each slides at v = omega x. Rolling friction 2.0, above the sliding friction
``mu``, keeps them from spinning up. Used by the shear-intensity test of the mesh walls and the
Coulomb-sliding test of the energy accounting.
"""

from __future__ import annotations

import numpy as np
import trimesh

from screwdoe.solver import Interaction, Material, Simulation

RADIUS = 1e-3
SPHERE_X = np.array([0.03, 0.034, 0.038, 0.042])


def turning_plate(mu: float, omega: float, gravity: float = 9.81, **options):
    """(sim, plate wall) of the scene above, not yet run; ``options`` go to Simulation."""
    sim = Simulation(
        [
            Material("soft", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3),
            Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3),
            Material("fence", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3),
        ],
        {
            ("soft", "soft"): Interaction(restitution=0.5, friction=0.0),
            ("soft", "steel"): Interaction(restitution=0.5, friction=mu, rolling_friction=2.0),
            ("soft", "fence"): Interaction(restitution=0.5, friction=0.0),
        },
        gravity=(0.0, 0.0, -gravity),
        **options,
    )
    n = SPHERE_X.size
    sim.add_particles(np.column_stack([SPHERE_X, np.zeros(n), np.full(n, RADIUS)]), RADIUS, "soft")
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.05, height=1e-3, sections=64)
    keep = (ring.vertices[:, 2] > 0)[ring.faces].all(axis=1)
    v = ring.vertices.copy()
    v[:, 2] = 0.0
    plate = sim.add_mesh((v, ring.faces[keep]), "steel", axis=(0, 0, 1), angular_velocity=omega)
    sim.add_plane((0.0, RADIUS, 0.0), (0.0, -1.0, 0.0), "fence")
    return sim, plate

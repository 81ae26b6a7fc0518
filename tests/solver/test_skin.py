"""The Verlet skin option: a larger skin rebuilds less often and changes nothing physical."""

from __future__ import annotations

import numpy as np
import pytest

from solver import Interaction, Material, Simulation


def _gas(skin_fraction):
    m = Material("glass", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    sim = Simulation(
        [m],
        {("glass", "glass"): Interaction(restitution=0.5, friction=0.3)},
        gravity=(0.0, 0.0, 0.0),
        periodic={"x": (0.0, 0.05), "y": (0.0, 0.05), "z": (0.0, 0.05)},
        skin_fraction=skin_fraction,
    )
    rng = np.random.default_rng(4)
    grid = np.stack(np.meshgrid(*[np.arange(5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = 0.005 + 0.01 * grid + rng.uniform(-1e-3, 1e-3, grid.shape)
    sim.add_particles(pos, 2e-3, "glass", velocities=rng.normal(0.0, 0.5, pos.shape))
    return sim


def test_a_larger_skin_rebuilds_less_and_gives_the_same_trajectories():
    runs = {}
    for skin in (0.1, 0.6):
        sim = _gas(skin)
        sim.run(800 * sim.dt)
        runs[skin] = (sim.positions, sim.velocities, sim.rebuild_count)
    (p1, v1, n1), (p2, v2, n2) = runs[0.1], runs[0.6]
    assert n2 < n1 / 2
    # the same contacts in a different list order: equal to round-off growth over 800 steps
    assert np.allclose(p1, p2, rtol=0, atol=1e-9)
    assert np.allclose(v1, v2, rtol=0, atol=1e-6)


@pytest.mark.parametrize("bad", [0.0, -0.1, 3.0, "0.2"])
def test_bad_skin_fraction_is_refused(bad):
    with pytest.raises(ValueError, match="skin_fraction must be in"):
        _gas(bad)

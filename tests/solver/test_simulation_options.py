"""Simulation options: a larger Verlet skin rebuilds less often and changes nothing physical;
the overlap stop is the scenario's to raise."""

from __future__ import annotations

import numpy as np
import pytest

from solver import Interaction, Material, Simulation
from solver._simulation import SimulationError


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


def _head_on(overlap_stop=None):
    """Two spheres closing at 2 m/s on a soft material: Hertz peak overlap 9.1 % of R."""
    m = Material("soft", density=2500.0, youngs_modulus=2e7, poisson_ratio=0.3)
    sim = Simulation([m], {("soft", "soft"): Interaction(restitution=0.9, friction=0.0)},
                     gravity=(0.0, 0.0, 0.0), overlap_stop=overlap_stop)  # fmt: skip
    sim.add_particles([[0.0, 0.0, 0.0], [2.02e-3, 0.0, 0.0]], 1e-3, "soft",
                      velocities=[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # fmt: skip
    return sim


def test_overlap_stop_is_the_scenarios_limit():
    r, rho, e_star = 1e-3, 2500.0, 2e7 / (2 * (1 - 0.3**2))
    m_star = 0.5 * rho * 4 / 3 * np.pi * r**3
    peak = (15 * m_star * 2.0**2 / (16 * e_star * np.sqrt(r / 2))) ** 0.4 / r
    assert 0.05 < peak < 0.1
    with pytest.warns(RuntimeWarning, match="largest overlap"):
        with pytest.raises(SimulationError, match="passed the limit 5%"):
            sim = _head_on(overlap_stop=0.05)
            sim.run(400 * sim.dt)
    with pytest.warns(RuntimeWarning, match="largest overlap"):
        sim = _head_on()  # the default 20 % is not reached
        sim.run(400 * sim.dt)
    assert sim.max_overlap_ratio < 0.2


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.2, "0.3"])
def test_bad_overlap_stop_is_refused(bad):
    with pytest.raises(ValueError, match="overlap_stop must be in"):
        _head_on(overlap_stop=bad)

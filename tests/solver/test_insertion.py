"""Rate insertion inside the step loop: the rate over a long window, no overlap at insertion
(particles, planes, meshes), the shortfall of a full region, determinism, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from screwdoe.solver import Box, Cylinder, Interaction, Material, Simulation
from screwdoe.solver._insertion import Batch, place_batch

GRAIN = Material("grain", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
STEEL = Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3)
INTER = {
    ("grain", "grain"): Interaction(restitution=0.5, friction=0.3),
    ("grain", "steel"): Interaction(restitution=0.5, friction=0.3),
}


def _sim(gravity=(0.0, 0.0, -9.81), **kw):
    return Simulation([GRAIN, STEEL], INTER, gravity=gravity, dt=1e-5, **kw)


def _gaps(pos, rad):
    """Smallest surface gap between any two spheres (numpy, all pairs)."""
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(len(rad)) * 1e9
    return (d - rad[:, None] - rad[None]).min()


def test_mass_rate_over_a_long_window_is_rate_times_time_within_one_batch():
    sim = _sim()
    rate, every, r = 0.02, 400, (0.0008, 0.0012)
    ins = sim.add_insertion(Box((0, 0, 0.1), (0.04, 0.04, 0.12)), r, "grain", mass_rate=rate,
                            every=every, velocity=(0.0, 0.0, -0.5), seed=3)  # fmt: skip
    sim.set_domain(Box((-1, -1, 0.0), (1, 1, 1)))
    report = sim.run(0.2)
    stats = sim.insertion_stats(ins)
    t = sim.step_count * sim.dt
    assert stats.batches == math.ceil(sim.step_count / every) == 50
    assert stats.shortfall_count == 0 and report.insertion_shortfall == 0
    assert report.inserted == stats.inserted_count > 100
    batch = rate * every * sim.dt
    assert abs(stats.inserted_mass - rate * t) <= batch
    # the budget spent so far: every batch's worth, less what is left (under one particle)
    largest = GRAIN.density * 4 / 3 * math.pi * r[1] ** 3
    assert 0 <= rate * stats.batches * every * sim.dt - stats.inserted_mass < largest
    balance = sim.mass_balance().loc["grain"]
    assert balance.added_mass == pytest.approx(stats.inserted_mass, rel=1e-12)
    radii = sim.radii
    assert radii.min() >= r[0] and radii.max() <= r[1]


def test_count_rate_inserts_whole_particles_and_counts_the_shortfall_of_a_full_region():
    sim = _sim(gravity=(0.0, 0.0, 0.0))
    region = Box((0, 0, 0), (0.008, 0.008, 0.008))
    ins = sim.add_insertion(region, 0.001, "grain", count_rate=1e5, every=100, seed=1)
    report = sim.run(30 * 100 * sim.dt)
    stats = sim.insertion_stats(ins)
    assert stats.batches == 30
    assert stats.inserted_count + stats.shortfall_count == 30 * 100
    assert stats.shortfall_count > 0 and report.insertion_shortfall == stats.shortfall_count
    assert stats.shortfall_mass == pytest.approx(
        stats.shortfall_count * GRAIN.density * 4 / 3 * math.pi * 1e-9, rel=1e-12
    )
    assert sim.n_particles == stats.inserted_count == report.inserted
    # at rest, no gravity: every particle is still where it was put, inside and apart
    pos, rad = sim.positions, sim.radii
    assert np.abs(sim.velocities).max() == 0.0
    assert _gaps(pos, rad) >= -1e-12
    assert np.all(pos - rad[:, None] >= -1e-12) and np.all(pos + rad[:, None] <= 0.008 + 1e-12)


def test_inserted_particles_overlap_no_particle_plane_or_mesh():
    sim = _sim(gravity=(0.0, 0.0, 0.0))
    # a bed already in part of the region, a floor plane and a triangle-mesh plate crossing it
    sim.add_plane((0.0, 0.0, 0.002), (0.0, 0.0, 1.0), "steel")
    sim.fill(Box((0.0, 0.0, 0.002), (0.03, 0.015, 0.0135)), 0.0012, "grain", count=60, seed=4)
    plate = (np.array([[-0.01, -0.01, 0.015], [0.04, -0.01, 0.015], [0.04, 0.04, 0.015],
                       [-0.01, 0.04, 0.015]]), np.array([[0, 1, 2], [0, 2, 3]]))  # fmt: skip
    sim.add_mesh(plate, "steel")
    before = set(sim.ids)
    ins = sim.add_insertion(Box((0.0, 0.0, 0.0), (0.03, 0.03, 0.03)), (0.0008, 0.0012), "grain",
                            count_rate=2e5, every=50, seed=7)  # fmt: skip
    sim.run(10 * 50 * sim.dt)
    stats = sim.insertion_stats(ins)
    assert stats.inserted_count > 200
    pos, rad = sim.positions, sim.radii
    new = np.array([i not in before for i in sim.ids])
    assert new.sum() == stats.inserted_count
    assert _gaps(pos, rad) >= -1e-12  # nothing touches: nothing moved either
    assert np.all(pos[new, 2] - rad[new] >= 0.002)  # above the floor plane
    assert np.all(np.abs(pos[new, 2] - 0.015) >= rad[new])  # clear of the plate
    assert sim.contact_count == 0


def test_cylinder_region_and_the_same_seed_gives_the_same_particles():
    def once(seed):
        # all at one velocity, no gravity: they never touch, each keeps its insertion x and y
        sim = _sim(gravity=(0.0, 0.0, 0.0))
        cylinder = Cylinder((0.0, 0.0, 0.05), (0.0, 0.0, 1.0), radius=0.01, length=0.02)
        sim.add_insertion(cylinder, 0.001, "grain", count_rate=2e4, every=100, seed=seed,
                          velocity=(0.0, 0.0, -1.0))  # fmt: skip
        sim.run(0.02)
        return sim.positions, sim.velocities

    a, b, c = once(5), once(5), once(6)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert a[0].shape != c[0].shape or not np.array_equal(a[0], c[0])
    assert a[0].shape[0] > 200
    # every particle was inserted inside the cylinder, one radius from its mantle
    assert np.all(np.hypot(a[0][:, 0], a[0][:, 1]) <= 0.009 + 1e-12)
    assert np.all(a[1] == [0.0, 0.0, -1.0])


def test_place_batch_against_a_numpy_check():
    """The kernel alone: a mass budget, existing spheres and a plane; what it places is inside,
    apart and clear, and the budget is spent to within one particle."""
    sim = _sim(gravity=(0.0, 0.0, 0.0))
    sim.add_plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "steel")
    rng = np.random.default_rng(0)
    ex = rng.uniform(0.0, 0.02, (60, 3))
    ex_r = np.full(60, 0.001)
    lo, hi = np.zeros(3), np.full(3, 0.02)
    data = np.zeros(10)
    data[3:6] = hi
    mass_1mm = GRAIN.density * 4 / 3 * math.pi * 1e-9
    batch = Batch(0, data, lo, hi, 0.5 * (lo + hi), np.zeros(3, bool), 0.0008, 0.0012,
                  GRAIN.density, True, 40 * mass_1mm, 0.0, 50, 11)  # fmt: skip
    pos, rad, budget, pending, short, short_mass = place_batch(
        batch, ex, ex_r, np.zeros(3), sim._wall_table, sim._mesh_data()
    )
    masses = GRAIN.density * 4 / 3 * math.pi * rad**3
    assert short == 0 and short_mass == 0.0
    assert budget == pytest.approx(40 * mass_1mm - masses.sum(), rel=1e-9)
    assert 0 <= budget < GRAIN.density * 4 / 3 * math.pi * pending**3
    assert np.all(pos - rad[:, None] >= lo) and np.all(pos + rad[:, None] <= hi)
    allp, allr = np.vstack([ex, pos]), np.concatenate([ex_r, rad])
    d = np.linalg.norm(pos[:, None] - allp[None], axis=2)
    gap = d - rad[:, None] - allr[None]
    gap[np.arange(len(rad)), 60 + np.arange(len(rad))] = np.inf
    assert gap.min() >= -1e-12


def test_bad_insertion_requests_name_the_field():
    sim = _sim()
    box = Box((0, 0, 0), (0.02, 0.02, 0.02))
    with pytest.raises(ValueError, match="exactly one of count_rate and mass_rate"):
        sim.add_insertion(box, 0.001, "grain", every=10)
    with pytest.raises(ValueError, match="mass_rate must be > 0 kg/s, got -1"):
        sim.add_insertion(box, 0.001, "grain", mass_rate=-1.0, every=10)
    with pytest.raises(ValueError, match="every must be an integer >= 1, got 0"):
        sim.add_insertion(box, 0.001, "grain", count_rate=10.0, every=0)
    with pytest.raises(ValueError, match="radius must be > 0 with r_min <= r_max, got -0.001"):
        sim.add_insertion(box, -0.001, "grain", count_rate=10.0, every=10)
    with pytest.raises(ValueError, match="region must be wider than a particle"):
        sim.add_insertion(box, 0.011, "grain", count_rate=10.0, every=10)
    with pytest.raises(ValueError, match="unknown material 'sand'"):
        sim.add_insertion(box, 0.001, "sand", count_rate=10.0, every=10)
    with pytest.raises(ValueError, match="stop must be > start"):
        sim.add_insertion(box, 0.001, "grain", count_rate=10.0, every=10, start=0.1, stop=0.05)
    with pytest.raises(ValueError, match="insertion must be one of this simulation's"):
        sim.insertion_stats(3)

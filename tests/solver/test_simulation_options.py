"""Simulation options: a larger Verlet skin rebuilds less often and changes nothing physical;
the overlap stop is the scenario's to raise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from screwdoe.solver import Interaction, Material, Simulation
from screwdoe.solver._simulation import SimulationError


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


# ------------------------------------------------------------------------ overlap policy
def test_a_run_continues_after_a_stop_as_if_it_had_only_warned():
    steps = 400
    warned = _head_on(overlap_stop=0.05)
    warned.overlap_policy = "warn"
    with pytest.warns(RuntimeWarning) as record:
        warned.run(steps * warned.dt)
    stopped = _head_on(overlap_stop=0.05)
    with pytest.warns(RuntimeWarning, match="largest overlap"):
        with pytest.raises(SimulationError, match=r"between particles 0 and 1\) passed the limit"):
            stopped.run(steps * stopped.dt)
    k = stopped.step_count
    # the step that passed the limit is complete: time, step count and forces agree
    assert 0 < k < steps and stopped.time == pytest.approx(k * stopped.dt, rel=1e-12)
    assert stopped.max_overlap_ratio > 0.05
    assert np.abs(stopped.forces).max() > 0
    stopped.overlap_policy = "warn"
    with pytest.warns(RuntimeWarning, match="passed overlap_stop 5%"):
        stopped.run((steps - k) * stopped.dt)
    assert stopped.step_count == warned.step_count == steps
    for a, b in ((stopped.positions, warned.positions), (stopped.velocities, warned.velocities)):
        assert np.array_equal(a, b)
    # "warn" warned once, naming the pair and the overlap
    policy = [w for w in record if "passed overlap_stop" in str(w.message)]
    assert len(policy) == 1
    assert str(policy[0].message).startswith("overlap ")
    assert "between particles 0 and 1 passed overlap_stop 5%" in str(policy[0].message)
    # the spheres separated after the impact
    assert warned.velocities[0, 0] < 0 < warned.velocities[1, 0]


def test_cap_holds_the_contact_force_at_the_capped_overlap():
    """Elastic (e = 1: no dashpot) head-on impact: beyond the cap the Hertz force stays at its
    value at overlap_stop x R, and the spheres press deeper than without the cap."""
    m = Material("soft", density=2500.0, youngs_modulus=2e7, poisson_ratio=0.3)

    def run(policy):
        inter = {("soft", "soft"): Interaction(restitution=1.0, friction=0.0)}
        sim = Simulation([m], inter, gravity=(0.0, 0.0, 0.0), overlap_stop=0.05,
                         overlap_policy=policy)  # fmt: skip
        sim.add_particles([[0.0, 0.0, 0.0], [2.02e-3, 0.0, 0.0]], 1e-3, "soft",
                          velocities=[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # fmt: skip
        peak = {"force": 0.0, "overlap": 0.0}

        def grab(s):
            peak["force"] = max(peak["force"], abs(s.forces[0, 0]))
            peak["overlap"] = max(peak["overlap"], s.max_overlap_ratio)

        peak["report"] = sim.run(600 * sim.dt, callback=grab)
        return sim, peak

    with pytest.warns(RuntimeWarning) as record:
        capped, peak = run("cap")
    # the call's report holds the largest overlap of any step (sampled here at every step)
    assert peak["report"].max_overlap_ratio == pytest.approx(peak["overlap"], rel=1e-12)
    policy = [w for w in record if "passed overlap_stop" in str(w.message)]
    assert len(policy) == 1 and "overlap_policy='cap'" in str(policy[0].message)
    e_star = 2e7 / (2 * (1 - 0.3**2))
    f_cap = 4 / 3 * e_star * np.sqrt(0.5e-3) * (0.05e-3) ** 1.5
    assert peak["force"] == pytest.approx(f_cap, rel=1e-9)
    with pytest.warns(RuntimeWarning):
        _, free = run("warn")
    assert free["force"] > 1.5 * f_cap
    assert peak["overlap"] > free["overlap"] > 0.05
    assert capped.velocities[0, 0] == pytest.approx(-1.0, rel=0.01)  # still elastic


@pytest.mark.parametrize("bad", ["halt", None, 1])
def test_bad_overlap_policy_is_refused(bad):
    m = Material("soft", density=2500.0, youngs_modulus=2e7, poisson_ratio=0.3)
    with pytest.raises(ValueError, match=r"overlap_policy must be one of \('stop', 'warn', 'cap'"):
        Simulation([m], {("soft", "soft"): Interaction(0.5, 0.0)}, overlap_policy=bad)


# ------------------------------------------------------------------- compile-time booking
def test_compile_time_inside_a_run_is_booked_as_compile_not_as_stepping():
    """Numba's compiler lock held inside run() (here by a callback, for 0.3 s) is booked in
    compile_seconds and taken out of wall_seconds."""
    import time

    from numba.core import event

    sim = _gas(0.1)
    sim.run(10 * sim.dt)  # kernels loaded

    def callback(s):
        event.start_event("numba:compiler_lock")
        time.sleep(0.3)
        event.end_event("numba:compiler_lock")

    t0 = time.perf_counter()
    report = sim.run(20 * sim.dt, callback=callback, every=10)
    elapsed = time.perf_counter() - t0
    assert report.compile_seconds >= 0.6
    assert report.wall_seconds + report.compile_seconds <= elapsed
    assert report.wall_seconds < elapsed - 0.6
    quiet = sim.run(20 * sim.dt, callback=lambda s: None, every=10)
    assert quiet.compile_seconds == 0.0


def test_the_mesh_kernels_first_load_is_compile_time(tmp_path):
    """In a fresh process whose engine kernels are loaded (a run without meshes), the first run
    with a mesh wall books the mesh kernels' load in compile_seconds; the next run books none."""
    import subprocess
    import sys

    script = tmp_path / "first_mesh.py"
    script.write_text(
        "import numpy as np\n"
        "from screwdoe.solver import Interaction, Material, Simulation\n"
        "m = Material('m', density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)\n"
        "def sim():\n"
        "    s = Simulation([m], {('m', 'm'): Interaction(0.5, 0.3)}, dt=1e-5)\n"
        "    s.add_particles([[0.0, 0.0, 0.002]], 0.001, 'm')\n"
        "    return s\n"
        "sim().run(1e-4)\n"
        "s = sim()\n"
        "s.add_mesh((np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0.0]]), np.array([[0, 1, 2]])),"
        " 'm')\n"
        "a, b = s.run(1e-4), s.run(1e-4)\n"
        "print(a.compile_seconds, b.compile_seconds)\n"
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parents[2])  # fmt: skip
    first, second = (float(v) for v in out.stdout.split())
    assert first > 0.0
    assert second == 0.0

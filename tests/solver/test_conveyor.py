"""simulate_conveyor: smoke runs of both modes against exact balances and the theoretical
capacity, determinism, bad input; slow validations against the seed papers' trends."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.solver import _fidelity, materials
from screwdoe.solver.conveyor import ConveyorResult, simulate_conveyor

SEED_002 = ScrewConveyor(
    screw_diameter=0.16, shaft_diameter=0.07, pitch=0.075, clearance=0.005, length=0.15
)


def seed_004(length=0.2475, inclination_deg=0.0):
    return ScrewConveyor(
        screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006,
        length=length, inclination_deg=inclination_deg,
    )  # fmt: skip


def quiet(**kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(**kwargs)


@pytest.fixture(scope="module")
def periodic():
    return quiet(conveyor=SEED_002, material=materials.get("limestone-powder"), speed_rpm=80.0,
                 fill_level=0.95, mode="periodic", fidelity="smoke", seed=0, tags=2)  # fmt: skip


@pytest.fixture(scope="module")
def full():
    return quiet(conveyor=seed_004(), material=materials.get("alumina-abrasive"), speed_rpm=200.0,
                 mode="full", fidelity="smoke", seed=0)  # fmt: skip


def test_a_truncated_full_run_is_the_short_screw_with_length_responses_scaled():
    """max_pitches simulates the first pitches only: the same run as a screw of that length,
    with torque, power, wear rate and the conveying flight's shear intensity extended to the
    whole length by the first conveying pitch (mass flow as it is; with 3 pitches the one
    conveying pitch is the shear intensity of both)."""
    import dataclasses

    from screwdoe.solver import _fidelity

    three = dataclasses.replace(_fidelity.get("smoke"), name="smoke-3", max_pitches=3)
    kwargs = dict(material=materials.get("alumina-abrasive"), speed_rpm=200.0, mode="full",
                  fidelity=three, seed=1, duration=0.3)  # fmt: skip
    short = quiet(conveyor=seed_004(length=3 * 0.0825), **kwargs)
    long = quiet(conveyor=seed_004(length=7.5 * 0.0825), **kwargs)
    assert short.parameters["length_scale"] == 1.0
    assert long.parameters["length_scale"] == pytest.approx(2.5)
    assert long.parameters["simulated_length"] == pytest.approx(3 * 0.0825)
    assert long.n_particles == short.n_particles
    for name in ("mass_flow", "shear_intensity", "fill_fraction"):
        assert getattr(long, name) == pytest.approx(getattr(short, name), rel=1e-12), name
    # torque and power: the 3 pitches as simulated, the conveying pitch (pitch 1) over the rest
    np.testing.assert_allclose(short.revolutions["length_factor"], 1.0)
    np.testing.assert_allclose(
        long.revolutions["torque"],
        short.revolutions["torque"] * long.revolutions["length_factor"],
        rtol=1e-12,
    )
    assert long.revolutions["length_factor"].between(1.0, 2.5 * 1.5).all()
    assert long.wear_rate > short.wear_rate
    with pytest.raises(ValueError, match="fidelity.max_pitches must be an integer >= 3"):
        quiet(
            conveyor=seed_004(), **{**kwargs, "fidelity": dataclasses.replace(three, max_pitches=2)}
        )


def test_periodic_smoke_flow_is_positive_and_plausible(periodic):
    res = periodic
    assert isinstance(res, ConveyorResult)
    q_th = math.pi / 4 * (0.16**2 - 0.07**2) * 0.075 * 80 / 60 * 1170  # fill 1, issue formula
    assert res.details["theoretical_capacity"] == pytest.approx(q_th, rel=1e-12)
    assert res.volumetric_efficiency == pytest.approx(res.mass_flow / q_th, rel=1e-12)
    assert res.mass_flow > 0 and res.mass_flow_tph == pytest.approx(3.6 * res.mass_flow)
    # plausibility at smoke resolution (2 diameters across the channel): a band, not a target
    assert 0.1 < res.volumetric_efficiency < 1.05
    # in a periodic section the mean section flux equals sum(m v_x) / L (independent estimate)
    mom = res.details["mass_flow_momentum"]
    assert res.mass_flow == pytest.approx(mom, abs=4 * res.mass_flow_stderr + 0.05 * mom)
    # the bed's axial speed ratio is that momentum estimate over (holdup / L) p n
    flight_speed = 0.075 * 80 / 60
    holdup = res.details["domain_mass"] / res.parameters["simulated_length"]
    assert res.details["axial_speed_ratio"] * flight_speed * holdup == pytest.approx(mom, rel=1e-9)
    assert -1.0 < res.details["corotation"] < 1.0
    # the screw does work on the bulk
    assert res.power > 0 and res.torque > 0
    assert res.power == pytest.approx(res.torque * 2 * math.pi * 80 / 60, rel=1e-9)
    assert res.specific_energy == pytest.approx(res.power / res.mass_flow, rel=1e-9)
    assert res.shear_intensity > 0 and res.wear_rate > 0


def test_periodic_mass_is_constant_and_tags_add_up(periodic):
    res = periodic
    ts = res.timeseries
    assert ts["n_particles"].nunique() == 1  # nothing enters or leaves a periodic section
    assert res.details["inserted_count"] == res.n_particles
    per_tag = res.details["mass_flow_per_tag"]
    assert set(per_tag) == {"band0", "band1"}
    assert sum(per_tag.values()) == pytest.approx(res.mass_flow, rel=1e-9, abs=1e-12)
    # fill by mass against the free volume and the bulk density
    target = 0.95 * SEED_002.free_space.volume_per_pitch * 2 * 1170
    assert res.details["fill_target_mass"] == pytest.approx(target)
    assert res.fill_fraction == pytest.approx(res.details["inserted_mass"] / target * 0.95)


def test_full_smoke_conserves_mass_exactly(full):
    d = full.details
    assert d["inserted_count"] == d["domain_count"] + d["outlet_count"]
    assert d["inserted_mass"] == pytest.approx(d["domain_mass"] + d["outlet_mass"], rel=1e-12)
    assert d["outlet_count"] > 0 and full.mass_flow > 0
    assert 0.1 < full.volumetric_efficiency < 1.05
    # in a steady run the control section and the outlet pass the same mass flow
    assert full.mass_flow == pytest.approx(d["outlet_mass_flow"], rel=0.15)
    ts = full.timeseries
    last = ts.iloc[-1]
    assert last["inserted_mass"] == pytest.approx(last["holdup_mass"] + last["outlet_mass"])


def test_pitch_fills_add_up_to_the_fill_and_a_periodic_bed_is_even(periodic, full):
    """Each pitch's fill is its holdup over its share of the free volume (by its length): their
    length-weighted mean is the run's fill; the two pitches of a periodic section hold the same
    bed within its noise."""
    for res in (periodic, full):
        fills = np.array(res.details["pitch_fill"])
        assert fills.mean() == pytest.approx(res.fill_fraction, rel=1e-9)  # whole pitches
        last = res.timeseries.iloc[-1]
        pitches = [last[f"holdup_pitch_{k}"] for k in range(fills.size)]
        assert sum(pitches) == pytest.approx(last["holdup_mass"], rel=1e-12)
    fills = np.array(periodic.details["pitch_fill"])
    errors = np.array(periodic.details["pitch_fill_stderr"])
    assert fills.size == 2
    assert abs(fills[0] - fills[1]) < 4 * np.hypot(*errors) + 0.05 * fills.mean()


def test_result_records_inputs_and_resolved_fidelity(full):
    d = full.to_dict()
    json.dumps(d)  # JSON-able
    assert "timeseries" not in d and "revolutions" not in d
    for key in ("mass_flow", "mass_flow_stderr", "power", "power_stderr", "torque",
                "torque_stderr", "shear_intensity", "shear_intensity_stderr", "wear_rate",
                "volumetric_efficiency", "specific_energy", "fill_fraction", "steady",
                "simulated_time", "wall_time", "n_particles"):  # fmt: skip
        assert key in d
    assert d["fidelity"] == "smoke" and d["seed"] == 0 and d["mode"] == "full"
    assert d["inputs"]["speed_rpm"] == 200.0
    # the largest overlap is over every step, so at least the last-step value of each sample;
    # a chunk counts as capped only if it reached the stop ratio
    details = full.details
    assert details["max_overlap_ratio"] >= full.timeseries["max_overlap_ratio"].max()
    assert details["capped_chunks"] == 0 or details["max_overlap_ratio"] >= 0.45
    p = d["parameters"]
    assert p["preset"]["name"] == "smoke" and p["scale"] > 1 and p["dt"] > 0
    assert p["youngs_modulus"] < 2.8e8  # smoke softens
    assert d["inputs"]["material"]["name"] == "alumina-abrasive"
    assert list(full.to_frame().columns)[:3] == ["mass_flow", "mass_flow_stderr", "mass_flow_tph"]


def test_same_seed_same_result_and_short_runs_are_flagged():
    kwargs = dict(conveyor=SEED_002, material=materials.get("limestone-powder"),
                  speed_rpm=120.0, fill_level=0.5, mode="periodic", fidelity="smoke",
                  duration=0.5)  # fmt: skip
    with pytest.warns(RuntimeWarning, match="no steady state"):
        a = simulate_conveyor(seed=3, **kwargs)
    b = quiet(seed=3, **kwargs)
    c = quiet(seed=4, **kwargs)
    assert not a.steady
    assert a.mass_flow == b.mass_flow and a.torque == b.torque
    assert np.array_equal(a.timeseries["torque"], b.timeseries["torque"])
    assert c.timeseries["torque"].to_numpy().tolist() != a.timeseries["torque"].to_numpy().tolist()


def test_placement_angle_follows_the_engine_rotating_mesh():
    """Particles placed for the screw angle omega t after the engine turned the screw for t
    touch neither flight nor housing (the engine refuses overlaps above 5 % of the radius and
    counts every contact), while the same particles at the opposite angle would overlap."""
    from screwdoe.solver import Simulation
    from screwdoe.solver import _conveyor_fill as fill

    eng = materials.get("limestone-powder").to_engine(scale=2.0, youngs_modulus=1e7)
    name = eng.phase_names[0]
    r = eng.radii[name]
    period = 2 * SEED_002.pitch
    sim = Simulation(eng.materials, eng.interactions, gravity=(0, 0, 0), dt=2e-5,
                     periodic={"x": (0.0, period)})  # fmt: skip
    omega = -3.0
    sim.add_mesh(SEED_002.periodic_screw_surface(2), material="steel", angular_velocity=omega)
    sim.add_mesh(SEED_002.periodic_housing_surface(2), material="steel")
    sim.add_particles([[0.01, 0.0, -0.078]], r, name)  # a lone particle so the screw turns
    sim.run(0.25)
    angle = omega * sim.time
    rng = np.random.default_rng(0)
    pos, _ = fill.place(SEED_002, 200, [r], [1.0], angle=angle, gravity=(0, 0, -9.81), rng=rng,
                        x_range=(0, period), period_x=period, existing_positions=sim.positions,
                        existing_radii=sim.radii)  # fmt: skip
    wrong = fill.clear_of_walls(pos, r, SEED_002, -angle)
    assert not wrong.all()  # the test can fail: the mirrored angle puts some in the flight
    sim.add_particles(pos, r, name)
    sim.run(2 * sim.dt)
    assert sim.wall_contact_count <= 1  # at most the lone particle touches a wall


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"fill_level": 0.0}, "fill_level must be in \\(0, 1\\], got 0.0"),
        ({"fill_level": 1.5}, "fill_level must be in \\(0, 1\\], got 1.5"),
        ({"fill_level": None}, "fill_level must be given"),
        ({"speed_rpm": 0.0}, "speed_rpm must be > 0, got 0.0"),
        ({"speed_rpm": -5}, "speed_rpm must be > 0, got -5"),
        ({"material": "sand"}, "material must be one of"),
        ({"fidelity": "fast"}, "fidelity must be one of smoke, quick, fine, paper, got 'fast'"),
        ({"mode": "batch"}, "mode must be one of periodic, full, got 'batch'"),
        ({"feed_rate": 1.0}, "feed_rate applies only to mode 'full'"),
        ({"duration": 0.1}, "duration must be >= one revolution"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"mode": "full", "conveyor": seed_004(length=0.2)}, "length must be >= 3 pitches"),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(change, message):
    kwargs = dict(conveyor=SEED_002, material=materials.get("limestone-powder"), speed_rpm=40.0,
                  fill_level=0.5, mode="periodic", fidelity="smoke", seed=0)  # fmt: skip
    kwargs.update(change)
    with pytest.raises(ValueError, match=message):
        simulate_conveyor(**kwargs)


def test_particles_larger_than_the_clearance_warn():
    with pytest.warns(UserWarning, match="larger than the clearance"):
        simulate_conveyor(SEED_002, "limestone-powder", speed_rpm=120.0, fill_level=0.3,
                          mode="periodic", fidelity="smoke", duration=0.5)  # fmt: skip


def test_a_fill_the_parcels_cannot_reach_warns_and_reports_the_fill_reached(periodic):
    # the module's periodic run asked for 0.95; smoke's 2-across parcels pack more loosely
    reached = periodic.details["inserted_mass"] / (
        periodic.details["free_volume"] * periodic.details["bulk_density"]
    )
    assert periodic.fill_fraction == pytest.approx(reached, rel=1e-12)
    assert reached < 0.9 * 0.95
    with pytest.warns(RuntimeWarning, match=r"fill_level 0\.95 asked, 0\.\d+ reached"):
        simulate_conveyor(SEED_002, "limestone-powder", speed_rpm=120.0, fill_level=0.95,
                          mode="periodic", fidelity="smoke", duration=0.5)  # fmt: skip


# --------------------------------------------------------------------------- slow validations
# Run with `pytest -m slow tests/solver/test_conveyor.py`; figures recorded in
# docs/validation.md ("Conveyor"). Bands are plausibility checks from the seeds, not targets.


def _limestone(speed, fill=0.95, fidelity="quick", seed=0, **overrides):
    material = materials.get("limestone-powder")
    if overrides:
        material = material.replace(**overrides)
    return quiet(conveyor=SEED_002, material=material, speed_rpm=speed, fill_level=fill,
                 mode="periodic", fidelity=fidelity, seed=seed)  # fmt: skip


@pytest.mark.slow
def test_seed_002_mass_flow_is_linear_in_speed():
    speeds = np.array([10.0, 20.0, 40.0, 60.0])
    results = [_limestone(s) for s in speeds]
    flow = np.array([r.mass_flow for r in results])
    slope, intercept = np.polyfit(speeds, flow, 1)
    fit = slope * speeds + intercept
    r2 = 1 - np.sum((flow - fit) ** 2) / np.sum((flow - flow.mean()) ** 2)
    print("seed 002 flows", flow, "R2", r2, "eta", [r.volumetric_efficiency for r in results])
    assert r2 >= 0.98


#: quick's numerics (3 % design overlap, dt 20 % of Rayleigh) at the material's own particles:
#: seed 002's 3 mm limestone, 8.3 diameters across its channel.
QUICK_AT_SEED_PARTICLES = dataclasses.replace(
    _fidelity.get("quick"), name="quick-seed-particles", diameters_across=None
)


@pytest.mark.slow
def test_seed_002_mass_flow_at_40_rpm_is_near_capacity_with_the_seed_particles():
    """Seed 002's own 3 mm particles (about 13,000): the band 0.6-1.05 of the theoretical
    capacity at fill 1 and 1170 kg/m3. Quick's coarse parcels (12.5 mm) convey less of a bulk
    this frictional (docs/validation.md, "Conveyor"). About 40 min on one thread."""
    res = _limestone(40.0, fidelity=QUICK_AT_SEED_PARTICLES)
    d = res.details
    print("seed 002 at 3 mm: eta", res.volumetric_efficiency, "fill", res.fill_fraction,
          "n", res.n_particles, "axial", d["axial_speed_ratio"], "corotation", d["corotation"],
          "wall", res.wall_time)  # fmt: skip
    assert res.parameters["radii"]["limestone-powder"] == 3e-3
    assert 0.6 <= res.volumetric_efficiency <= 1.05


@pytest.mark.slow
def test_seed_002_wall_friction_lowers_flow_and_raises_power():
    low = _limestone(40.0, wall_friction=0.1)
    high = _limestone(40.0, wall_friction=0.5)
    print("wall friction 0.1 / 0.5:", low.mass_flow, high.mass_flow, low.power, high.power)
    assert high.mass_flow < low.mass_flow
    assert high.power > low.power


@pytest.mark.slow
def test_power_rises_with_speed_and_fill():
    slow_half, fast_half = _limestone(20.0, fill=0.5), _limestone(60.0, fill=0.5)
    full = _limestone(60.0, fill=0.95)
    print("power 20/60 rpm at 0.5, 60 rpm at 0.95:", slow_half.power, fast_half.power, full.power)
    assert fast_half.power > slow_half.power
    assert full.power > fast_half.power


SEED_000 = ScrewConveyor(
    screw_diameter=0.06, shaft_diameter=0.024, pitch=0.04, clearance=0.003, length=0.08
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "conveyor", "off"),
    [
        ("concrete", SEED_000, {"surface_energy": 0.0}),  # seed 000: JKR
        ("fine-powder", SEED_002, {"adhesion_fraction": 0.0}),  # seed 003: constant adhesion
    ],
)
def test_cohesion_lowers_mass_flow(name, conveyor, off):
    cohesive = materials.get(name)
    results = [
        quiet(conveyor=conveyor, material=m, speed_rpm=30.0, fill_level=0.5, mode="periodic",
              fidelity="quick", seed=0)
        for m in (cohesive, cohesive.replace(**off))
    ]  # fmt: skip
    print(name, "cohesion on / off:", [(r.mass_flow, r.mass_flow_stderr) for r in results])
    assert results[0].mass_flow < results[1].mass_flow


@pytest.mark.slow
def test_seed_003_inclined_flow_grows_with_shrinking_increments():
    conveyor = seed_004(length=0.33, inclination_deg=45.0)
    flows, results = [], []
    for speed in (100.0, 300.0, 500.0):
        res = quiet(conveyor=conveyor, material=materials.get("alumina-abrasive"),
                    speed_rpm=speed, mode="full", fidelity="quick", seed=0)  # fmt: skip
        d = res.details
        assert d["inserted_count"] == d["domain_count"] + d["outlet_count"]
        flows.append(res.mass_flow)
        results.append(res)
    print("45 deg flows", flows)
    assert flows[0] < flows[1] < flows[2]
    assert flows[2] - flows[1] < flows[1] - flows[0]


@pytest.mark.slow
def test_different_seeds_differ_by_about_the_standard_error():
    runs = [_limestone(40.0, fill=0.5, seed=s) for s in range(4)]
    flows = np.array([r.mass_flow for r in runs])
    errors = np.array([r.mass_flow_stderr for r in runs])
    spread = flows.std(ddof=1)
    print("seeds", flows, errors, spread)
    assert spread < 4 * errors.mean() and spread > errors.mean() / 4


@pytest.mark.slow
def test_starve_fed_screw_passes_the_feed_rate():
    """Fed below its capacity, a screw in steady state discharges what it is fed."""
    feed = 0.3  # kg/s, about a third of the flooded smoke flow of this screw
    res = quiet(conveyor=seed_004(length=0.33), material=materials.get("alumina-abrasive"),
                speed_rpm=200.0, mode="full", fidelity="smoke", seed=0, fill_level=0.05,
                feed_rate=feed, duration=3.0)  # fmt: skip
    d = res.details
    print("starve fed", res.mass_flow, res.mass_flow_stderr, d["outlet_mass_flow"])
    assert d["inserted_count"] == d["domain_count"] + d["outlet_count"]
    assert res.mass_flow == pytest.approx(feed, rel=0.15)


# --------------------------------------------------------------------------- standard power

DIN_G = 9.80665  # gravity of screwdoe.geometry.din15262_power


def test_the_standard_power_is_din_15262_at_the_runs_own_mass_flow(full):
    """Beside the DEM power: DIN 15262's P = P_H + P_N + P_St with P_H = lambda m_dot g L and
    P_N = D L / 20 kW, at the run's mass flow, over the whole 3-pitch screw, for the alumina's
    abrasive class lambda = 4; the ratio is to the material terms (the DEM has no bearings)."""
    length, diameter = 3 * 0.0825, 0.0775
    assert materials.get("alumina-abrasive").progress_resistance == 4.0
    p_h = 4.0 * full.mass_flow * DIN_G * length
    p_n = 50.0 * diameter * length
    assert full.power_standard == pytest.approx(p_h + p_n, rel=1e-12)
    assert full.power_standard_ratio == pytest.approx(full.power / p_h, rel=1e-12)
    assert full.power_standard_stderr == pytest.approx(
        4.0 * DIN_G * length * full.mass_flow_stderr, rel=1e-12
    )
    terms = full.details["power_standard"]
    assert terms["method"] == "DIN 15262"
    assert terms["progress"] == pytest.approx(p_h, rel=1e-12)
    assert terms["no_load"] == pytest.approx(p_n, rel=1e-12)
    assert terms["lift"] == 0.0 and terms["length"] == pytest.approx(length, rel=1e-12)
    assert terms["band"] == [0.3, 3.0]
    d = full.to_dict()
    json.dumps(d)
    assert d["power_standard"] == full.power_standard
    assert d["inputs"]["material"]["progress_resistance"] == 4.0
    assert "power_standard_ratio" in full.to_frame().columns


def _recorded(**kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate_conveyor(**kwargs)
    return result, [str(w.message) for w in caught if w.category is RuntimeWarning]


def test_a_dem_power_outside_the_band_warns_and_the_lengths_follow_the_power_scaling():
    """Periodic mode: the standard takes the simulated section's length (2 pitches, the length
    the unscaled DEM power stands for), not the conveyor's. A lambda of 1000 (no material has
    one) puts any conveying DEM far below the band: the warning names the ratio and the band.
    The inclination enters as P_St = m_dot g L sin(theta)."""
    conveyor = dataclasses.replace(SEED_002, length=1.2, inclination_deg=10.0)
    material = dataclasses.replace(materials.get("limestone-powder"), progress_resistance=1000.0)
    res, messages = _recorded(conveyor=conveyor, material=material, speed_rpm=80.0,
                              fill_level=0.5, mode="periodic", fidelity="smoke", seed=0,
                              duration=1.5)  # fmt: skip
    section = 2 * 0.075
    assert res.mass_flow > 0
    lift = res.mass_flow * DIN_G * section * math.sin(math.radians(10.0))
    p_h = 1000.0 * res.mass_flow * DIN_G * section
    terms = res.details["power_standard"]
    assert terms["length"] == pytest.approx(section, rel=1e-12)
    assert terms["lift"] == pytest.approx(lift, rel=1e-12)
    assert res.power_standard == pytest.approx(p_h + 50.0 * 0.16 * section + lift, rel=1e-12)
    assert res.power_standard_ratio == pytest.approx(res.power / (p_h + lift), rel=1e-12)
    assert res.power_standard_ratio < 0.3
    hits = [m for m in messages if "DIN 15262" in m]
    assert len(hits) == 1
    assert f"{res.power_standard_ratio:.2g} times" in hits[0] and "[0.3, 3]" in hits[0]


def test_a_truncated_full_run_compares_with_the_standard_over_the_whole_length():
    """Full mode simulates 4 pitches of a 10-pitch screw at smoke and scales the power to the
    whole length; the standard takes the whole length too, so the ratio is that of the section."""
    conveyor = seed_004(length=10 * 0.0825)
    res = quiet(conveyor=conveyor, material="alumina-abrasive", speed_rpm=200.0, mode="full",
                fidelity="smoke", seed=0, duration=0.6)  # fmt: skip
    assert res.parameters["length_scale"] == pytest.approx(2.5)
    terms = res.details["power_standard"]
    assert terms["length"] == pytest.approx(conveyor.length, rel=1e-12)
    assert res.power_standard == pytest.approx(
        (4.0 * res.mass_flow * DIN_G + 50.0 * 0.0775) * conveyor.length, rel=1e-12
    )


def test_the_plausibility_band_is_closed_and_no_flow_gives_no_estimate():
    from screwdoe.solver._conveyor_measure import compare_power_with_standard

    kwargs = dict(length=1.0, screw_diameter=0.0775, inclination=0.0, progress_resistance=4.0)
    material = 4.0 * 1.0 * DIN_G  # P_H at 1 kg/s over 1 m
    for ratio, outside in ((0.3, False), (3.0, False), (1.0, False), (0.29, True), (3.1, True),
                           (-0.5, True)):  # fmt: skip
        c = compare_power_with_standard(ratio * material, 1.0, 0.1, **kwargs)
        assert c.ratio == pytest.approx(ratio, rel=1e-12)
        assert c.outside is outside, ratio
    for flow in (0.0, -0.2, float("nan")):
        c = compare_power_with_standard(10.0, flow, 0.1, **kwargs)
        assert c.standard is None and math.isnan(c.ratio) and not c.outside


def test_an_even_bed_reads_the_same_fill_in_a_short_last_pitch():
    """1 m of 82.5 mm pitch is 12 whole pitches and a 10 mm end: a bed of even fill 0.6 holds mass
    in proportion to each region's length, and every region, the short one too, reads 0.6 (an
    equal share per region read the whole pitches 7 % fuller and the end 92 % emptier)."""
    from types import SimpleNamespace

    from screwdoe.solver.conveyor import _ConveyorRun

    pitch, length, volume, density = 0.0825, 1.0, 5.6e-3, 1780.0
    n = 13
    lengths = [min(pitch, length - k * pitch) for k in range(n)]
    values = {f"holdup_pitch_{k}": 0.6 * volume * density * lengths[k] / length for k in range(n)}
    run = SimpleNamespace(
        regions=SimpleNamespace(n_pitches=n), conveyor=SimpleNamespace(pitch=pitch),
        length=length, _fill_of=lambda mass: mass / (volume * density),
    )  # fmt: skip
    fills = _ConveyorRun._pitch_fill(run, values)
    np.testing.assert_allclose(fills, 0.6, rtol=1e-12)

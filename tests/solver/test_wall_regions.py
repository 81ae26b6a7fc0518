"""Screw loads by pitch and surface class: the classification against the geometry's analytic
areas, the developed-pitch length scaling against hand-computed cases, and a smoke run whose
region torques (integrated every step) agree with the engine's sampled screw torque."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from screwdoe.geometry import ScrewConveyor
from screwdoe.geometry._sections import helicoid_area
from screwdoe.solver import _wall_regions as R
from screwdoe.solver import materials, simulate_conveyor

SEED_004 = ScrewConveyor(
    screw_diameter=0.0775, shaft_diameter=0.0275, pitch=0.0825, clearance=0.006, length=0.33
)


def test_surfaces_and_pitches_partition_the_screw_with_the_analytic_areas():
    mesh = SEED_004.screw_mesh
    regions = R.ScrewRegions.from_mesh(mesh, SEED_004.pitch, SEED_004.length)
    assert regions.n_pitches == 4
    areas = regions.cell_areas()
    assert areas.sum() == pytest.approx(float(mesh.area), rel=1e-12)
    one_face = helicoid_area(SEED_004.shaft_radius, SEED_004.screw_radius, SEED_004.pitch,
                             2.0 * math.pi)  # fmt: skip
    push, trail = R.SURFACES.index("pushing_face"), R.SURFACES.index("trailing_face")
    for k in range(4):  # each pitch holds one turn of either face (meshed helicoid: 1 %)
        assert areas[k, push] == pytest.approx(one_face, rel=0.01)
        assert areas[k, trail] == pytest.approx(one_face, rel=0.01)
    shaft = areas[:, R.SURFACES.index("shaft")].sum()
    # the shaft surface between the flight's roots: pi d L less the root band it covers
    assert shaft < math.pi * SEED_004.shaft_diameter * SEED_004.length
    assert shaft > 0.8 * math.pi * SEED_004.shaft_diameter * SEED_004.length


#: The steady whole 1 m screw at seed 004's centre point (quick, hopper, seed 1, revolutions
#: 32-39 of 40: docs/validation.md, "Session 13"): torque per pitch, N m, pitch 0 under the
#: hopper, pitch 12 the short end. A level stretch between the inlet and the outlet region.
WHOLE_PROFILE = np.array(
    [1.373, 0.583, 1.004, 0.741, 0.783, 0.736, 0.672, 0.742, 0.838, 0.621, 0.448, 0.14, 0.0]
)


def _truncation_of(whole, n, outlet=3):
    """A truncated run of n pitches of a screw whose profile is ``whole``: the inlet pitch, then
    its level torque, then the whole screw's outlet region (its last ``outlet`` pitches) as the
    run's last pitches (a truncated run ends in the same outlet region)."""
    level = np.full(n - 1 - outlet, whole[1:-outlet].mean())
    return np.concatenate([whole[:1], level, whole[-outlet:]])


def test_truncated_scaling_keeps_the_simulated_pitches_and_extends_the_first_conveying_one():
    # uniform pitches: the plain length ratio
    assert R.developed_length_factor([2.0, 2.0, 2.0, 2.0], 4, 12.0) == pytest.approx(3.0)
    # a heavy inlet pitch counts once; the 8 pitches beyond the 4 take pitch 1's torque
    t = [5.0, 1.0, 2.0, 0.5]
    assert R.developed_length_factor(t, 4, 12.0) == pytest.approx((8.5 + 1.0 * 8) / 8.5)
    assert R.developed_length_factor(t, 4, 4.0) == 1.0
    with pytest.raises(ValueError, match="pitch_torques must hold >= 3 pitches"):
        R.developed_length_factor([1.0, 2.0], 2, 12.0)


def test_a_truncation_that_reaches_the_level_stretch_gives_the_whole_screws_torque():
    """On a profile of inlet pitch, level stretch and outlet region (the measured shape), a
    truncated run with at least one level pitch recovers the whole screw's torque exactly; the
    rule of the last conveying pitch would take the outlet region for the whole length."""
    measured = WHOLE_PROFILE[:-1]  # without the short end piece: 12 whole pitches
    level = measured[1:-3].mean()
    whole = np.concatenate([measured[:1], np.full(8, level), measured[-3:]])
    full = float(len(whole))
    for n in (5, 6, 8):
        simulated = _truncation_of(whole, n)
        estimate = simulated.sum() * R.developed_length_factor(simulated, n, full)
        assert estimate == pytest.approx(whole.sum(), rel=1e-12)
        if n >= 6:  # two level pitches: pitch 2 is not yet in the outlet region
            assert R.developing_ratio(simulated) == pytest.approx(1.0)
        last_rule = simulated.sum() + simulated[-2] * (full - n)
        assert last_rule < 0.9 * whole.sum()  # the outlet region stood for the rest
    assert R.developing_ratio([1.0, 0.5, 0.5, 0.2]) == pytest.approx(1.0)
    assert math.isnan(R.developing_ratio([1.0, 0.5, 0.2]))


def test_a_truncation_inside_the_outlet_region_is_low_and_says_so():
    """4 pitches: inlet plus the outlet region, no level pitch. The estimate from pitch 1 is
    below the whole screw's, closer than the last conveying pitch's, and developing_ratio is
    above the warning's threshold."""
    whole = WHOLE_PROFILE[:-1]
    simulated = np.concatenate([whole[:1], whole[-3:]])  # inlet, then the outlet region
    full = float(len(whole))
    estimate = simulated.sum() * R.developed_length_factor(simulated, 4, full)
    last_rule = simulated.sum() + simulated[-2] * (full - 4)
    assert last_rule < estimate < whole.sum()
    assert R.developing_ratio(simulated) > 1.2


def test_the_conveying_shear_intensity_of_a_truncated_run_extends_its_first_conveying_pitch():
    """By hand: pitches 1 .. n - 2 as simulated plus the first conveying pitch's work and area
    for each unsimulated pitch; on a screw of inlet, level stretch and outlet region, the
    estimate from a truncation with a level pitch is the whole conveying flight's intensity."""
    work, area = [9.0, 3.0, 2.0, 0.5], [1.0, 1.0, 1.0, 0.8]
    expected = (3.0 + 2.0 + 6.0 * 3.0) / (2.0 + 6.0 * 1.0)
    assert R.developed_conveying_intensity(work, area, 4, 10.0) == pytest.approx(expected)
    assert R.developed_conveying_intensity(work, area, 4, 4.0) == pytest.approx(5.0 / 2.0)
    whole = np.array([9.0] + [2.5] * 8 + [1.7, 1.3, 0.5])  # W per pitch
    areas = np.full(len(whole), 0.01)
    exact = whole[1:-1].sum() / areas[1:-1].sum()
    for n in (5, 6, 8):
        simulated = _truncation_of(whole, n)
        estimate = R.developed_conveying_intensity(simulated, areas[:n], n, float(len(whole)))
        assert estimate == pytest.approx(exact, rel=1e-12)
    with pytest.raises(ValueError, match="pitch_work and pitch_area must hold >= 3 pitches"):
        R.developed_conveying_intensity([1.0, 2.0], [1.0, 1.0], 2, 12.0)


@pytest.fixture(scope="module")
def smoke_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_conveyor(
            dataclasses.replace(SEED_004, length=1.0), materials.get("alumina-abrasive"),
            speed_rpm=200.0, mode="full", fidelity="smoke", seed=0,
        )  # fmt: skip


def test_region_torques_agree_with_the_sampled_screw_torque(smoke_run):
    rev = smoke_run.revolutions[smoke_run.revolutions["steady"]]
    section = rev["region_torque"].to_numpy()
    sampled = (rev["torque_sampled"] / rev["length_factor"]).to_numpy()
    n = len(rev)
    assert n >= 2
    diff = section.mean() - sampled.mean()
    noise = math.sqrt(section.var(ddof=1) / n + sampled.var(ddof=1) / n)
    assert abs(diff) < 3.0 * noise + 0.05 * abs(sampled.mean()), (diff, noise)
    table = smoke_run.wall_regions
    assert table["torque"].sum() == pytest.approx(section.mean(), rel=1e-9)
    assert table["torque_share"].sum() == pytest.approx(1.0, rel=1e-9)
    by_surface = table.groupby("surface")["torque"].sum()
    assert by_surface["pushing_face"] > 0.8 * table["torque"].sum()  # the face that pushes
    assert smoke_run.details["wall_regions"][0].keys() >= {"pitch", "surface", "torque"}
    # per pitch, revolution by revolution: the pitches add up to the section, and their steady
    # means are the table's pitches
    pitch_cols = sorted((c for c in rev if c.startswith("torque_pitch_")),
                        key=lambda c: int(c.rsplit("_", 1)[1]))  # fmt: skip
    assert len(pitch_cols) == table["pitch"].nunique()
    np.testing.assert_allclose(rev[pitch_cols].sum(axis=1), section, rtol=1e-9)
    by_pitch = table.groupby("pitch")["torque"].sum().sort_index().to_numpy()
    np.testing.assert_allclose(rev[pitch_cols].mean().to_numpy(), by_pitch, rtol=1e-9, atol=1e-12)


def test_a_truncated_run_scales_only_the_developed_pitches(smoke_run):
    """1 m of seed 004 simulated as its first 4 pitches at smoke: torque = the 4 pitches + the
    first conveying pitch's over the other 8.1 pitches, revolution by revolution."""
    rev = smoke_run.revolutions
    full = 1.0 / SEED_004.pitch
    table = smoke_run.wall_regions.groupby("pitch")["torque"].sum().to_numpy()
    factor = R.developed_length_factor(table, 4, full)
    assert factor == pytest.approx((table.sum() + table[1] * (full - 4.0)) / table.sum())
    steady = rev[rev["steady"]]
    np.testing.assert_allclose(
        steady["torque"], steady["region_torque"] * steady["length_factor"], rtol=1e-12
    )
    assert smoke_run.torque == pytest.approx(steady["torque"].mean(), rel=1e-9)
    # the conveying flight's shear intensity by the same rule, from the region table's cells
    cells = smoke_run.wall_regions
    flight = cells[cells["surface"].isin(["pushing_face", "trailing_face", "rim"])]
    by_pitch = flight.groupby("pitch")[["shear_power", "area"]].sum().to_numpy()
    intensity = R.developed_conveying_intensity(by_pitch[:, 0], by_pitch[:, 1], 4, full)
    assert smoke_run.shear_intensity == pytest.approx(intensity, rel=1e-9)


def test_the_region_fields_are_written_to_vtk_and_csv(tmp_path):
    import meshio
    import pandas as pd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate_conveyor(
            SEED_004, materials.get("alumina-abrasive"), speed_rpm=200.0, mode="full",
            fidelity="smoke", seed=0, duration=0.6, output_dir=tmp_path,
        )  # fmt: skip
    table = pd.read_csv(tmp_path / "wall_regions.csv")
    pd.testing.assert_frame_equal(table, result.wall_regions, check_dtype=False)
    grid = meshio.read(tmp_path / "vtk" / "screw_regions.vtu")
    data = {name: np.concatenate(values).ravel() for name, values in grid.cell_data.items()}
    push = data["surface_class"] == R.SURFACES.index("pushing_face")
    first = data["pitch"] == 0
    expected = table[(table.pitch == 0) & (table.surface == "pushing_face")]["torque"].item()
    np.testing.assert_allclose(data["cell_torque"][push & first], expected, rtol=1e-12)
    assert sorted(set(data["pitch"].tolist())) == [0, 1, 2, 3]  # 0.33 m: four pitches
    assert set(data["surface_class"].tolist()) >= {0, 1, 2, 4}  # faces, rim, shaft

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


def test_truncated_scaling_keeps_the_simulated_pitches_and_extends_the_last_conveying_one():
    # uniform pitches: the plain length ratio
    assert R.developed_length_factor([2.0, 2.0, 2.0, 2.0], 4, 12.0) == pytest.approx(3.0)
    # a heavy inlet pitch counts once; the 8 pitches beyond the 4 take pitch 2's torque
    t = [5.0, 1.0, 2.0, 0.5]
    assert R.developed_length_factor(t, 4, 12.0) == pytest.approx((8.5 + 2.0 * 8) / 8.5)
    assert R.developed_length_factor(t, 4, 4.0) == 1.0
    with pytest.raises(ValueError, match="pitch_torques must hold >= 3 pitches"):
        R.developed_length_factor([1.0, 2.0], 2, 12.0)


def test_a_decaying_torque_profile_is_overestimated_less_the_more_pitches_are_simulated():
    """A whole screw whose pitch torque decays from the inlet to a plateau: a truncated run of
    its first n pitches (the outlet pitch as the whole screw's) is an upper bound that closes
    on the whole screw's torque as n grows, and `developing_ratio` falls to 1."""
    k = np.arange(12)
    whole = 0.1 + 1.4 * np.exp(-k / 1.2)  # N m per pitch
    whole[-1] = 0.06  # the outlet pitch
    errors, ratios = [], []
    for n in (4, 6, 8):
        simulated = np.append(whole[: n - 1], whole[-1])
        estimate = simulated.sum() * R.developed_length_factor(simulated, n, 12.0)
        errors.append(estimate / whole.sum() - 1.0)
        ratios.append(R.developing_ratio(simulated))
    assert all(e > 0 for e in errors) and errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.05 and ratios[0] > ratios[1] > ratios[2] > 1.0
    assert R.developing_ratio([1.0, 0.5, 0.5, 0.2]) == pytest.approx(1.0)
    assert math.isnan(R.developing_ratio([1.0, 0.5, 0.2]))


def test_the_conveying_shear_intensity_of_a_truncated_run_extends_its_last_conveying_pitch():
    """By hand: pitches 1 .. n - 2 as simulated plus the last conveying pitch's work and area
    for each unsimulated pitch; on a whole screw whose shear work decays to a plateau, the
    estimate from its first n pitches closes on the whole conveying flight's intensity."""
    work, area = [9.0, 3.0, 2.0, 0.5], [1.0, 1.0, 1.0, 0.8]
    expected = (3.0 + 2.0 + 6.0 * 2.0) / (2.0 + 6.0 * 1.0)
    assert R.developed_conveying_intensity(work, area, 4, 10.0) == pytest.approx(expected)
    assert R.developed_conveying_intensity(work, area, 4, 4.0) == pytest.approx(5.0 / 2.0)
    k = np.arange(12)
    whole = 0.2 + 3.0 * np.exp(-k / 1.2)  # W per pitch
    whole[-1] = 0.1  # the outlet pitch
    areas = np.full(12, 0.01)
    exact = whole[1:-1].sum() / areas[1:-1].sum()
    errors = []
    for n in (4, 6, 8):
        simulated = np.append(whole[: n - 1], whole[-1])
        estimate = R.developed_conveying_intensity(simulated, areas[:n], n, 12.0)
        errors.append(estimate / exact - 1.0)
    assert all(e > 0 for e in errors) and errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.05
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
    last conveying pitch's over the other 8.1 pitches, revolution by revolution."""
    rev = smoke_run.revolutions
    full = 1.0 / SEED_004.pitch
    table = smoke_run.wall_regions.groupby("pitch")["torque"].sum().to_numpy()
    factor = R.developed_length_factor(table, 4, full)
    assert factor == pytest.approx((table.sum() + table[2] * (full - 4.0)) / table.sum())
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

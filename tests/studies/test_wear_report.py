"""The report's "Where the screw wears" section (screwdoe.studies._wear_report) and the store's
per-region loads (RunStore.wall_regions_frame)."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from screwdoe.studies._html import HtmlDocument
from screwdoe.studies._store import RunStore
from screwdoe.studies._wear_report import most_worn, surface_loads, surface_table, wear_section


def _cells(key, design_index, tip_intensity, *, pitches=3, role="design"):
    """Loads of one point: the flight tip with the given shear intensity, the pushing face at
    10 W/m2, the shaft at 1 W/m2; areas 0.002 (tip), 0.01 (face), 0.02 (shaft) per pitch."""
    rows = []
    for pitch in range(pitches):
        for surface, area, intensity, torque in (
            ("rim", 0.002, tip_intensity, 0.2),
            ("pushing_face", 0.01, 10.0, 0.7),
            ("shaft", 0.02, 1.0, 0.1),
        ):
            rows.append(
                {
                    "key": key,
                    "role": role,
                    "design_index": design_index,
                    "pitch": pitch,
                    "surface": surface,
                    "area": area,
                    "shear_power": area * intensity,
                    "shear_intensity": intensity,
                    "shear_intensity_stderr": 0.1 * intensity,
                    "torque": torque,
                }
            )
    return rows


def test_surface_loads_shares_sum_to_one_and_intensity_is_power_over_area():
    frame = pd.DataFrame(_cells("a", 1, 50.0) + _cells("b", 2, 5.0))
    loads = surface_loads(frame)
    for _, point in loads.groupby("key"):
        assert point["area_share"].sum() == pytest.approx(1.0)
        assert point["shear_share"].sum() == pytest.approx(1.0)
        assert point["torque_share"].sum() == pytest.approx(1.0)
    a = loads[loads["key"] == "a"].set_index("surface")
    assert a.loc["rim", "shear_intensity"] == pytest.approx(50.0)
    # whole screw: (0.002*50 + 0.01*10 + 0.02*1) / 0.032 W/m2 over three pitches alike
    mean = (0.002 * 50 + 0.01 * 10 + 0.02 * 1) / 0.032
    assert a.loc["rim", "intensity_ratio"] == pytest.approx(50.0 / mean)
    assert a.loc["pushing_face", "torque_share"] == pytest.approx(0.7)


def test_most_worn_names_the_surface_with_the_highest_intensity_per_point():
    loads = surface_loads(pd.DataFrame(_cells("a", 1, 50.0) + _cells("b", 2, 5.0)))
    worst = most_worn(loads)
    assert worst["a"] == "rim"
    assert worst["b"] == "pushing_face"
    table = surface_table(loads)
    assert table.loc["flight tip (rim)", "most worn at (points)"] == 1
    assert table.loc["pushing face", "most worn at (points)"] == 1
    assert table.loc["shaft", "most worn at (points)"] == 0


def test_inlet_pitch_share_is_pitch_zeros_part_of_the_screw():
    from screwdoe.studies._wear_report import inlet_pitch_shares

    frame = pd.DataFrame(_cells("a", 1, 50.0, pitches=4))
    frame.loc[frame["pitch"] == 0, ["shear_power", "torque"]] *= 5.0
    shares = inlet_pitch_shares(frame)
    assert shares.loc["a", "shear_share"] == pytest.approx(5.0 / 8.0)
    assert shares.loc["a", "torque_share"] == pytest.approx(5.0 / 8.0)


def test_section_flags_points_whose_parcels_miss_the_gap():
    frame = pd.DataFrame(_cells("a", 1, 50.0) + _cells("b", 2, 60.0))
    flag = SimpleNamespace(points=(2, 7))  # design point 7 has no loads here
    doc = HtmlDocument(title="t")
    wear_section(doc, [("quick", frame, [flag])], figures=None)
    html = doc.render()
    assert "At 2 of 2 quick points the flight tip has the screw&#x27;s highest" in html
    assert "At 1 of these points the quick parcels are not smaller than the clearance" in html
    assert 'class="verdict warn"' in html
    assert "The inlet pitch carries a median 33 % of the shear work" in html


def test_section_passes_when_every_resolved_point_wears_at_the_tip(tmp_path):
    frame = pd.DataFrame(_cells("a", 1, 50.0) + _cells("b", 2, 60.0))
    doc = HtmlDocument(title="t")
    confirmation = pd.DataFrame(_cells("c", 0, 70.0, role="confirmation"))
    wear_section(doc, [("fine", frame, [])], tmp_path, detail=confirmation, detail_label="c")
    html = doc.render()
    assert 'class="verdict pass"' in html and "as seed 004 found" in html
    assert (tmp_path / "wear_by_pitch.png").stat().st_size > 0
    assert "Shear intensity per pitch and surface class at c (pitch 0" in html


def test_section_says_so_without_region_loads():
    doc = HtmlDocument(title="t")
    wear_section(doc, [("quick", pd.DataFrame(), [])], figures=None)
    assert "cannot say where the wear is" in doc.render()


def test_store_returns_each_finished_points_region_cells(tmp_path):
    from screwdoe.studies._store import PlannedPoint

    cells = [c for c in _cells("k1", 0, 40.0) if c["pitch"] == 0]
    region_cols = ["pitch", "surface", "area", "shear_power", "shear_intensity", "torque"]
    with RunStore(tmp_path / "campaign.sqlite") as store:
        store.bind_study(name="s", spec_text="x", spec_hash="h", versions={})
        store.plan(
            [
                PlannedPoint(
                    key=k,
                    design_index=i,
                    role="design",
                    run_order=i,
                    point_type="center",
                    coded={},
                    natural={},
                    seed=0,
                )  # fmt: skip
                for i, k in enumerate(("k1", "k2", "k3"))
            ]
        )
        result = {
            "details": {"wall_regions": [{c: cell[c] for c in region_cols} for cell in cells]}
        }
        store.record_success("k1", {"power": (1.0, 0.1)}, result, host="h", started=0.0,
                             finished=1.0)  # fmt: skip
        store.record_success("k2", {"power": (1.0, 0.1)}, {"details": {}}, host="h",
                             started=0.0, finished=1.0)  # fmt: skip
        frame = store.wall_regions_frame()
    assert list(frame["key"].unique()) == ["k1"]
    assert len(frame) == 3
    assert np.allclose(frame["shear_intensity"], [40.0, 10.0, 1.0])

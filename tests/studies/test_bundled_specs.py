from pathlib import Path

import pytest

from screwdoe.studies._plan import plan_study
from screwdoe.studies._spec import load_spec

SPECS = sorted((Path(__file__).resolve().parents[2] / "studies" / "specs").glob("*.toml"))


def test_the_seed_studies_are_bundled():
    assert {p.stem for p in SPECS} >= {"horizontal-ccd", "concrete-batch-time", "inclined-speed"}


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_every_bundled_spec_plans_valid_points(path):
    spec = load_spec(path)
    plan = plan_study(spec)
    assert len(plan.points) == len({p.key for p in plan.points}) >= 2
    for point in plan.points:
        inputs = plan.inputs[point.key]
        assert inputs["fidelity"] == spec.fidelity and inputs["mode"] == spec.mode


def test_concrete_batch_times_follow_seed_000():
    plan = plan_study(load_spec(next(p for p in SPECS if p.stem == "concrete-batch-time")))
    times = [plan.inputs[p.key]["material"]["batch_time_min"] for p in plan.points]
    assert times == [5.0, 15.0, 25.0, 35.0, 45.0, 55.0]
    geometry = plan.inputs[plan.points[0].key]["geometry"]
    assert (geometry["pitch"], geometry["screw_diameter"], geometry["shaft_diameter"]) == (
        0.04,
        0.06,
        0.024,
    )


def test_limestone_sensitivity_crosses_seed_002_ofat_with_every_speed_and_fill():
    spec = load_spec(next(p for p in SPECS if p.stem == "limestone-sensitivity"))
    assert spec.mode == "periodic"
    assert {r.name: r.normalise for r in spec.responses} == {
        "mass_flow": "baseline",
        "power": "baseline",
    }
    plan = plan_study(spec)
    frame = plan.natural_frame()
    # inner: 1 baseline + 2 + 2 + 3 + 2 + 2 sweep runs; outer: 3 speeds x 2 fills
    assert len(plan.points) == 12 * 6 and frame.drop(columns="design_index").duplicated().sum() == 0
    operating = frame.groupby(["speed_rpm", "fill_level"]).size()
    assert operating.to_dict() == {(s, f): 12 for s in (10.0, 40.0, 80.0) for f in (0.5, 0.95)}
    baselines = frame[frame["point_type"] == "baseline"]
    assert len(baselines) == 6
    base = plan.inputs[plan.points[0].key]
    assert base["material"]["name"] == "limestone-powder"
    # seed 002 Table 1: radius 3 mm, internal friction 0.24, external friction 0.44; the
    # study's assumed rolling friction 0.05 for both pairs
    assert base["material"]["overrides"] == {
        "particle_radius": 0.003,
        "friction": 0.24,
        "wall_friction": 0.44,
        "restitution": 0.5,
        "rolling_friction": 0.05,
        "wall_rolling_friction": 0.05,
    }
    assert base["geometry"] == {
        "screw_diameter": 0.16,
        "shaft_diameter": 0.07,
        "pitch": 0.075,
        "length": 0.15,
        "clearance": 0.005,
        "housing": "tube",
    }
    # the baseline material is seed 002's Table 1 set, not the library's calibrated friction
    from screwdoe.solver import materials
    from screwdoe.studies._evaluate import build_material

    table_1 = materials.get("limestone-powder").replace(
        friction=0.24, rolling_friction=0.05, wall_rolling_friction=0.05
    )
    assert build_material(base["material"]).contacts == table_1.contacts
    assert build_material(base["material"]).phases == table_1.phases


def test_the_seed_004_ccd_replicates_its_centre_with_other_packing_seeds():
    import numpy as np
    import pandas as pd

    from screwdoe import surrogate
    from screwdoe.studies._plan import doe_factors

    spec = load_spec(next(p for p in SPECS if p.stem == "horizontal-ccd"))
    plan = plan_study(spec)
    centres = [p for p in plan.points if p.point_type == "center"]
    assert len(plan.points) == 29 and [p.seed for p in centres] == [0, 1, 2]
    assert (
        len({p.key for p in centres}) == 3 and len({tuple(p.natural.items()) for p in centres}) == 1
    )
    # a quadratic fit of any response on this design has 2 pure-error and 6 lack-of-fit DF
    frame = plan.natural_frame()
    frame["y"] = np.arange(len(frame), dtype=float) ** 1.5
    rs = surrogate.ResponseSurface("quadratic").fit(
        pd.DataFrame(frame), "y", factors=doe_factors(spec)
    )
    anova = rs.anova()
    assert anova.loc["Pure Error", "DF"] == 2 and anova.loc["Lack-of-Fit", "DF"] == 29 - 21 - 2

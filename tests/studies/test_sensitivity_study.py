"""The seed 002 sensitivity study (crossed OFAT design, normalised responses) end to end on a
closed-form stand-in: the normalised columns equal the closed-form ratios, in the store-derived
report and in the CSV."""

import math
from pathlib import Path

import pandas as pd
import pytest
from sensitivity_fixtures import BASE, limestone_point, material_factor

from screwdoe.studies._campaign import run_study
from screwdoe.studies._normalise import add_normalised
from screwdoe.studies._runner import LocalPool
from screwdoe.studies._spec import SpecError, parse_spec
from screwdoe.studies._store import RunStore

SPEC_PATH = Path(__file__).resolve().parents[2] / "studies" / "specs" / "limestone-sensitivity.toml"
_CROSSED = SPEC_PATH.read_text()


def _small_spec() -> str:
    """The bundled spec with two of its material factors (the report's standard plots for all
    seven factors take a minute): 5 inner runs x 6 operating points."""
    text = _CROSSED
    for name in ("particle_radius", "restitution", "rolling_friction"):
        start = text.index(f'[[factors]]\nname = "{name}"')
        text = text[:start] + text[text.index("\n\n", start) + 2 :]
    text = text.replace(
        text[text.index("baseline = {") : text.index("[design.outer]")],
        "baseline = { friction = 0.24, wall_friction = 0.44 }\n"
        "levels = { friction = [0.1, 0.24, 0.5], wall_friction = [0.1, 0.44, 0.5] }\n\n",
    )
    return text


def small_spec():
    return parse_spec(_small_spec(), source="small limestone")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("limestone")
    pool = LocalPool(workers=2)
    try:
        outcome = run_study(small_spec(), out, pool, evaluate=limestone_point, progress=False)
    finally:
        pool.close()
    with RunStore(out, readonly=True) as store:
        frame = store.points_frame("design")
    return out, outcome, frame


def test_normalised_responses_equal_the_closed_form_ratios(finished):
    _, outcome, frame = finished
    assert outcome.done == 30 and outcome.failed == 0
    table = add_normalised(small_spec(), frame)
    for _, row in table.iterrows():
        overrides = {**BASE, "friction": row["friction"], "wall_friction": row["wall_friction"]}
        fill = row["fill_level"]
        # independent: the stand-in's material multiplier over the baseline's, same speed/fill
        want = material_factor(overrides, fill) / material_factor(BASE, fill)
        assert row["mass_flow_norm"] == pytest.approx(want, rel=1e-12)
        assert row["power_norm"] == pytest.approx(
            (1 + row["wall_friction"]) / (1 + BASE["wall_friction"]), rel=1e-12
        )
        if row["point_type"] == "baseline":
            assert row["mass_flow_norm"] == 1.0 and row["mass_flow_norm_stderr"] == 0.0
        else:  # two independent 1 % errors
            assert row["mass_flow_norm_stderr"] == pytest.approx(
                want * math.hypot(0.01, 0.01), rel=1e-9
            )
    assert table.groupby(["speed_rpm", "fill_level"]).size().to_dict() == {
        (s, f): 5 for s in (10.0, 40.0, 80.0) for f in (0.5, 0.95)
    }


def test_report_shows_the_sweeps_and_says_the_quadratic_is_not_estimable(finished):
    out, outcome, _ = finished
    page = (out / "report.html").read_text()
    assert "Sensitivity (one factor at a time)" in page
    assert "A quadratic response surface is not estimable from this design" in page
    assert "mass flow norm [1]" in page and "power norm [1]" in page  # the table's headers
    for name in ("mass_flow", "power"):
        assert (out / "figures" / f"sensitivity_{name}.png").stat().st_size > 10_000
    # the linear main-effects surface is what the design supports, and it was fitted
    assert outcome.analysis.fits["mass_flow"].model is not None


def test_csv_export_carries_the_normalised_columns(finished, tmp_path):
    from screwdoe.studies.cli import main

    out, _, frame = finished
    csv = tmp_path / "limestone.csv"
    assert main(["export-results", str(out), "--csv", str(csv)]) == 0
    exported = pd.read_csv(csv).set_index("key")
    want = add_normalised(small_spec(), frame).set_index("key")
    for column in ("mass_flow_norm", "mass_flow_norm_stderr", "power_norm"):
        pd.testing.assert_series_equal(
            exported[column], want.loc[exported.index, column], check_names=False, rtol=1e-12
        )


def test_a_missing_baseline_leaves_its_operating_point_unnormalised(finished):
    _, _, frame = finished
    spec = small_spec()
    broken = frame.copy()
    at = (broken["point_type"] == "baseline") & (broken["speed_rpm"] == 10.0)
    at &= broken["fill_level"] == 0.5
    broken.loc[at, "status"] = "failed"
    table = add_normalised(spec, broken)
    group = (table["speed_rpm"] == 10.0) & (table["fill_level"] == 0.5)
    assert table.loc[group, "mass_flow_norm"].isna().all()
    assert table.loc[~group, "mass_flow_norm"].notna().all()


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            '[design.inner]\ntype = "ofat"',
            '[design.inner]\ntype = "ofat"\nfactors = ["friction", "speed_rpm"]',
            "design: factor 'speed_rpm' is in both design.inner and design.outer",
        ),
        (
            'type = "grid"',
            'type = "crossed"',
            "design.outer.type must be one of ccd, bbd, ff, frac, pb, lhs, ofat, grid, "
            "got 'crossed'",
        ),
        (
            "speed_rpm = [10, 40, 80]",
            "speed_rpm = [10, 40, 90]",
            "design.outer: levels of speed_rpm must be within [10, 80], got 90",
        ),
        (
            'type = "ofat"',
            'type = "ofat"\ncenter = 2',
            "unknown key design.inner.center for type 'ofat'",
        ),
        (
            'normalise = "baseline" }\npower',
            'normalise = "reference" }\npower',
            "responses.mass_flow.normalise must be one of baseline, got 'reference'",
        ),
    ],
)
def test_bad_crossed_specs_are_refused_naming_the_key(old, new, message):
    from screwdoe.studies._plan import plan_study

    assert old in _CROSSED
    with pytest.raises(SpecError) as info:
        plan_study(parse_spec(_CROSSED.replace(old, new, 1)))
    assert message in str(info.value)


def test_every_factor_must_be_in_one_part_of_a_crossed_design():
    text = _CROSSED.replace(
        '[design.inner]\ntype = "ofat"',
        '[design.inner]\ntype = "ofat"\nfactors = ["particle_radius", "friction", '
        '"wall_friction", "restitution", "rolling_friction"]',
    ).replace(
        '[design.outer]\ntype = "grid"\n'
        "levels = { speed_rpm = [10, 40, 80], fill_level = [0.5, 0.95] }",
        '[design.outer]\ntype = "ff"\nfactors = ["speed_rpm"]\nlevels = 3',
    )
    assert text.count("factors = [") == 2
    with pytest.raises(SpecError) as info:
        parse_spec(text)
    assert (
        str(info.value) == "design: factor 'fill_level' is in neither design.inner nor design.outer"
    )


def test_normalising_needs_a_baseline_design():
    from test_campaign import SPEC

    bad = SPEC.replace('power = { unit = "W" }', 'power = { unit = "W", normalise = "baseline" }')
    with pytest.raises(SpecError) as info:
        parse_spec(bad)
    assert str(info.value) == (
        "responses.power.normalise = 'baseline' needs a design with baseline points "
        "(type 'ofat', or 'crossed' with an 'ofat' inner design), got type 'ccd'"
    )

"""The resolution guard on the bundled seed 004 study: which points' parcels cannot enter the
flight-housing gap at each preset, and which preset resolves them."""

from pathlib import Path

import pytest

from screwdoe.studies._plan import plan_study
from screwdoe.studies._resolution import resolution_guard, resolve_points
from screwdoe.studies._spec import parse_spec

SPEC = Path(__file__).resolve().parents[2] / "studies" / "specs" / "horizontal-ccd.toml"


@pytest.fixture(scope="module")
def study():
    spec = parse_spec(SPEC.read_text())
    return spec, plan_study(spec)


def test_quick_flags_every_point_whose_parcels_exceed_its_clearance(study):
    spec, plan = study
    (flag,) = resolution_guard(spec, plan, "quick")
    points = {p.design_index + 1: p for p in resolve_points(plan, "quick")}
    expected = {n for n, p in points.items() if p.parcel_diameter >= p.clearance}
    assert set(flag.points) == expected
    # quick's parcels (11-15 mm) exceed every clearance below the 10 mm axial point
    assert {n for n, p in points.items() if p.clearance < 0.0099} <= expected
    assert flag.factor == "clearance" and flag.fidelity == "quick"
    assert set(flag.responses) == {"mass_flow_tph", "power", "shear_intensity"}


def test_remedies_partition_the_flagged_points_by_the_coarsest_preset_that_resolves_them(study):
    spec, plan = study
    (flag,) = resolution_guard(spec, plan, "quick")
    named = [n for _, pts in flag.remedies for n in pts] + list(flag.unresolvable)
    assert sorted(named) == sorted(flag.points)
    fine = {p.design_index + 1: p.resolved for p in resolve_points(plan, "fine")}
    for name, pts in flag.remedies:
        assert name in ("fine", "paper")
        assert all(fine[n] == (name == "fine") for n in pts)
    # the 2 mm axial point is narrower than the alumina's own 2.7 mm particles
    narrow = [p.design_index + 1 for p in resolve_points(plan, "paper") if p.clearance < 0.0025]
    assert narrow and set(narrow) == set(flag.unresolvable)
    assert flag.remedy is None
    message = flag.message()
    assert "not resolved at fidelity 'quick'" in message and "no preset resolves point" in message


def test_a_clearance_every_preset_resolves_raises_no_flag(study):
    spec, plan = study
    wide = parse_spec(
        SPEC.read_text()
        .replace('clearance = "6mm"', 'clearance = "10mm"')
        .replace(
            'field = "geometry.clearance"\nlow = 2\nhigh = 10',
            'field = "geometry.clearance"\nlow = 9.5\nhigh = 10',
        )
    )
    assert resolution_guard(wide, plan_study(wide), "fine") == []


def test_a_study_says_it_once_and_the_report_flags_each_affected_response(tmp_path, caplog):
    """The two-factor smoke study of test_campaign (clearance 2-10 mm, smoke parcels of 13-16
    mm): one warning before the points run, and a flag box in each response section."""
    import logging

    from runner_fixtures import analytic_conveyor
    from test_campaign import SPEC as TWO_FACTOR

    from screwdoe.studies._campaign import run_study
    from screwdoe.studies._runner import LocalPool

    spec = parse_spec(TWO_FACTOR)
    (flag,) = resolution_guard(spec, plan_study(spec))
    pool = LocalPool(workers=1)
    try:
        with caplog.at_level(logging.WARNING, logger="screwdoe"):
            run_study(spec, tmp_path, pool, evaluate=analytic_conveyor, progress=False)
    finally:
        pool.close()
    guard = [r for r in caplog.records if "not resolved at fidelity 'smoke'" in r.getMessage()]
    assert len(guard) == 1 and guard[0].getMessage() == flag.message()
    html = (tmp_path / "report.html").read_text()
    assert html.count("Not resolved at this fidelity") == 3  # mass flow, power, shear intensity

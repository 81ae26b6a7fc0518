"""Convergence runs through the store and runner: the spec, the plan, the per-level table and the
evidence, with a stand-in whose responses follow a known law f0 + C d^p of the resolved parcel
diameter (so the extrapolated value and the observed order are known exactly)."""

import json

import pytest
from runner_fixtures import PARCEL_LAW, parcel_law_point

from screwdoe.studies._convergence_study import (
    load_convergence_spec,
    parse_convergence_spec,
    plan_convergence,
    run_convergence,
)
from screwdoe.studies._runner import LocalPool
from screwdoe.studies._spec import SpecError

SPEC = """
name = "seed004-centre-test"
mode = "full"
[geometry]
screw_diameter = "77.5mm"
shaft_diameter = "27.5mm"
pitch = "82.5mm"
clearance = "6mm"
length = "1000mm"
[material]
name = "alumina-abrasive"
[operating]
speed_rpm = 200
[responses]
power = { unit = "W" }
mass_flow = { unit = "kg/s" }
[convergence]
base = "fine"
levels = [{levels}]
replicates = {replicates}
"""


def _spec(levels='"15mm", "13mm", "4.8mm", "3.6mm"', replicates=1):
    return parse_convergence_spec(
        SPEC.replace("{levels}", levels).replace("{replicates}", str(replicates))
    )


def test_levels_are_presets_or_lengths_on_the_base_numerics():
    spec = _spec('"quick", "fine", "4mm"')
    assert [lv.label for lv in spec.levels] == ["quick", "fine", "4mm"]
    assert spec.levels[2].preset == "fine" and spec.levels[2].parcel_diameter == pytest.approx(
        0.004
    )
    plan = plan_convergence(spec)
    assert plan.parcel_diameters[1] == pytest.approx(0.0048)  # fine: 0.8 of the 6 mm clearance
    assert plan.parcel_diameters[2] == pytest.approx(0.004)
    assert len({p.key for p in plan.points}) == 3


@pytest.mark.parametrize(
    "levels, message",
    [
        ('"quick"', "at least 2 levels"),
        ('"quick", "quick"', "must not repeat"),
        ('"quick", "fast"', "convergence.levels[1]"),
        ('"quick", "-4mm"', "convergence.levels[1]"),
    ],
)
def test_bad_levels_are_refused_naming_the_field(levels, message):
    with pytest.raises(SpecError, match=message.replace("[", r"\[").replace("]", r"\]")):
        _spec(levels)


def test_the_evidence_recovers_a_known_law_through_the_store(tmp_path):
    spec = _spec(replicates=2)
    pool = LocalPool(workers=1)
    try:
        outcome = run_convergence(spec, tmp_path, pool, evaluate=parcel_law_point, progress=False)
    finally:
        pool.close()
    assert outcome.done == 8 and outcome.failed == 0
    assert list(outcome.table["runs"]) == [2, 2, 2, 2]
    f0, c, p = PARCEL_LAW["power"]
    d = outcome.table["parcel_diameter_mm"].to_numpy() / 1e3
    assert outcome.table["power"].to_numpy() == pytest.approx(f0 + c * d**p, rel=1e-12)
    power = outcome.evidence["power"]
    assert power.verdict == "monotone"
    assert power.order == pytest.approx(p, rel=1e-6)
    assert power.extrapolated == pytest.approx(f0, rel=1e-6)
    flow = outcome.evidence["mass_flow"]
    assert flow.order == pytest.approx(1.0, rel=1e-6)
    saved = json.loads((tmp_path / "convergence.json").read_text())
    assert saved["power"]["verdict"] == "monotone"
    assert (tmp_path / "figures" / "convergence_power.png").stat().st_size > 1000
    assert "Extrapolated to zero parcel size" in (tmp_path / "convergence.html").read_text()


def test_a_rerun_reuses_every_finished_level(tmp_path):
    spec = _spec()
    calls = []

    def counting(inputs):
        calls.append(inputs)
        return parcel_law_point(inputs)

    pool = LocalPool(workers=1)
    try:
        run_convergence(spec, tmp_path, pool, evaluate=parcel_law_point, progress=False)
        again = run_convergence(spec, tmp_path, pool, evaluate=counting, progress=False)
    finally:
        pool.close()
    assert calls == [] and again.done == 4


def test_bundled_convergence_specs_parse_and_plan():
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "studies" / "specs" / "convergence"
    specs = sorted(folder.glob("*.toml"))
    assert len(specs) >= 2
    for path in specs:
        spec = load_convergence_spec(path)
        plan = plan_convergence(spec)
        assert len(spec.levels) >= 3
        assert list(plan.parcel_diameters) == sorted(plan.parcel_diameters, reverse=True)

"""`[multifidelity]` in a study file: the bundled seed 004 study with quick + fine, and every bad
table refused before anything runs, with one message naming the field, the rule and the value."""

from pathlib import Path

import pytest
from multifidelity_fixtures import BASE, GOALS

import screwdoe.studies._campaign as campaign
from screwdoe.studies._campaign import run_study
from screwdoe.studies._plan import plan_study
from screwdoe.studies._spec import SpecError, load_spec, parse_spec
from screwdoe.studies.cli import main

SPECS = Path(__file__).resolve().parents[2] / "studies" / "specs"


def _table(**entries) -> str:
    lines = ["", "[multifidelity]"]
    for key, value in entries.items():
        lines.append(f"{key} = {value!r}".replace("'", '"'))
    return "\n".join(lines) + "\n"


GOOD = {"low": "smoke", "high": "quick", "high_points": 5, "delta": "linear"}


def test_a_multifidelity_table_sets_both_levels_and_the_low_one_runs_the_design():
    spec = parse_spec(BASE + GOALS + _table(**GOOD))
    mf = spec.multifidelity
    assert (mf.low, mf.high, mf.high_points, mf.delta) == ("smoke", "quick", 5, "linear")
    assert mf.select_on == "mass_flow_tph"  # the first response
    assert spec.fidelity == "smoke"
    plan = plan_study(spec)
    assert {plan.inputs[p.key]["fidelity"] for p in plan.points} == {"smoke"}
    # "auto" is the fewest the delta accepts: 3 for the constant delta whatever k, k + 3 for
    # linear and auto, k + 5 for the GP
    for delta, n in (("constant", 3), ("linear", 5), ("auto", 5), ("gp", 7)):
        table = _table(low="smoke", high="quick", high_points="auto", delta=delta)
        assert parse_spec(BASE + table).multifidelity.n_high(2) == n


def test_the_bundled_seed_004_study_runs_quick_and_eight_fine_points():
    mf_spec = load_spec(SPECS / "horizontal-ccd-mf.toml")
    single = load_spec(SPECS / "horizontal-ccd.toml")
    mf = mf_spec.multifidelity
    assert (mf.low, mf.high, mf.high_points, mf.delta) == ("quick", "fine", "auto", "auto")
    assert mf.n_high(len(mf_spec.factors)) == 5 + 3
    assert mf_spec.text.startswith("# Seed 004's study")
    # otherwise seed 004's study: the same design, responses, goals and confirmation
    for field in ("mode", "seed", "replicates", "geometry", "material", "operating", "factors",
                  "design", "responses", "goals", "confirmation", "fidelity"):  # fmt: skip
        assert getattr(mf_spec, field) == getattr(single, field), field
    assert mf_spec.name == "horizontal-ccd-mf"


@pytest.mark.parametrize(
    ("entries", "message"),
    [
        (
            {**GOOD, "high": "smoke"},
            "multifidelity.high must be finer than multifidelity.low ('smoke') on the ladder "
            "smoke < quick < fine < paper, got 'smoke'",
        ),
        (
            {**GOOD, "low": "fine", "high": "quick"},
            "multifidelity.high must be finer than multifidelity.low ('fine') on the ladder "
            "smoke < quick < fine < paper, got 'quick'",
        ),
        (
            {**GOOD, "high": "ultra"},
            "multifidelity.high must be one of smoke, quick, fine, paper, got 'ultra'",
        ),
        (
            {**GOOD, "high_points": 4},
            "multifidelity.high_points must be >= 5 (the fewest delta = 'linear' accepts with 2 "
            "factors), got 4",
        ),
        (
            {**GOOD, "high_points": 6, "delta": "gp"},
            "multifidelity.high_points must be >= 7 (the fewest delta = 'gp' accepts with 2 "
            "factors), got 6",
        ),
        (
            {**GOOD, "high_points": 2, "delta": "constant"},
            "multifidelity.high_points must be >= 3 (the fewest delta = 'constant' accepts "
            "with 2 factors), got 2",
        ),
        (
            {**GOOD, "high_points": "most"},
            'multifidelity.high_points must be "auto" or an integer, got \'most\'',
        ),
        (
            {**GOOD, "delta": "spline"},
            "multifidelity.delta must be one of constant, linear, gp, auto, got 'spline'",
        ),
        (
            {**GOOD, "select_on": "power"},
            "multifidelity.select_on must be one of the [responses] (mass_flow_tph, "
            "shear_intensity), got 'power'",
        ),
        (
            {"low": "smoke"},
            "multifidelity.high is required",
        ),
        (
            {**GOOD, "levels": 2},
            "unknown key multifidelity.levels; allowed: delta, high, high_points, low, select_on",
        ),
    ],
    ids=["high-equals-low", "high-coarser", "unknown-preset", "too-few", "too-few-for-gp",
         "too-few-for-constant", "not-a-number", "unknown-delta", "unknown-response", "no-high",
         "unknown-key"],
)  # fmt: skip
def test_a_bad_table_is_refused_naming_field_rule_and_value(entries, message):
    with pytest.raises(SpecError) as caught:
        parse_spec(BASE + GOALS + _table(**entries))
    assert str(caught.value) == message


def test_a_top_level_fidelity_is_refused_beside_the_levels():
    with pytest.raises(SpecError) as caught:
        parse_spec('fidelity = "quick"\n' + BASE + _table(**GOOD))
    assert str(caught.value) == (
        "fidelity must not be set in a study with [multifidelity] (its levels are "
        "multifidelity.low and multifidelity.high), got 'quick'"
    )


def test_a_linear_low_model_is_refused_for_a_linear_delta():
    text = BASE.replace('mass_flow_tph = { unit = "t/h" }',
                        'mass_flow_tph = { unit = "t/h", surrogate = "linear" }')  # fmt: skip
    rule = r"^responses\.mass_flow_tph\.surrogate must have curvature .* for multifidelity\."
    with pytest.raises(SpecError, match=rule + r"delta = 'auto'.*got 'linear'"):
        parse_spec(text + _table(low="smoke", high="quick", delta="auto"))
    # the GP and the constant delta do not need it ([low, 1] only needs low values that vary)
    for delta in ("gp", "constant"):
        assert parse_spec(text + _table(low="smoke", high="quick", delta=delta)).multifidelity


@pytest.fixture()
def nothing_runs(monkeypatch):
    def refuse(inputs):
        raise AssertionError("a point ran for a refused study")

    monkeypatch.setattr(campaign, "_default_evaluate", lambda: refuse)
    return refuse


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            BASE + _table(low="smoke", high="quick", high_points=12, delta="linear"),
            "multifidelity.high_points must be <= the design's 11 points, got 12",
        ),
        (
            BASE.replace('type = "ccd"\nalpha = "face"\ncenter = 3', 'type = "ff"\nlevels = 4')
            + _table(low="smoke", high="quick", delta="linear"),
            "multifidelity needs a design with a centre point (all factors at coded 0; the "
            "high points always include it), got none in 16 points of design type 'ff'",
        ),
    ],
    ids=["more-than-the-design", "no-centre"],
)  # fmt: skip
def test_rules_that_need_the_design_are_checked_before_anything_runs(
    tmp_path, nothing_runs, text, message
):
    spec = parse_spec(text)  # the table itself is valid
    with pytest.raises(SpecError) as caught:
        run_study(spec, tmp_path / "out", pool=None, evaluate=nothing_runs, progress=False)
    assert str(caught.value) == message
    assert not (tmp_path / "out").exists()


def test_run_refuses_a_fidelity_override_of_a_multifidelity_study(tmp_path, capsys, nothing_runs):
    path = tmp_path / "mf.toml"
    path.write_text(BASE + GOALS + _table(**GOOD))
    out = tmp_path / "out"
    status = main(["run", str(path), "--fidelity", "fine", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.err == (
        "screwdoe: error: --fidelity must not be given for a multi-fidelity study (its levels "
        "are multifidelity.low = 'smoke' and multifidelity.high = 'quick'; edit those instead), "
        "got 'fine'\n"
    )
    assert not out.exists()
    # the same rule from the API
    with pytest.raises(SpecError, match=r"^--fidelity must not be given"):
        load_spec(path).with_fidelity("fine")

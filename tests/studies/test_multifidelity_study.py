"""A multi-fidelity study end to end on a stand-in with a known correction (high = rho * low +
delta): both levels in one store, the D-optimal high points, the corrected models and their
optimum against the known high functions, the confirmation at the high level, the report's
Fidelity section, the refused export, and resume across the levels."""

import contextlib
import html
import io
import json
import math

import numpy as np
import pandas as pd
import pytest
from multifidelity_fixtures import (
    BASE,
    CPU_SECONDS,
    GOALS,
    HIGH,
    LOW,
    NOISE,
    TRUTH,
    InlinePool,
    coded,
    high_value,
    low_value,
    two_level_point,
)
from test_smoke_study import _tables

import screwdoe.studies._campaign as campaign
from screwdoe import surrogate
from screwdoe.studies._campaign import NOT_EXPORTED_FILENAME, rebuild_report, run_study
from screwdoe.studies._multifidelity_study import SELECTION_META, level_costs
from screwdoe.studies._plan import doe_factors
from screwdoe.studies._spec import parse_spec
from screwdoe.studies._store import RunStore

N_HIGH = 7
MULTIFIDELITY = f"""
[multifidelity]
low = "{LOW}"
high = "{HIGH}"
high_points = {N_HIGH}
delta = "linear"
"""
SPEC = BASE + GOALS + MULTIFIDELITY
NAMES = ["speed_rpm", "clearance"]


@pytest.fixture(autouse=True, scope="module")
def own_cache(tmp_path_factory):
    """The kept analyses go to this module's directory, not the user's cache."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SCREWDOE_CACHE_DIR", str(tmp_path_factory.mktemp("user-cache")))
        yield


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("mf-study")
    pool = InlinePool()
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        outcome = run_study(parse_spec(SPEC), out, pool, evaluate=two_level_point, progress=True)
    with RunStore(out, readonly=True) as store:
        frames = {role: store.points_frame(role) for role in ("design", "high", "confirmation")}
        selection = json.loads(store.meta(SELECTION_META))
    return {"out": out, "outcome": outcome, "pool": pool, "stderr": stderr.getvalue(),
            "selection": selection, **frames}  # fmt: skip


def _coded_frame(frame):
    return np.column_stack([(frame["speed_rpm"] - 200.0) / 50.0, (frame["clearance"] - 6.0) / 4.0])


def test_both_levels_run_in_one_store_with_the_d_optimal_subset(finished):
    design, high, pool = finished["design"], finished["high"], finished["pool"]
    assert len(design) == 11 and (design["status"] == "done").all()
    assert len(high) == N_HIGH and (high["status"] == "done").all()
    # the pool ran every design point at the low level first, then the subset at the high level,
    # then the confirmation at the high level
    levels = [t["fidelity"] for t in pool.submitted]
    assert levels == [LOW] * 11 + [HIGH] * N_HIGH + [HIGH]
    # each level's values are its own function at the point (the store keeps them apart)
    for frame, level in ((design, low_value), (high, high_value)):
        c = _coded_frame(frame)
        for name in TRUTH:
            assert np.abs(frame[name] - level(name, c[:, 0], c[:, 1])).max() < 5 * NOISE
    # the subset is select_high_points on the coded design and the low values of the first
    # response, centre included; the high rows carry their design points' indices and seeds
    chosen = surrogate.select_high_points(
        _coded_frame(design), design["mass_flow_tph"].to_numpy(), N_HIGH, seed=0
    )
    expected = design["design_index"].to_numpy()[chosen.indices].tolist()
    assert finished["selection"]["design_indices"] == expected
    assert finished["selection"]["response"] == "mass_flow_tph"
    assert high["design_index"].tolist() == expected
    centre = int(design.loc[design["point_type"] == "center", "design_index"].iloc[0])
    assert finished["selection"]["centre_index"] == centre and centre in expected
    by_index = design.set_index("design_index")
    for _, row in high.iterrows():
        low_row = by_index.loc[row["design_index"]]
        assert (row["seed"], row["speed_rpm"], row["clearance"]) == (
            low_row["seed"], low_row["speed_rpm"], low_row["clearance"],
        )  # fmt: skip
        assert row["key"] != low_row["key"]


def test_progress_lines_name_the_level(finished):
    lines = finished["stderr"].splitlines()
    assert f"screwdoe: low-fidelity ({LOW}) design points 11/11 (done 11" in finished["stderr"]
    assert (
        f"screwdoe: high-fidelity ({HIGH}) points {N_HIGH}/{N_HIGH} (done {N_HIGH}"
        in (finished["stderr"])
    )
    assert any(line.startswith(f"screwdoe: confirmation ({HIGH}) 1/1") for line in lines)


def test_the_corrected_models_recover_the_known_rho_and_delta(finished):
    fid = finished["outcome"].analysis.fidelity
    for name, (_, rho, delta) in TRUTH.items():
        model = fid.corrected[name].model
        assert model.delta_ == "linear"
        coefficients = model.coefficients(level=0.99)
        for term, true in zip(["rho", "Constant", *NAMES], [rho, *delta], strict=True):
            row = coefficients.loc[term]
            assert row["lower"] <= true <= row["upper"], (name, term, row, true)
            assert row["coef"] == pytest.approx(true, abs=0.03)
        assert fid.corrected[name].verdict.verdict == "predicts"


def _true_optimum(level):
    spec = parse_spec(SPEC)
    from screwdoe.studies._analysis import surrogate_goal

    def model(name):
        def f(frame):
            c1, c2 = coded(frame["speed_rpm"].to_numpy(), frame["clearance"].to_numpy() * 1e-3)
            return level(name, c1, c2)

        return f

    goals = {g.response: surrogate_goal(g) for g in spec.goals}
    return surrogate.optimize(
        {name: model(name) for name in goals}, goals, factors=doe_factors(spec), bound=1.0, seed=0
    )


def test_the_corrected_optimum_is_the_known_high_optimum(finished):
    analysis = finished["outcome"].analysis
    opt, low_opt = analysis.optimum, analysis.fidelity.low_optimum
    true_high, true_low = _true_optimum(high_value), _true_optimum(low_value)
    assert np.abs(opt.coded.to_numpy() - true_high.coded.to_numpy()).max() < 0.02
    assert opt.desirability == pytest.approx(true_high.desirability, abs=0.005)
    for name in TRUTH:
        truth = true_high.predictions.loc[name, "mean"]
        assert opt.predictions.loc[name, "mean"] == pytest.approx(truth, abs=0.01)
        lower, upper = opt.predictions.loc[name, ["lower", "upper"]]
        assert lower < opt.predictions.loc[name, "mean"] < upper  # intervals of the corrected model
    # the low models' own optimum is the low functions' one, and a different design
    assert np.abs(low_opt.coded.to_numpy() - true_low.coded.to_numpy()).max() < 0.02
    assert abs(low_opt.coded["clearance"] - opt.coded["clearance"]) > 0.1


def test_the_confirmation_ran_at_the_high_fidelity(finished):
    outcome, confirmations = finished["outcome"], finished["confirmation"]
    assert len(confirmations) == 1 and confirmations["status"].tolist() == ["done"]
    with RunStore(finished["out"], readonly=True) as store:
        record = store.point(confirmations["key"].iloc[0])["result"]
    assert record["fidelity"] == HIGH
    settings = outcome.confirmation.settings
    c1, c2 = coded(settings["speed_rpm"], settings["clearance"] * 1e-3)
    table = outcome.confirmation.table
    for name in TRUTH:
        assert table.loc[name, "simulated"] == pytest.approx(
            high_value(name, c1, c2), abs=5 * NOISE
        )
        assert (
            table.loc[name, "predicted"] == outcome.analysis.optimum.predictions.loc[name, "mean"]
        )


def _fidelity_tables(out):
    page = (out / "report.html").read_text()
    start = page.index('">Fidelity</h2>')
    end = page.index("<h2", start)
    return page[start:end], _tables(page[start:end])


def _find(tables, caption_start):
    return next(rows for caption, rows in tables if caption.startswith(caption_start))


def test_the_report_has_a_fidelity_section_with_the_models_numbers(finished):
    out, analysis = finished["out"], finished["outcome"].analysis
    section, tables = _fidelity_tables(out)
    page = (out / "report.html").read_text()
    assert '<a href="#' in page and ">Fidelity</a>" in page  # in the table of contents
    summary = {r["response"]: r for r in _find(tables, "Low against high at the shared points")}
    labels = {"mass_flow_tph": "mass flow [t/h]", "shear_intensity": "shear intensity [W/m2]"}
    for name, label in labels.items():
        s = analysis.fidelity.corrected[name].model.summary(level=0.95)
        row = summary[label]
        assert row["high points"] == str(N_HIGH)
        for column, value in (("ratio high/low", s.ratio), ("correlation", s.correlation),
                              ("rho", s.rho.value), ("rho lower", s.rho.lower),
                              ("rho upper", s.rho.upper), ("LOO RMSE", s.loo_rmse["linear"]),
                              ("residual s", s.noise_std)):  # fmt: skip
            assert row[column] == f"{value:.6g}", (name, column)
        assert (row["delta"], row["verdict"]) == ("linear", "predicts")
        # the ratio is the high over the low observations at the shared points
        shared = analysis.fidelity.corrected[name].model.shared_points()
        assert s.ratio == pytest.approx(shared["high"].mean() / shared["low_observed"].mean())
    # main effects: the shear intensity's clearance effect is + at the low level and - at the
    # high level (2 b2 = +1.0 against 2 (rho b2 + d2) = -4.8); every other sign agrees
    for name, label in labels.items():
        rows = {r["factor"]: r for r in _find(tables, f"{label}: main effects")}
        for factor, display in (("speed_rpm", "speed"), ("clearance", "clearance")):
            b = dict(zip(["b0", "b1", "b2"], TRUTH[name][0][:3], strict=True))
            j = 1 if factor == "speed_rpm" else 2
            low_effect = 2 * b[f"b{j}"]
            high_effect = 2 * (TRUTH[name][1] * b[f"b{j}"] + TRUTH[name][2][j])
            row = rows[display]
            assert float(row["low effect"]) == pytest.approx(low_effect, abs=0.02)
            assert float(row["corrected effect"]) == pytest.approx(high_effect, abs=0.02)
            assert row["low sign"] == ("+" if low_effect > 0 else "-")
            assert row["corrected sign"] == ("+" if high_effect > 0 else "-")
            flipped = name == "shear_intensity" and factor == "clearance"
            assert row["status"] == ("warn" if flipped else "pass")
    # the conclusions that change: that sign, the clearance of the optimum, the desirability
    conclusions = _find(tables, "Conclusions of the low-only analysis")
    changed = {(r["conclusion"], r["response"], r["item"]) for r in conclusions
               if r["changes"] == "True"}  # fmt: skip
    assert ("main-effect sign", "shear_intensity", "clearance") in changed
    assert ("main-effect sign", "mass_flow_tph", "clearance") not in changed
    assert ("optimum setting", "", "clearance") in changed
    assert ("model verdict", "mass_flow_tph", "verdict") not in changed
    assert f"{len(changed)} of {len(conclusions)} conclusions change" in section
    # the cost of each level, from the store: the stand-in burns 5x the CPU at the high level
    costs = {r["level"]: r for r in _find(tables, "Cost of each level")}
    expected = level_costs(parse_spec(SPEC), finished["design"], finished["high"])
    for level in ("low", "high"):
        assert costs[level]["points"] == str(int(expected.loc[level, "points"]))
        median = float(expected.loc[level, "cpu_median"])
        assert costs[level]["CPU per point, median [s]"] == f"{median:.6g}"
        assert median >= CPU_SECONDS[{"low": LOW, "high": HIGH}[level]]
    assert 3.0 < float(costs["high"]["cost ratio"]) < 6.0
    assert "Surrogates not exported" in section


def test_the_low_models_are_not_exported_as_the_answer(finished):
    surrogates = finished["out"] / "surrogates"
    assert [p.name for p in surrogates.iterdir()] == [NOT_EXPORTED_FILENAME]
    text = (surrogates / NOT_EXPORTED_FILENAME).read_text()
    assert "mass_flow_tph, shear_intensity" in text and "corrected model" in text


def test_the_response_sections_show_the_corrected_model_without_an_f_table(finished):
    page = (finished["out"] / "report.html").read_text()
    tables = _tables(page)
    model = finished["outcome"].analysis.fidelity.corrected["shear_intensity"].model
    rows = {r["term"]: r for caption, rows in tables
            if caption.startswith("Coefficients of the correction") for r in rows
            if "Coef [W/m2]" in r}  # fmt: skip
    coefficients = model.coefficients(level=0.95)
    assert rows["rho"]["lower"] == f"{coefficients.loc['rho', 'lower']:.6g}"
    assert rows["clearance"]["Coef [W/m2]"] == f"{coefficients.loc['clearance', 'coef']:.6g}"
    assert page.count("No ANOVA table for the corrected model") == 2
    assert page.count("Low-level model: smoke, 11 design points") == 2


def test_status_counts_the_high_points(finished, capsys):
    from screwdoe.studies.cli import main

    assert main(["status", str(finished["out"])]) == 0
    out = capsys.readouterr().out
    assert "11/11 design points done" in out
    assert f"high fidelity {N_HIGH}/{N_HIGH} done, 0 running, 0 pending, 0 failed" in out


def test_the_report_rebuilds_from_the_store_with_the_same_corrected_optimum(finished, monkeypatch):
    monkeypatch.setattr(campaign, "write_report", lambda *a, **k: finished["out"] / "report.html")
    again = rebuild_report(finished["out"])
    assert again.analysis.optimum.to_dict() == finished["outcome"].analysis.optimum.to_dict()
    assert again.confirmation.table.equals(finished["outcome"].confirmation.table)


# -- resume across levels ------------------------------------------------------------------
RESUME_SPEC = BASE + MULTIFIDELITY  # no goals: fits only, so each run takes a second or two


@pytest.mark.parametrize(
    ("interrupt_at", "low_rerun", "high_rerun"),
    [((LOW, 5), 6, N_HIGH), ((HIGH, 0), 0, N_HIGH), ((HIGH, 3), 0, N_HIGH - 3)],
    ids=["in-the-low-stage", "after-the-low-stage", "in-the-high-stage"],
)
def test_an_interrupted_study_resumes_across_levels(
    tmp_path, monkeypatch, interrupt_at, low_rerun, high_rerun
):
    monkeypatch.setattr(campaign, "write_report", lambda *a, **k: tmp_path / "report.html")
    spec = parse_spec(RESUME_SPEC)
    with pytest.raises(KeyboardInterrupt):
        run_study(spec, tmp_path, InlinePool(interrupt_at), evaluate=two_level_point,
                  progress=False)  # fmt: skip
    with RunStore(tmp_path, readonly=True) as store:
        before = store.meta(SELECTION_META)
        high_before = store.points_frame("high")
        assert (store.points_frame(None)["status"] != "running").all()
    if interrupt_at[0] == HIGH:
        assert before is not None and len(high_before) == N_HIGH  # chosen before any high run
        assert (high_before["status"] == "done").sum() == interrupt_at[1]
    else:
        assert before is None and not len(high_before)  # chosen only once the low stage is done

    if before is not None:  # a resumed high stage never chooses again

        def refuse(*args, **kwargs):
            raise AssertionError("the high points were chosen again")

        monkeypatch.setattr(surrogate, "select_high_points", refuse)
    pool = InlinePool()
    again = run_study(spec, tmp_path, pool, evaluate=two_level_point, progress=False)
    levels = [t["fidelity"] for t in pool.submitted]
    assert levels == [LOW] * low_rerun + [HIGH] * high_rerun
    with RunStore(tmp_path, readonly=True) as store:
        after = store.meta(SELECTION_META)
        high_after = store.points_frame("high")
    if before is not None:
        assert after == before
        assert high_after["key"].tolist() == high_before["key"].tolist()
        pending = set(high_before.loc[high_before["status"] != "done", "key"])
        ran = {
            k for k in high_after["key"]
            if any(k == _key_of(t) for t in pool.submitted)
        }  # fmt: skip
        assert ran == pending  # exactly the missing high points, no finished one again
    assert (high_after["status"] == "done").all() and len(high_after) == N_HIGH
    assert again.analysis.fidelity.corrected["mass_flow_tph"].model.rho_ == pytest.approx(
        TRUTH["mass_flow_tph"][1], abs=0.03
    )


def _key_of(inputs):
    from screwdoe.studies._hashing import content_key

    return content_key(inputs)


def test_a_third_run_of_a_finished_study_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(campaign, "write_report", lambda *a, **k: tmp_path / "report.html")
    spec = parse_spec(RESUME_SPEC)
    run_study(spec, tmp_path, InlinePool(), evaluate=two_level_point, progress=False)
    pool = InlinePool()
    outcome = run_study(spec, tmp_path, pool, evaluate=two_level_point, progress=False)
    assert pool.submitted == [] and outcome.done == 11 + N_HIGH
    assert math.isfinite(outcome.analysis.fidelity.corrected["shear_intensity"].model.rho_)
    assert isinstance(outcome.analysis.fidelity.high_data, pd.DataFrame)


def test_no_high_point_runs_when_the_low_centre_failed(tmp_path, monkeypatch):
    def centre_fails(inputs):
        c1, c2 = coded(inputs["operating"]["speed_rpm"], inputs["geometry"]["clearance"])
        if inputs["fidelity"] == LOW and abs(c1) < 1e-9 and abs(c2) < 1e-9:
            raise RuntimeError("solver diverged")
        return two_level_point(inputs)

    pool = InlinePool()
    with pytest.raises(ValueError) as caught:
        run_study(parse_spec(RESUME_SPEC), tmp_path, pool, evaluate=centre_fails, progress=False)
    assert str(caught.value) == (
        "the high points must include the centre point, got no finished centre run with "
        f"mass_flow_tph at the low level ({LOW}); run the study again to retry it"
    )
    assert {t["fidelity"] for t in pool.submitted} == {LOW}
    with RunStore(tmp_path, readonly=True) as store:
        assert store.meta(SELECTION_META) is None and not len(store.points_frame("high"))


# -- a constant delta ----------------------------------------------------------------------
CONSTANT_SPEC = BASE + MULTIFIDELITY.replace(f"high_points = {N_HIGH}", 'high_points = "auto"'
                                             ).replace('"linear"', '"constant"')  # fmt: skip


def test_a_constant_delta_study_runs_three_high_points_chosen_for_the_constant_delta(tmp_path):
    from screwdoe.studies._multifidelity_study import HighSelection

    spec = parse_spec(CONSTANT_SPEC)
    assert spec.multifidelity.n_high(2) == 3  # 3 < k + 3: the linear criterion is singular
    outcome = run_study(spec, tmp_path, InlinePool(), evaluate=two_level_point, progress=False)
    with RunStore(tmp_path, readonly=True) as store:
        design, high = store.points_frame("design"), store.points_frame("high")
        selection = json.loads(store.meta(SELECTION_META))
    chosen = surrogate.select_high_points(
        _coded_frame(design), design["mass_flow_tph"].to_numpy(), 3, delta="constant", seed=0
    )
    assert selection["delta"] == "constant"
    assert selection["design_indices"] == design["design_index"].to_numpy()[chosen.indices].tolist()
    assert high["design_index"].tolist() == selection["design_indices"]
    for name in TRUTH:
        cfit = outcome.analysis.fidelity.corrected[name]
        assert cfit.model.delta_ == "constant"
        assert cfit.model.coefficients().index.tolist() == ["rho", "Constant"]
        note = next(c for c in cfit.verdict.checks if c.name == "degrees of freedom")
        assert note.statement.startswith("3 high points, 1 residual DF: 95% intervals use t = 12.7")
    page = (tmp_path / "report.html").read_text()
    assert "D-optimal for the constant correction model [low, 1]" in page
    assert "Constant is the constant delta" in page and "LOO RMSE constant" in page
    assert "interval carries the low model's uncertainty as well as rho's" in html.unescape(page)
    # a selection recorded before the constant delta existed was chosen for the linear one
    old = {k: v for k, v in selection.items() if k != "delta"}
    assert HighSelection.from_dict(old).delta == "linear"

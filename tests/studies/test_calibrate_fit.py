"""The inverse problem of a calibration against an analytic stand-in whose truth is known
(studies._calibration_fit): recovery of a known parameter set, the consistent set against the
true one, sensitivities against the analytic derivatives, non-uniqueness, bad targets."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from calibration_fixtures import NOISE, analytic_bulk_tests, laws, spec_text

from screwdoe.studies._calibration_fit import (
    InverseProblem,
    confirm,
    fit_quality,
    fit_quantities,
    repeatability,
    solve_inverse,
)
from screwdoe.studies._calibration_plan import plan_calibration
from screwdoe.studies._calibration_spec import parse_calibration_spec

KNOWN = {"friction": 0.45, "rolling_friction": 0.3}


def solve(targets: dict, **options):
    """(spec, problem, solution) of a calibration of the stand-in on ``targets``."""
    spec = parse_calibration_spec(spec_text(targets, **options))
    plan = plan_calibration(spec)
    rows = []
    for p in plan.points:
        outcome = analytic_bulk_tests(plan.inputs[p.key])
        rows.append({**p.natural, "status": "done",
                     **{q: v for q, (v, _) in outcome.responses.items()}})  # fmt: skip
    fits = fit_quantities(spec, pd.DataFrame(rows))
    problem = InverseProblem(spec, {q: f.model for q, f in fits.items()})
    return spec, problem, solve_inverse(spec, problem, fit_quality_frame=fit_quality(spec, fits))


def truth(points: np.ndarray) -> np.ndarray:
    """The stand-in's noiseless (angle, density) at (n, 2) (friction, rolling) points."""
    return np.array([[laws(f, r)[q] for q in ("angle_of_repose_deg", "bulk_density")]
                     for f, r in points])  # fmt: skip


@pytest.fixture(scope="module")
def recovery():
    known = laws(**{"friction": KNOWN["friction"], "rolling": KNOWN["rolling_friction"]})
    targets = {q: known[q] for q in ("angle_of_repose_deg", "bulk_density")}
    return (targets, *solve(targets))


def test_known_set_lies_in_the_consistent_region(recovery):
    targets, spec, problem, solution = recovery
    x = np.array([[KNOWN["friction"], KNOWN["rolling_friction"]]])
    assert problem.consistent(x)[0]
    for name, value in KNOWN.items():
        row = solution.ranges.loc[name]
        assert row["consistent_low"] < value < row["consistent_high"]
    assert solution.verdict.kind == "calibrated"
    assert solution.verdict.unreachable == () and solution.verdict.missed == ()


def test_best_set_meets_the_targets_in_truth(recovery):
    """The best set's true (noiseless) quantities lie within the targets' uncertainty."""
    targets, spec, problem, solution = recovery
    best = np.array([[solution.best["friction"], solution.best["rolling_friction"]]])
    true = truth(best)[0]
    for i, q in enumerate(("angle_of_repose_deg", "bulk_density")):
        assert abs(true[i] - targets[q]) <= spec.target(q).uncertainty
        assert solution.predictions.loc[q, "met"]
    assert solution.objective < 0.05  # two targets met at the surrogates' optimum


def test_consistent_set_matches_the_true_one(recovery):
    """Of the sampled sets the surrogates call consistent, at least 95 % meet the targets in
    truth (within the band plus three noise standard deviations); of the truly consistent
    sets, at least 90 % are called consistent."""
    targets, spec, problem, solution = recovery
    t = np.array(list(targets.values()))
    u = np.array([spec.target(q).uncertainty for q in targets])
    slack = 3 * np.array([NOISE[q] for q in targets])
    cons = solution.consistent[["friction", "rolling_friction"]].to_numpy()
    assert len(cons) > 100
    truly = (np.abs(truth(cons) - t) <= u + slack).all(axis=1)
    assert truly.mean() >= 0.95
    sample = problem.samples(4096, seed=1)
    inside = (np.abs(truth(sample) - t) <= u).all(axis=1)
    assert inside.sum() > 50
    assert problem.consistent(sample[inside]).mean() >= 0.9


def test_sensitivities_follow_the_analytic_derivatives(recovery):
    """Each derivative at the best set has the true sign and lies within 25 % of the true
    derivative (the quadratic surrogate of a non-polynomial law)."""
    targets, spec, problem, solution = recovery
    f, r = solution.best["friction"], solution.best["rolling_friction"]
    h = 1e-6
    for _, row in solution.sensitivities.iterrows():
        q = row["quantity"]
        if row["parameter"] == "friction":
            exact = (laws(f + h, r)[q] - laws(f - h, r)[q]) / (2 * h)
        else:
            exact = (laws(f, r + h)[q] - laws(f, r - h)[q]) / (2 * h)
        assert np.sign(row["derivative"]) == np.sign(exact)
        assert row["derivative"] == pytest.approx(exact, rel=0.25)
        span = 0.8 if row["parameter"] == "friction" else 0.55
        assert row["scaled"] == pytest.approx(row["derivative"] * span / spec.target(q).uncertainty)


def test_one_target_for_two_parameters_is_not_unique():
    """The angle alone fixes a curve, not a point: the consistent set spans most of both
    ranges, the smallest singular value is zero and the verdict says so."""
    known = laws(KNOWN["friction"], KNOWN["rolling_friction"])
    spec, problem, solution = solve({"angle_of_repose_deg": known["angle_of_repose_deg"]})
    assert solution.verdict.kind == "calibrated"
    assert solution.singular_values[-1] == pytest.approx(0.0, abs=1e-9)
    assert any("not unique" in line for line in solution.verdict.lines)
    for name in KNOWN:
        row = solution.ranges.loc[name]
        assert (row["consistent_high"] - row["consistent_low"]) > 0.4 * (row["high"] - row["low"])
    # along the curve: friction and rolling friction trade against each other
    cons = solution.consistent
    assert np.corrcoef(cons["friction"], cons["rolling_friction"])[0, 1] < -0.5


def test_unreachable_target_is_named_and_not_clipped():
    spec, problem, solution = solve({"angle_of_repose_deg": 70.0, "bulk_density": 1150.0})
    v = solution.verdict
    assert v.status == "fail" and v.kind == "unreachable"
    assert v.unreachable == ("angle_of_repose_deg",)
    assert "unreachable target angle_of_repose_deg" in v.headline
    reach = solution.reach.loc["angle_of_repose_deg"]
    true_max = laws(0.9, 0.6)["angle_of_repose_deg"]
    assert reach["highest"] == pytest.approx(true_max, abs=1.0)
    assert reach["gap"] == pytest.approx(70.0 - reach["highest"])
    assert any("70 deg is unreachable" in line for line in v.lines)
    # the best compromise is reported as missing the target, not moved onto it
    p = solution.predictions.loc["angle_of_repose_deg"]
    assert not p["met"] and p["residual"] < -15
    assert len(solution.consistent) == 0


def test_mutually_inconsistent_targets_are_named():
    """A heap as steep as the roughest spheres give with a bed as dense as the smoothest give:
    each reachable alone, not together."""
    steep = laws(0.85, 0.55)["angle_of_repose_deg"]
    dense = laws(0.15, 0.08)["bulk_density"]
    spec, problem, solution = solve({"angle_of_repose_deg": steep, "bulk_density": dense})
    v = solution.verdict
    assert v.status == "fail" and v.kind == "inconsistent"
    assert v.unreachable == ()
    assert solution.reach["reachable"].all()
    assert v.missed and set(v.missed) <= {"angle_of_repose_deg", "bulk_density"}
    assert "mutually inconsistent" in v.headline
    assert all(q in v.headline for q in v.missed)
    assert len(solution.consistent) == 0


def test_fit_quality_reports_leave_one_out_errors(recovery):
    targets, spec, problem, solution = recovery
    plan = plan_calibration(spec)
    rows = [{**p.natural, "status": "done",
             **{q: v for q, (v, _) in analytic_bulk_tests(plan.inputs[p.key]).responses.items()}}
            for p in plan.points]  # fmt: skip
    quality = fit_quality(spec, fit_quantities(spec, pd.DataFrame(rows)))
    for q in targets:
        row = quality.loc[q]
        assert row["points"] == 18
        assert 0.95 < row["r2_pred"] <= row["r2"] <= 1.0
        assert row["rmse"] <= row["rmse_loo"]
        assert row["loo_over_uncertainty"] == pytest.approx(
            row["rmse_loo"] / spec.target(q).uncertainty
        )
        assert row["loo_over_uncertainty"] < 1.0


def test_a_missed_confirmation_says_how_noisy_the_test_is_and_which_points_met_the_targets(
    recovery,
):
    """The repeatability is the pooled within-replicate standard deviation (checked against
    numpy's per-group variances), the runs it would take follow (2 sd / u)^2, and a design point
    whose own measurements meet every target is named; one that misses by a hair is not."""
    targets, spec, problem, solution = recovery
    angle, density = targets["angle_of_repose_deg"], targets["bulk_density"]
    rows = [  # design index, friction, rolling, angle, density
        (0, 0.30, 0.20, angle - 6.0, density + 40.0),
        (1, 0.50, 0.40, angle - 1.5, density + 5.0),  # replicate pair A
        (2, 0.50, 0.40, angle + 3.0, density - 5.0),
        (3, 0.70, 0.10, angle + 0.5, density - 10.0),  # meets both targets
        (4, 0.20, 0.50, angle + 0.2, density + 15.5),  # misses density by 0.5 kg/m3
        (5, 0.60, 0.30, angle - 2.0, density),  # replicate pair B (three runs)
        (6, 0.60, 0.30, angle + 1.2, density + 2.0),
        (7, 0.60, 0.30, angle + 1.5, density - 2.0),
    ]
    data = pd.DataFrame(rows, columns=["design_index", "friction", "rolling_friction",
                                       "angle_of_repose_deg", "bulk_density"])  # fmt: skip
    data["status"] = "done"
    groups = [np.array([-1.5, 3.0]), np.array([-2.0, 1.2, 1.5])]
    expected = np.sqrt(sum(g.var(ddof=1) * (len(g) - 1) for g in groups) / 3)
    sd, dof = repeatability(data, ["friction", "rolling_friction"], "angle_of_repose_deg")
    assert dof == 3 and sd == pytest.approx(expected, rel=1e-12)
    measured = {"angle_of_repose_deg": (angle + 3.0, 1.0), "bulk_density": (density, 3.0)}
    check = confirm(solution, measured, data, runs=2)
    assert not check.confirmed
    assert list(check.design_matches.index) == [3]
    text = check.text
    assert f"repeats to +- {expected:.3g} deg" in text and "3 degree(s) of freedom" in text
    assert f"about {int(np.ceil((2 * expected / 1.0) ** 2))} runs" in text
    assert f"the mean of 2 confirmation run(s) scatters by +- {expected / np.sqrt(2):.3g}" in text
    assert "#3 (friction 0.7, rolling_friction 0.1" in text and "#4" not in text
    # a quiet test that misses gets no repeatability advice; no data, no design points
    quiet = confirm(solution, measured)
    assert "repeats" not in quiet.text and quiet.design_matches is None
    assert quiet.text.startswith("not confirmed: the bulk tests at the best set miss")

"""Desirability optimisation: published optima, exhaustive grids, hand-worked optima."""

from __future__ import annotations

import itertools
import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from screwdoe.doe import Factor
from screwdoe.surrogate import (
    InfeasibleGoalsWarning,
    InRange,
    LinearConstraint,
    Maximize,
    Minimize,
    Target,
    composite_desirability,
    optimize,
)

# ---------------------------------------------------------------- published examples


def _quadratic(coef, names=("x1", "x2", "x3")):
    """Quadratic b0 + b_i x_i + b_ii x_i^2 + b_ij x_i x_j; coef order 1,2,3,11,22,33,12,13,23."""
    b0, b1, b2, b3, b11, b22, b33, b12, b13, b23 = coef

    def model(X):
        x1, x2, x3 = (X[n].to_numpy(dtype=float) for n in names)
        return (
            b0
            + b1 * x1
            + b2 * x2
            + b3 * x3
            + b11 * x1 * x1
            + b22 * x2 * x2
            + b33 * x3 * x3
            + b12 * x1 * x2
            + b13 * x1 * x3
            + b23 * x2 * x3
        )

    return model


# R desirability vignette (Myers & Montgomery 1995): conversion and thermal activity.
VIGNETTE = ("time", "temperature", "catalyst")
VIGNETTE_MODELS = {
    "conversion": _quadratic(
        [81.09, 1.0284, 4.043, 6.2037, -1.8366, 2.9382, -5.1915, 2.2150, 11.375, -3.875], VIGNETTE
    ),
    "activity": _quadratic(
        [59.85, 3.583, 0.2546, 2.2298, 0.83479, 0.07484, 0.05716, -0.3875, -0.375, 0.3125],
        VIGNETTE,
    ),
}
VIGNETTE_GOALS = {"conversion": Maximize(80, 97), "activity": Target(55, 57.5, 60)}


def test_r_vignette_cube_optimum():
    # The vignette's best Nelder-Mead result over the cube |x| <= 1.682: D = 0.9425094 at
    # (-0.5117132, 1.682, -0.5863863), conversion 95.1, activity 57.5.
    opt = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, list(VIGNETTE), region="cube", axial=1.682)
    assert opt.feasible and opt.bound == 1.682
    assert opt.desirability >= 0.9425094 - 1e-7
    assert opt.desirability == pytest.approx(0.9425094, abs=1e-6)
    np.testing.assert_allclose(opt.coded.to_numpy(), [-0.5117132, 1.682, -0.5863863], atol=2e-3)
    assert opt.predictions.loc["conversion", "mean"] == pytest.approx(95.1, abs=0.05)
    assert opt.predictions.loc["activity", "mean"] == pytest.approx(57.5, abs=1e-3)


def test_r_vignette_sphere_optimum():
    # Sphere of radius 1.682: D = 0.8581525 at (-0.5094851, 1.5034146, -0.5561415),
    # conversion 92.52, activity 57.5.
    opt = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, list(VIGNETTE), region="sphere", bound=1.682)
    assert opt.desirability >= 0.8581525 - 1e-6
    assert opt.desirability == pytest.approx(0.8581525, abs=1e-6)
    np.testing.assert_allclose(opt.coded.to_numpy(), [-0.5094851, 1.5034146, -0.5561415], atol=2e-3)
    assert np.linalg.norm(opt.coded.to_numpy()) == pytest.approx(1.682, abs=1e-6)
    assert opt.predictions.loc["conversion", "mean"] == pytest.approx(92.52, abs=0.01)


# Derringer & Suich (1980) tire tread compound: fitted quadratics in coded silica (x1), silane
# (x2) and sulfur (x3); CCD with alpha = 1.633.
TIRE_MODELS = {
    "pico": _quadratic([139.12, 16.49, 17.88, 10.91, -4.01, -3.45, -1.57, 5.13, 7.13, 7.88]),
    "modulus": _quadratic(
        [1261.11, 268.15, 246.50, 139.48, -83.55, -124.79, 199.17, 69.38, 94.13, 104.38]
    ),
    "elongation": _quadratic([400.38, -99.67, -31.40, -73.92, 7.93, 17.31, 0.43, 8.75, 6.25, 1.25]),
    "hardness": _quadratic([68.91, -1.41, 4.32, 1.63, 1.56, 0.06, -0.32, -1.63, 0.13, -0.25]),
}
TIRE_GOALS = {
    "pico": Maximize(120, 170),
    "modulus": Maximize(1000, 1300),
    "elongation": Target(400, 500, 600),
    "hardness": Target(60, 67.5, 75),
}


def test_derringer_suich_tire_tread_optimum():
    # Published: x = (-0.05, 0.145, -0.868), y = (129.5, 1300, 465.7, 68.0),
    # d = (0.189, 1.0, 0.656, 0.932), D = 0.583.
    opt = optimize(TIRE_MODELS, TIRE_GOALS, ["x1", "x2", "x3"], region="sphere", bound=1.633)
    assert opt.desirability == pytest.approx(0.583, abs=1e-3)
    np.testing.assert_allclose(opt.coded.to_numpy(), [-0.05, 0.145, -0.868], atol=0.01)
    np.testing.assert_allclose(
        opt.predictions["mean"].to_numpy(), [129.5, 1300.0, 465.7, 68.0], atol=0.5
    )
    np.testing.assert_allclose(opt.individual.to_numpy(), [0.189, 1.0, 0.656, 0.932], atol=0.005)


# ---------------------------------------------------------------- exhaustive grid search


def _random_problem(rng, k):
    """Two random quadratics with known structure and goals built from their grid ranges."""
    names = [f"x{i + 1}" for i in range(k)]
    coefs = []
    for _ in range(2):
        b = rng.normal(size=k)
        B = rng.normal(size=(k, k))
        coefs.append((rng.normal(), b, 0.5 * (B + B.T)))

    def make(c):
        b0, b, B = c

        def model(X):
            Z = X[names].to_numpy(dtype=float)
            return b0 + Z @ b + np.einsum("ni,ij,nj->n", Z, B, Z)

        return model

    models = {"y1": make(coefs[0]), "y2": make(coefs[1])}
    return names, models


def _grid_max(models, goals, names, region, bound, n):
    axes = [np.linspace(-bound, bound, n)] * len(names)
    Z = np.array(list(itertools.product(*axes)))
    if region == "sphere":
        Z = Z[np.sum(Z * Z, axis=1) <= bound * bound]
    X = pd.DataFrame(Z, columns=names)
    d = {r: goals[r](models[r](X)) for r in goals}
    D = composite_desirability(d, goals)
    return D.max(), Z[D.argmax()]


@pytest.mark.parametrize(
    ("k", "region", "seed", "n"),
    [(2, "cube", 11, 401), (2, "sphere", 12, 401), (3, "cube", 13, 61), (3, "sphere", 14, 61)],
)
def test_agrees_with_exhaustive_grid_search(k, region, seed, n):
    rng = np.random.default_rng(seed)
    names, models = _random_problem(rng, k)
    # goals from the response ranges over the region: target in the middle third of y1,
    # minimise y2 from its 20th to 80th percentile
    probe = pd.DataFrame(rng.uniform(-1, 1, size=(2000, k)), columns=names)
    y1, y2 = models["y1"](probe), models["y2"](probe)
    lo1, hi1 = np.percentile(y1, [5, 95])
    goals = {
        "y1": Target(lo1, lo1 + 0.6 * (hi1 - lo1), hi1, weight_low=2.0),
        "y2": Minimize(*np.percentile(y2, [20, 80])),
    }
    opt = optimize(models, goals, names, region=region, bound=1.0, n_starts=32)
    grid_D, _ = _grid_max(models, goals, names, region, 1.0, n)
    assert grid_D > 0
    # never worse than the grid, and the grid (spacing 0.005 / 0.033) is close to the optimum
    assert opt.desirability >= grid_D - 1e-9
    assert opt.desirability - grid_D <= (2e-3 if k == 2 else 2e-2)
    # the reported D is the exact D at the reported settings
    X = pd.DataFrame([opt.natural.to_numpy()], columns=names)
    d = {r: goals[r](models[r](X)) for r in goals}
    assert composite_desirability(d, goals)[0] == pytest.approx(opt.desirability, abs=1e-12)
    for r in goals:
        assert opt.individual[r] == pytest.approx(d[r][0], abs=1e-12)


def test_same_optimum_for_any_seed_and_factor_order():
    factors = [Factor("time", -1, 1), Factor("temperature", -1, 1), Factor("catalyst", -1, 1)]
    base = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, factors, axial=1.682, seed=0, n_starts=32)
    for seed in (1, 2024):
        other = optimize(
            VIGNETTE_MODELS, VIGNETTE_GOALS, factors, axial=1.682, seed=seed, n_starts=32
        )
        assert other.desirability == pytest.approx(base.desirability, abs=1e-8)
        np.testing.assert_allclose(other.natural.to_numpy(), base.natural.to_numpy(), atol=1e-4)
    reordered = [factors[2], factors[0], factors[1]]
    other = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, reordered, axial=1.682, n_starts=32)
    assert list(other.natural.index) == ["catalyst", "time", "temperature"]
    assert other.desirability == pytest.approx(base.desirability, abs=1e-8)
    np.testing.assert_allclose(
        other.natural[list(VIGNETTE)], base.natural[list(VIGNETTE)], atol=1e-4
    )


# ---------------------------------------------------------------- optima worked out by hand


def _linear(**coefs):
    def model(X):
        return sum(c * X[name].to_numpy(dtype=float) for name, c in coefs.items())

    return model


def test_cube_optimum_with_active_bound_and_target_kink():
    # d_a = (x1 + 1) / 4 rises to the cube face x1 = 1 (d_a = 0.5); y_b = x2 hits its target
    # 0.5 exactly (d_b = 1): D = sqrt(0.5) at (1, 0.5).
    models = {"a": _linear(x1=1.0), "b": _linear(x2=1.0)}
    goals = {"a": Maximize(-1.0, 3.0), "b": Target(-1.0, 0.5, 1.0)}
    opt = optimize(models, goals, ["x1", "x2"])
    np.testing.assert_allclose(opt.coded.to_numpy(), [1.0, 0.5], atol=1e-6)
    assert opt.desirability == pytest.approx(math.sqrt(0.5), abs=1e-9)
    np.testing.assert_allclose(opt.individual.to_numpy(), [0.5, 1.0], atol=1e-8)


def test_sphere_optimum_by_lagrange():
    # maximise y = x1 + x2 in the unit ball: x = (1, 1)/sqrt(2), y = sqrt(2),
    # d = (sqrt(2) + 3) / 6 with Maximize(-3, 3).
    models = {"y": _linear(x1=1.0, x2=1.0)}
    opt = optimize(models, {"y": Maximize(-3.0, 3.0)}, ["x1", "x2"], region="sphere", bound=1.0)
    np.testing.assert_allclose(opt.coded.to_numpy(), [2**-0.5, 2**-0.5], atol=1e-6)
    assert opt.desirability == pytest.approx((math.sqrt(2) + 3) / 6, abs=1e-9)


def test_importance_enters_as_weighted_geometric_mean():
    # d1 = (1 + x1)/2, d2 = (1 + x2)/2 on the unit circle: maximise r1 log d1 + r2 log d2.
    # Equal importance: x1 = x2 = 1/sqrt(2). With r = (3, 1) the optimum moves towards x1;
    # reference: dense 1-D search over the angle of the circle.
    models = {"a": _linear(x1=1.0), "b": _linear(x2=1.0)}
    theta = np.linspace(0.0, math.pi / 2, 200001)
    for r1, r2 in ((1.0, 1.0), (3.0, 1.0)):
        goals = {"a": Maximize(-1.0, 1.0, importance=r1), "b": Maximize(-1.0, 1.0, importance=r2)}
        opt = optimize(models, goals, ["x1", "x2"], region="sphere", bound=1.0)
        logD = (r1 * np.log((1 + np.cos(theta)) / 2) + r2 * np.log((1 + np.sin(theta)) / 2)) / (
            r1 + r2
        )
        best = theta[logD.argmax()]
        np.testing.assert_allclose(
            opt.coded.to_numpy(), [math.cos(best), math.sin(best)], atol=1e-4
        )
        assert opt.desirability == pytest.approx(math.exp(logD.max()), abs=1e-9)
    assert opt.coded["x1"] > opt.coded["x2"]


def test_weight_above_one_moves_the_optimum_towards_that_goal():
    # y1 = x and y2 = -x compete on [-1, 1]; raising y1's weight makes its goal harder, so
    # the optimum gives y1 more: maximise w log((1+x)/2) + log((1-x)/2) -> x = (w-1)/(w+1).
    models = {"y1": _linear(x=1.0), "y2": _linear(x=-1.0)}
    for w in (1.0, 2.0, 3.0):
        goals = {"y1": Maximize(-1.0, 1.0, weight=w), "y2": Maximize(-1.0, 1.0)}
        opt = optimize(models, goals, ["x"])
        assert opt.coded["x"] == pytest.approx((w - 1) / (w + 1), abs=1e-6)


# ---------------------------------------------------------------- infeasible goals


def test_unreachable_goal_is_reported_with_closest_miss():
    models = {"y": _linear(x1=1.0, x2=0.5)}
    with pytest.warns(InfeasibleGoalsWarning, match="no feasible point"):
        opt = optimize(models, {"y": Maximize(2.0, 3.0)}, ["x1", "x2"])
    assert not opt.feasible and opt.desirability == 0.0
    # closest miss: the corner (1, 1) where y = 1.5, 0.5 short of low = 2
    np.testing.assert_allclose(opt.coded.to_numpy(), [1.0, 1.0], atol=1e-6)
    assert opt.misses.loc["y", "limit"] == 2.0
    assert opt.misses.loc["y", "shortfall"] == pytest.approx(0.5, abs=1e-6)
    assert "misses 2 by 0.5" in opt.message


def test_conflicting_goals_are_reported_as_infeasible():
    # y1 = x needs x >= 0.5, y2 = x needs x <= -0.5: whatever x in [-0.5, 0.5] the two
    # shortfalls add up to exactly 1.
    models = {"y1": _linear(x=1.0), "y2": _linear(x=1.0)}
    goals = {"y1": Maximize(0.5, 1.0), "y2": Minimize(-1.0, -0.5)}
    with pytest.warns(InfeasibleGoalsWarning):
        opt = optimize(models, goals, ["x"])
    assert not opt.feasible
    assert set(opt.misses.index) == {"y1", "y2"}
    assert opt.misses["shortfall"].sum() == pytest.approx(1.0, abs=1e-6)


# ---------------------------------------------------------------- fixed factors, constraints


def _machine():
    factors = [Factor("speed_rpm", 150, 250, unit="rpm"), Factor("pitch", 75, 90, unit="mm")]

    def flow(X):
        s, p = X["speed_rpm"].to_numpy(), X["pitch"].to_numpy()
        return 0.02 * s + 0.05 * (p - 75) - 0.00002 * (s - 200) ** 2

    def wear(X):
        s, p = X["speed_rpm"].to_numpy(), X["pitch"].to_numpy()
        return 0.08 * s - 0.3 * (p - 82.5) + 0.002 * (p - 82.5) ** 2

    goals = {"flow": Target(3.5, 4.3, 5.0), "wear": Minimize(10.0, 20.0)}
    return factors, {"flow": flow, "wear": wear}, goals


def test_fixed_factor_is_held_and_the_rest_optimised():
    factors, models, goals = _machine()
    opt = optimize(models, goals, factors, n_starts=16, fixed={"speed_rpm": 200.0})
    assert opt.natural["speed_rpm"] == 200.0 and opt.fixed == {"speed_rpm": 200.0}
    assert opt.coded["speed_rpm"] == 0.0
    pitch = np.linspace(75, 90, 30001)
    X = pd.DataFrame({"speed_rpm": 200.0, "pitch": pitch})
    D = composite_desirability({r: goals[r](models[r](X)) for r in goals}, goals)
    assert opt.desirability >= D.max() - 1e-9
    assert opt.natural["pitch"] == pytest.approx(pitch[D.argmax()], abs=2e-3)


def test_linear_constraint_on_natural_values_is_respected():
    factors, models, goals = _machine()
    free = optimize(models, goals, factors, n_starts=16)
    con = LinearConstraint({"speed_rpm": 1.0, "pitch": 4.0}, "<=", 520.0)
    assert con.slack(free.natural) < 0  # the unconstrained optimum breaks it
    opt = optimize(models, goals, factors, n_starts=16, constraints=[con])
    assert con.slack(opt.natural) >= -1e-6
    # brute force over the feasible part of a fine grid
    s, p = np.meshgrid(np.linspace(150, 250, 801), np.linspace(75, 90, 801))
    X = pd.DataFrame({"speed_rpm": s.ravel(), "pitch": p.ravel()})
    X = X[X["speed_rpm"] + 4.0 * X["pitch"] <= 520.0]
    D = composite_desirability({r: goals[r](models[r](X)) for r in goals}, goals)
    assert opt.desirability >= D.max() - 1e-9
    assert opt.desirability - D.max() < 1e-3
    # the same constraint spelled as a tuple, and ">=" as its mirror image
    tup = optimize(
        models, goals, factors, n_starts=16, constraints=[({"speed_rpm": 1, "pitch": 4}, "<=", 520)]
    )
    assert tup.desirability == pytest.approx(opt.desirability, abs=1e-9)
    neg = optimize(
        models, goals, factors, constraints=[({"speed_rpm": -1, "pitch": -4}, ">=", -520)]
    )
    assert neg.desirability == pytest.approx(opt.desirability, abs=1e-9)


def test_in_range_goal_acts_as_a_response_constraint():
    factors, models, goals = _machine()
    goals = dict(goals, flow=InRange(4.0, 4.2))
    opt = optimize(models, goals, factors, n_starts=16)
    assert 4.0 - 1e-7 <= opt.predictions.loc["flow", "mean"] <= 4.2 + 1e-7
    s, p = np.meshgrid(np.linspace(150, 250, 801), np.linspace(75, 90, 801))
    X = pd.DataFrame({"speed_rpm": s.ravel(), "pitch": p.ravel()})
    D = composite_desirability({r: goals[r](models[r](X)) for r in goals}, goals)
    assert opt.desirability >= D.max() - 1e-6


# ---------------------------------------------------------------- results and inputs


class _IntervalModel:
    """A surrogate with predict(X, interval, level) returning mean/lower/upper (duck type)."""

    class _P:
        def __init__(self, mean, lower=None, upper=None):
            self.mean, self.lower, self.upper = mean, lower, upper

    def __init__(self, f, half_width):
        self.f, self.half_width = f, half_width

    def predict(self, X, interval=None, level=0.95):
        mean = self.f(X)
        if interval is None:
            return self._P(mean)
        hw = self.half_width * (1.0 if level == 0.95 else 2.0)
        return self._P(mean, mean - hw, mean + hw)


def test_predictions_carry_the_models_prediction_intervals():
    factors, models, goals = _machine()
    wrapped = {"flow": _IntervalModel(models["flow"], 0.1), "wear": models["wear"]}
    opt = optimize(wrapped, goals, factors, n_starts=16)
    row = opt.predictions.loc["flow"]
    assert row["upper"] - row["mean"] == pytest.approx(0.1) and row["mean"] - row[
        "lower"
    ] == pytest.approx(0.1)
    assert np.isnan(opt.predictions.loc["wear", "lower"])  # a plain callable gives no interval
    wide = optimize(wrapped, goals, factors, n_starts=16, level=0.99)
    assert wide.predictions.loc["flow", "upper"] - wide.predictions.loc[
        "flow", "mean"
    ] == pytest.approx(0.2)


def test_results_serialise_and_alternatives_are_distinct_best_first():
    opt = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, list(VIGNETTE), axial=1.682, top=5)
    data = json.loads(json.dumps(opt.to_dict()))
    assert data["desirability"] == pytest.approx(opt.desirability)
    assert data["natural"] == pytest.approx(opt.natural.to_dict())
    assert data["goals"]["activity"] == {
        "kind": "target",
        "low": 55.0,
        "target": 57.5,
        "high": 60.0,
        "weight_low": 1.0,
        "weight_high": 1.0,
        "importance": 1.0,
    }
    D = [alt.desirability for alt in opt.alternatives]
    assert 1 <= len(D) <= 5 and D == sorted(D, reverse=True) and D[0] == opt.desirability
    for a, b in itertools.combinations(opt.alternatives, 2):
        assert np.linalg.norm(a.coded.to_numpy() - b.coded.to_numpy()) > 0.02
    frame = opt.to_frame()
    assert list(frame.index) == ["conversion", "activity"] and frame.loc[
        "activity", "d"
    ] == pytest.approx(opt.individual["activity"])


def test_trace_passes_through_the_optimum_and_never_exceeds_it():
    opt = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, list(VIGNETTE), axial=1.682, n_starts=32)
    for name in VIGNETTE:
        trace = opt.trace(name, points=201)
        assert trace["D"].max() <= opt.desirability + 1e-9
        at = trace.iloc[(trace["coded"] - opt.coded[name]).abs().argmin()]
        slope_bound = 2 * 1.682 / 200 * 2.0  # grid spacing * a bound on |dD/dx|
        assert at["D"] == pytest.approx(opt.desirability, abs=slope_bound)


def test_plot_writes_an_image_with_one_panel_per_factor_and_row(tmp_path):
    opt = optimize(VIGNETTE_MODELS, VIGNETTE_GOALS, list(VIGNETTE), axial=1.682, n_starts=8)
    path = opt.plot(tmp_path / "opt.png", points=21, dpi=50)
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    # figsize (1.8 + 2.4 * 3 factors, 0.9 + 1.7 * 3 rows) inches at 50 dpi
    assert (width, height) == (450, 300)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"region": "ball"}, "region must be one of"),
        ({"bound": 0.0}, "bound must be > 0, got 0"),
        ({"fixed": {"speed": 1.0}}, "fixed factor must be one of"),
        ({"fixed": {"speed_rpm": 400.0}}, "fixed speed_rpm must lie inside the cube region"),
        ({"constraints": [({"flow": 1.0}, "<=", 1.0)]}, "constraint factors must be among"),
        ({"constraints": [({"pitch": 1.0}, "<", 80.0)]}, "constraint op must be"),
        ({"constraints": [({"pitch": 1.0}, "<=", 10.0)]}, "constraints leave no feasible settings"),
        ({"n_starts": 0}, "n_starts must be an integer >= 1"),
    ],
)
def test_bad_inputs_are_rejected_with_one_message(kwargs, message):
    factors, models, goals = _machine()
    with pytest.raises(ValueError, match=message):
        optimize(models, goals, factors, **{"n_starts": 4, **kwargs})


def test_goal_without_model_is_rejected():
    factors, models, goals = _machine()
    with pytest.raises(ValueError, match=r"missing \['wear'\]"):
        optimize({"flow": models["flow"]}, goals, factors, n_starts=4)


def test_fixed_factors_count_towards_the_sphere_radius():
    factors, models, goals = _machine()
    with pytest.raises(ValueError, match="inside the sphere region"):
        optimize(
            models,
            goals,
            factors,
            n_starts=16,
            region="sphere",
            fixed={"speed_rpm": 250.0, "pitch": 90.0},
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InfeasibleGoalsWarning)
        opt = optimize(
            models, goals, factors, n_starts=16, region="sphere", fixed={"speed_rpm": 240.0}
        )
    # the free coded pitch is limited to sqrt(1 - 0.8^2) = 0.6
    assert abs(opt.coded["pitch"]) <= 0.6 + 1e-7


# ---------------------------------------------------------------- with a fitted ResponseSurface


def test_with_fitted_response_surfaces():
    from screwdoe.doe import central_composite
    from screwdoe.surrogate import ResponseSurface

    factors = [Factor("speed_rpm", 150, 250, unit="rpm"), Factor("pitch", 75, 90, unit="mm")]
    design = central_composite(factors)
    data = design.natural[["speed_rpm", "pitch"]].copy()
    noise = np.random.default_rng(3).normal(0.0, 1.0, len(data))
    s, p = data["speed_rpm"], data["pitch"]
    data["flow"] = 0.02 * s + 0.05 * (p - 75) - 2e-5 * (s - 200) ** 2 + 0.02 * noise
    data["wear"] = 0.08 * s - 0.3 * (p - 82.5) + 0.01 * (p - 82.5) ** 2 + 0.2 * noise[::-1]
    rs = {r: ResponseSurface("quadratic").fit(data, r, factors) for r in ("flow", "wear")}
    goals = {"flow": Maximize(3.5, 5.0), "wear": Minimize(8.0, 16.0)}
    opt = optimize(rs, goals, factors, n_starts=16)
    # the default bound is the fitted CCD's axial distance
    assert opt.bound == pytest.approx(design.alpha, rel=1e-9)
    # same optimum as the plain-callable form of the same surfaces
    plain = {r: (lambda X, m=m: m.predict(X).mean) for r, m in rs.items()}
    ref = optimize(plain, goals, factors, axial=design.alpha, n_starts=16)
    assert 0 < opt.desirability < 1
    assert opt.desirability == pytest.approx(ref.desirability, abs=1e-10)
    np.testing.assert_allclose(opt.natural.to_numpy(), ref.natural.to_numpy(), atol=1e-6)
    # intervals at the optimum are the surfaces' prediction intervals
    X = pd.DataFrame([opt.natural.to_dict()])
    for r, model in rs.items():
        pi = model.predict(X, interval="prediction", level=0.95)
        assert opt.predictions.loc[r, "lower"] == pytest.approx(pi.lower[0], rel=1e-12)
        assert opt.predictions.loc[r, "upper"] == pytest.approx(pi.upper[0], rel=1e-12)
    assert ref.predictions["lower"].isna().all()  # a callable has no interval


@pytest.mark.slow
@pytest.mark.parametrize(("k", "region"), [(2, "cube"), (2, "sphere"), (3, "cube"), (3, "sphere")])
def test_many_random_problems_never_lose_to_a_fine_grid(k, region):
    # 10 random quadratic pairs per case, random weights and importances; the grid has
    # spacing 0.0025 (k = 2) or 0.02 (k = 3) over [-1.5, 1.5].
    n = 1201 if k == 2 else 151
    gaps = []
    for seed in range(10):
        rng = np.random.default_rng(1000 + 10 * k + seed + (5 if region == "sphere" else 0))
        names, models = _random_problem(rng, k)
        probe = pd.DataFrame(rng.uniform(-1.5, 1.5, size=(4000, k)), columns=names)
        y1, y2 = models["y1"](probe), models["y2"](probe)
        q1 = np.percentile(y1, [10, 50, 90])
        goals = {
            "y1": Target(*q1, weight_low=rng.uniform(0.5, 3), weight_high=rng.uniform(0.5, 3)),
            "y2": Maximize(
                *np.percentile(y2, [30, 95]),
                weight=rng.uniform(0.5, 3),
                importance=rng.uniform(0.5, 3),
            ),
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InfeasibleGoalsWarning)
            opt = optimize(models, goals, names, region=region, bound=1.5)
        grid_D, _ = _grid_max(models, goals, names, region, 1.5, n)
        assert opt.desirability >= grid_D - 1e-9, (seed, opt.desirability, grid_D)
        gaps.append(opt.desirability - grid_D)
    print(f"k={k} {region}: opt D - grid D: min {min(gaps):.2e}, max {max(gaps):.2e}")

"""One calibration point: the bulk tests of a material variant, reduced to measured quantities.

`bulk_test_point` runs in worker processes (local pool or Dask) like `screwdoe.studies._evaluate.
simulate_point`: a module-level function of plain inputs (the material entry with the
parameters as overrides, the coarse-graining ``scale`` and ``youngs_modulus``, each test's
settings, the seed) returning a `screwdoe.studies._runner.PointOutcome`. It runs only the tests the
targets need (`QUANTITIES` says which test measures what), on the number of numba threads its
inputs name. Warnings of the tests (large overlaps) go into the point's record.

The tests' sizes by fidelity preset are `TEST_SETTINGS`; the parcel size and stiffness come from
the preset resolved for the reference conveyor (`screwdoe.studies._calibration_plan`), so a quick
calibration measures the parcels a quick conveyor run uses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from screwdoe.studies._runner import PointOutcome


@dataclass(frozen=True)
class Quantity:
    """A measured bulk property: the test that measures it, its unit and plausible range."""

    name: str
    test: str
    unit: str
    label: str
    low: float
    high: float


#: Every quantity a target may name; `test` is a key of `TEST_SETTINGS[fidelity]`.
QUANTITIES = {
    q.name: q
    for q in (
        Quantity("angle_of_repose_deg", "heap", "deg", "angle of repose", 0.0, 90.0),
        Quantity("bulk_density", "bulk_density", "kg/m3", "poured bulk density", 0.0, 3e4),
        Quantity("friction_angle_deg", "shear", "deg", "shear-box friction angle (steady)",
                 0.0, 90.0),
        Quantity("peak_friction_angle_deg", "shear", "deg", "shear-box friction angle (peak)",
                 0.0, 90.0),
        Quantity("cohesion", "shear", "Pa", "shear-box cohesion (steady locus)", -1e7, 1e7),
        Quantity("wall_friction_angle_deg", "plate", "deg", "inclined-plate wall friction angle",
                 0.0, 90.0),
        Quantity("cylinder_repose_deg", "cylinder", "deg",
                 "angle of repose (lifting cylinder)", 0.0, 90.0),
    )
}  # fmt: skip

#: Bulk-test settings per fidelity preset. Heap and bed sizes are in particles (the tests
#: Froude-scale their geometry with the parcel, so the count sets the cost): quick and above use
#: the calibration heap and pour of solver.bulk_tests (1,200 spheres each, about 50 s per test
#: at quick on one loaded core), smoke a third of them (400 and 600 spheres: a few seconds, for
#: tests; its heaps scatter more). The shear box shears at 0.01 m/s (inertial number below the
#: quasi-static 1e-3 bound, solver.bulk_tests._shear_box) except at paper, which uses seed 004's
#: 0.001 m/s; its side is the larger of seed 004's 60 mm and BOX_MIN_DIAMETERS parcels. The
#: inclined plate bisects the wall friction angle under a bed 4 diameters deep (2 at smoke) to
#: 0.25 deg (1 deg at smoke); the lifting cylinder holds the function's 2,000 spheres (600).
TEST_SETTINGS = {
    "smoke": {
        "heap": {"batches": 20, "count": 20},
        "bulk_density": {"batches": 30, "count": 20, "points": 50_000},
        "shear": {"normal_stresses": [3e3, 9e3], "shear_velocity": 0.01, "travel": 0.05},
        "plate": {"layers": 2, "tolerance_deg": 1.0},
        "cylinder": {"count": 600},
    },
    "quick": {
        "heap": {"batches": 40, "count": 30},
        "bulk_density": {"batches": 30, "count": 40, "points": 200_000},
        "shear": {"normal_stresses": [3e3, 6e3, 9e3], "shear_velocity": 0.01, "travel": 0.1},
        "plate": {"layers": 4, "tolerance_deg": 0.25},
        "cylinder": {"count": 2000},
    },
}
TEST_SETTINGS["fine"] = TEST_SETTINGS["quick"]
TEST_SETTINGS["paper"] = {
    **TEST_SETTINGS["quick"],
    "shear": {"normal_stresses": [3e3, 6e3, 9e3], "shear_velocity": 0.001, "travel": 0.1},
}

#: Seed 004's shear box side, m, and the least box side in parcel diameters. ASTM D3080 asks
#: for 10; the box's random fill (sized for a solid fraction of 0.25 of the whole box, placed
#: clear of its walls) needs more room for coarse parcels: at 10 diameters it placed only 519 of
#: 536 smoke alumina parcels (15.5 mm) before giving up, so 15.
BOX_LENGTH = 0.06
BOX_MIN_DIAMETERS = 15.0

#: Offset of the bed pour's seed from the point's seed (the pour and the heap draw apart).
BED_SEED_OFFSET = 100


def tests_for(quantities) -> list[str]:
    """The tests that measure ``quantities``, in `TEST_SETTINGS` order."""
    wanted = {QUANTITIES[q].test for q in quantities}
    return [t for t in TEST_SETTINGS["quick"] if t in wanted]


def test_settings(fidelity: str, quantities, radius: float) -> dict:
    """Each needed test's settings at ``fidelity`` for parcels of ``radius`` (m)."""
    out = {}
    for test in tests_for(quantities):
        settings = dict(TEST_SETTINGS[fidelity][test])
        if test == "shear":
            settings["box_length"] = max(BOX_LENGTH, BOX_MIN_DIAMETERS * 2.0 * radius)
        out[test] = settings
    return out


def bulk_test_point(inputs: Mapping) -> PointOutcome:
    """Run the point's bulk tests; responses are the measured quantities it asks for.

    Parameters
    ----------
    inputs : mapping
        ``material`` (``name``, ``overrides``), ``scale``, ``youngs_modulus`` (Pa), ``tests``
        (settings by test), ``quantities``, ``seed``, ``numba_threads``
        (`screwdoe.studies._calibration_plan.point_inputs`).

    Returns
    -------
    PointOutcome
        ``responses``: quantity -> (value, standard error or None); ``record``: each test's
        full result and the warnings.
    """
    import warnings

    from screwdoe.studies._evaluate import build_material, point_threads

    material = build_material(inputs["material"])
    results = {}
    with point_threads(inputs), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for test, settings in inputs["tests"].items():
            results[test] = _run_test(test, material, inputs, settings)
    responses = {q: _measured(q, results[QUANTITIES[q].test]) for q in inputs["quantities"]}
    record = {
        "tests": {name: result.to_dict() for name, result in results.items()},
        "warnings": list(dict.fromkeys(str(w.message) for w in caught)),
    }
    return PointOutcome(responses=responses, record=record)


def _run_test(test: str, material, inputs: Mapping, settings: Mapping):
    from screwdoe.solver import bulk_tests

    common = {"scale": float(inputs["scale"]), "youngs_modulus": float(inputs["youngs_modulus"])}
    seed = int(inputs["seed"])
    if test == "heap":
        return bulk_tests.poured_heap(material, **common, **settings, seed=seed)
    if test == "bulk_density":
        return bulk_tests.poured_bulk_density(material, **common, **settings,
                                              seed=seed + BED_SEED_OFFSET)  # fmt: skip
    if test == "plate":
        return bulk_tests.inclined_plate(material, **common, **settings, seed=seed)
    if test == "cylinder":
        return bulk_tests.lifting_cylinder(material, **common, **settings, seed=seed)
    box = float(settings["box_length"])
    return bulk_tests.direct_shear(
        material,
        settings["normal_stresses"],
        **common,
        shear_velocity=float(settings["shear_velocity"]),
        box_length=box,
        displacement=float(settings["travel"]) * box,
        seed=seed,
    )


def _finite_or_none(value) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _measured(quantity: str, result) -> tuple[float, float | None]:
    """(value, standard error) of ``quantity`` from its test's result. A heap's error is that of
    the mean of its two flanks, |left - right| / 2, a lifted cone's that of the mean of its four
    (sd / 2); a bed's is not estimated (None); the plate's is that of a value uniform over its
    bisection interval (half-width / sqrt 3)."""
    if quantity == "angle_of_repose_deg":
        return result.angle_of_repose_deg, abs(result.left_deg - result.right_deg) / 2.0
    if quantity == "bulk_density":
        return result.bulk_density, None
    if quantity == "wall_friction_angle_deg":
        return result.wall_friction_angle_deg, _finite_or_none(
            result.uncertainty_deg / math.sqrt(3)
        )
    if quantity == "cylinder_repose_deg":
        flanks = [float(f) for f in result.flanks_deg]
        se = float(np.std(flanks, ddof=1) / math.sqrt(len(flanks))) if len(flanks) > 1 else None
        return result.angle_of_repose_deg, se
    if quantity == "friction_angle_deg":
        return result.steady.friction_angle_deg, _finite_or_none(
            result.steady.friction_angle_stderr_deg
        )
    if quantity == "peak_friction_angle_deg":
        return result.peak.friction_angle_deg, _finite_or_none(
            result.peak.friction_angle_stderr_deg
        )
    return result.steady.cohesion, _finite_or_none(result.steady.cohesion_stderr)


def warmup_bulk_tests(inputs: Mapping) -> None:
    """Run each of the point's tests at a token size (a few spheres, a short shear), so that the
    engine's kernels for its contact laws and walls are compiled and cached; results and
    refusals (a heap too small to fit) are discarded."""
    tiny = {
        "heap": {"batches": 1, "count": 8},
        "bulk_density": {"batches": 1, "count": 8, "points": 1000},
        "shear": {"normal_stresses": [3e3, 6e3], "shear_velocity": 0.05, "travel": 0.01},
        "plate": {"layers": 1, "tolerance_deg": 30.0},
        "cylinder": {"count": 50, "batches": 1},
    }
    for test, settings in inputs["tests"].items():
        small = {**settings, **tiny[test]}
        try:
            bulk_test_point({**inputs, "tests": {test: small}, "quantities": []})
        except ValueError:
            pass

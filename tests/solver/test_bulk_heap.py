"""The poured heap's flank fit against heaps of known slope (screwdoe.solver.bulk_tests._heap).

The heap itself against seed 002 Table 1 is the slow test in test_limestone_calibration.py;
the coarse-grained heap against the material's own particles is the slow test here.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import flank_fit, poured_heap


def triangle_heap(angle_deg, height, radius, *, left_deg=None, seed=0):
    """Spheres filling a triangular heap on z >= 0 (flanks at the given angles), with the
    centres of its top layer on the flanks."""
    rng = np.random.default_rng(seed)
    left = math.radians(angle_deg if left_deg is None else left_deg)
    right = math.radians(angle_deg)
    half_l, half_r = height / math.tan(left), height / math.tan(right)
    pts = rng.uniform([-half_l, 0.0, 0.0], [half_r, 1.0, height], size=(20_000, 3))
    surface = np.where(pts[:, 0] < 0, height + pts[:, 0] * math.tan(left),
                       height - pts[:, 0] * math.tan(right))  # fmt: skip
    inside = pts[pts[:, 2] <= surface]
    # the surface itself: one centre on each flank at every 0.1 radius
    x = np.arange(-half_l, half_r, 0.1 * radius)
    top = np.where(x < 0, height + x * math.tan(left), height - x * math.tan(right))
    crest = np.column_stack([x, np.zeros_like(x), top])
    return np.vstack([inside, crest])


@pytest.mark.parametrize("angle", [20.0, 36.4, 50.0])
def test_flank_fit_recovers_the_slope_of_a_triangular_heap(angle):
    pos = triangle_heap(angle, 0.05, 0.003)
    fit = flank_fit(pos, 0.25, 0.006)
    assert fit.height == pytest.approx(0.05, abs=0.1 * 0.003 * math.tan(math.radians(angle)))
    # the bins' highest centres lie on the flank within a bin's width of slope
    assert fit.left_deg == pytest.approx(angle, abs=0.3)
    assert fit.right_deg == pytest.approx(angle, abs=0.3)
    assert fit.angle_deg == pytest.approx(0.5 * (fit.left_deg + fit.right_deg))


def test_flank_fit_reports_each_flank():
    fit = flank_fit(triangle_heap(40.0, 0.05, 0.003, left_deg=30.0), 0.25, 0.006)
    assert fit.left_deg == pytest.approx(30.0, abs=0.3)
    assert fit.right_deg == pytest.approx(40.0, abs=0.3)
    assert set(fit.to_dict()) == {"angle_deg", "left_deg", "right_deg", "height"}


def test_flank_fit_refuses_a_bed_without_flanks():
    flat = np.column_stack([np.linspace(0.001, 0.2, 50), np.zeros(50), np.full(50, 0.003)])
    with pytest.raises(ValueError, match="positions must form a heap with a left flank"):
        flank_fit(flat, 0.25, 0.006)


@pytest.mark.parametrize(("change", "message"), [
    ({"batches": 0}, "batches must be an integer >= 1, got 0"),
    ({"count": 2.5}, "count must be an integer >= 1, got 2.5"),
    ({"scale": -1.0}, "scale"),
    ({"material": "limestone-powder"}, "material must be a screwdoe.solver.materials.BulkMaterial"),
])  # fmt: skip
def test_bad_heap_arguments_are_refused(change, message):
    kwargs = {"material": materials.get("limestone-powder"), **change}
    with pytest.raises(ValueError, match=message):
        poured_heap(**kwargs)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:largest overlap:RuntimeWarning")
def test_coarse_grained_heap_stands_at_the_angle_of_the_material_particles():
    """The limestone heap with 2x parcels (6 mm, Froude-scaled pour) against the 3 mm spheres'
    37.3 deg (test_limestone_calibration.py): coarse graining keeps friction and rolling
    friction, so the heap keeps its angle within the 2.5 deg two pours of the same spheres
    differ by. About 80 s on one thread."""
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        res = poured_heap(materials.get("limestone-powder"), scale=2.0, youngs_modulus=6.5e7)
    finally:
        numba.set_num_threads(old)
    print(f"6 mm limestone parcels: heap {res.angle_of_repose_deg:.1f} deg "
          f"({res.left_deg:.1f} / {res.right_deg:.1f}), {res.run.wall_time:.0f} s")  # fmt: skip
    assert res.run.kinetic_energy < 1e-5 * 2.0**4  # the heap's energy scale grows as s^4
    assert res.angle_of_repose_deg == pytest.approx(36.4, abs=2.5)

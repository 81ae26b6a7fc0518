"""The orifice discharge (solver.bulk_tests._discharge) against Beverloo's correlation; slow
tests: ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s tests/solver/test_bulk_discharge.py``.

Beverloo's W = C rho_b sqrt(g) (D0 - k d)^2.5 with C = 0.58 and k between 1.4 and 2.9 is a
plausibility band (the correlation's spread over the materials measured), not a target: a
verified engine may land outside it, and then the figure and the evidence are reported. The
band's robust part is the exponent: two orifices in the same bin discharge in the ratio
((D0' - k d) / (D0 - k d))^2.5 for the same k, whatever C.

Free-rolling spheres: the library limestone (friction 0.5 on both pairs) with rolling friction
0.05 instead of its 0.4, coarse-grained twice (6 mm radius) at quick's 6.5e7 Pa. Beverloo's
correlation was measured on free-flowing materials; the library limestone's rolling friction,
which stands in for a powder's shape, arches over orifices of 5 and 7 diameters: its flow goes
in bursts between stalls (measured while writing the test), no steady rate to compare.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from bulk_runs import on_one_thread

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import DischargeResult, orifice_discharge
from screwdoe.solver.bulk_tests._box import annulus, quads
from screwdoe.solver.bulk_tests._discharge import BEVERLOO_K, beverloo

QUICK_YOUNGS_MODULUS = 6.5e7
SCALE = 2.0
FREE_ROLLING = {"rolling_friction": 0.05, "wall_rolling_friction": 0.05}


def discharge(orifice_diameters, count=3000, bin_diameters=16.0, **replace) -> DischargeResult:
    mat = materials.get("limestone-powder").replace(**{**FREE_ROLLING, **replace})
    res = on_one_thread(
        orifice_discharge,
        mat,
        scale=SCALE,
        youngs_modulus=QUICK_YOUNGS_MODULUS,
        orifice_diameters=orifice_diameters,
        count=count,
        bin_diameters=bin_diameters,
    )
    print(f"\nD0 {orifice_diameters} d: {res.mass_flow:.3f} +- {res.mass_flow_stderr:.3f} kg/s "
          f"(Beverloo band {res.beverloo_low:.3f}-{res.beverloo_high:.3f}, k at C 0.58 "
          f"{res.beverloo_k:.2f}); rho_b {res.bulk_density:.0f} kg/m3, fill "
          f"{res.fill_mass:.2f} kg, window {res.window[0]:.2f}-{res.window[1]:.2f} s, depth / D0 "
          f"{res.min_depth_over_orifice:.2f}; {res.run.wall_time:.0f} s")  # fmt: skip
    return res


def test_beverloo_by_hand():
    # 1200 kg/m3, D0 60 mm, d 10 mm, k 1.5: 0.58 * 1200 * sqrt(9.81) * 0.045^2.5
    assert beverloo(1200.0, 0.06, 0.01, 1.5) == pytest.approx(
        0.58 * 1200.0 * 3.1320919526731650 * 0.045**2.5, rel=1e-12
    )
    assert beverloo(1200.0, 0.06, 0.01, 1.5, c=0.6) == pytest.approx(
        beverloo(1200.0, 0.06, 0.01, 1.5) * 0.6 / 0.58
    )
    assert beverloo(1200.0, 0.02, 0.01, 2.9) == 0.0  # the orifice is all empty annulus


def test_the_floor_ring_holds_its_hole_and_meets_its_tube():
    inner, outer, n = 0.02, 0.05, 48
    vertices, faces = quads(annulus(inner, outer, 0.0, n))
    assert faces.shape == (2 * n, 3)
    rho = np.hypot(vertices[:, 0], vertices[:, 1])
    corner = 1.0 / math.cos(math.pi / n)
    assert set(np.round(rho / corner, 12)) == {inner, outer}
    assert np.all(vertices[:, 2] == 0.0)
    # its area is the outer polygon's less the hole's
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    polygon = n * math.tan(math.pi / n)  # area of the circumscribed n-gon over r^2
    assert area.sum() == pytest.approx(polygon * (outer**2 - inner**2), rel=1e-12)


@pytest.mark.filterwarnings("ignore:largest overlap:RuntimeWarning")
def test_a_small_bin_discharges_at_a_steady_rate():
    """800 spheres in a bin 12 diameters across through a 6-diameter orifice (about 25 s on one
    thread): the discharged mass rises along a line (the four parts of the window agree within
    a fifth), the bin held the poured bed's density, and the record says how the run went."""
    res = discharge(6.0, count=800, bin_diameters=12.0)
    assert res.discharged_fraction >= 0.4
    assert res.mass_flow > 0
    assert res.mass_flow_stderr < 0.2 * res.mass_flow
    assert res.orifice_diameter == pytest.approx(6 * 0.012)
    assert res.bin_over_orifice == pytest.approx(2.0)
    assert res.bulk_density == pytest.approx(1205.0, rel=0.1)  # the poured bed's
    sphere = 4.0 / 3.0 * math.pi * 0.006**3 * 1980.0  # kg
    left = res.fill_mass * (1.0 - res.discharged_fraction)
    assert res.run.n_particles * sphere == pytest.approx(left, rel=1e-9)
    json.dumps(res.to_dict())


@pytest.mark.parametrize(("change", "message"), [
    ({"orifice_diameters": 2.0}, r"orifice_diameters must be in \[3, inf\], got 2"),
    ({"bin_diameters": 7.0}, r"bin_diameters must be > orifice_diameters \+ 2 \(8\), got 7.0"),
    ({"count": 50}, "count must be an integer >= 100, got 50"),
    ({"batches": True}, "batches must be an integer >= 1, got True"),
    ({"youngs_modulus": -1.0}, "youngs_modulus"),
])  # fmt: skip
def test_bad_discharge_arguments_are_refused(change, message):
    kwargs = {"material": "limestone-powder", **change}
    with pytest.raises(ValueError, match=message):
        orifice_discharge(**kwargs)


@pytest.fixture(scope="module")
def two_orifices():
    """Orifices of 5 and 7 diameters in a bin 16 across, 3,000 spheres each."""
    return discharge(5.0), discharge(7.0)


@pytest.mark.slow
def test_two_orifices_discharge_in_beverloos_ratio(two_orifices):
    """The flow rises by ((7 - k) / (5 - k))^2.5: between 3.0 (k = 1.4) and 5.3 (k = 2.9), within
    two standard errors of the measured ratio (from the two flows' standard errors)."""
    small, large = two_orifices
    lo, hi = (((7.0 - k) / (5.0 - k)) ** 2.5 for k in BEVERLOO_K)
    ratio = large.mass_flow / small.mass_flow
    error = ratio * math.hypot(small.mass_flow_stderr / small.mass_flow,
                               large.mass_flow_stderr / large.mass_flow)  # fmt: skip
    exponent = math.log(ratio) / math.log((7.0 - 1.5) / (5.0 - 1.5))
    print(f"ratio {ratio:.2f} +- {error:.2f} (Beverloo {lo:.2f}-{hi:.2f}); exponent at k = 1.5: "
          f"{exponent:.2f}")  # fmt: skip
    assert lo - 2.0 * error <= ratio <= hi + 2.0 * error


@pytest.mark.slow
def test_each_flow_lies_in_beverloos_band(two_orifices):
    """Each flow between W(k = 2.9) and W(k = 1.4) at C = 0.58 (a plausibility band)."""
    for res in two_orifices:
        assert res.beverloo_low <= res.mass_flow <= res.beverloo_high

"""The library limestone against the bulk properties seed 002 Table 1 measured (slow).

Table 1 gives the angle of repose (36.4 deg) and the bulk density (1170 kg/m3) of the powder
its DEM set was calibrated on. The library entry's particle and rolling friction were
calibrated here on that angle (solver/catalogue/limestone-powder.toml); these two virtual tests
check the calibration with the engine: a poured quasi-2D heap of the 3 mm spheres and a pour
into a laterally periodic box, both at the stiffness the quick preset gives the seed 002 screw
(E 6.5e7 Pa). About 80 s each on one thread.
"""

import numba
import pytest

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import poured_bulk_density, poured_heap

# the pour's first impacts (about 2 m/s) overlap a few per cent at this soft modulus
pytestmark = pytest.mark.filterwarnings("ignore:largest overlap:RuntimeWarning")

#: Young's modulus of quick's limestone parcels in seed 002's screw at 40 rpm, Pa.
QUICK_YOUNGS_MODULUS = 6.5e7


@pytest.fixture
def one_thread():
    old = numba.get_num_threads()
    numba.set_num_threads(1)  # ~1,000 spheres: a second thread only adds waits
    yield
    numba.set_num_threads(old)


@pytest.mark.slow
def test_limestone_heap_stands_at_table_1_angle_of_repose(one_thread):
    """solver.bulk_tests.poured_heap: 1,200 spheres poured from a 24 mm wide slot 0.16-0.22 m
    high onto the steel floor, in a slice 3.5 diameters thick (periodic y); flanks fitted
    between 20 % and 80 % of the height. Table 1: 36.4 deg. Measured 37.3 deg (2026-12-13, seed
    0; 36.3 deg with the engine of session 4). With Table 1's friction 0.24 and rolling 0.05 the
    same heap stands at 19.8 deg."""
    res = poured_heap(materials.get("limestone-powder"), youngs_modulus=QUICK_YOUNGS_MODULUS)
    assert res.run.radius == 3.0e-3
    assert res.run.kinetic_energy < 1e-5
    print(f"limestone heap: {res.angle_of_repose_deg:.1f} deg (Table 1: 36.4 deg), "
          f"{res.run.wall_time:.0f} s")  # fmt: skip
    assert res.angle_of_repose_deg == pytest.approx(36.4, abs=2.5)


@pytest.mark.slow
def test_limestone_poured_bed_has_table_1_bulk_density(one_thread):
    """solver.bulk_tests.poured_bulk_density: 1,200 spheres poured from 0.14-0.2 m into a box 8
    diameters square (periodic x and y); the bed's solid volume from 3 diameters above the floor
    to 3 below the surface, times the DEM solid density 1980 kg/m3. Table 1: 1170 kg/m3."""
    res = poured_bulk_density(materials.get("limestone-powder"),
                              youngs_modulus=QUICK_YOUNGS_MODULUS)  # fmt: skip
    assert res.run.kinetic_energy < 1e-6
    print(f"limestone poured bulk density: {res.bulk_density:.0f} kg/m3 (solid fraction "
          f"{res.solid_fraction:.3f}), {res.run.wall_time:.0f} s")  # fmt: skip
    assert res.bulk_density == pytest.approx(1170.0, rel=0.05)

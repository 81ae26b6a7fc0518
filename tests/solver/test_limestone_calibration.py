"""The library limestone against the bulk properties seed 002 Table 1 measured (slow).

Table 1 gives the angle of repose (36.4 deg) and the bulk density (1170 kg/m3) of the powder
its DEM set was calibrated on. The library entry's particle and rolling friction were
calibrated here on that angle (solver/catalogue/limestone-powder.toml); these two virtual tests
check the calibration with the engine: a poured quasi-2D heap of the 3 mm spheres and a pour
into a laterally periodic box, both at the stiffness the quick preset gives the seed 002 screw
(E 6.5e7 Pa). About 80 s each on one thread.
"""

import numba
import numpy as np
import pytest
from repose import flank_angle, pour, slab_solid_fraction

from solver import Box, Simulation, materials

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


def _limestone_sim(periodic):
    eng = materials.get("limestone-powder").to_engine(youngs_modulus=QUICK_YOUNGS_MODULUS)
    sim = Simulation(eng.materials, eng.interactions, gravity=(0, 0, -9.81), periodic=periodic,
                     rolling_model=eng.rolling_model, skin_fraction=0.5)  # fmt: skip
    (name,) = eng.phase_names
    sim.add_plane((0, 0, 0), (0, 0, 1), eng.wall_name)  # a steel floor
    return sim, name, eng.radii[name]


@pytest.mark.slow
def test_limestone_heap_stands_at_table_1_angle_of_repose(one_thread):
    """1,200 spheres poured from a 24 mm wide slot 0.16-0.22 m high onto the steel floor, in a
    slice 3.5 diameters thick (periodic y); flanks fitted between 20 % and 80 % of the height.
    Table 1: 36.4 deg. Measured 37.3 deg (2026-12-13, seed 0; 36.3 deg with the engine of
    session 4). With Table 1's friction 0.24 and rolling 0.05 the same heap stands at 19.8 deg."""
    r = 3.0e-3
    ly = 3.5 * 2 * r
    sim, name, radius = _limestone_sim({"y": (0.0, ly)})
    assert radius == r
    sim.add_outlet(Box((-1, -1, -1), (-0.25, 1, 1)))
    sim.add_outlet(Box((0.25, -1, -1), (1, 1, 1)))
    slot = Box((-0.012, 0.0, 0.16), (0.012, ly, 0.22))
    pour(sim, slot, r, name, batches=40, count=30, interval=0.08, settle=1.0)
    assert sim.kinetic_energy() < 1e-5
    angle = flank_angle(sim.positions, 0.25, 2 * r)
    print(f"limestone heap: {angle:.1f} deg (Table 1: 36.4 deg)")
    assert angle == pytest.approx(36.4, abs=2.5)


@pytest.mark.slow
def test_limestone_poured_bed_has_table_1_bulk_density(one_thread):
    """1,200 spheres poured from 0.14-0.2 m into a box 8 diameters square (periodic x and y);
    solid fraction of the slab from 3 diameters above the floor to 3 below the surface, times
    the DEM solid density 1980 kg/m3. Table 1: 1170 kg/m3. Measured 1205 kg/m3 (2026-12-13)."""
    r = 3.0e-3
    side = 8 * 2 * r
    sim, name, _ = _limestone_sim({"x": (0.0, side), "y": (0.0, side)})
    pour(sim, Box((0, 0, 0.14), (side, side, 0.2)), r, name, batches=30, count=40,
         interval=0.07, settle=0.8, first_seed=100)  # fmt: skip
    assert sim.kinetic_energy() < 1e-6
    z = np.sort(sim.positions[:, 2])
    surface = z[-40:].mean()
    phi = slab_solid_fraction(sim.positions, r, side * side, 6 * r, surface - 6 * r)
    bulk = phi * 1980.0
    print(f"limestone poured bulk density: {bulk:.0f} kg/m3 (solid fraction {phi:.3f})")
    assert bulk == pytest.approx(1170.0, rel=0.05)

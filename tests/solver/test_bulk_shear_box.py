"""The direct shear box (solver.bulk_tests._shear_box) against Mohr-Coulomb and the particle-level
trends; slow tests: ``NUMBA_NUM_THREADS=1 python -m pytest -m slow -s
tests/solver/test_bulk_shear_box.py`` (about 40 min on one free core).

The library limestone (6 mm spheres, 10 across seed 004's 60 mm box) at quick's modulus in
seed 002's screw (6.5e7 Pa), sheared 15 mm (the module's default, 25 % of the box) at 0.01 m/s:
I <= 1e-3 at 5 kPa and below it at 10-15 kPa (the module docstring's quasi-static bound,
checked on each result). The stresses are the contact traction across the mid-gap plane (the
module docstring says why not the walls' reaction).

Frictionless spheres: a random pack of frictionless spheres still has a macroscopic friction,
mu* = 0.10 +- 0.01 (phi ~ 5.7 deg), and no dilatancy (P.-E. Peyneau and J.-N. Roux, "Frictionless
bead packs have macroscopic friction, but no dilatancy", Phys. Rev. E 78, 011307 (2008), in
steady simple shear in the quasi-static limit).
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
import pytest

from screwdoe.solver import materials
from screwdoe.solver.bulk_tests import ShearBoxResult, direct_shear, fit_yield_locus
from screwdoe.solver.bulk_tests._box import LEVER, Drive, quads, rectangle, translating_mesh
from screwdoe.solver.bulk_tests._shear_box import contact_traction

QUICK_YOUNGS_MODULUS = 6.5e7
STRESSES = (5e3, 10e3, 15e3)
VELOCITY = 0.01


def shear(**replace) -> ShearBoxResult:
    mat = materials.get("limestone-powder")
    if replace:
        mat = mat.replace(**replace)
    old = numba.get_num_threads()
    numba.set_num_threads(1)  # ~700 spheres: a second thread only adds waits
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # soft contacts overlap a few %
            res = direct_shear(mat, STRESSES, youngs_modulus=QUICK_YOUNGS_MODULUS,
                               shear_velocity=VELOCITY)  # fmt: skip
    finally:
        numba.set_num_threads(old)
    st, pk = res.steady, res.peak
    frame = res.to_frame()
    walls = fit_yield_locus(frame["lid_normal_stress"], frame["wall_shear_stress"])
    print(f"\n{replace or 'limestone'}: steady phi {st.friction_angle_deg:.1f} +- "
          f"{st.friction_angle_stderr_deg:.1f} deg, c {st.cohesion:.0f} +- {st.cohesion_stderr:.0f}"
          f" Pa (R2 {st.r_squared:.3f}); peak phi {pk.friction_angle_deg:.1f} deg, c "
          f"{pk.cohesion:.0f} Pa; walls' locus phi {walls.friction_angle_deg:.1f} deg, c "
          f"{walls.cohesion:.0f} Pa; {res.run.wall_time:.0f} s")  # fmt: skip
    print(frame[["target_normal_stress", "normal_stress", "lid_normal_stress", "peak_shear_stress",
                 "steady_shear_stress", "steady_shear_stress_stderr", "wall_shear_stress",
                 "dilation", "consolidated_bulk_density", "inertial_number",
                 "max_overlap_ratio"]].to_string())  # fmt: skip
    return res


@pytest.mark.parametrize("direction", ["x", "z"])
def test_a_wall_turning_about_a_distant_axis_translates(direction):
    """Every vertex of a 60 mm plate moves at the drive's speed along the axis asked, within
    extent / LEVER (module docstring of screwdoe.solver.bulk_tests._box)."""
    from screwdoe.solver import Interaction, Material, Simulation

    sim = Simulation([Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)],
                     {("m", "m"): Interaction(0.5, 0.5)})  # fmt: skip
    drive = Drive(0.004)
    at = (0.0, 0.0, 0.02)
    plate = quads([rectangle((-0.03, 0.03), (-0.03, 0.03), 0.02)])
    translating_mesh(sim, plate, "m", direction, drive, "plate", at=at)
    omega = np.array([0.0, drive.angular_velocity(0.0), 0.0])  # about +y (translating_mesh)
    origin = np.add(at, (0, 0, LEVER) if direction == "x" else (-LEVER, 0, 0))
    v = np.cross(omega, plate[0] - origin)
    want = np.array([1.0, 0, 0] if direction == "x" else [0, 0, 1.0]) * 0.004
    assert np.abs(v - want).max() < 0.004 * 0.1 / LEVER
    with pytest.raises(ValueError, match="direction must be 'x' or 'z', got 'y'"):
        translating_mesh(sim, plate, "m", "y", drive, "bad")


@pytest.mark.parametrize(("change", "message"), [
    ({"normal_stresses": (5e3,)}, "normal_stresses must hold >= 2 distinct stresses > 0 Pa"),
    ({"normal_stresses": (5e3, -1.0)}, "normal_stresses must hold >= 2 distinct stresses"),
    ({"shear_velocity": 0.0}, "shear_velocity must be > 0 m/s, got 0.0"),
    ({"box_length": 0.05}, r"box_length must be >= 10 particle diameters \(0.06 m\)"),
    ({"displacement": 0.02}, r"displacement must be in \(0, 0.015\] m"),
])  # fmt: skip
def test_bad_shear_box_arguments_are_refused(change, message):
    kwargs = {"normal_stresses": (5e3, 10e3), **change}
    with pytest.raises(ValueError, match=message):
        direct_shear(materials.get("limestone-powder"), **kwargs)


@pytest.mark.filterwarnings("ignore:largest overlap")  # the fill's drop; the bed rests after
def test_contact_traction_carries_the_weight_of_a_tilted_bed():
    """At rest, the contacts crossing a horizontal plane hold the material above it: their
    force is minus its weight, the x part too once gravity is tilted 10 deg (the Mindlin springs
    carry it), with no wall above the plane to share it."""
    from screwdoe.solver import Box, Interaction, Material, Simulation

    m = Material("m", density=2500.0, youngs_modulus=1e7, poisson_ratio=0.3)
    r, side = 1e-3, 8e-3
    sim = Simulation([m], {("m", "m"): Interaction(0.3, 0.5, rolling_friction=0.3)},
                     periodic={"x": (0.0, side), "y": (0.0, side)})  # fmt: skip
    sim.add_plane((0, 0, 0), (0, 0, 1), "m")
    sim.fill(Box((0, 0, r), (side, side, 24 * r)), r, "m", count=90, seed=1)
    sim.run(0.3)
    tilt = math.radians(10.0)
    sim.gravity = np.array([9.81 * math.sin(tilt), 0.0, -9.81 * math.cos(tilt)])
    sim.run(0.1)
    planes = [3.0 * r, 4.5 * r]
    seen = []
    sim.run(0.05, callback=lambda s: seen.append(contact_traction(s, planes)), every=10)
    force = np.mean(seen, axis=0)
    z = sim.positions[:, 2]
    for k, plane in enumerate(planes):
        weight = sim.masses[z > plane].sum() * sim.gravity
        assert np.allclose(force[k], -weight, atol=0.02 * np.linalg.norm(weight))
    assert abs(force[0][0]) > 0.15 * abs(force[0][2])  # the tangential part is there


def test_weighted_locus_matches_statsmodels_wls():
    """With the points' errors: statsmodels' WLS, its covariance scaled by max(1, chi2/dof)."""
    import statsmodels.api as sm

    rng = np.random.default_rng(5)
    sigma = np.array([4e3, 7e3, 10e3, 13e3, 16e3])
    err = np.array([100.0, 150.0, 200.0, 250.0, 300.0])
    for noise in (1.0, 0.2):  # scattered as the errors say; much less (chi2 / dof < 1)
        tau = 200.0 + 0.55 * sigma + noise * err * rng.normal(size=sigma.size)
        loc = fit_yield_locus(sigma, tau, err)
        ref = sm.WLS(tau, sm.add_constant(sigma), weights=1.0 / err**2).fit()
        birge = max(1.0, ref.scale)
        assert loc.cohesion == pytest.approx(ref.params[0], rel=1e-9)
        assert loc.slope == pytest.approx(ref.params[1], rel=1e-9)
        assert loc.cohesion_stderr == pytest.approx(ref.bse[0] * math.sqrt(birge / ref.scale),
                                                    rel=1e-9)  # fmt: skip
    with pytest.raises(ValueError, match="shear_stress_stderr must hold one finite value > 0"):
        fit_yield_locus(sigma, tau, np.zeros(5))


@pytest.fixture(scope="module")
def limestone():
    return shear()


def assert_mohr_coulomb(res: ShearBoxResult):
    """The locus runs through the points (each within 4 of its own standard errors of the line
    or 4 % of its stress), sheared quasi-statically."""
    loc = res.steady
    for t in res.tests:
        gap = abs(t.steady_shear_stress - float(loc.shear_stress(t.normal_stress)))
        assert gap < max(4 * t.steady_shear_stress_stderr, 0.04 * t.steady_shear_stress)
    assert all(t.inertial_number < 1.2e-3 for t in res.tests)


def assert_no_cohesion(res: ShearBoxResult):
    """A cohesionless material shows no cohesion: |c| within 3 standard errors, or under 5 % of
    the largest shear stress."""
    loc = res.steady
    largest = max(t.steady_shear_stress for t in res.tests)
    assert abs(loc.cohesion) < max(3 * loc.cohesion_stderr, 0.05 * largest)


#: Measured at 6187926 (seed 0, the stresses as the contact traction on the shear plane, 15 mm
#: travel): friction 0.2 gives 22.8 +- 1.7 deg against the limestone's 26.8 +- 1.5, a
#: difference of 4.0 deg against the 4.5 this asks (1.8 combined standard errors): the trend
#: is there, not resolved with three normal stresses in a box ten grains wide. Before, with the
#: walls' reaction and 6 mm travel: 23.9 +- 0.3 against 24.9 +- 2.1. Rolling friction 0.05
#: gives 29.2 +- 1.8 deg against the limestone's 26.8 +- 1.5 at 0.4: the other way round, 1.0
#: combined standard error (see docs/validation.md). Seeds 1 and 2 (dabb466), locus through
#: the origin: rolling friction 0.05 is above the limestone at both (31.8 / 32.6 deg against
#: 31.1 / 27.7); it consolidates denser and dilates, and 15 mm of travel does not reach the
#: critical state, so the box compares two densities, not two critical-state frictions.
KNOWN_BIAS = pytest.mark.xfail(
    reason="the box does not resolve the friction trends at 2 standard errors yet",
    strict=False,
)


def assert_lower(low: ShearBoxResult, high: ShearBoxResult):
    """low's steady friction angle is below high's by more than twice their combined error."""
    a, b = low.steady, high.steady
    error = math.hypot(a.friction_angle_stderr_deg, b.friction_angle_stderr_deg)
    assert a.friction_angle_deg < b.friction_angle_deg - 2 * error


@pytest.mark.slow
def test_limestone_follows_a_mohr_coulomb_locus(limestone):
    assert_mohr_coulomb(limestone)
    assert 20.0 < limestone.steady.friction_angle_deg < 45.0


@pytest.mark.slow
def test_limestone_locus_has_no_cohesion(limestone):
    """Measured at 6187926: 767 +- 286 Pa at a largest shear stress of 8.0 kPa (within 3 standard
    errors, 2.7 of them; the walls' reaction gave 1440 +- 470 Pa at 6 mm travel)."""
    assert_no_cohesion(limestone)


@pytest.mark.slow
def test_the_walls_take_more_than_the_shear_plane(limestone):
    """The moving half's trailing edge pushes the grains above the shear plane directly: the
    walls' reaction exceeds the traction across the plane at every normal stress (measured at
    6187926: by 710, 1250 and 2550 Pa at 5, 10 and 15 kPa)."""
    assert all(t.wall_shear_stress > t.steady_shear_stress for t in limestone.tests)


@pytest.mark.slow
def test_frictionless_spheres_shear_at_a_low_friction_angle(limestone):
    """Frictionless particles and walls: phi near Peyneau & Roux's 5.7 deg, far below the
    frictional limestone's. Measured 5.0 +- 1.5 deg (c 119 +- 168 Pa) against the limestone's
    26.8 +- 1.5 with the contact traction and 15 mm travel (docs/validation.md)."""
    res = shear(friction=0.0, rolling_friction=0.0, wall_friction=0.0, wall_rolling_friction=0.0)
    assert_mohr_coulomb(res)
    assert res.steady.friction_angle_deg < 12.0
    assert res.steady.friction_angle_deg < limestone.steady.friction_angle_deg - 15.0


@pytest.mark.slow
@KNOWN_BIAS
def test_friction_angle_rises_with_particle_friction(limestone):
    low = shear(friction=0.2)
    assert_lower(low, limestone)


@pytest.mark.slow
@KNOWN_BIAS
def test_friction_angle_rises_with_rolling_friction(limestone):
    low = shear(rolling_friction=0.05)
    assert_lower(low, limestone)

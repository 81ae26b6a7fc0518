"""Scaling laws against theory: Hertz impact (ODE), Rayleigh wave root, coarse graining."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from screwdoe.solver import _scaling as sc
from screwdoe.solver import config

# ----------------------------------------------------------------------------- references


def _hertz_ode(e_star, r_star, m_star, v):
    """Integrate m* x'' = -4/3 E* sqrt(R*) x**1.5 from first touch to separation."""
    k = 4.0 / 3.0 * e_star * math.sqrt(r_star)

    def rhs(_t, y):
        x = max(y[0], 0.0)
        return [y[1], -k * x**1.5 / m_star]

    def separated(_t, y):
        return y[0]

    separated.terminal = True
    separated.direction = -1
    t_guess = 10.0 * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2
    sol = solve_ivp(
        rhs, (0.0, t_guess), [0.0, v], events=separated, rtol=1e-11, atol=1e-16, dense_output=True
    )
    t_end = sol.t_events[0][-1]
    ts = np.linspace(0.0, t_end, 20001)
    x = sol.sol(ts)[0]
    return x.max(), t_end, k * x.max() ** 1.5


def _rayleigh_root(nu):
    """c_R / c_s from the exact Rayleigh secular equation (Graff, Wave Motion in Elastic Solids)."""
    k2 = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))

    def f(xi):
        return xi**6 - 8.0 * xi**4 + (24.0 - 16.0 * k2) * xi**2 - 16.0 * (1.0 - k2)

    return brentq(f, 0.5, 0.99999)


# ----------------------------------------------------------------------------- Rayleigh time


def test_rayleigh_time_matches_hand_evaluated_formula_for_chung_ooi_glass():
    # Chung & Ooi (2011) test 1 glass: R 10 mm, rho 2800, E 48 GPa, nu 0.2 -> G = 20 GPa.
    # pi * 0.01 * sqrt(2800 / 2e10) / (0.1631 * 0.2 + 0.8766) = 1.29284e-5 s (by hand).
    g = sc.shear_modulus(4.8e10, 0.2)
    assert g == pytest.approx(2.0e10, rel=1e-12)
    assert sc.rayleigh_time(0.01, 2800.0, g, 0.2) == pytest.approx(1.29284e-5, rel=1e-5)


@pytest.mark.parametrize("nu", [0.0, 0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45])
def test_rayleigh_time_agrees_with_exact_rayleigh_wave_speed(nu):
    radius, density, g = 1.5e-3, 2500.0, 1.0e9
    c_s = math.sqrt(g / density)
    exact = math.pi * radius / (_rayleigh_root(nu) * c_s)
    assert sc.rayleigh_time(radius, density, g, nu) == pytest.approx(exact, rel=3.5e-3)


def test_rayleigh_time_step_is_the_fraction_and_refuses_unsafe_fractions():
    t_r = sc.rayleigh_time(1e-3, 2000.0, 1e8, 0.3)
    assert sc.rayleigh_time_step(1e-3, 2000.0, 1e8, 0.3, fraction=0.2) == pytest.approx(0.2 * t_r)
    assert sc.rayleigh_time_step(1e-3, 2000.0, 1e8, 0.3) == pytest.approx(
        config.DT_RAYLEIGH_FRACTION * t_r
    )
    limit = config.DT_RAYLEIGH_FRACTION_MAX
    with pytest.raises(ValueError, match=rf"fraction must be in \(0, {limit:g}\].*got 0.8"):
        sc.rayleigh_time_step(1e-3, 2000.0, 1e8, 0.3, fraction=0.8)
    assert sc.rayleigh_time_step(1e-3, 2000.0, 1e8, 0.3, fraction=limit) == pytest.approx(
        limit * t_r
    )
    with pytest.raises(ValueError, match="fraction must be in"):
        sc.rayleigh_time_step(1e-3, 2000.0, 1e8, 0.3, fraction=0.0)
    with pytest.raises(ValueError, match="radius must be > 0 m, got -0.001"):
        sc.rayleigh_time(-1e-3, 2000.0, 1e8, 0.3)
    with pytest.raises(ValueError, match=r"poisson_ratio must be in \[0, 0.5\), got 0.5"):
        sc.rayleigh_time(1e-3, 2000.0, 1e8, 0.5)


# ----------------------------------------------------------------------------- Hertz impact


@pytest.mark.parametrize(
    "e_star,r_star,m_star,v",
    [
        # Chung & Ooi test 1, glass spheres at +-10 m/s: v_rel 20, R* = 5 mm, m* = m/2.
        (4.8e10 / (2 * (1 - 0.2**2)), 5e-3, 0.5 * 4 / 3 * math.pi * 0.01**3 * 2800, 20.0),
        # soft coarse-grained particle on a rigid wall at 1 m/s
        (3.0e8, 1.35e-3, 4 / 3 * math.pi * 1.35e-3**3 * 3490, 1.0),
    ],
)
def test_hertz_impact_matches_direct_integration(e_star, r_star, m_star, v):
    delta_ode, t_ode, f_ode = _hertz_ode(e_star, r_star, m_star, v)
    impact = sc.hertz_impact(e_star, r_star, m_star, v)
    assert impact.max_overlap == pytest.approx(delta_ode, rel=1e-6)
    assert impact.contact_time == pytest.approx(t_ode, rel=1e-6)
    assert impact.peak_force == pytest.approx(f_ode, rel=1e-5)
    assert sc.hertz_max_overlap(e_star, r_star, m_star, v) == impact.max_overlap
    assert sc.hertz_contact_time(e_star, r_star, m_star, v) == pytest.approx(impact.contact_time)
    # Johnson, Contact Mechanics eq. 11.24: t = 2.87 (m*^2 / (R* E*^2 V))^(1/5)
    johnson = 2.87 * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2
    assert impact.contact_time == pytest.approx(johnson, rel=2e-3)
    assert impact.to_dict()["max_overlap"] == impact.max_overlap


def test_effective_quantities():
    e, nu = 7.0e10, 0.3
    assert sc.effective_modulus(e, nu) == pytest.approx(e / (2 * (1 - nu**2)))
    assert sc.effective_modulus(e, nu, math.inf, 0.3) == pytest.approx(e / (1 - nu**2))
    mixed = 1 / ((1 - 0.3**2) / 7e10 + (1 - 0.35**2) / 4e10)
    assert sc.effective_modulus(7e10, 0.3, 4e10, 0.35) == pytest.approx(mixed)
    assert sc.effective_radius(2.0, 2.0) == pytest.approx(1.0)
    assert sc.effective_radius(2.0) == 2.0
    assert sc.effective_mass(3.0, 6.0) == pytest.approx(2.0)
    assert sc.youngs_modulus_from_shear(sc.shear_modulus(e, nu), nu) == pytest.approx(e)
    with pytest.raises(ValueError, match="must be given together"):
        sc.effective_modulus(e, nu, 1e9)


# ----------------------------------------------------------------------------- stiffness reduction


@pytest.mark.parametrize("partner", ["particle", "wall"])
@pytest.mark.parametrize("ratio", [0.001, 0.003, 0.01])
def test_reduced_modulus_round_trips_through_hertz(partner, ratio):
    radius, density, nu, v = 1.35e-3, 3490.0, 0.4, 0.3
    wall_e, wall_nu = 2.1e11, 0.3
    red = sc.reduced_youngs_modulus(
        radius,
        density,
        nu,
        v,
        target_overlap_ratio=ratio,
        partner=partner,
        wall_youngs_modulus=wall_e,
        wall_poisson_ratio=wall_nu,
    )
    m = sc.sphere_mass(radius, density)
    if partner == "particle":
        e_star = sc.effective_modulus(red.youngs_modulus, nu)
        delta = sc.hertz_max_overlap(e_star, radius / 2, m / 2, v)
    else:
        e_star = sc.effective_modulus(red.youngs_modulus, nu, wall_e, wall_nu)
        delta = sc.hertz_max_overlap(e_star, radius, m, v)
    assert delta / radius == pytest.approx(ratio, rel=1e-10)
    assert red.max_overlap == pytest.approx(ratio * radius)
    assert red.shear_modulus == pytest.approx(red.youngs_modulus / (2 * (1 + nu)))
    assert red.meets_lommen_modulus == (red.shear_modulus >= 1e8)


def test_stiffness_reduction_scaling_and_lommen_flag():
    # E ~ v**2 / ratio**2.5 at fixed size: doubling v needs 4x the modulus.
    a = sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 0.5)
    b = sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 1.0)
    assert b.youngs_modulus / a.youngs_modulus == pytest.approx(4.0)
    c = sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 0.5, target_overlap_ratio=0.012)
    assert a.youngs_modulus / c.youngs_modulus == pytest.approx(4.0**2.5)
    slow = sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 0.05)
    assert not slow.meets_lommen_modulus and slow.shear_modulus < 1e8
    assert a.meets_lommen_modulus and a.shear_modulus > 1e8


def test_stiffness_reduction_rejects_bad_input():
    with pytest.raises(ValueError, match=r"target_overlap_ratio must be in \(0, 0.1\], got 0.5"):
        sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 1.0, target_overlap_ratio=0.5)
    with pytest.raises(ValueError, match="partner must be one of 'particle', 'wall', got 'floor'"):
        sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 1.0, partner="floor")
    with pytest.raises(ValueError, match="impact_velocity must be > 0 m/s"):
        sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 0.0)
    with pytest.raises(ValueError, match="wall_youngs_modulus .* is too soft"):
        sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 5.0, partner="wall", wall_youngs_modulus=1e6)


# ----------------------------------------------------------------------------- coarse graining


@pytest.mark.parametrize("s", [0.5, 2.0, 5.0, 18.0])
def test_coarse_graining_preserves_overlap_ratio_stresses_and_energy_densities(s):
    radius, density, e, nu, v = 0.4e-3, 2600.0, 5.0e8, 0.3, 0.7
    gamma, f_adh, d_adh, g = 0.05, 3.0, 20e-6, 9.81
    cg = sc.coarse_graining(s)
    r2 = radius * cg.radius
    rho2 = density * cg.density
    e2 = e * cg.youngs_modulus
    v2 = v * cg.velocity

    def pp_impact(r, rho, e_):
        m = sc.sphere_mass(r, rho)
        return sc.hertz_impact(sc.effective_modulus(e_, nu), r / 2, m / 2, v2 if r == r2 else v)

    before, after = pp_impact(radius, density, e), pp_impact(r2, rho2, e2)
    # Hertz overlap ratio and contact stress are invariant; contact time scales with s.
    assert after.max_overlap / r2 == pytest.approx(before.max_overlap / radius, rel=1e-12)
    assert after.peak_force / r2**2 == pytest.approx(before.peak_force / radius**2, rel=1e-12)
    assert after.contact_time / before.contact_time == pytest.approx(cg.time, rel=1e-12)
    assert after.peak_force / before.peak_force == pytest.approx(cg.force, rel=1e-12)
    # Kinetic energy density m v^2 / R^3 (velocities and density kept).
    ke = sc.sphere_mass(radius, density) * v**2 / radius**3
    ke2 = sc.sphere_mass(r2, rho2) * v2**2 / r2**3
    assert ke2 == pytest.approx(ke, rel=1e-12)
    # JKR pull-off force per unit area.
    po = sc.jkr_pull_off_force(gamma, radius / 2) / radius**2
    po2 = sc.jkr_pull_off_force(gamma * cg.surface_energy, r2 / 2) / r2**2
    assert po2 == pytest.approx(po, rel=1e-12)
    # Constant adhesion (seed 003 eq. 11): stress and work of separation per volume.
    m, m2 = sc.sphere_mass(radius, density), sc.sphere_mass(r2, rho2)
    fa = sc.constant_adhesion_force(f_adh, m, m, gravity=g)
    fa2 = sc.constant_adhesion_force(f_adh * cg.adhesion_fraction, m2, m2, gravity=g)
    assert fa2 / r2**2 == pytest.approx(fa / radius**2, rel=1e-12)
    assert fa2 * d_adh * cg.adhesion_distance / r2**3 == pytest.approx(
        fa * d_adh / radius**3, rel=1e-12
    )
    # What the scaling does NOT keep (documented): the single-particle Bond number falls as 1/s.
    bond = sc.jkr_pull_off_force(gamma, radius / 2) / (m * g)
    bond2 = sc.jkr_pull_off_force(gamma * cg.surface_energy, r2 / 2) / (m2 * g)
    assert bond2 / bond == pytest.approx(1.0 / s, rel=1e-12)
    # Rayleigh time (and so the stable time step) grows by s.
    g_mod = sc.shear_modulus(e, nu)
    assert sc.rayleigh_time(r2, rho2, g_mod, nu) / sc.rayleigh_time(
        radius, density, g_mod, nu
    ) == pytest.approx(cg.time, rel=1e-12)
    assert cg.particles_per_parcel == pytest.approx(s**3)
    assert cg.mass == pytest.approx(sc.sphere_mass(r2, rho2) / sc.sphere_mass(radius, density))


def test_coarse_graining_keeps_dimensionless_coefficients_and_validates():
    cg = sc.coarse_graining(7.0)
    for name in (
        "density",
        "youngs_modulus",
        "poisson_ratio",
        "friction",
        "rolling_friction",
        "restitution",
        "velocity",
    ):
        assert getattr(cg, name) == 1.0
    assert sc.coarse_graining(1.0).to_dict() == {k: 1.0 for k in sc.coarse_graining(1.0).to_dict()}
    assert sc.coarse_grain_scale(0.5e-3, 2e-3) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="scale must be > 0, got 0$"):
        sc.coarse_graining(0.0)
    with pytest.raises(ValueError, match="surface_energy must be >= 0 J/m2"):
        sc.jkr_pull_off_force(-1.0, 1e-3)
    with pytest.raises(ValueError, match="adhesion_fraction must be >= 0"):
        sc.constant_adhesion_force(-0.1, 1e-6)


def test_jkr_pull_off_and_constant_adhesion_formulas():
    # JKR (1971): pull-off 1.5 pi gamma R*; seed 003 eq. 11: f g min(m1, m2).
    assert sc.jkr_pull_off_force(3.8, 1.25e-3) == pytest.approx(1.5 * math.pi * 3.8 * 1.25e-3)
    assert sc.constant_adhesion_force(2.0, 1e-6, 3e-6, gravity=9.81) == pytest.approx(2 * 9.81e-6)
    assert sc.constant_adhesion_force(2.0, 1e-6) == pytest.approx(2 * 9.81e-6)


def test_results_as_frames():
    impact = sc.hertz_impact(1e9, 1e-3, 1e-6, 1.0)
    frame = impact.to_frame()
    assert frame.shape == (1, 7) and frame["max_overlap"].iloc[0] == impact.max_overlap
    red = sc.reduced_youngs_modulus(1e-3, 2500.0, 0.3, 0.5)
    assert red.to_frame()["youngs_modulus"].iloc[0] == red.youngs_modulus
    assert sc.coarse_graining(3.0).to_frame()["surface_energy"].iloc[0] == 3.0

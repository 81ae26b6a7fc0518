"""The contact-law functions against closed forms and an independent numerical restitution."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from screwdoe.solver import _law
from screwdoe.solver._properties import PAIR_DTYPE, damping_beta


def _record(**kw):
    rec = np.zeros(1, dtype=PAIR_DTYPE)
    base = dict(e_star=5e6, g_star=2e6, beta=0.0, mu=0.5, mu_roll=0.0, k_roll=-1.0,
                c_roll=-1.0, eta_roll=0.3, w_adh=0.0, f_adh=0.0, d_adh=0.0)  # fmt: skip
    base.update(kw)
    for k, v in base.items():
        rec[k] = v
    return rec[0]


def _call(rec, delta, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), hist=None, rolling=0, cohesion=0,
          r_eff=1e-3, m_eff=1e-5, i_eff=1e-11, m_min=1e-5, dt=1e-6):  # fmt: skip
    h = np.zeros((1, _law.HIST_WIDTH)) if hist is None else hist
    out = _law.contact_law(
        rolling, cohesion, rec, 0.0, 0.0, 1.0, delta, r_eff, m_eff, i_eff, m_min,
        v[0], v[1], v[2], w[0], w[1], w[2], h, 0, dt, 9.81,
    )  # fmt: skip
    return out, h


def test_hertz_force_and_stiffness():
    rec = _record()
    for delta in (1e-7, 1e-6, 1e-5):
        (touch, fx, fy, fz, *_), _ = _call(rec, delta)
        assert touch
        assert fz == pytest.approx(4 / 3 * 5e6 * math.sqrt(1e-3) * delta**1.5, rel=1e-14)
        assert fx == fy == 0.0
    (touch, *_), _ = _call(rec, -1e-9)
    assert not touch


def test_restitution_of_the_damped_hertz_law_by_independent_ode():
    """Integrating the same damped Hertz force with scipy gives back e exactly (Tsuji form)."""
    for e in (0.2, 0.5, 0.9):
        beta = damping_beta(e)
        rec = _record(beta=beta)

        def rhs(t, y, rec=rec):
            d, v = y  # overlap and its rate (approach positive)
            if d <= 0:
                return [v, 0.0]
            (_, _, _, fz, *_), _ = _call(rec, d, v=(0.0, 0.0, -v))
            return [v, -fz / 1e-5]

        def out(t, y):
            return y[0] if t > 1e-9 else 1.0

        out.terminal, out.direction = True, -1
        sol = solve_ivp(
            rhs, [0, 1.0], [0.0, 0.5], events=out, rtol=1e-10, atol=1e-14, max_step=1e-6
        )
        assert -sol.y[1, -1] / 0.5 == pytest.approx(e, rel=1e-4)


def test_tangential_spring_coulomb_cap_and_history_rotation():
    rec = _record(mu=0.3)
    delta = 1e-5
    fn = 4 / 3 * 5e6 * math.sqrt(1e-3) * delta**1.5
    s_t = 8 * 2e6 * math.sqrt(1e-3 * delta)
    # small sliding velocity: elastic spring s_t * v * dt
    (_, fx, *_), h = _call(rec, delta, v=(1e-4, 0.0, 0.0), dt=1e-6)
    assert fx == pytest.approx(-s_t * 1e-10, rel=1e-12)
    assert h[0, 0] == pytest.approx(1e-10)
    # large: capped at mu F_n, spring truncated to the cap
    (_, fx, fy, fz, *_), h = _call(rec, delta, v=(10.0, 0.0, 0.0), dt=1e-6)
    assert fx == pytest.approx(-0.3 * fn, rel=1e-12)
    assert h[0, 0] == pytest.approx(0.3 * fn / s_t, rel=1e-12)
    # a spring with a normal component is rotated into the tangent plane, length kept
    hist = np.zeros((1, _law.HIST_WIDTH))
    hist[0, :3] = [3e-9, 0.0, 4e-9]
    (_, fx, fy, fz, *_), h = _call(rec, delta, hist=hist, dt=1e-6)
    np.testing.assert_allclose(h[0, :3], [5e-9, 0, 0], rtol=1e-12)


def test_rolling_models():
    rec = _record(mu_roll=0.1)
    delta = 1e-5
    fn = 4 / 3 * 5e6 * math.sqrt(1e-3) * delta**1.5
    cap = 0.1 * 1e-3 * fn
    # constant torque: against the rolling part of omega, normal (twist) part ignored
    (_, *_f, mx, my, mz), _ = _call(rec, delta, w=(0.0, 50.0, 7.0), rolling=_law.ROLL_CONSTANT)
    assert (mx, my, mz) == pytest.approx((0.0, -cap, 0.0), rel=1e-12)
    # ... limited to what stops the rolling within one step
    (_, *_f, mx, my, mz), _ = _call(rec, delta, w=(0.0, 1e-6, 0.0), rolling=_law.ROLL_CONSTANT)
    assert my == pytest.approx(-1e-11 * 1e-6 / 1e-6, rel=1e-12)
    # EPSD: spring k_r theta + dashpot, Ai et al. defaults, capped at the same torque
    s_n = 2 * 5e6 * math.sqrt(1e-3 * delta)
    k_r = 2.25 * 0.1**2 * 1e-6 * s_n
    c_r = 2 * 0.3 * math.sqrt(1e-11 * k_r)
    (_, *_f, mx, my, mz), h = _call(rec, delta, w=(0.0, 1e-3, 0.0), rolling=_law.ROLL_EPSD)
    assert my == pytest.approx(-k_r * 1e-9 - c_r * 1e-3, rel=1e-12)
    assert h[0, 4] == pytest.approx(1e-9)
    (_, *_f, mx, my, mz), h = _call(rec, delta, w=(0.0, 1e3, 0.0), rolling=_law.ROLL_EPSD)
    assert my == pytest.approx(-cap, rel=1e-12)


def test_jkr_contact_radius_and_pull_off():
    e_star, r, w = 5e6, 1e-3, 0.05
    for delta in (2e-6, 0.0, -1e-7):
        a = _law.jkr_contact_radius(delta, r, e_star, w)
        ref = brentq(lambda a, d=delta: a * a / r - math.sqrt(2 * math.pi * w * a / e_star) - d,
                     (math.pi * w * r * r / (8 * e_star)) ** (1 / 3), 1e-2)  # fmt: skip
        assert a == pytest.approx(ref, rel=1e-10)
    d_c = _law.jkr_pulloff_separation(e_star, r, w)
    assert _law.jkr_contact_radius(-1.001 * d_c, r, e_star, w) < 0
    assert _law.jkr_contact_radius(-0.999 * d_c, r, e_star, w) > 0
    # the largest tension along the whole curve is the pull-off force 1.5 pi w R
    deltas = np.linspace(-0.9999 * d_c, 1e-6, 4001)
    f = [_law.jkr_normal(e_star, r, w, _law.jkr_contact_radius(d, r, e_star, w)) for d in deltas]
    assert -min(f) == pytest.approx(1.5 * math.pi * w * r, rel=1e-5)


def test_jkr_hysteresis_and_constant_adhesion():
    rec = _record(w_adh=0.05)
    d_c = _law.jkr_pulloff_separation(5e6, 1e-3, 0.05)
    # a new contact does not form in tension, an existing one persists until -d_c
    (touch, *_), _ = _call(rec, -0.5 * d_c, cohesion=_law.COH_JKR)
    assert not touch
    hist = np.zeros((1, _law.HIST_WIDTH))
    (touch, *_), hist = _call(rec, 1e-7, cohesion=_law.COH_JKR, hist=hist)
    (touch, _, _, fz, *_), hist = _call(rec, -0.5 * d_c, cohesion=_law.COH_JKR, hist=hist)
    assert touch and fz < 0
    (touch, *_), hist = _call(rec, -1.01 * d_c, cohesion=_law.COH_JKR, hist=hist)
    assert not touch and hist[0, _law.H_TOUCH] == 0
    # seed 003 eq. 11: f_adh g min(m) inside the adhesion distance, nothing beyond
    rec = _record(f_adh=0.7, d_adh=1e-4)
    (touch, _, _, fz, *_), _ = _call(rec, -5e-5, cohesion=_law.COH_ADHESION, m_min=2e-5)
    assert touch and fz == pytest.approx(-0.7 * 9.81 * 2e-5, rel=1e-14)
    (touch, *_), _ = _call(rec, -2e-4, cohesion=_law.COH_ADHESION)
    assert not touch
    (touch, _, _, fz, *_), _ = _call(rec, 1e-6, cohesion=_law.COH_ADHESION, m_min=2e-5)
    hertz = 4 / 3 * 5e6 * math.sqrt(1e-3) * 1e-6**1.5
    assert fz == pytest.approx(hertz - 0.7 * 9.81 * 2e-5, rel=1e-12)

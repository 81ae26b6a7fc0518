"""The contact law as small jitted functions shared by every contact kind (pairs, planes, meshes).

A law is one choice per slot, fixed when the Simulation is built and passed to the kernels as
compile-time constants (``numba.literally``), so each combination compiles to its own kernel:

- normal: Hertz, F = 4/3 E* sqrt(R*) delta^1.5 (or JKR when the cohesion slot is ``jkr``);
- damping: Tsuji/EDEM, F_d = 2 sqrt(5/6) beta sqrt(S_n m*) v_n, beta = ln e / sqrt(ln^2 e + pi^2);
- tangential: Mindlin no-slip, S_t = 8 G* sqrt(R* delta) (8 G* a for JKR), incremental spring kept
  per contact, rotated into the current tangent plane with its length kept, Coulomb cap
  mu |F_n + 2 F_pulloff| with the spring truncated to the cap (as LAMMPS' mindlin), tangential
  damping 2 sqrt(5/6) beta sqrt(S_t m*);
- rolling: ``ROLL_CONSTANT`` (EDEM type A): torque mu_r R* |F_n| against the relative rolling
  angular velocity, limited to what stops the relative rolling within one step (no chatter at
  rest); ``ROLL_EPSD`` (type C, Ai et al. 2011): spring k_r and dashpot C_r on the relative
  rolling rotation, total capped at mu_r R* |F_n| with the spring truncated;
- cohesion: none, ``COH_JKR`` (contact persists in tension until the pull-off separation) or
  ``COH_ADHESION`` (seed 003 eq. 11: constant attraction f_adh g min(m_i, m_j) while the gap is
  below d_adh).

Each slot is one inline function (:func:`normal_cohesion`, :func:`tangential_mindlin`,
:func:`rolling_resistance`, and the dissipation accounting :func:`dashpot_dissipation` and
:func:`stiffness_dissipation`); each declares the history columns it keeps per contact
(``*_HISTORY``, as LAMMPS GRANULAR's sub-models declare their history size), and
:func:`contact_law_dissipation` composes them. The running dissipation (J) and the spring
energies the accounting needs are handed from slot to slot as values, never through shared
scratch.

Conventions of every function here: ``n`` is the unit normal pointing from partner j to particle
i, ``delta`` the overlap (m, negative for a gap), ``v`` the velocity of i's contact point relative
to j's, ``w`` = omega_i - omega_j. The returned force and rolling torque act on i; j gets the
opposite. History row layout (``HIST_WIDTH`` floats): tangential spring (3, m), rolling rotation
(3, rad), JKR touching flag (1).
"""

from __future__ import annotations

import math

from numba import njit

from . import config

ROLL_CONSTANT = 0
ROLL_EPSD = 1
COH_NONE = 0
COH_JKR = 1
COH_ADHESION = 2

#: History columns each slot keeps per contact.
TANGENTIAL_HISTORY = 3  # Mindlin spring displacement (3, m)
ROLLING_HISTORY = 3  # EPSD rolling rotation (3, rad); the constant torque keeps none but the row
NORMAL_HISTORY = 1  # JKR: the contact is touching (1.0) or not (0.0)
H_TANGENTIAL = 0
H_ROLLING = H_TANGENTIAL + TANGENTIAL_HISTORY
H_TOUCH = H_ROLLING + ROLLING_HISTORY
HIST_WIDTH = H_TOUCH + NORMAL_HISTORY

_SQRT_5_6 = math.sqrt(5.0 / 6.0)


@njit(cache=True, inline="always")
def hertz_normal(e_star, r_eff, delta):
    """Hertz elastic force (N), normal stiffness dF/ddelta (N/m) and contact radius a (m)."""
    a = math.sqrt(r_eff * delta)
    return 4.0 / 3.0 * e_star * a * delta, 2.0 * e_star * a, a


@njit(cache=True)
def jkr_contact_radius(delta, r_eff, e_star, w):
    """JKR contact radius a (m) on the stable branch for overlap ``delta`` (may be negative).

    Solves delta = a^2/R - sqrt(2 pi w a / E*) for x = sqrt(a) (x^4 - R c x - R delta = 0, convex
    in x) by Newton from an upper bound, which converges monotonically to the largest root.
    Returns -1 when no root exists (delta below the pull-off separation).
    """
    c = math.sqrt(2.0 * math.pi * w / e_star)
    rc = r_eff * c
    rd = r_eff * delta
    x = max((2.0 * rc) ** (1.0 / 3.0), (2.0 * abs(rd)) ** 0.25)
    for _ in range(config.JKR_MAX_ITERATIONS):
        x2 = x * x
        g = x2 * x2 - rc * x - rd
        dg = 4.0 * x2 * x - rc
        if dg <= 0.0:
            return -1.0
        step = g / dg
        x -= step
        if abs(step) <= config.JKR_RELATIVE_TOLERANCE * x:
            break
    x2 = x * x
    if x2 * x2 - rc * x - rd > 1e-9 * (x2 * x2 + abs(rd) + 1e-300):
        return -1.0
    return x2


@njit(cache=True)
def jkr_normal(e_star, r_eff, w, a):
    """JKR normal force (N, positive repulsive) at contact radius a.

    F = 4 E* a^3 / (3 R*) - sqrt(8 pi w E* a^3).
    """
    a3 = a * a * a
    return 4.0 * e_star * a3 / (3.0 * r_eff) - math.sqrt(8.0 * math.pi * w * e_star * a3)


@njit(cache=True, inline="always")
def jkr_pulloff_separation(e_star, r_eff, w):
    """Separation (m, positive) at which a JKR contact breaks under displacement control."""
    a_min = (math.pi * w * r_eff * r_eff / (8.0 * e_star)) ** (1.0 / 3.0)
    return 3.0 * a_min * a_min / r_eff


@njit(cache=True, inline="always")
def interaction_range(cohesion, p, r_eff):
    """Largest gap (m) at which the pair still interacts (0 without cohesion)."""
    if cohesion == COH_JKR:
        if p.w_adh > 0.0:
            return jkr_pulloff_separation(p.e_star, r_eff, p.w_adh)
        return 0.0
    if cohesion == COH_ADHESION:
        if p.f_adh > 0.0:
            return p.d_adh
        return 0.0
    return 0.0


@njit(cache=True, inline="always")
def capped_overlap(cap_ratio, delta, r_min):
    """The overlap the law sees: ``delta`` (m), at most ``cap_ratio`` x ``r_min`` (m)
    (``cap_ratio`` inf: ``delta`` itself)."""
    return min(delta, cap_ratio * r_min)


@njit(cache=True, inline="always")
def _rotate_keep_length(hist, row, k, nx, ny, nz):
    """Project a history vector into the tangent plane of n and restore its length (in place)."""
    hx = hist[row, k]
    hy = hist[row, k + 1]
    hz = hist[row, k + 2]
    old2 = hx * hx + hy * hy + hz * hz
    if old2 == 0.0:
        return 0.0, 0.0, 0.0
    hn = hx * nx + hy * ny + hz * nz
    hx -= hn * nx
    hy -= hn * ny
    hz -= hn * nz
    new2 = hx * hx + hy * hy + hz * hz
    if new2 > 0.0:
        s = math.sqrt(old2 / new2)
        hx *= s
        hy *= s
        hz *= s
    return hx, hy, hz


@njit(cache=True, inline="always")
def contact_law(
    rolling, cohesion, p, nx, ny, nz, delta, r_eff, m_eff, i_eff, m_min, vx, vy, vz, wx, wy, wz,
    hist, row, dt, g_mag,
):  # fmt: skip
    """Force and rolling torque on particle i from one contact; updates the history row.

    Parameters
    ----------
    rolling, cohesion : int
        Law slots (``ROLL_*``, ``COH_*``), compile-time constants.
    p : PAIR_DTYPE record
        Pair parameters.
    nx, ny, nz : float
        Unit normal from partner j to particle i.
    delta : float
        Overlap, m (negative: gap).
    r_eff, m_eff : float
        Effective radius R* (m) and mass m* (kg).
    i_eff : float
        Effective rolling inertia, kg m2 (Ai et al. I_r).
    m_min : float
        min(m_i, m_j), kg (constant adhesion).
    vx, vy, vz : float
        Velocity of i's contact point relative to j's, m/s.
    wx, wy, wz : float
        omega_i - omega_j, rad/s.
    hist : (m, HIST_WIDTH) float
        Contact history; ``row`` is this contact's row.
    dt : float
        Time step, s.
    g_mag : float
        |gravity|, m/s2 (constant adhesion).

    Returns
    -------
    touching : bool
        The contact carries force (its history stays alive).
    fx, fy, fz : float
        Force on i, N.
    mx, my, mz : float
        Rolling-resistance torque on i, N m.
    """
    touching, fx, fy, fz, mx, my, mz, _ = contact_law_dissipation(
        rolling, cohesion, p, nx, ny, nz, delta, r_eff, m_eff, i_eff, m_min, vx, vy, vz,
        wx, wy, wz, hist, row, dt, g_mag,
    )  # fmt: skip
    return touching, fx, fy, fz, mx, my, mz


#: Solid spheres (I = 2/5 m r^2): the effective mass of the tangential motion of the contact
#: point, 1/m_t = 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j, is 2/7 m*, and the inertia of the
#: relative rotation under a couple, 1/I = 1/I_i + 1/I_j, is 2/7 of the rolling inertia i_eff
#: (Ai et al., I_i + m_i r_i^2 per sphere).
_SOLID_SPHERE_FRACTION = 2.0 / 7.0


@njit(cache=True, inline="always")
def contact_law_dissipation(
    rolling, cohesion, p, nx, ny, nz, delta, r_eff, m_eff, i_eff, m_min, vx, vy, vz, wx, wy, wz,
    hist, row, dt, g_mag,
):  # fmt: skip
    """:func:`contact_law` plus the energy the contact dissipates in this step (J, last value).

    The dissipative terms are accumulated directly (the elastic parts, the Hertz/JKR normal
    force and the tangential and rolling springs below their caps, are conservative and
    contribute nothing):

    - normal dashpot: -F_d,n . u_n dt (F_d,n the damping part of the normal force);
    - tangential: below the Coulomb cap the dashpot, -F_d,t . u_t dt; on a step where the cap
      acts, the work of the capped force minus the change of the spring energy,
      -F_t . u_t dt - S_t (|h_new|^2 - |h_old|^2) / 2 (slip and truncation of the spring);
    - rolling: constant torque -M . u_r dt; EPSD like the tangential slot (dashpot below the cap,
      work minus spring-energy change on capped steps);
    - the energy the Mindlin and EPSD springs lose (or gain) when their stiffness changes with
      the overlap at fixed spring length: (S_prev - S) |h|^2 / 2 (likewise for a default
      rolling stiffness, which scales with S_n).

    u is the relative velocity at the full step. For the normal dashpot and the constant
    rolling torque it is the half-step velocity given here plus half a step of the acceleration
    the contact's own force gives the pair (F_n / m*; for solid spheres M / (2/7 i_eff)), exact
    for an isolated impact and for the torque's own stop-within-a-step limit; the tangential
    and EPSD terms use the half-step velocity (their loads are mostly balanced by other
    contacts, where an own-force correction would be wrong). Not counted: the JKR
    hysteresis (energy released when a cohesive contact breaks at the pull-off separation) and
    spring energy left in a history row when the contact ends (zero for Hertz, whose stiffness
    vanishes with the overlap).
    """
    touching, fn_el, s_n, a, f_po, f_adh = normal_cohesion(
        cohesion, p, delta, r_eff, m_min, g_mag, hist, row
    )
    if not touching:
        for k in range(HIST_WIDTH):
            hist[row, k] = 0.0
        if f_adh > 0.0:
            return True, -f_adh * nx, -f_adh * ny, -f_adh * nz, 0.0, 0.0, 0.0, 0.0
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0

    # normal force with Tsuji/EDEM damping (beta <= 0)
    vn = vx * nx + vy * ny + vz * nz
    fn_d = 2.0 * _SQRT_5_6 * p.beta * math.sqrt(s_n * m_eff) * vn
    fn = fn_el + fn_d
    f_crit = abs(fn + 2.0 * f_po)
    track = p.track_dissipation != 0.0
    dis = 0.0
    if track:
        dis = dashpot_dissipation(fn_d, vn, fn, f_adh, m_eff, dt)
    ftx, fty, ftz, spring2, dis = tangential_mindlin(
        p, a, m_eff, f_crit, nx, ny, nz, vn, vx, vy, vz, hist, row, dt, track, dis
    )
    mx, my, mz, spring2, dis = rolling_resistance(
        rolling, p, r_eff, i_eff, s_n, f_crit, nx, ny, nz, wx, wy, wz, hist, row, dt, track,
        spring2, dis,
    )  # fmt: skip
    if track and spring2 > 0.0:
        dis = stiffness_dissipation(cohesion, p, a, r_eff, delta, vn, dt, spring2, dis)
    fnet = fn - f_adh
    return True, fnet * nx + ftx, fnet * ny + fty, fnet * nz + ftz, mx, my, mz, dis


@njit(cache=True, inline="always")
def normal_cohesion(cohesion, p, delta, r_eff, m_min, g_mag, hist, row):
    """Normal slot: the elastic normal force with its cohesion (``NORMAL_HISTORY`` columns).

    Hertz, or JKR when ``cohesion`` is ``COH_JKR`` and the pair has a work of adhesion (a JKR
    contact stays touching in tension until the pull-off separation: its flag is kept in
    column ``H_TOUCH``); the constant adhesion of ``COH_ADHESION`` acts while the gap is below
    d_adh, touching or not.

    Returns
    -------
    touching : bool
        The surfaces are in (elastic) contact.
    fn_el : float
        Elastic normal force, N (positive repulsive).
    s_n : float
        Normal stiffness dF/ddelta, N/m.
    a : float
        Contact radius, m.
    f_po : float
        JKR pull-off force 1.5 pi w R*, N (0 otherwise; it raises the Coulomb limits).
    f_adh : float
        Constant adhesion, N (attractive, 0 otherwise).
    """
    touching = False
    fn_el = 0.0
    s_n = 0.0
    a = 0.0
    f_po = 0.0
    if cohesion == COH_JKR and p.w_adh > 0.0:
        was = hist[row, H_TOUCH] > 0.5
        if delta >= 0.0 or (was and delta > -jkr_pulloff_separation(p.e_star, r_eff, p.w_adh)):
            a = jkr_contact_radius(delta, r_eff, p.e_star, p.w_adh)
            if a > 0.0:
                touching = True
                fn_el = jkr_normal(p.e_star, r_eff, p.w_adh, a)
                s_n = 2.0 * p.e_star * a
                f_po = 1.5 * math.pi * p.w_adh * r_eff
    elif delta > 0.0:
        touching = True
        fn_el, s_n, a = hertz_normal(p.e_star, r_eff, delta)
    if touching and cohesion == COH_JKR:
        hist[row, H_TOUCH] = 1.0

    f_adh = 0.0
    if cohesion == COH_ADHESION:
        if p.f_adh > 0.0 and delta > -p.d_adh:
            f_adh = p.f_adh * g_mag * m_min
    return touching, fn_el, s_n, a, f_po, f_adh


@njit(cache=True, inline="always")
def dashpot_dissipation(fn_d, vn, fn, f_adh, m_eff, dt):
    """Dissipation accounting: the normal dashpot's work this step, J.

    -F_d,n . u_n dt with u_n the half-step normal velocity plus half a step of the
    acceleration the contact's own force gives the pair (see :func:`contact_law_dissipation`).
    """
    half_dt = 0.5 * dt
    return -fn_d * (vn + half_dt * (fn - f_adh) / m_eff) * dt


@njit(cache=True, inline="always")
def tangential_mindlin(p, a, m_eff, f_crit, nx, ny, nz, vn, vx, vy, vz, hist, row, dt, track,
                       dis):  # fmt: skip
    """Tangential slot: Mindlin spring with Coulomb cap (``TANGENTIAL_HISTORY`` columns).

    The spring (columns ``H_TANGENTIAL`` ..) is rotated into the current tangent plane with
    its length kept, loaded by the tangential velocity, damped, capped at mu f_crit with the
    spring truncated to the cap.

    Returns
    -------
    ftx, fty, ftz : float
        Tangential force on i, N.
    spring2 : float
        S_t |h_old|^2: twice the spring energy at the old length, J (stiffness accounting).
    dis : float
        ``dis`` plus this slot's dissipation when ``track``, J.
    """
    vtx = vx - vn * nx
    vty = vy - vn * ny
    vtz = vz - vn * nz
    s_t = 8.0 * p.g_star * a
    hx, hy, hz = _rotate_keep_length(hist, row, H_TANGENTIAL, nx, ny, nz)
    h_old2 = hx * hx + hy * hy + hz * hz
    spring2 = s_t * h_old2
    hx += vtx * dt
    hy += vty * dt
    hz += vtz * dt
    g_t = -2.0 * _SQRT_5_6 * p.beta * math.sqrt(s_t * m_eff)
    ftx = -s_t * hx - g_t * vtx
    fty = -s_t * hy - g_t * vty
    ftz = -s_t * hz - g_t * vtz
    ft_cap = p.mu * f_crit
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    if ft2 > ft_cap * ft_cap:
        s = ft_cap / math.sqrt(ft2)
        ftx *= s
        fty *= s
        ftz *= s
        if s_t > 0.0:
            hx = -(ftx + g_t * vtx) / s_t
            hy = -(fty + g_t * vty) / s_t
            hz = -(ftz + g_t * vtz) / s_t
        if track:
            dis -= (ftx * vtx + fty * vty + ftz * vtz) * dt + 0.5 * s_t * (
                hx * hx + hy * hy + hz * hz - h_old2
            )
    elif track:
        dis += g_t * (vtx * vtx + vty * vty + vtz * vtz) * dt
    hist[row, H_TANGENTIAL] = hx
    hist[row, H_TANGENTIAL + 1] = hy
    hist[row, H_TANGENTIAL + 2] = hz
    return ftx, fty, ftz, spring2, dis


@njit(cache=True, inline="always")
def rolling_resistance(rolling, p, r_eff, i_eff, s_n, f_crit, nx, ny, nz, wx, wy, wz, hist, row,
                       dt, track, spring2, dis):  # fmt: skip
    """Rolling slot: constant torque or EPSD on the rolling part of w (``ROLLING_HISTORY``).

    ``ROLL_CONSTANT``: torque mu_r R* f_crit against the relative rolling angular velocity,
    limited to what stops it within one step. ``ROLL_EPSD``: spring k_r (columns
    ``H_ROLLING`` ..) and dashpot C_r, capped at mu_r R* f_crit with the spring truncated.

    Returns
    -------
    mx, my, mz : float
        Rolling torque on i, N m (0 when mu_r = 0).
    spring2 : float
        ``spring2`` plus k_r |t_old|^2 when k_r scales with S_n, J.
    dis : float
        ``dis`` plus this slot's dissipation when ``track``, J.
    """
    mx = 0.0
    my = 0.0
    mz = 0.0
    if p.mu_roll > 0.0:
        wn = wx * nx + wy * ny + wz * nz
        wrx = wx - wn * nx
        wry = wy - wn * ny
        wrz = wz - wn * nz
        m_cap = p.mu_roll * r_eff * f_crit
        if rolling == ROLL_CONSTANT:
            wr = math.sqrt(wrx * wrx + wry * wry + wrz * wrz)
            if wr > 0.0:
                m_mag = min(m_cap, i_eff * wr / dt)
                mx = -m_mag * wrx / wr
                my = -m_mag * wry / wr
                mz = -m_mag * wrz / wr
                if track:
                    # u_r = w_r - k_w m_mag: the couple's own change of w_r over half a step
                    k_w = 0.5 * dt / (_SOLID_SPHERE_FRACTION * i_eff)
                    dis += m_mag * (wr - k_w * m_mag) * dt
        else:
            k_r = p.k_roll
            if k_r < 0.0:
                k_r = 2.25 * p.mu_roll * p.mu_roll * r_eff * r_eff * s_n
                k_scales = True
            else:
                k_scales = False
            c_r = p.c_roll
            if c_r < 0.0:
                c_r = 2.0 * p.eta_roll * math.sqrt(i_eff * k_r)
            tx, ty, tz = _rotate_keep_length(hist, row, H_ROLLING, nx, ny, nz)
            t_old2 = tx * tx + ty * ty + tz * tz
            if k_scales:
                spring2 += k_r * t_old2
            tx += wrx * dt
            ty += wry * dt
            tz += wrz * dt
            mx = -k_r * tx - c_r * wrx
            my = -k_r * ty - c_r * wry
            mz = -k_r * tz - c_r * wrz
            m2 = mx * mx + my * my + mz * mz
            if m2 > m_cap * m_cap:
                s = m_cap / math.sqrt(m2)
                mx *= s
                my *= s
                mz *= s
                if k_r > 0.0:
                    tx = -(mx + c_r * wrx) / k_r
                    ty = -(my + c_r * wry) / k_r
                    tz = -(mz + c_r * wrz) / k_r
                if track:
                    dis -= (mx * wrx + my * wry + mz * wrz) * dt + 0.5 * k_r * (
                        tx * tx + ty * ty + tz * tz - t_old2
                    )
            elif track:
                dis += c_r * (wrx * wrx + wry * wry + wrz * wrz) * dt
            hist[row, H_ROLLING] = tx
            hist[row, H_ROLLING + 1] = ty
            hist[row, H_ROLLING + 2] = tz
    return mx, my, mz, spring2, dis


@njit(cache=True, inline="always")
def stiffness_dissipation(cohesion, p, a, r_eff, delta, vn, dt, spring2, dis):
    """Dissipation accounting: what the springs lose as their stiffness follows the overlap.

    The springs' stiffness scales with the contact radius a; over the step the overlap changed
    by -vn dt, so S_prev - S = -S da / a and the springs lose (S_prev - S) |h|^2 / 2
    (``spring2`` = S |h|^2 summed over the springs whose stiffness scales). Returns ``dis``
    plus that, J.
    """
    if cohesion == COH_JKR and p.w_adh > 0.0:
        c = math.sqrt(2.0 * math.pi * p.w_adh / (p.e_star * a))
        ddelta_da = 2.0 * a / r_eff - 0.5 * c
        if ddelta_da > 0.0:
            dis += 0.5 * spring2 * vn * dt / (ddelta_da * a)
    else:
        dis += 0.25 * spring2 * vn * dt / delta
    return dis

"""Scaling laws for DEM materials: coarse graining, stiffness reduction, Hertz and Rayleigh times.

Pure functions, SI units. Each law names its source. The contact law they assume is the one the
engine implements: Hertz normal force ``F = 4/3 E* sqrt(R*) delta**1.5`` with
``1/E* = (1 - nu_1**2)/E_1 + (1 - nu_2**2)/E_2``, ``1/R* = 1/R_1 + 1/R_2`` and
``1/m* = 1/m_1 + 1/m_2`` (a wall has infinite radius and mass).

Coarse graining (Bierwisch et al. 2009, the scheme Rocky uses in seeds 003 and 004)
------------------------------------------------------------------------------------
Particles are enlarged by a factor ``s`` (radius ``R -> s R``) while solid density, solid volume
fraction and velocities are kept, so the densities of kinetic and gravitational potential energy
of the bulk are unchanged (seed 004 section 2.2, seed 003 section 2.2). What the other parameters
must do follows from asking that every *stress* (force per unit area, ``F / R**2``) and every
energy density (energy per contact ``/ R**3``) of the coarse system equal the original's:

* friction, rolling friction and restitution are dimensionless ratios: kept.
* Hertz stiffness: with ``E`` kept, ``delta_max`` from an impact at velocity ``v`` scales as
  ``(m* v**2 / (E* sqrt(R*)))**(2/5) ~ (s**3 / s**0.5)**(2/5) = s``, so the overlap *ratio*
  ``delta_max / R`` and the contact stress are invariant: ``E`` is kept (Bierwisch et al.: Hertzian
  contacts are scale invariant). A linear spring ``k_n`` would have to scale as ``s``.
* JKR: pull-off force ``1.5 pi gamma R*``; a constant pull-off *stress* needs ``gamma R ~ s**2``,
  so ``gamma -> s gamma``. The adhesion energy per contact (``~ gamma a**2 ~ s**3``) then also
  keeps its density.
* constant adhesion (seed 003 eq. 11): ``F = f_adh g min(m_1, m_2) ~ f_adh s**3``; a constant
  adhesion stress needs ``F ~ s**2``, so ``f_adh -> f_adh / s``. The adhesion range is a length:
  ``delta_adh -> s delta_adh``, so the work of separation per unit volume is also unchanged.
  Seed 003 itself does not state a formula: it re-calibrated the adhesion parameters on the
  enlarged particles (its Figure 3, "repetition of calibration with enlarged particles"); the rule
  above is the derivation for the energy-density-preserving scheme it cites.

  Note what is *not* preserved: the single-particle Bond number (adhesive force / own weight)
  falls as ``1/s``. Bulk cohesive behaviour is set by cohesive stress against the gravitational
  stress ``rho g H`` (which is scale free), not by the single-particle ratio.
* times: the contact time scales as ``s`` and so does the Rayleigh time, so the stable time step
  grows by ``s``.

Reference: Bierwisch, Kraft, Riedel & Moseler, J. Mech. Phys. Solids 57 (2009) 10-31.

Stiffness reduction (Lommen et al. 2014, as applied in seed 004 section 2.3)
----------------------------------------------------------------------------
A particle shear modulus above about ``1e8`` Pa, giving overlaps at or below 0.3 %, left bulk
resistance unchanged; softer particles smooth the interactions. :func:`reduced_youngs_modulus`
inverts the Hertz impact formula to give the modulus whose peak overlap at a characteristic
impact velocity is a target fraction of the particle radius. (Lommen, Schott & Lodewijks, "DEM
speedup: stiffness effects on behavior of bulk material", Particuology 12 (2014) 107-112.)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

from scipy.special import beta as _beta_function

import screwdoe._validation as validate
from screwdoe.solver import config

# Literature thresholds of Lommen et al. (2014), quoted by seed 004 section 2.3.
LOMMEN_MIN_SHEAR_MODULUS = 1.0e8  # Pa
LOMMEN_MAX_OVERLAP_RATIO = 0.003  # peak overlap / particle radius

# Hertz impact: contact time = HERTZ_TIME_COEFFICIENT * delta_max / v, where the coefficient is
# 2 * integral_0^1 dx / sqrt(1 - x**2.5) = 2 * (2/5) * B(2/5, 1/2) = 2.943...
HERTZ_TIME_COEFFICIENT = 2.0 * 0.4 * float(_beta_function(0.4, 0.5))


def _one_row_frame(record: dict):
    import pandas as pd

    return pd.DataFrame([record])


# --------------------------------------------------------------------------- effective quantities


def shear_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """Shear modulus of an isotropic solid, ``G = E / (2 (1 + nu))``.

    Parameters
    ----------
    youngs_modulus : float
        Young's modulus ``E``, Pa (> 0).
    poisson_ratio : float
        Poisson ratio ``nu``, in [0, 0.5).

    Returns
    -------
    float
        Shear modulus, Pa.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    e = validate.positive("youngs_modulus", youngs_modulus, unit="Pa")
    nu = validate.poisson_ratio("poisson_ratio", poisson_ratio)
    return e / (2.0 * (1.0 + nu))


def youngs_modulus_from_shear(shear_modulus: float, poisson_ratio: float) -> float:
    """Young's modulus from shear modulus, ``E = 2 G (1 + nu)``.

    Parameters
    ----------
    shear_modulus : float
        Shear modulus ``G``, Pa (> 0).
    poisson_ratio : float
        Poisson ratio, in [0, 0.5).

    Returns
    -------
    float
        Young's modulus, Pa.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    g = validate.positive("shear_modulus", shear_modulus, unit="Pa")
    nu = validate.poisson_ratio("poisson_ratio", poisson_ratio)
    return 2.0 * g * (1.0 + nu)


def effective_modulus(
    youngs_modulus_1: float,
    poisson_ratio_1: float,
    youngs_modulus_2: float | None = None,
    poisson_ratio_2: float | None = None,
) -> float:
    """Hertz effective modulus ``E*`` of a contact.

    ``1/E* = (1 - nu_1**2)/E_1 + (1 - nu_2**2)/E_2``; with the second body omitted the two bodies
    are of the same material, ``E* = E / (2 (1 - nu**2))`` (seed 000 Table 1 footnote).

    Parameters
    ----------
    youngs_modulus_1, poisson_ratio_1 : float
        First body: Pa, and Poisson ratio in [0, 0.5).
    youngs_modulus_2, poisson_ratio_2 : float, optional
        Second body; both or neither. ``youngs_modulus_2=math.inf`` is a rigid body.

    Returns
    -------
    float
        ``E*``, Pa.

    Raises
    ------
    ValueError
        If an argument is out of range or only one of the second body's values is given.
    """
    e1 = validate.positive("youngs_modulus_1", youngs_modulus_1, unit="Pa")
    nu1 = validate.poisson_ratio("poisson_ratio_1", poisson_ratio_1)
    if (youngs_modulus_2 is None) != (poisson_ratio_2 is None):
        raise ValueError(
            "youngs_modulus_2 and poisson_ratio_2 must be given together, got "
            f"youngs_modulus_2={youngs_modulus_2!r}, poisson_ratio_2={poisson_ratio_2!r}"
        )
    if youngs_modulus_2 is None:
        e2, nu2 = e1, nu1
    else:
        e2 = float(youngs_modulus_2)
        if not e2 > 0.0:  # inf allowed (rigid)
            raise ValueError(f"youngs_modulus_2 must be > 0 Pa, got {youngs_modulus_2!r}")
        nu2 = validate.poisson_ratio("poisson_ratio_2", poisson_ratio_2)
    compliance = (1.0 - nu1**2) / e1 + ((1.0 - nu2**2) / e2 if math.isfinite(e2) else 0.0)
    return 1.0 / compliance


def effective_radius(radius_1: float, radius_2: float | None = None) -> float:
    """Effective radius ``R* = R_1 R_2 / (R_1 + R_2)``; ``radius_2=None`` or ``inf`` is a wall.

    Parameters
    ----------
    radius_1 : float
        m (> 0).
    radius_2 : float, optional
        m (> 0); None or ``math.inf`` for a flat wall (``R* = R_1``).

    Returns
    -------
    float
        ``R*``, m.

    Raises
    ------
    ValueError
        If a radius is not > 0.
    """
    r1 = validate.positive("radius_1", radius_1, unit="m")
    if radius_2 is None or radius_2 == math.inf:
        return r1
    r2 = validate.positive("radius_2", radius_2, unit="m")
    return r1 * r2 / (r1 + r2)


def effective_mass(mass_1: float, mass_2: float | None = None) -> float:
    """Effective mass ``m* = m_1 m_2 / (m_1 + m_2)``; ``mass_2=None`` or ``inf`` is a wall.

    Parameters
    ----------
    mass_1 : float
        kg (> 0).
    mass_2 : float, optional
        kg (> 0); None or ``math.inf`` for an immovable wall (``m* = m_1``).

    Returns
    -------
    float
        ``m*``, kg.

    Raises
    ------
    ValueError
        If a mass is not > 0.
    """
    m1 = validate.positive("mass_1", mass_1, unit="kg")
    if mass_2 is None or mass_2 == math.inf:
        return m1
    m2 = validate.positive("mass_2", mass_2, unit="kg")
    return m1 * m2 / (m1 + m2)


def sphere_mass(radius: float, density: float) -> float:
    """Mass of a solid sphere, ``4/3 pi R**3 rho``.

    Parameters
    ----------
    radius : float
        m (> 0).
    density : float
        kg/m3 (> 0).

    Returns
    -------
    float
        kg.

    Raises
    ------
    ValueError
        If an argument is not > 0.
    """
    r = validate.positive("radius", radius, unit="m")
    rho = validate.positive("density", density, unit="kg/m3")
    return 4.0 / 3.0 * math.pi * r**3 * rho


# --------------------------------------------------------------------------- Hertz impact


@dataclass(frozen=True)
class HertzImpact:
    """Elastic Hertz impact of two bodies at a normal approach velocity.

    Attributes
    ----------
    effective_modulus : float
        ``E*``, Pa.
    effective_radius : float
        ``R*``, m.
    effective_mass : float
        ``m*``, kg.
    impact_velocity : float
        Normal approach velocity, m/s.
    max_overlap : float
        Peak overlap ``delta_max``, m.
    contact_time : float
        Duration of the elastic contact, s.
    peak_force : float
        Peak normal force, N.
    """

    effective_modulus: float
    effective_radius: float
    effective_mass: float
    impact_velocity: float
    max_overlap: float
    contact_time: float
    peak_force: float

    def to_dict(self) -> dict[str, float]:
        """All fields as a plain dict (SI units)."""
        return asdict(self)

    def to_frame(self):
        """All fields as a one-row pandas DataFrame."""
        return _one_row_frame(self.to_dict())


def hertz_max_overlap(
    effective_modulus: float, effective_radius: float, effective_mass: float, impact_velocity: float
) -> float:
    """Peak overlap of an elastic Hertz impact.

    Energy balance ``m* v**2 / 2 = (8/15) E* sqrt(R*) delta_max**2.5`` gives
    ``delta_max = (15 m* v**2 / (16 E* sqrt(R*)))**(2/5)`` (Johnson, Contact Mechanics, 1985,
    section 11.4).

    Parameters
    ----------
    effective_modulus : float
        ``E*``, Pa (> 0).
    effective_radius : float
        ``R*``, m (> 0).
    effective_mass : float
        ``m*``, kg (> 0).
    impact_velocity : float
        Normal approach velocity, m/s (> 0).

    Returns
    -------
    float
        ``delta_max``, m.

    Raises
    ------
    ValueError
        If an argument is not > 0.
    """
    e = validate.positive("effective_modulus", effective_modulus, unit="Pa")
    r = validate.positive("effective_radius", effective_radius, unit="m")
    m = validate.positive("effective_mass", effective_mass, unit="kg")
    v = validate.positive("impact_velocity", impact_velocity, unit="m/s")
    return (15.0 * m * v**2 / (16.0 * e * math.sqrt(r))) ** 0.4


def hertz_contact_time(
    effective_modulus: float, effective_radius: float, effective_mass: float, impact_velocity: float
) -> float:
    """Duration of an elastic Hertz impact.

    ``t_c = 2 (delta_max / v) * integral_0^1 dx / sqrt(1 - x**2.5) = 2.943 delta_max / v``, which
    equals Johnson's ``2.87 (m*^2 / (R* E*^2 v))**(1/5)`` (Contact Mechanics, eq. 11.24).

    Parameters
    ----------
    effective_modulus, effective_radius, effective_mass, impact_velocity : float
        As in :func:`hertz_max_overlap`.

    Returns
    -------
    float
        Contact time, s.

    Raises
    ------
    ValueError
        If an argument is not > 0.
    """
    delta = hertz_max_overlap(effective_modulus, effective_radius, effective_mass, impact_velocity)
    return HERTZ_TIME_COEFFICIENT * delta / float(impact_velocity)


def hertz_impact(
    effective_modulus: float, effective_radius: float, effective_mass: float, impact_velocity: float
) -> HertzImpact:
    """Peak overlap, contact time and peak force of an elastic Hertz impact.

    Parameters
    ----------
    effective_modulus, effective_radius, effective_mass, impact_velocity : float
        As in :func:`hertz_max_overlap`.

    Returns
    -------
    HertzImpact

    Raises
    ------
    ValueError
        If an argument is not > 0.
    """
    delta = hertz_max_overlap(effective_modulus, effective_radius, effective_mass, impact_velocity)
    e, r = float(effective_modulus), float(effective_radius)
    return HertzImpact(
        effective_modulus=e,
        effective_radius=r,
        effective_mass=float(effective_mass),
        impact_velocity=float(impact_velocity),
        max_overlap=delta,
        contact_time=HERTZ_TIME_COEFFICIENT * delta / float(impact_velocity),
        peak_force=4.0 / 3.0 * e * math.sqrt(r) * delta**1.5,
    )


# --------------------------------------------------------------------------- Rayleigh time


def rayleigh_time(
    radius: float, density: float, shear_modulus: float, poisson_ratio: float
) -> float:
    """Rayleigh time: the time a Rayleigh surface wave takes to cross half a particle.

    ``T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766)``, the standard DEM estimate (Ning &
    Thornton; Li, Xu & Thornton, Powder Technol. 160 (2005) 219); the denominator approximates the
    root of the Rayleigh wave equation ``c_R / c_s`` within 0.3 % for 0 <= nu <= 0.5.

    Parameters
    ----------
    radius : float
        Particle radius, m (> 0).
    density : float
        Solid density, kg/m3 (> 0).
    shear_modulus : float
        Particle shear modulus ``G``, Pa (> 0).
    poisson_ratio : float
        Particle Poisson ratio, in [0, 0.5).

    Returns
    -------
    float
        ``T_R``, s.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    r = validate.positive("radius", radius, unit="m")
    rho = validate.positive("density", density, unit="kg/m3")
    g = validate.positive("shear_modulus", shear_modulus, unit="Pa")
    nu = validate.poisson_ratio("poisson_ratio", poisson_ratio)
    return math.pi * r * math.sqrt(rho / g) / (0.1631 * nu + 0.8766)


def rayleigh_time_step(
    radius: float,
    density: float,
    shear_modulus: float,
    poisson_ratio: float,
    *,
    fraction: float | None = None,
) -> float:
    """Time step equal to ``fraction`` of the Rayleigh time.

    Parameters
    ----------
    radius, density, shear_modulus, poisson_ratio : float
        As in :func:`rayleigh_time`; pass the smallest, softest, lightest particle of the system.
    fraction : float, optional
        Fraction of the Rayleigh time, in (0, ``config.DT_RAYLEIGH_FRACTION_MAX``]; 0.1-0.3 is
        standard. Fidelity presets choose it; None takes the engine default
        ``config.DT_RAYLEIGH_FRACTION``.

    Returns
    -------
    float
        Time step, s.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    f = config.DT_RAYLEIGH_FRACTION if fraction is None else float(fraction)
    limit = config.DT_RAYLEIGH_FRACTION_MAX
    if not math.isfinite(f) or not 0.0 < f <= limit:
        raise ValueError(
            f"fraction must be in (0, {limit:g}] of the Rayleigh time "
            f"(0.1-0.3 is standard), got {fraction!r}"
        )
    return f * rayleigh_time(radius, density, shear_modulus, poisson_ratio)


# --------------------------------------------------------------------------- stiffness reduction


@dataclass(frozen=True)
class StiffnessReduction:
    """Young's modulus that gives a target peak overlap in a Hertz impact.

    Attributes
    ----------
    youngs_modulus : float
        Particle Young's modulus giving the target overlap, Pa.
    shear_modulus : float
        The corresponding shear modulus, Pa.
    poisson_ratio : float
        Particle Poisson ratio used.
    target_overlap_ratio : float
        Peak overlap / particle radius aimed at.
    max_overlap : float
        Peak overlap at that modulus (Hertz), m.
    impact_velocity : float
        Characteristic normal impact velocity, m/s.
    partner : str
        ``"particle"`` (two identical particles) or ``"wall"``.
    meets_lommen_modulus : bool
        Whether the shear modulus is at or above the ``1e8`` Pa of Lommen et al. (2014).
    """

    youngs_modulus: float
    shear_modulus: float
    poisson_ratio: float
    target_overlap_ratio: float
    max_overlap: float
    impact_velocity: float
    partner: str
    meets_lommen_modulus: bool

    def to_dict(self) -> dict[str, object]:
        """All fields as a plain dict (SI units)."""
        return asdict(self)

    def to_frame(self):
        """All fields as a one-row pandas DataFrame."""
        return _one_row_frame(self.to_dict())


def reduced_youngs_modulus(
    radius: float,
    density: float,
    poisson_ratio: float,
    impact_velocity: float,
    *,
    target_overlap_ratio: float = LOMMEN_MAX_OVERLAP_RATIO,
    partner: Literal["particle", "wall"] = "particle",
    wall_youngs_modulus: float = math.inf,
    wall_poisson_ratio: float = 0.3,
) -> StiffnessReduction:
    """Particle Young's modulus whose Hertz peak overlap is ``target_overlap_ratio * radius``.

    Inverts :func:`hertz_max_overlap`: ``E* = 15 m* v**2 / (16 sqrt(R*) delta**2.5)`` with
    ``delta = target_overlap_ratio * radius``. For ``partner="particle"`` two identical spheres
    collide at relative velocity ``v`` (``R* = R/2``, ``m* = m/2``, ``E = 2 (1 - nu**2) E*``); for
    ``partner="wall"`` the sphere hits a flat immovable wall (``R* = R``, ``m* = m``) of the given
    modulus. Lommen et al. (2014, via seed 004) found overlaps at or below 0.3 % (shear modulus
    above about ``1e8`` Pa) leave bulk resistance unchanged; the result says whether the modulus
    meets that.

    Parameters
    ----------
    radius : float
        Particle radius, m (> 0).
    density : float
        Solid density, kg/m3 (> 0).
    poisson_ratio : float
        Particle Poisson ratio, in [0, 0.5).
    impact_velocity : float
        Characteristic normal impact velocity, m/s (> 0); e.g. the flight tip speed.
    target_overlap_ratio : float, optional
        Peak overlap / radius, in (0, 0.1]. Default 0.003 (Lommen et al.).
    partner : {"particle", "wall"}, optional
        The collision the target refers to.
    wall_youngs_modulus : float, optional
        Wall modulus for ``partner="wall"``, Pa; default rigid.
    wall_poisson_ratio : float, optional
        Wall Poisson ratio for ``partner="wall"``.

    Returns
    -------
    StiffnessReduction

    Raises
    ------
    ValueError
        If an argument is out of range, or the wall alone is too soft to reach the target.
    """
    r = validate.positive("radius", radius, unit="m")
    rho = validate.positive("density", density, unit="kg/m3")
    nu = validate.poisson_ratio("poisson_ratio", poisson_ratio)
    v = validate.positive("impact_velocity", impact_velocity, unit="m/s")
    ratio = validate.in_range("target_overlap_ratio", target_overlap_ratio, 0.0, 0.1, open_low=True)
    m = sphere_mass(r, rho)
    delta = ratio * r
    if partner == "particle":
        r_star, m_star = r / 2.0, m / 2.0
    elif partner == "wall":
        r_star, m_star = r, m
    else:
        raise ValueError(f"partner must be one of 'particle', 'wall', got {partner!r}")
    e_star = 15.0 * m_star * v**2 / (16.0 * math.sqrt(r_star) * delta**2.5)
    if partner == "particle":
        e = 2.0 * (1.0 - nu**2) * e_star
    else:
        ew = float(wall_youngs_modulus)
        if not ew > 0.0:
            raise ValueError(f"wall_youngs_modulus must be > 0 Pa, got {wall_youngs_modulus!r}")
        nuw = validate.poisson_ratio("wall_poisson_ratio", wall_poisson_ratio)
        particle_compliance = 1.0 / e_star - ((1.0 - nuw**2) / ew if math.isfinite(ew) else 0.0)
        if particle_compliance <= 0.0:
            raise ValueError(
                f"wall_youngs_modulus ({ew:g} Pa) is too soft to reach target_overlap_ratio "
                f"{ratio:g} at {v:g} m/s even with a rigid particle; raise the wall modulus "
                f"above {(1.0 - nuw**2) * e_star:g} Pa or accept a larger overlap"
            )
        e = (1.0 - nu**2) / particle_compliance
    g = e / (2.0 * (1.0 + nu))
    return StiffnessReduction(
        youngs_modulus=e,
        shear_modulus=g,
        poisson_ratio=nu,
        target_overlap_ratio=ratio,
        max_overlap=delta,
        impact_velocity=v,
        partner=partner,
        meets_lommen_modulus=bool(g >= LOMMEN_MIN_SHEAR_MODULUS),
    )


# --------------------------------------------------------------------------- coarse graining


@dataclass(frozen=True)
class CoarseGraining:
    """Multipliers that take original-particle parameters to coarse-grained ones (factor ``s``).

    Multiply each original value by the field of the same name. Derivation in the module
    docstring (Bierwisch et al. 2009 energy-density-preserving scaling, seeds 003 and 004).

    Attributes
    ----------
    scale : float
        Coarse-graining factor ``s`` (parcel radius / original radius).
    radius, adhesion_distance : float
        Lengths: ``s``.
    density, youngs_modulus, poisson_ratio, friction, rolling_friction, restitution : float
        Kept: 1.
    velocity : float
        Kept: 1.
    surface_energy : float
        JKR surface energy: ``s``.
    adhesion_fraction : float
        Constant-adhesion force fraction (seed 003 eq. 11): ``1/s``.
    mass : float
        ``s**3``.
    force : float
        Contact and cohesive forces: ``s**2`` (stresses kept).
    time : float
        Contact time and Rayleigh time: ``s``.
    particles_per_parcel : float
        Original particles one parcel stands for: ``s**3`` (seed 004 section 2.2).
    """

    scale: float
    radius: float
    adhesion_distance: float
    density: float
    youngs_modulus: float
    poisson_ratio: float
    friction: float
    rolling_friction: float
    restitution: float
    velocity: float
    surface_energy: float
    adhesion_fraction: float
    mass: float
    force: float
    time: float
    particles_per_parcel: float

    def to_dict(self) -> dict[str, float]:
        """All multipliers as a plain dict."""
        return asdict(self)

    def to_frame(self):
        """All multipliers as a one-row pandas DataFrame."""
        return _one_row_frame(self.to_dict())


def coarse_graining(scale: float) -> CoarseGraining:
    """Multipliers of the energy-density-preserving coarse graining by factor ``scale``.

    Parameters
    ----------
    scale : float
        Coarse-graining factor ``s`` (> 0; ``s < 1`` refines). ``s = 1`` is the identity.

    Returns
    -------
    CoarseGraining

    Raises
    ------
    ValueError
        If ``scale`` is not a finite number > 0.
    """
    s = validate.positive("scale", scale)
    return CoarseGraining(
        scale=s,
        radius=s,
        adhesion_distance=s,
        density=1.0,
        youngs_modulus=1.0,
        poisson_ratio=1.0,
        friction=1.0,
        rolling_friction=1.0,
        restitution=1.0,
        velocity=1.0,
        surface_energy=s,
        adhesion_fraction=1.0 / s,
        mass=s**3,
        force=s**2,
        time=s,
        particles_per_parcel=s**3,
    )


def jkr_pull_off_force(surface_energy: float, effective_radius: float) -> float:
    """JKR pull-off force ``1.5 pi gamma R*`` (Johnson, Kendall & Roberts 1971).

    Parameters
    ----------
    surface_energy : float
        ``gamma``, J/m2 (>= 0) -- the value the engine's ``Interaction.surface_energy`` takes.
    effective_radius : float
        ``R*``, m (> 0).

    Returns
    -------
    float
        Pull-off force, N.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    gamma = validate.non_negative("surface_energy", surface_energy, unit="J/m2")
    r = validate.positive("effective_radius", effective_radius, unit="m")
    return 1.5 * math.pi * gamma * r


def constant_adhesion_force(
    adhesion_fraction: float, mass_1: float, mass_2: float | None = None, *, gravity: float = 9.81
) -> float:
    """Constant adhesive force of seed 003 eq. 11, ``f_adh g min(m_1, m_2)``.

    Parameters
    ----------
    adhesion_fraction : float
        ``f_adh`` (>= 0), dimensionless.
    mass_1 : float
        kg (> 0).
    mass_2 : float, optional
        kg (> 0); None for a wall (the particle's own mass is used).
    gravity : float, optional
        Magnitude of gravitational acceleration, m/s2 (> 0).

    Returns
    -------
    float
        Adhesive force while the gap is below the adhesion distance, N.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    f = validate.non_negative("adhesion_fraction", adhesion_fraction)
    m1 = validate.positive("mass_1", mass_1, unit="kg")
    m = m1 if mass_2 is None else min(m1, validate.positive("mass_2", mass_2, unit="kg"))
    return f * validate.positive("gravity", gravity, unit="m/s2") * m


def coarse_grain_scale(original_radius: float, target_radius: float) -> float:
    """Coarse-graining factor that takes ``original_radius`` to ``target_radius``.

    Parameters
    ----------
    original_radius, target_radius : float
        m (> 0).

    Returns
    -------
    float
        ``target_radius / original_radius``.

    Raises
    ------
    ValueError
        If a radius is not > 0.
    """
    target = validate.positive("target_radius", target_radius, unit="m")
    return target / validate.positive("original_radius", original_radius, unit="m")

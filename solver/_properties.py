"""Materials, pair interactions, the mixing rule and the per-pair parameter table of the kernels."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

import screwdoe._validation as validate

from . import config

ROLLING_MODELS = ("constant-torque", "epsd")
COHESION_MODELS = (None, "jkr", "adhesion")

#: Per material pair parameters as the kernels read them (named fields, SI units).
PAIR_DTYPE = np.dtype(
    [
        ("e_star", np.float64),  # effective Young's modulus E*, Pa
        ("g_star", np.float64),  # effective shear modulus G*, Pa (Mindlin)
        ("beta", np.float64),  # ln e / sqrt(ln^2 e + pi^2), <= 0
        ("mu", np.float64),  # sliding friction coefficient
        ("mu_roll", np.float64),  # rolling friction coefficient
        ("k_roll", np.float64),  # EPSD rolling stiffness, N m/rad; < 0: Ai et al. default
        ("c_roll", np.float64),  # EPSD rolling damping, N m s/rad; < 0: from eta_roll
        ("eta_roll", np.float64),  # EPSD rolling damping ratio
        ("w_adh", np.float64),  # JKR work of adhesion, J/m2
        ("f_adh", np.float64),  # constant adhesion: fraction of g * min(m_i, m_j)
        ("d_adh", np.float64),  # constant adhesion: range of the adhesion (gap), m
        ("track_dissipation", np.float64),  # 1: the law also counts the energy dissipated
    ]
)


@dataclass(frozen=True)
class Material:
    """A solid material of particles or walls.

    Parameters
    ----------
    name : str
        Unique name used by the interaction table, ``add_particles`` and ``add_plane``.
    density : float
        Solid density, kg/m3 (> 0).
    youngs_modulus : float
        Young's modulus E, Pa (> 0). A rigid wall is a very large value (e.g. 1e30).
    poisson_ratio : float
        Poisson's ratio, in [0, 0.5) (``screwdoe._validation.poisson_ratio``).

    Raises
    ------
    ValueError
        A non-positive density or modulus, a Poisson's ratio outside [0, 0.5) or an empty name.
    """

    name: str
    density: float
    youngs_modulus: float
    poisson_ratio: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Material.name must be a non-empty string, got {self.name!r}")
        validate.positive(f"Material {self.name!r}.density", self.density)
        validate.positive(f"Material {self.name!r}.youngs_modulus", self.youngs_modulus)
        validate.poisson_ratio(f"Material {self.name!r}.poisson_ratio", self.poisson_ratio)

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True)
class Interaction:
    """Contact parameters of one material pair.

    Parameters
    ----------
    restitution : float
        Normal coefficient of restitution e, in (0, 1]. Sets the Tsuji/EDEM viscous damping.
    friction : float
        Coulomb sliding friction coefficient mu (>= 0).
    rolling_friction : float
        Rolling friction coefficient mu_r (>= 0): the rolling torque is capped at
        mu_r R* |F_n| (both rolling models).
    rolling_stiffness : float or None
        EPSD only: rolling spring stiffness, N m/rad. None: Ai et al. (2011),
        k_r = 2.25 mu_r^2 R*^2 S_n with S_n = 2 E* sqrt(R* delta) the current normal stiffness.
    rolling_damping : float or None
        EPSD only: rolling dashpot, N m s/rad. None: 2 eta_r sqrt(I_r k_r) with
        eta_r = ``rolling_damping_ratio``.
    rolling_damping_ratio : float
        EPSD only: damping ratio eta_r used when ``rolling_damping`` is None.
    surface_energy : float
        JKR only: work of adhesion w, J/m2 (pull-off force 1.5 pi w R*).
    adhesion_fraction : float
        Constant adhesion only: the attraction is ``adhesion_fraction * g * min(m_i, m_j)``.
    adhesion_distance : float
        Constant adhesion only: the attraction acts while the gap is below this distance, m.

    Raises
    ------
    ValueError
        Any value outside its range.
    """

    restitution: float
    friction: float
    rolling_friction: float = 0.0
    rolling_stiffness: float | None = None
    rolling_damping: float | None = None
    rolling_damping_ratio: float = config.EPSD_DAMPING_RATIO
    surface_energy: float = 0.0
    adhesion_fraction: float = 0.0
    adhesion_distance: float = 0.0

    def __post_init__(self):
        validate.restitution("Interaction.restitution", self.restitution)
        validate.non_negative("Interaction.friction", self.friction)
        validate.non_negative("Interaction.rolling_friction", self.rolling_friction)
        if self.rolling_stiffness is not None:
            validate.positive("Interaction.rolling_stiffness", self.rolling_stiffness)
        if self.rolling_damping is not None:
            validate.non_negative("Interaction.rolling_damping", self.rolling_damping)
        validate.non_negative("Interaction.rolling_damping_ratio", self.rolling_damping_ratio)
        validate.non_negative("Interaction.surface_energy", self.surface_energy)
        validate.non_negative("Interaction.adhesion_fraction", self.adhesion_fraction)
        validate.non_negative("Interaction.adhesion_distance", self.adhesion_distance)

    def to_dict(self) -> dict:
        """All fields as a plain dict."""
        return asdict(self)


def mixed_interaction(a: Interaction, b: Interaction) -> Interaction:
    """The mixing rule for a missing unlike pair (i, j) from the like pairs (i, i) and (j, j).

    Every field is the geometric mean of the two like-pair values (so a zero on either side,
    e.g. no cohesion, gives zero); an unset EPSD stiffness or damping stays unset (derived per
    contact).
    """

    def gm(x, y):
        return math.sqrt(float(x) * float(y))

    def gm_opt(x, y):
        return None if x is None or y is None else gm(x, y)

    return Interaction(
        restitution=gm(a.restitution, b.restitution),
        friction=gm(a.friction, b.friction),
        rolling_friction=gm(a.rolling_friction, b.rolling_friction),
        rolling_stiffness=gm_opt(a.rolling_stiffness, b.rolling_stiffness),
        rolling_damping=gm_opt(a.rolling_damping, b.rolling_damping),
        rolling_damping_ratio=gm(a.rolling_damping_ratio, b.rolling_damping_ratio),
        surface_energy=gm(a.surface_energy, b.surface_energy),
        adhesion_fraction=gm(a.adhesion_fraction, b.adhesion_fraction),
        adhesion_distance=gm(a.adhesion_distance, b.adhesion_distance),
    )


def resolve_interaction(table: dict, a: str, b: str) -> Interaction:
    """The interaction of materials ``a`` and ``b`` from ``table`` (keys in either order).

    Raises
    ------
    ValueError
        The pair is neither in the table nor resolvable by the mixing rule (a like pair missing).
    """
    for key in ((a, b), (b, a)):
        if key in table:
            return table[key]
    if a != b and (a, a) in table and (b, b) in table:
        return mixed_interaction(table[(a, a)], table[(b, b)])
    if a == b:
        raise ValueError(f"interactions must contain the pair ({a!r}, {a!r}), it is missing")
    raise ValueError(
        f"interactions must contain the pair ({a!r}, {b!r}) or both like pairs "
        f"({a!r}, {a!r}) and ({b!r}, {b!r}) for the mixing rule; got neither"
    )


def effective_moduli(ma: Material, mb: Material) -> tuple[float, float]:
    """(E*, G*) of a contact: 1/E* = sum (1 - nu^2)/E, 1/G* = sum (2 - nu)/G."""
    inv_e = (1 - ma.poisson_ratio**2) / ma.youngs_modulus + (
        1 - mb.poisson_ratio**2
    ) / mb.youngs_modulus
    inv_g = (2 - ma.poisson_ratio) / ma.shear_modulus + (2 - mb.poisson_ratio) / mb.shear_modulus
    return 1.0 / inv_e, 1.0 / inv_g


def damping_beta(restitution: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) of the Tsuji/EDEM damping (0 for e = 1)."""
    le = math.log(restitution)
    return le / math.sqrt(le * le + math.pi**2)


def pair_record(ma: Material, mb: Material, inter: Interaction) -> np.void:
    """One PAIR_DTYPE record for the pair (ma, mb) with interaction ``inter``."""
    rec = np.zeros((), dtype=PAIR_DTYPE)
    e_star, g_star = effective_moduli(ma, mb)
    rec["e_star"] = e_star
    rec["g_star"] = g_star
    rec["beta"] = damping_beta(inter.restitution)
    rec["mu"] = inter.friction
    rec["mu_roll"] = inter.rolling_friction
    rec["k_roll"] = -1.0 if inter.rolling_stiffness is None else inter.rolling_stiffness
    rec["c_roll"] = -1.0 if inter.rolling_damping is None else inter.rolling_damping
    rec["eta_roll"] = inter.rolling_damping_ratio
    rec["w_adh"] = inter.surface_energy
    rec["f_adh"] = inter.adhesion_fraction
    rec["d_adh"] = inter.adhesion_distance
    return rec


def check_interaction_for_models(
    pair: tuple[str, str], inter: Interaction, rolling_model: str, cohesion_model: str | None
) -> None:
    """Refuse parameters the chosen law would silently ignore (checked once, at build time)."""
    name = f"interactions[{pair!r}]"
    if cohesion_model != "jkr" and inter.surface_energy > 0:
        raise ValueError(
            f"{name}.surface_energy needs cohesion_model='jkr', "
            f"got cohesion_model={cohesion_model!r}"
        )
    if cohesion_model != "adhesion" and (
        inter.adhesion_fraction > 0 or inter.adhesion_distance > 0
    ):
        raise ValueError(
            f"{name}.adhesion_fraction/adhesion_distance need cohesion_model='adhesion', "
            f"got cohesion_model={cohesion_model!r}"
        )
    if (
        cohesion_model == "adhesion"
        and inter.adhesion_fraction > 0
        and inter.adhesion_distance <= 0
    ):
        raise ValueError(
            f"{name}.adhesion_distance must be > 0 when adhesion_fraction > 0, "
            f"got {inter.adhesion_distance!r}"
        )
    if rolling_model != "epsd" and (
        inter.rolling_stiffness is not None or inter.rolling_damping is not None
    ):
        raise ValueError(
            f"{name}.rolling_stiffness/rolling_damping need rolling_model='epsd', "
            f"got rolling_model={rolling_model!r}"
        )


def rayleigh_time(material: Material, radius: float) -> float:
    """Rayleigh wave time pi R sqrt(rho/G) / (0.1631 nu + 0.8766), s."""
    nu = material.poisson_ratio
    return (
        math.pi
        * radius
        * math.sqrt(material.density / material.shear_modulus)
        / (0.1631 * nu + 0.8766)
    )

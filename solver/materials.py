"""Bulk-material model and the catalogue of the seed papers' materials, for the engine.

``materials.get(name)`` returns a :class:`BulkMaterial`: the particle phase(s), the contact
coefficients of every particle-particle and particle-wall pair, the wall (steel, with Archard
wear defaults), the cohesion model and the reference bulk properties. The catalogue is data: one
TOML file per material in ``solver/catalogue/`` (listed by its ``index.toml``), each value
commented with the seed table it comes from or the reason it was chosen, and the works cited as
``references``; :func:`names` lists them. ``material.replace(...)`` makes variants for
sensitivity studies, ``material.scaled(s)`` coarse-grains it by the energy-density-preserving
rules of :mod:`screwdoe.solver._scaling`, and ``material.to_engine(scale)`` builds the engine's
``screwdoe.solver.Material`` / ``screwdoe.solver.Interaction`` objects.

Radii are those of the seed's DEM particles (already coarse-grained where the seed did so);
``scale`` is a further factor on top of them.
"""

from __future__ import annotations

import dataclasses
import functools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import screwdoe._validation as validate
from screwdoe.geometry import PROGRESS_RESISTANCE_CLASSES
from screwdoe.solver import _scaling

CohesionModel = Literal["jkr", "adhesion"]
RollingModel = Literal["constant-torque", "epsd"]
_COHESION_MODELS = (None, "jkr", "adhesion")
_ROLLING_MODELS = ("constant-torque", "epsd")

# Steel defaults for walls whose seed gives no value.
# Structural steel: E = 210 GPa, nu = 0.3 (EN 1993-1-1 section 3.2.6), density 7850 kg/m3
# (EN 1991-1-1 Table A.4).
STEEL_YOUNGS_MODULUS = 2.1e11
STEEL_POISSON_RATIO = 0.3
STEEL_DENSITY = 7850.0
# Archard wear of mild steel: dimensionless wear coefficient k = 7e-3 and hardness
# 186 kgf/mm2 = 1.824e9 Pa, the mild-steel-on-mild-steel entry of Archard & Hirst (1956),
# Proc. R. Soc. A 236, 397 (the classic table of Archard wear coefficients). Seeds 003 and 004
# used Rocky's default, uncalibrated, and do not state it; calibrate k for quantitative wear.
STEEL_ARCHARD_WEAR_COEFFICIENT = 7.0e-3
STEEL_HARDNESS = 186.0 * 9.80665e6

# Constant-adhesion distance used when adhesion is switched on for a material that has none
# (replace(adhesion_fraction=...) on a non-adhesive material), as a fraction of the smallest
# DEM radius. The same ratio is the fine-powder default (an assumption, see fine_powder()).
DEFAULT_ADHESION_DISTANCE_RATIO = 0.05

# Progress resistance coefficient lambda (DIN 15262 drive power, geometry.din15262_power) of a
# material the method's tables do not class: their heaviest class, 4.0 (cement, gypsum, clay,
# foundry sand, ash, lime), the conservative side of a sizing method (more drive power).
DEFAULT_PROGRESS_RESISTANCE = PROGRESS_RESISTANCE_CLASSES["abrasive"]

OVERRIDES = (
    "particle_radius",
    "friction",
    "wall_friction",
    "restitution",
    "wall_restitution",
    "rolling_friction",
    "wall_rolling_friction",
    "surface_energy",
    "adhesion_fraction",
    "density",
)


# --------------------------------------------------------------------------- building blocks


@dataclass(frozen=True)
class Phase:
    """One particle phase (species) of a bulk material.

    Attributes
    ----------
    name : str
        Phase name; also the engine material name.
    radius : float
        DEM particle radius at ``scale = 1``, m.
    density : float
        Solid (particle) density, kg/m3.
    youngs_modulus : float
        Particle Young's modulus, Pa.
    poisson_ratio : float
        Particle Poisson ratio, in [0, 0.5).
    count_fraction : float
        Fraction of the particles (by number) in this phase, in (0, 1].
    bulk_density : float or None
        Measured bulk density of this phase alone, kg/m3, where the seed gives it.
    """

    name: str
    radius: float
    density: float
    youngs_modulus: float
    poisson_ratio: float
    count_fraction: float = 1.0
    bulk_density: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"phase name must be a non-empty string, got {self.name!r}")
        validate.positive(f"{self.name} radius", self.radius, unit="m")
        validate.positive(f"{self.name} density", self.density, unit="kg/m3")
        validate.positive(f"{self.name} youngs_modulus", self.youngs_modulus, unit="Pa")
        validate.poisson_ratio(f"{self.name} poisson_ratio", self.poisson_ratio)
        validate.in_range(
            f"{self.name} count_fraction", self.count_fraction, 0.0, 1.0, open_low=True
        )
        if self.bulk_density is not None:
            validate.positive(f"{self.name} bulk_density", self.bulk_density, unit="kg/m3")

    @property
    def diameter(self) -> float:
        """DEM particle diameter, m."""
        return 2.0 * self.radius

    @property
    def shear_modulus(self) -> float:
        """Particle shear modulus ``E / (2 (1 + nu))``, Pa."""
        return _scaling.shear_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def particle_mass(self) -> float:
        """Mass of one DEM particle, kg."""
        return _scaling.sphere_mass(self.radius, self.density)

    def rayleigh_time(self) -> float:
        """Rayleigh time of this phase's particles, s (:func:`solver._scaling.rayleigh_time`)."""
        return _scaling.rayleigh_time(
            self.radius, self.density, self.shear_modulus, self.poisson_ratio
        )


@dataclass(frozen=True)
class Contact:
    """Contact coefficients of one pair (two phases, or a phase and the wall).

    Attributes
    ----------
    first, second : str
        Names of the two partners (phase names, or the wall's name as ``second``).
    restitution : float
        Coefficient of restitution, in (0, 1].
    friction : float
        Coefficient of static (sliding) friction, >= 0.
    rolling_friction : float
        Coefficient of rolling friction, >= 0 (dimensionless; torque = mu_r R F_n).
    surface_energy : float
        JKR surface energy, J/m2 (the engine's ``Interaction.surface_energy``), >= 0.
    adhesion_fraction : float
        Constant-adhesion force as a fraction of ``g min(m_i, m_j)`` (seed 003 eq. 11), >= 0.
    adhesion_distance : float
        Gap below which the constant adhesion acts, m, >= 0.
    """

    first: str
    second: str
    restitution: float
    friction: float
    rolling_friction: float
    surface_energy: float = 0.0
    adhesion_fraction: float = 0.0
    adhesion_distance: float = 0.0

    def __post_init__(self) -> None:
        label = f"{self.first}-{self.second}"
        validate.restitution(f"{label} restitution", self.restitution)
        validate.non_negative(f"{label} friction", self.friction)
        validate.non_negative(f"{label} rolling_friction", self.rolling_friction)
        validate.non_negative(f"{label} surface_energy", self.surface_energy, unit="J/m2")
        validate.non_negative(f"{label} adhesion_fraction", self.adhesion_fraction)
        validate.non_negative(f"{label} adhesion_distance", self.adhesion_distance, unit="m")

    @property
    def key(self) -> tuple[str, str]:
        """The pair as ``(first, second)``."""
        return (self.first, self.second)

    def coefficients(self) -> dict[str, float]:
        """The six coefficients as a dict (the engine's ``Interaction`` keyword names)."""
        return {
            "restitution": self.restitution,
            "friction": self.friction,
            "rolling_friction": self.rolling_friction,
            "surface_energy": self.surface_energy,
            "adhesion_fraction": self.adhesion_fraction,
            "adhesion_distance": self.adhesion_distance,
        }


@dataclass(frozen=True)
class WallMaterial:
    """The conveyor's wall material (screw, shaft, housing).

    Attributes
    ----------
    name : str
        Engine material name.
    density : float
        kg/m3.
    youngs_modulus : float
        Pa.
    poisson_ratio : float
        In [0, 0.5).
    archard_wear_coefficient : float
        Dimensionless Archard ``k`` in ``V = k W / H`` (seed 003 eq. 12; W = tangential work).
    hardness : float
        Wall hardness ``H``, Pa.
    source : str
        Where the values come from.
    """

    name: str = "steel"
    density: float = STEEL_DENSITY
    youngs_modulus: float = STEEL_YOUNGS_MODULUS
    poisson_ratio: float = STEEL_POISSON_RATIO
    archard_wear_coefficient: float = STEEL_ARCHARD_WEAR_COEFFICIENT
    hardness: float = STEEL_HARDNESS
    source: str = (
        "structural steel defaults: E 210 GPa, nu 0.3 (EN 1993-1-1 3.2.6), 7850 kg/m3 "
        "(EN 1991-1-1 Table A.4); Archard k 7e-3, H 1.824e9 Pa (Archard & Hirst 1956, mild steel)"
    )

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"wall name must be a non-empty string, got {self.name!r}")
        validate.positive("wall density", self.density, unit="kg/m3")
        validate.positive("wall youngs_modulus", self.youngs_modulus, unit="Pa")
        validate.poisson_ratio("wall poisson_ratio", self.poisson_ratio)
        validate.positive("wall archard_wear_coefficient", self.archard_wear_coefficient)
        validate.positive("wall hardness", self.hardness, unit="Pa")

    @property
    def shear_modulus(self) -> float:
        """Wall shear modulus, Pa."""
        return _scaling.shear_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def wear_coefficient_per_hardness(self) -> float:
        """``k / H``, m3/J: worn volume per joule of tangential work."""
        return self.archard_wear_coefficient / self.hardness


@dataclass(frozen=True)
class EngineMaterials:
    """What :meth:`BulkMaterial.to_engine` builds for the engine.

    Attributes
    ----------
    materials : list of screwdoe.solver.Material
        One per phase, then the wall.
    interactions : dict
        ``(name_a, name_b) -> solver.Interaction`` for every particle-particle pair and every
        particle-wall pair.
    phase_names : tuple of str
        Phase (particle material) names, in order.
    wall_name : str
        The wall material name.
    radii : dict
        Phase name -> particle radius after scaling, m.
    count_fractions : dict
        Phase name -> fraction by number.
    cohesion_model : {None, "jkr", "adhesion"}
        For ``screwdoe.solver.Simulation(cohesion_model=...)``.
    rolling_model : {"constant-torque", "epsd"}
        For ``screwdoe.solver.Simulation(rolling_model=...)``.
    scale : float
        Coarse-graining factor applied on top of the material's DEM radii.
    material : BulkMaterial
        The scaled material the objects were built from (all numbers, for records).
    """

    materials: list
    interactions: dict
    phase_names: tuple[str, ...]
    wall_name: str
    radii: dict[str, float]
    count_fractions: dict[str, float]
    cohesion_model: str | None
    rolling_model: str
    scale: float
    material: BulkMaterial

    def to_dict(self) -> dict[str, Any]:
        """The resolved parameters as plain data (for result records)."""
        return {
            "scale": self.scale,
            "phase_names": list(self.phase_names),
            "wall_name": self.wall_name,
            "radii": dict(self.radii),
            "count_fractions": dict(self.count_fractions),
            "cohesion_model": self.cohesion_model,
            "rolling_model": self.rolling_model,
            "material": self.material.to_dict(),
        }


@dataclass(frozen=True)
class Reference:
    """One source of a catalogue material's values.

    Attributes
    ----------
    label : str
        Short name the ``source`` and ``notes`` strings use, e.g. ``"seed 002"``.
    citation : str
        Authors, title and where it was published, as far as known (the seed file for a seed).
    gives : str
        Which values come from it.
    """

    label: str
    citation: str
    gives: str


# --------------------------------------------------------------------------- the bulk material


@dataclass(frozen=True)
class BulkMaterial:
    """A conveyed bulk material: particle phases, pair contacts, wall, cohesion, references.

    Build one with :func:`get` (or :func:`concrete`); derive variants with :meth:`replace`
    (sensitivity overrides) and :meth:`scaled` (coarse graining).

    Attributes
    ----------
    name : str
        Library name, e.g. ``"limestone-powder"``.
    phases : tuple of Phase
        The particle phases; count fractions sum to 1.
    contacts : tuple of Contact
        One per unordered phase pair and one per phase-wall pair.
    wall : WallMaterial
        The wall material.
    cohesion_model : {None, "jkr", "adhesion"}
        Cohesion law the contacts' cohesion coefficients belong to.
    rolling_model : {"constant-torque", "epsd"}
        Rolling-resistance law (EDEM type A / Rocky type C).
    bulk_density : float or None
        Measured bulk density of the material, kg/m3 (reference checks), where the seed gives it.
    angle_of_repose_deg : float or None
        Measured angle of repose, degrees, where the seed gives it.
    progress_resistance : float
        DIN 15262 progress resistance coefficient lambda, dimensionless, > 0: the material's
        class in ``geometry.PROGRESS_RESISTANCE_CLASSES`` (1.2 free-flowing to 4.0 abrasive),
        for the standard's power estimate beside the DEM power (default
        ``DEFAULT_PROGRESS_RESISTANCE`` = 4.0, the heaviest class, for unclassed materials).
    coarse_graining : float or None
        Factor between the real particles and these DEM particles (None: not a defined factor).
    source : str
        Seed and table every number comes from.
    notes : str
        Defaults chosen where the seed is silent, and other caveats.
    references : tuple of Reference
        The works ``source`` and ``notes`` cite.
    variant : str
        What distinguishes this instance from the library entry (overrides, batch time, scale).
    """

    name: str
    phases: tuple[Phase, ...]
    contacts: tuple[Contact, ...]
    wall: WallMaterial = field(default_factory=WallMaterial)
    cohesion_model: CohesionModel | None = None
    rolling_model: RollingModel = "constant-torque"
    bulk_density: float | None = None
    angle_of_repose_deg: float | None = None
    progress_resistance: float = DEFAULT_PROGRESS_RESISTANCE
    coarse_graining: float | None = None
    source: str = ""
    notes: str = ""
    references: tuple[Reference, ...] = ()
    variant: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "phases", tuple(self.phases))
        object.__setattr__(self, "contacts", tuple(self.contacts))
        object.__setattr__(self, "references", tuple(self.references))
        if not self.phases:
            raise ValueError(f"{self.name}: phases must hold at least one Phase, got none")
        names = [p.name for p in self.phases]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: phase names must be unique, got {names}")
        if self.wall.name in names:
            raise ValueError(
                f"{self.name}: wall name must differ from the phase names, got {self.wall.name!r}"
            )
        total = sum(p.count_fraction for p in self.phases)
        if abs(total - 1.0) > 1e-9:
            raise ValueError(f"{self.name}: phase count fractions must sum to 1, got {total!r}")
        required = {frozenset((a, b)) for i, a in enumerate(names) for b in names[i:]}
        required |= {frozenset((a, self.wall.name)) for a in names}
        seen: set[frozenset[str]] = set()
        for contact in self.contacts:
            pair = frozenset(contact.key)
            if pair not in required:
                raise ValueError(f"{self.name}: contact {contact.key} names an unknown partner")
            if pair in seen:
                raise ValueError(f"{self.name}: contact {contact.key} is given twice")
            seen.add(pair)
        missing = sorted("-".join(sorted(p)) for p in required - seen)
        if missing:
            raise ValueError(f"{self.name}: contacts missing for pairs {missing}")
        if self.cohesion_model not in _COHESION_MODELS:
            raise ValueError(
                "cohesion_model must be one of None, 'jkr', 'adhesion', "
                f"got {self.cohesion_model!r}"
            )
        if self.rolling_model not in _ROLLING_MODELS:
            raise ValueError(
                "rolling_model must be one of 'constant-torque', 'epsd', "
                f"got {self.rolling_model!r}"
            )
        jkr = any(c.surface_energy > 0.0 for c in self.contacts)
        adh = any(c.adhesion_fraction > 0.0 for c in self.contacts)
        if jkr and self.cohesion_model != "jkr":
            raise ValueError(
                f"{self.name}: surface_energy > 0 needs cohesion_model 'jkr', "
                f"got {self.cohesion_model!r}"
            )
        if adh and self.cohesion_model != "adhesion":
            raise ValueError(
                f"{self.name}: adhesion_fraction > 0 needs cohesion_model 'adhesion', "
                f"got {self.cohesion_model!r}"
            )
        if adh:
            for c in self.contacts:
                if c.adhesion_fraction > 0.0 and c.adhesion_distance <= 0.0:
                    raise ValueError(
                        f"{c.first}-{c.second} adhesion_distance must be > 0 m when "
                        f"adhesion_fraction > 0, got {c.adhesion_distance!r}"
                    )
        if self.bulk_density is not None:
            validate.positive("bulk_density", self.bulk_density, unit="kg/m3")
        if self.angle_of_repose_deg is not None:
            validate.in_range(
                "angle_of_repose_deg",
                self.angle_of_repose_deg,
                0,
                90,
                open_low=True,
                open_high=True,
            )
        if self.coarse_graining is not None:
            validate.positive("coarse_graining", self.coarse_graining)
        validate.positive("progress_resistance", self.progress_resistance)

    # ----------------------------------------------------------------- lookups

    @property
    def phase_names(self) -> tuple[str, ...]:
        """Phase names in order."""
        return tuple(p.name for p in self.phases)

    def phase(self, name: str) -> Phase:
        """The phase called ``name``.

        Raises
        ------
        ValueError
            If there is no such phase.
        """
        for p in self.phases:
            if p.name == name:
                return p
        raise ValueError(f"phase must be one of {list(self.phase_names)}, got {name!r}")

    def contact(self, first: str, second: str) -> Contact:
        """Contact coefficients of a pair, in either order (the wall by its name).

        Raises
        ------
        ValueError
            If the pair is not part of this material.
        """
        wanted = frozenset((first, second))
        for c in self.contacts:
            if frozenset(c.key) == wanted:
                return c
        raise ValueError(
            f"pair must be two of {list(self.phase_names) + [self.wall.name]}, "
            f"got ({first!r}, {second!r})"
        )

    @property
    def particle_contacts(self) -> tuple[Contact, ...]:
        """The particle-particle contacts."""
        return tuple(c for c in self.contacts if self.wall.name not in c.key)

    @property
    def wall_contacts(self) -> tuple[Contact, ...]:
        """The particle-wall contacts."""
        return tuple(c for c in self.contacts if self.wall.name in c.key)

    @property
    def particle_radius(self) -> float:
        """DEM particle radius, m; for several phases the count-weighted mean radius."""
        return sum(p.count_fraction * p.radius for p in self.phases)

    @property
    def min_radius(self) -> float:
        """Smallest DEM particle radius, m."""
        return min(p.radius for p in self.phases)

    @property
    def max_radius(self) -> float:
        """Largest DEM particle radius, m."""
        return max(p.radius for p in self.phases)

    @property
    def mass_fractions(self) -> dict[str, float]:
        """Phase name -> fraction of the particle mass."""
        masses = {p.name: p.count_fraction * p.particle_mass for p in self.phases}
        total = sum(masses.values())
        return {k: v / total for k, v in masses.items()}

    @property
    def is_cohesive(self) -> bool:
        """Whether any contact carries JKR surface energy or constant adhesion."""
        return any(c.surface_energy > 0.0 or c.adhesion_fraction > 0.0 for c in self.contacts)

    def rayleigh_time(self) -> float:
        """Smallest Rayleigh time over the phases, s (the time-step limit)."""
        return min(p.rayleigh_time() for p in self.phases)

    def time_step(self, fraction: float | None = None) -> float:
        """Time step as ``fraction`` of the smallest Rayleigh time over the phases, s.

        Parameters
        ----------
        fraction : float, optional
            Fraction of the Rayleigh time (see :func:`screwdoe.solver._scaling.rayleigh_time_step`);
            None takes the engine default ``screwdoe.solver.config.DT_RAYLEIGH_FRACTION``.

        Returns
        -------
        float

        Raises
        ------
        ValueError
            If ``fraction`` is out of range.
        """
        return min(
            _scaling.rayleigh_time_step(
                p.radius, p.density, p.shear_modulus, p.poisson_ratio, fraction=fraction
            )
            for p in self.phases
        )

    def stiffness_for_overlap(
        self,
        impact_velocity: float,
        *,
        target_overlap_ratio: float = _scaling.LOMMEN_MAX_OVERLAP_RATIO,
        partner: Literal["particle", "wall"] = "particle",
    ) -> _scaling.StiffnessReduction:
        """Particle Young's modulus giving ``target_overlap_ratio`` at ``impact_velocity``.

        Evaluates :func:`solver._scaling.reduced_youngs_modulus` for every phase (like-phase
        impacts for ``partner="particle"``, impacts on this material's wall for
        ``partner="wall"``) and returns the most demanding (stiffest) result, so no phase
        overlaps more than the target. A preset that reduces stiffness uses
        ``min(phase modulus, result.youngs_modulus)``.

        Parameters
        ----------
        impact_velocity : float
            Characteristic normal impact velocity, m/s (> 0).
        target_overlap_ratio : float, optional
            Peak overlap / particle radius; default 0.003 (Lommen et al., seed 004).
        partner : {"particle", "wall"}, optional
            The collision the target refers to.

        Returns
        -------
        StiffnessReduction

        Raises
        ------
        ValueError
            If an argument is out of range or the wall is too soft for the target.
        """
        results = [
            _scaling.reduced_youngs_modulus(
                p.radius,
                p.density,
                p.poisson_ratio,
                impact_velocity,
                target_overlap_ratio=target_overlap_ratio,
                partner=partner,
                wall_youngs_modulus=self.wall.youngs_modulus,
                wall_poisson_ratio=self.wall.poisson_ratio,
            )
            for p in self.phases
        ]
        return max(results, key=lambda r: r.youngs_modulus)

    # ----------------------------------------------------------------- variants

    def replace(self, **overrides: Any) -> BulkMaterial:
        """A copy with some parameters overridden (sensitivity studies).

        Overrides (exactly these names; each value validated):

        ``particle_radius`` (m, > 0), ``density`` (kg/m3, > 0)
            Phase properties. A number for a single-phase material; a ``{phase: value}``
            mapping for several phases (a bare number is ambiguous there and is refused).
            Changing the radius does *not* rescale cohesion; use :meth:`scaled` for coarse
            graining.
        ``friction``, ``restitution``, ``rolling_friction``
            Particle-particle coefficients. A number sets every particle pair; a mapping
            ``{(phase_a, phase_b): value}`` sets the named pairs.
        ``wall_friction``, ``wall_restitution``, ``wall_rolling_friction``
            Particle-wall coefficients. A number sets every phase's wall contact; a mapping
            ``{phase: value}`` sets the named phases.
        ``surface_energy`` (J/m2, >= 0), ``adhesion_fraction`` (>= 0)
            Cohesion. A number sets every pair, particle-particle and particle-wall (so 0
            switches cohesion off); a mapping ``{(a, b): value}`` (``b`` may be the wall) sets the
            named pairs. Turning cohesion on selects ``cohesion_model`` "jkr" / "adhesion"
            (constant adhesion with no distance yet gets ``DEFAULT_ADHESION_DISTANCE_RATIO`` times
            the smallest radius); mixing both models is refused. When every cohesion coefficient
            is 0 the model becomes None.

        Restitution values lie in (0, 1]; friction and rolling friction are >= 0.

        Parameters
        ----------
        **overrides
            Override name -> value (see above).

        Returns
        -------
        BulkMaterial
            A new material; ``variant`` records the overrides.

        Raises
        ------
        ValueError
            On an unknown override name, a bad key, or a value out of range (the message names
            the override, the rule and the value).
        """
        unknown = [k for k in overrides if k not in OVERRIDES]
        if unknown:
            raise ValueError(
                f"override must be one of {', '.join(OVERRIDES)}, got {', '.join(unknown)}"
            )
        if not overrides:
            return self
        phases = {p.name: p for p in self.phases}
        contacts = {frozenset(c.key): c for c in self.contacts}
        wall = self.wall.name

        # Phase properties.
        for override, attr, check in (
            ("particle_radius", "radius", functools.partial(validate.positive, unit="m")),
            ("density", "density", functools.partial(validate.positive, unit="kg/m3")),
        ):
            if override not in overrides:
                continue
            values = self._per_phase(override, overrides[override], check, scalar_ok=False)
            for name, value in values.items():
                phases[name] = dataclasses.replace(phases[name], **{attr: value})

        # Particle-particle and particle-wall coefficients.
        coefficient_overrides = (
            ("friction", "friction", False, validate.non_negative),
            ("restitution", "restitution", False, validate.restitution),
            ("rolling_friction", "rolling_friction", False, validate.non_negative),
            ("wall_friction", "friction", True, validate.non_negative),
            ("wall_restitution", "restitution", True, validate.restitution),
            ("wall_rolling_friction", "rolling_friction", True, validate.non_negative),
        )
        for override, attr, at_wall, check in coefficient_overrides:
            if override not in overrides:
                continue
            if at_wall:
                per_phase = self._per_phase(override, overrides[override], check, scalar_ok=True)
                values = {frozenset((n, wall)): v for n, v in per_phase.items()}
            else:
                values = self._per_pair(override, overrides[override], check, walls=False)
            for pair, value in values.items():
                contacts[pair] = dataclasses.replace(contacts[pair], **{attr: value})

        for override in ("surface_energy", "adhesion_fraction"):
            if override not in overrides:
                continue
            unit = "J/m2" if override == "surface_energy" else ""
            values = self._per_pair(
                override,
                overrides[override],
                functools.partial(validate.non_negative, unit=unit),
                walls=True,
            )
            for pair, value in values.items():
                update: dict[str, float] = {override: value}
                if (
                    override == "adhesion_fraction"
                    and value > 0.0
                    and contacts[pair].adhesion_distance <= 0.0
                ):
                    update["adhesion_distance"] = DEFAULT_ADHESION_DISTANCE_RATIO * min(
                        p.radius for p in phases.values()
                    )
                contacts[pair] = dataclasses.replace(contacts[pair], **update)
        jkr = any(c.surface_energy > 0.0 for c in contacts.values())
        adh = any(c.adhesion_fraction > 0.0 for c in contacts.values())
        if jkr and adh:
            raise ValueError(
                "surface_energy (JKR) and adhesion_fraction (constant adhesion) cannot both be > 0 "
                f"in {self.name} (one cohesion model per material; set the other to 0 in the same "
                f"call), got surface_energy={overrides.get('surface_energy', 'unchanged')!r}, "
                f"adhesion_fraction={overrides.get('adhesion_fraction', 'unchanged')!r}"
            )
        cohesion_model = "jkr" if jkr else "adhesion" if adh else None

        described = ", ".join(f"{k}={overrides[k]!r}" for k in OVERRIDES if k in overrides)
        variant = f"{self.variant}; {described}" if self.variant else described
        return dataclasses.replace(
            self,
            phases=tuple(phases[n] for n in self.phase_names),
            contacts=tuple(contacts[frozenset(c.key)] for c in self.contacts),
            cohesion_model=cohesion_model,
            variant=variant,
        )

    def _per_phase(self, override, value, check, *, scalar_ok: bool) -> dict[str, float]:
        if isinstance(value, Mapping):
            out = {}
            for name, v in value.items():
                if name not in self.phase_names:
                    raise ValueError(
                        f"{override} keys must be phases of {self.name} "
                        f"{list(self.phase_names)}, got {name!r}"
                    )
                out[name] = check(f"{override}[{name!r}]", v)
            return out
        if len(self.phases) > 1 and not scalar_ok:
            raise ValueError(
                f"{override} for the multi-phase material {self.name} must be a mapping "
                f"{{phase: value}} over {list(self.phase_names)}, got {value!r}"
            )
        number = check(override, value)
        return {name: number for name in self.phase_names}

    def _per_pair(self, override, value, check, *, walls: bool) -> dict[frozenset, float]:
        allowed = {frozenset(c.key) for c in (self.contacts if walls else self.particle_contacts)}
        if isinstance(value, Mapping):
            out = {}
            for key, v in value.items():
                pair = frozenset(key) if isinstance(key, tuple) and len(key) == 2 else None
                if pair is None or pair not in allowed:
                    choices = sorted(
                        tuple(c.key) for c in self.contacts if frozenset(c.key) in allowed
                    )
                    raise ValueError(
                        f"{override} keys must be pairs of {self.name} {choices}, got {key!r}"
                    )
                out[pair] = check(f"{override}[{key!r}]", v)
            return out
        number = check(override, value)
        return {pair: number for pair in allowed}

    def scaled(self, scale: float, *, youngs_modulus: float | None = None) -> BulkMaterial:
        """This material coarse-grained by ``scale`` (and optionally with reduced stiffness).

        Applies :func:`screwdoe.solver._scaling.coarse_graining`: radii and adhesion distances times
        ``s``, JKR surface energies times ``s``, constant-adhesion fractions divided by ``s``;
        density, moduli, Poisson ratios, friction, rolling friction and restitution kept (Hertz
        contacts keep their overlap ratio and stresses with unchanged moduli). The wall is not
        scaled.

        Parameters
        ----------
        scale : float
            Coarse-graining factor on top of the DEM radii (> 0; 1 keeps them).
        youngs_modulus : float, optional
            If given, every phase's Young's modulus is set to this value (Pa, > 0): the reduced
            stiffness of a fidelity preset (see :func:`solver._scaling.reduced_youngs_modulus`).
            Walls keep their modulus.

        Returns
        -------
        BulkMaterial

        Raises
        ------
        ValueError
            If ``scale`` or ``youngs_modulus`` is not a finite number > 0.
        """
        factors = _scaling.coarse_graining(scale)
        s = factors.scale
        if youngs_modulus is not None:
            youngs_modulus = validate.positive("youngs_modulus", youngs_modulus, unit="Pa")
        if s == 1.0 and youngs_modulus is None:
            return self
        phases = tuple(
            dataclasses.replace(
                p,
                radius=p.radius * factors.radius,
                youngs_modulus=p.youngs_modulus if youngs_modulus is None else youngs_modulus,
            )
            for p in self.phases
        )
        contacts = tuple(
            dataclasses.replace(
                c,
                surface_energy=c.surface_energy * factors.surface_energy,
                adhesion_fraction=c.adhesion_fraction * factors.adhesion_fraction,
                adhesion_distance=c.adhesion_distance * factors.adhesion_distance,
            )
            for c in self.contacts
        )
        parts = [f"scale={s:g}"] if s != 1.0 else []
        if youngs_modulus is not None:
            parts.append(f"youngs_modulus={youngs_modulus:g}")
        described = ", ".join(parts)
        return dataclasses.replace(
            self,
            phases=phases,
            contacts=contacts,
            coarse_graining=None if self.coarse_graining is None else self.coarse_graining * s,
            variant=f"{self.variant}; {described}" if self.variant else described,
        )

    def to_engine(self, scale: float = 1.0, *, youngs_modulus: float | None = None):
        """Build the engine's materials and pair interactions.

        Parameters
        ----------
        scale : float, optional
            Coarse-graining factor on top of the DEM radii (see :meth:`scaled`).
        youngs_modulus : float, optional
            Reduced particle Young's modulus, Pa (see :meth:`scaled`).

        Returns
        -------
        EngineMaterials
            ``materials`` (list of ``solver.Material``: phases then the wall), ``interactions``
            (dict ``(a, b) -> solver.Interaction`` for every particle pair and particle-wall
            pair), the scaled radii, the cohesion and rolling models to pass to
            ``screwdoe.solver.Simulation``.

        Raises
        ------
        ValueError
            If ``scale`` or ``youngs_modulus`` is invalid.
        ImportError
            If the engine (``solver.Material``, ``solver.Interaction``) is not available.
        """
        scaled = self.scaled(scale, youngs_modulus=youngs_modulus)
        from screwdoe.solver import Interaction, Material  # lazy: solver imports this module

        materials = [
            Material(
                p.name,
                density=p.density,
                youngs_modulus=p.youngs_modulus,
                poisson_ratio=p.poisson_ratio,
            )
            for p in scaled.phases
        ]
        w = scaled.wall
        materials.append(
            Material(
                w.name,
                density=w.density,
                youngs_modulus=w.youngs_modulus,
                poisson_ratio=w.poisson_ratio,
            )
        )
        interactions = {}
        for c in scaled.contacts:
            coefficients = c.coefficients()
            if scaled.cohesion_model != "adhesion":
                # A distance kept from a switched-off adhesion model means nothing to the other
                # laws (and the engine refuses it).
                coefficients["adhesion_distance"] = 0.0
            interactions[c.key] = Interaction(**coefficients)
        return EngineMaterials(
            materials=materials,
            interactions=interactions,
            phase_names=scaled.phase_names,
            wall_name=w.name,
            radii={p.name: p.radius for p in scaled.phases},
            count_fractions={p.name: p.count_fraction for p in scaled.phases},
            cohesion_model=scaled.cohesion_model,
            rolling_model=scaled.rolling_model,
            scale=float(scale),
            material=scaled,
        )

    # ----------------------------------------------------------------- records

    def to_dict(self) -> dict[str, Any]:
        """Every parameter as plain data (pairs keyed ``"a/b"``), for result records."""
        return {
            "name": self.name,
            "variant": self.variant,
            "phases": [dataclasses.asdict(p) for p in self.phases],
            "contacts": {f"{c.first}/{c.second}": c.coefficients() for c in self.contacts},
            "wall": dataclasses.asdict(self.wall),
            "cohesion_model": self.cohesion_model,
            "rolling_model": self.rolling_model,
            "bulk_density": self.bulk_density,
            "angle_of_repose_deg": self.angle_of_repose_deg,
            "progress_resistance": self.progress_resistance,
            "coarse_graining": self.coarse_graining,
            "source": self.source,
            "notes": self.notes,
            "references": [dataclasses.asdict(r) for r in self.references],
        }

    def to_frame(self):
        """The pair coefficients as a pandas DataFrame, one row per contact."""
        import pandas as pd

        rows = [{"first": c.first, "second": c.second, **c.coefficients()} for c in self.contacts]
        return pd.DataFrame(rows)


def count_fractions_from_mass(
    radii: tuple[float, ...] | list[float],
    densities: tuple[float, ...] | list[float],
    mass_fractions: tuple[float, ...] | list[float],
) -> tuple[float, ...]:
    """Count fractions of phases (size classes) given as mass fractions.

    A phase's particle count is proportional to its mass fraction over its particle mass,
    ``n_i ~ w_i / (rho_i R_i**3)``; use the result as :attr:`Phase.count_fraction` to build a
    size or phase distribution specified by mass (e.g. a sieve analysis).

    Parameters
    ----------
    radii : sequence of float
        Particle radius of each class, m (> 0).
    densities : sequence of float
        Solid density of each class, kg/m3 (> 0).
    mass_fractions : sequence of float
        Mass fraction of each class (> 0); normalised to sum 1.

    Returns
    -------
    tuple of float
        Count fractions, summing to 1.

    Raises
    ------
    ValueError
        If the sequences differ in length or hold values that are not > 0.
    """
    if not (len(radii) == len(densities) == len(mass_fractions)) or not radii:
        raise ValueError(
            "radii, densities and mass_fractions must have the same non-zero length, got "
            f"{len(radii)}, {len(densities)}, {len(mass_fractions)}"
        )
    counts = [
        validate.positive(f"mass_fractions[{i}]", w)
        / (
            validate.positive(f"densities[{i}]", rho, unit="kg/m3")
            * validate.positive(f"radii[{i}]", r, unit="m") ** 3
        )
        for i, (r, rho, w) in enumerate(zip(radii, densities, mass_fractions, strict=True))
    ]
    total = sum(counts)
    return tuple(c / total for c in counts)


# --------------------------------------------------------------------------- the catalogue

# One TOML file per material (values, their sources, and the reasons for every value the seeds do
# not give), listed in order by index.toml; shipped with the package.
CATALOGUE = Path(__file__).resolve().parent / "catalogue"

_TOP_KEYS = {
    "name": True,
    "phases": True,
    "contacts": True,
    "wall": False,
    "cohesion_model": True,
    "rolling_model": True,
    "bulk_density": False,
    "angle_of_repose_deg": False,
    "progress_resistance_class": False,
    "coarse_graining": False,
    "source": True,
    "notes": False,
    "references": True,
    "batch_time": False,
    "calibration": False,  # how a calibrated material's values were found (a record, not read)
}
_PHASE_KEYS = {f.name: f.default is dataclasses.MISSING for f in dataclasses.fields(Phase)}
_CONTACT_KEYS = {"pair": True} | {
    f.name: f.default is dataclasses.MISSING
    for f in dataclasses.fields(Contact)
    if f.name not in ("first", "second")
}
_WALL_KEYS = {f.name: False for f in dataclasses.fields(WallMaterial)}
_REFERENCE_KEYS = {"label": True, "citation": True, "gives": True}
_BATCH_TIME_KEYS = {
    "reference_min": True,
    "max_min": True,
    "exponent": True,
    "basis": True,
    "source": True,
    "surface_energy": True,
}
_BATCH_TIME_ENERGY_KEYS = {"pair": True, "at_reference": True}


@dataclass(frozen=True)
class _BatchTimeCohesion:
    """JKR surface energies that grow with batch time as ``(t / reference_min)**exponent``."""

    reference_min: float
    max_min: float
    exponent: float
    basis: str
    source: str
    at_reference: tuple[tuple[tuple[str, str], float], ...]


def _fields(table: Any, keys: Mapping[str, bool], where: str) -> dict[str, Any]:
    """``table`` as a dict; refuses unknown keys and missing required ones (``keys``: required?)."""
    if not isinstance(table, Mapping):
        raise ValueError(f"{where} must be a table, got {table!r}")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise ValueError(f"{where} keys must be among {', '.join(keys)}, got {', '.join(unknown)}")
    missing = [k for k, required in keys.items() if required and k not in table]
    if missing:
        raise ValueError(f"{where} must give {', '.join(missing)}, got none")
    return dict(table)


def _pair(value: Any, where: str) -> tuple[str, str]:
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, str) for v in value)):
        raise ValueError(f"{where} pair must be two names, got {value!r}")
    return value[0], value[1]


@functools.cache
def _read(name: str) -> dict[str, Any]:
    """The parsed TOML of one catalogue material (cached; never handed out)."""
    with (CATALOGUE / f"{name}.toml").open("rb") as f:
        return tomllib.load(f)


@functools.cache
def _index() -> tuple[str, ...]:
    with (CATALOGUE / "index.toml").open("rb") as f:
        listed = tuple(tomllib.load(f)["materials"])
    files = sorted(p.stem for p in CATALOGUE.glob("*.toml") if p.stem != "index")
    if sorted(listed) != files:
        raise RuntimeError(
            f"the material catalogue {CATALOGUE} is inconsistent: index.toml lists "
            f"{sorted(listed)}, the folder holds {files}"
        )
    return listed


def _build(name: str, table: dict | None = None,
           where: str | None = None) -> tuple[BulkMaterial, _BatchTimeCohesion | None]:  # fmt: skip
    """The material of ``catalogue/<name>.toml`` (or of the parsed file ``table`` read from
    ``where``) and its batch-time law, if it has one."""
    where = where or f"{name}.toml"
    raw = _fields(_read(name) if table is None else table, _TOP_KEYS, where)
    if raw["name"] != name:
        raise ValueError(f"{where} name must be the file's name {name!r}, got {raw['name']!r}")
    wall = WallMaterial(**_fields(raw.get("wall", {}), _WALL_KEYS, f"{where} [wall]"))
    phases = tuple(
        Phase(**_fields(table, _PHASE_KEYS, f"{where} [[phases]] {i}"))
        for i, table in enumerate(raw["phases"])
    )
    contacts = []
    for i, table in enumerate(raw["contacts"]):
        fields = _fields(table, _CONTACT_KEYS, f"{where} [[contacts]] {i}")
        first, second = _pair(fields.pop("pair"), f"{where} [[contacts]] {i}")
        contacts.append(Contact(first, second, **fields))
    references = tuple(
        Reference(**_fields(table, _REFERENCE_KEYS, f"{where} [[references]] {i}"))
        for i, table in enumerate(raw["references"])
    )
    cohesion_model = None if raw["cohesion_model"] == "none" else raw["cohesion_model"]
    if "progress_resistance_class" in raw:
        klass = raw["progress_resistance_class"]
        if klass not in PROGRESS_RESISTANCE_CLASSES:
            raise ValueError(
                f"{where} progress_resistance_class must be one of "
                f"{', '.join(PROGRESS_RESISTANCE_CLASSES)}, got {klass!r}"
            )
        progress_resistance = PROGRESS_RESISTANCE_CLASSES[klass]
    else:
        progress_resistance = DEFAULT_PROGRESS_RESISTANCE
    material = BulkMaterial(
        name=name,
        phases=phases,
        contacts=tuple(contacts),
        wall=wall,
        cohesion_model=cohesion_model,
        rolling_model=raw["rolling_model"],
        bulk_density=raw.get("bulk_density"),
        angle_of_repose_deg=raw.get("angle_of_repose_deg"),
        progress_resistance=progress_resistance,
        coarse_graining=raw.get("coarse_graining"),
        source=raw["source"],
        notes=raw.get("notes", ""),
        references=references,
    )
    law = None
    if "batch_time" in raw:
        fields = _fields(raw["batch_time"], _BATCH_TIME_KEYS, f"{where} [batch_time]")
        energies = []
        for i, table in enumerate(fields.pop("surface_energy")):
            entry = f"{where} [[batch_time.surface_energy]] {i}"
            entry_fields = _fields(table, _BATCH_TIME_ENERGY_KEYS, entry)
            pair = _pair(entry_fields["pair"], entry)
            material.contact(*pair)  # the pair must be one of the material's
            value = validate.non_negative(f"{entry} at_reference", entry_fields["at_reference"])
            energies.append((pair, value))
        law = _BatchTimeCohesion(**fields, at_reference=tuple(energies))
    return material, law


def names() -> tuple[str, ...]:
    """Names of the catalogue materials, in the order of ``catalogue/index.toml``.

    Returns
    -------
    tuple of str
    """
    return _index()


def load(path: str | Path) -> BulkMaterial:
    """A material from a TOML file in the catalogue's format outside the catalogue (e.g. the one
    ``screwdoe calibrate`` writes); its name is the file's ``name``.

    Parameters
    ----------
    path : str or Path
        The ``.toml`` file (a relative path from the working directory).

    Returns
    -------
    BulkMaterial

    Raises
    ------
    ValueError
        If the file is not valid TOML or breaks a rule of the format (the message names the
        file, the key, the rule and the value).
    FileNotFoundError
        If there is no such file.
    """
    path = Path(path)
    with path.open("rb") as f:
        try:
            raw = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"material file {path} must be valid TOML: {exc}") from None
    name = raw.get("name")
    if not isinstance(name, str) or not name:
        raise ValueError(f"material file {path} name must be a non-empty string, got {name!r}")
    return _build(name, raw, str(path))[0]


def get(name: str) -> BulkMaterial:
    """The catalogue material called ``name``, as its TOML file gives it, or the material of a
    file: a ``name`` ending in ``.toml`` is a path (:func:`load`).

    Parameters
    ----------
    name : str
        One of :func:`names`: "limestone-powder", "concrete", "alumina-abrasive",
        "fine-powder"; or the path of a material file ``*.toml``.

    Returns
    -------
    BulkMaterial

    Raises
    ------
    ValueError
        If ``name`` is not a catalogue material (the message lists the known ones).
    """
    if isinstance(name, str | Path) and str(name).endswith(".toml"):
        return load(name)
    if not isinstance(name, str) or name not in _index():
        raise ValueError(f"material must be one of {', '.join(_index())}, got {name!r}")
    return _build(name)[0]


def concrete(batch_time_min: float | None = None) -> BulkMaterial:
    """Fresh concrete as gravel + mortar (seeds 000 and 001), optionally at a batch time.

    Without a batch time this is ``get("concrete")``, whose cohesion is seed 001 Table 4's
    (JKR 3.8 J/m2 mortar-mortar, 2.5 J/m2 mortar-steel). With one, the pairs listed in the
    catalogue file's ``[batch_time]`` table get the surface energy

        gamma(t) = gamma(t_ref) * (t / t_ref)**exponent

    with seed 000's calibrated values at ``t_ref = 5 min`` (0.25 and 0.15 J/m2) and the exponent
    of its driving-power law against batch time (0.343); ``catalogue/concrete.toml`` gives the
    reasoning and the sources. Everything else is the same as without a batch time.

    Parameters
    ----------
    batch_time_min : float, optional
        Batch (rest) time of the fresh concrete, minutes, in (0, 55].

    Returns
    -------
    BulkMaterial

    Raises
    ------
    ValueError
        If ``batch_time_min`` is outside (0, 55].
    """
    material, law = _build("concrete")
    if batch_time_min is None:
        return material
    t = validate.finite("batch_time_min", batch_time_min)
    if not 0.0 < t <= law.max_min:
        raise ValueError(
            f"batch_time_min must be in (0, {law.max_min:g}] min ({law.basis}), "
            f"got {batch_time_min!r}"
        )
    growth = (t / law.reference_min) ** law.exponent
    energies = {frozenset(pair): value * growth for pair, value in law.at_reference}
    contacts = tuple(
        dataclasses.replace(c, surface_energy=energies[frozenset(c.key)])
        if frozenset(c.key) in energies
        else c
        for c in material.contacts
    )
    return dataclasses.replace(
        material, contacts=contacts, source=law.source, variant=f"batch_time_min={t:g}"
    )

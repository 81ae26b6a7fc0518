"""Study specifications (TOML) and their validation.

A study file says what to vary, what to measure and what to aim for. Everything is checked before
anything runs: an unknown key, a bad unit or a factor level that makes an invalid geometry is
rejected with one message naming the key (and the design point) and the rule.

Lengths in `[geometry]` are numbers in metres or strings with a unit ("77.5mm"); a factor on a
length field gives its levels in its own `unit` ("mm"), converted to SI here, once.

`[design] type = "crossed"` runs every run of `[design.inner]` at every run of `[design.outer]`
(each a design table of its own; `factors = [...]` says which factors it takes, by default the
outer one takes the names of its `levels` table and the inner one the rest); `type = "grid"`
is every combination of typed `levels`. A response with `normalise = "baseline"` also reports
`<name>_norm`, its value over the baseline point's (at the same outer settings); it needs a
design with baseline points (`ofat`, or `crossed` with an `ofat` inner part).

`[multifidelity]` makes a two-level study (`MultiFidelitySpec`): every design point runs at the
`low` preset, a subset of `high_points` of them also at the finer `high` preset, and each
response gets a correction model high ~ rho * low + delta(x) (`screwdoe.surrogate.MultiFidelity`)::

    [multifidelity]
    low = "quick"            # every design point
    high = "fine"            # finer on the ladder smoke < quick < fine < paper
    high_points = "auto"     # or an integer; "auto" = the fewest the delta accepts
    delta = "auto"           # "constant", "linear", "gp" or "auto" (by leave-one-out error)
    select_on = "power"      # optional: the response whose low values choose the subset

The study's `fidelity` key is then not allowed (the levels say it), and
`StudySpec.fidelity` is the low level, at which the design points run.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from screwdoe.studies._units import parse_length, units_per_metre

GEOMETRY_LENGTHS = (
    "screw_diameter",
    "shaft_diameter",
    "pitch",
    "clearance",
    "flight_thickness",
    "length",
)
GEOMETRY_OTHER = ("housing", "inclination_deg", "trough_side_height")
OPERATING_FIELDS = ("speed_rpm", "fill_level", "feed_rate")
MATERIAL_OVERRIDES = (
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
MATERIAL_PARAMETERS = ("batch_time_min",)
RESPONSE_FIELDS = (
    "mass_flow",
    "mass_flow_tph",
    "power",
    "torque",
    "shear_intensity",
    "wear_rate",
    "volumetric_efficiency",
    "specific_energy",
)
DESIGN_TYPES = ("ccd", "bbd", "ff", "frac", "pb", "lhs", "ofat", "grid", "crossed")
#: design types that may be the inner or outer part of a crossed design
PART_TYPES = DESIGN_TYPES[:-1]
NORMALISATIONS = ("baseline",)
#: response transforms of a polynomial surrogate (screwdoe.surrogate.ResponseSurface's `transform`)
TRANSFORMS = ("none", "log", "boxcox")
MODES = ("periodic", "full")
FIDELITIES = ("smoke", "quick", "fine", "paper")
SURROGATES = ("linear", "interaction", "quadratic", "cubic", "gp", "rbf", "power-law")
GOAL_KINDS = ("max", "min", "target", "range")
#: inlets of a full-mode study (solver.simulate_conveyor's `inlet`; "fed" needs a feed rate)
INLETS = ("hopper", "flooded")
#: correction models of a multi-fidelity study (screwdoe.surrogate.MultiFidelity's `delta`)
DELTAS = ("constant", "linear", "gp", "auto")

_TOP_KEYS = {
    "name",
    "description",
    "fidelity",
    "mode",
    "seed",
    "replicates",
    "geometry",
    "material",
    "operating",
    "factors",
    "design",
    "responses",
    "goals",
    "confirmation",
    "multifidelity",
    "inlet",
}


@dataclass(frozen=True)
class FactorSpec:
    """One varied quantity: `field` is "geometry.<name>", "operating.<name>" or
    "material.<name>"; `low`/`high` in `unit` as written; `per_si` converts to SI."""

    name: str
    field: str
    low: float
    high: float
    unit: str | None
    per_si: float = 1.0  # natural units per SI unit (1000 for a length in mm)

    @property
    def section(self) -> str:
        return self.field.split(".", 1)[0]

    @property
    def target(self) -> str:
        return self.field.split(".", 1)[1]

    def to_si(self, value: float) -> float:
        return value / self.per_si


@dataclass(frozen=True)
class ResponseSpec:
    name: str
    unit: str | None = None
    surrogate: str = "quadratic"
    reduce: bool = False
    normalise: str | None = None  # "baseline": divided by the baseline point's value
    transform: str = "none"  # "log" / "boxcox": fit a transform of a positive response

    @property
    def normalised_name(self) -> str:
        """Column name of the normalised response."""
        return f"{self.name}_norm"


@dataclass(frozen=True)
class GoalSpec:
    response: str
    kind: str
    low: float
    high: float
    target: float | None = None
    weight: float = 1.0
    importance: float = 1.0


@dataclass(frozen=True)
class MultiFidelitySpec:
    """The `[multifidelity]` table: two fidelity presets and the correction model.

    Attributes
    ----------
    low, high : str
        Presets of the ladder (`FIDELITIES`), `high` finer than `low`.
    high_points : int or "auto"
        Design points that also run at `high`; "auto" is the fewest `delta` accepts
        (`surrogate.min_high_points`: 3 for "constant", k + 3 for "linear" and "auto", k + 5
        for "gp").
    delta : {"constant", "linear", "gp", "auto"}
        Correction model of every response.
    select_on : str
        Response whose low values choose the D-optimal high points (one subset for all
        responses; default the first `[responses]` entry).
    """

    low: str
    high: str
    high_points: int | str
    delta: str
    select_on: str

    def n_high(self, n_factors: int) -> int:
        """Design points that run at the high level for `n_factors` factors."""
        if self.high_points != "auto":
            return int(self.high_points)
        from screwdoe.surrogate import min_high_points

        return min_high_points(self.delta, n_factors)


@dataclass(frozen=True)
class StudySpec:
    """A validated study. `text` is the file as written; `spec_hash` its SHA-256."""

    name: str
    description: str
    fidelity: str
    mode: str
    seed: int
    replicates: int
    geometry: Mapping[str, Any]
    material: Mapping[str, Any]
    operating: Mapping[str, Any]
    factors: tuple[FactorSpec, ...]
    design: Mapping[str, Any]
    responses: tuple[ResponseSpec, ...]
    goals: tuple[GoalSpec, ...]
    confirmation: bool
    text: str = field(repr=False, default="")
    multifidelity: MultiFidelitySpec | None = None
    inlet: Mapping[str, Any] | None = None

    @property
    def spec_hash(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    def with_fidelity(self, fidelity: str) -> StudySpec:
        """The same study at another fidelity preset (the hash changes with it).

        Raises
        ------
        SpecError
            For an unknown preset, and for a multi-fidelity study (its `[multifidelity]`
            levels are the fidelity; one override cannot say which level it means).
        """
        _check_choice("fidelity", fidelity, FIDELITIES)
        from dataclasses import replace

        mf = self.multifidelity
        if mf is not None:
            raise SpecError(
                f"--fidelity must not be given for a multi-fidelity study (its levels are "
                f"multifidelity.low = {mf.low!r} and multifidelity.high = {mf.high!r}; edit "
                f"those instead), got {fidelity!r}"
            )

        return replace(
            self, fidelity=fidelity, text=self.text + f"\n# fidelity overridden: {fidelity}\n"
        )


class SpecError(ValueError):
    """A study file breaks a rule; the message names the key and the rule."""


def load_spec(path: str | Path) -> StudySpec:
    """Read and validate a study file.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    SpecError
        Naming the key, the rule and the value for anything invalid.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    return parse_spec(text, source=str(path))


def parse_spec(text: str, *, source: str = "<spec>") -> StudySpec:
    """Validate a study given as TOML text; see `load_spec`."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    _check_keys(
        "",
        raw,
        _TOP_KEYS,
        required=("name", "geometry", "material", "factors", "design", "responses"),
    )
    name = _string("name", raw["name"])
    if "multifidelity" in raw and "fidelity" in raw:
        raise SpecError(
            "fidelity must not be set in a study with [multifidelity] (its levels are "
            f"multifidelity.low and multifidelity.high), got {raw['fidelity']!r}"
        )
    fidelity = _check_choice("fidelity", raw.get("fidelity", "quick"), FIDELITIES)
    mode = _check_choice("mode", raw.get("mode", "periodic"), MODES)
    seed = _integer("seed", raw.get("seed", 0), minimum=0)
    replicates = _integer("replicates", raw.get("replicates", 0), minimum=0)
    geometry = _geometry(raw["geometry"])
    material = _material(raw["material"])
    operating = _operating(raw.get("operating", {}))
    factors = _factors(raw["factors"])
    design = _design(raw["design"], factors)
    responses = _responses(raw["responses"], design)
    goals = _goals(raw.get("goals", []), {r.name for r in responses})
    confirmation = _confirmation(raw.get("confirmation", {}))
    if confirmation and not goals:
        raise SpecError("confirmation.enabled needs at least one [[goals]] entry")
    multifidelity = None
    if "multifidelity" in raw:
        multifidelity = _multifidelity(raw["multifidelity"], responses, len(factors))
        fidelity = multifidelity.low
    return StudySpec(
        name=name,
        description=_string("description", raw.get("description", "")),
        fidelity=fidelity,
        mode=mode,
        seed=seed,
        replicates=replicates,
        geometry=geometry,
        material=material,
        operating=operating,
        factors=factors,
        design=design,
        responses=responses,
        goals=goals,
        confirmation=confirmation,
        text=text,
        multifidelity=multifidelity,
        inlet=inlet_table(raw.get("inlet"), mode),
    )


# -- sections ------------------------------------------------------------------------------


def inlet_table(table, mode: str) -> dict | None:
    """The ``[inlet]`` of a full-mode spec: ``kind`` "hopper" (the default: a hopper column
    over the inlet pitch kept full, solver._conveyor_inlet) or "flooded" (the inlet pitch kept
    full without overburden), and for a hopper its ``head`` (a length above the housing; default
    two housing diameters). None in periodic mode, which has no inlet.

    Raises
    ------
    SpecError
        An [inlet] in periodic mode, an unknown key or kind, a head for a flooded inlet.
    """
    if mode != "full":
        if table is not None:
            raise SpecError(f"inlet applies only to mode 'full', got mode {mode!r}")
        return None
    table = {} if table is None else table
    _check_table("inlet", table)
    _check_keys("inlet", table, {"kind", "head"})
    kind = _check_choice("inlet.kind", table.get("kind", "hopper"), INLETS)
    if "head" in table and kind != "hopper":
        raise SpecError(f"inlet.head applies only to inlet.kind 'hopper', got kind {kind!r}")
    head = _length("inlet.head", table["head"]) if "head" in table else None
    return {"kind": kind, "head": head}


def _geometry(table) -> dict:
    _check_table("geometry", table)
    _check_keys("geometry", table, set(GEOMETRY_LENGTHS) | set(GEOMETRY_OTHER))
    out: dict[str, Any] = {}
    for key, value in table.items():
        where = f"geometry.{key}"
        if key in GEOMETRY_LENGTHS or key == "trough_side_height":
            out[key] = _length(where, value)
        elif key == "housing":
            out[key] = _string(where, value)
        else:
            out[key] = _number(where, value)
    return out


def _material(table) -> dict:
    _check_table("material", table)
    _check_keys("material", table, {"name", "overrides", *MATERIAL_PARAMETERS}, required=("name",))
    out: dict[str, Any] = {"name": _string("material.name", table["name"]), "overrides": {}}
    overrides = table.get("overrides", {})
    _check_table("material.overrides", overrides)
    _check_keys("material.overrides", overrides, set(MATERIAL_OVERRIDES))
    for key, value in overrides.items():
        where = f"material.overrides.{key}"
        out["overrides"][key] = (
            _length(where, value) if key == "particle_radius" else _number(where, value)
        )
    for key in MATERIAL_PARAMETERS:
        if key in table:
            out[key] = _number(f"material.{key}", table[key])
    return out


def _operating(table) -> dict:
    _check_table("operating", table)
    _check_keys("operating", table, set(OPERATING_FIELDS))
    return {key: _number(f"operating.{key}", value) for key, value in table.items()}


def _factors(items) -> tuple[FactorSpec, ...]:
    if not isinstance(items, list) or not items:
        raise SpecError("factors must be a non-empty array of tables ([[factors]])")
    out, names = [], set()
    for i, item in enumerate(items):
        where = f"factors[{i}]"
        _check_table(where, item)
        _check_keys(
            where,
            item,
            {"name", "field", "low", "high", "unit"},
            required=("name", "field", "low", "high"),
        )
        name = _string(f"{where}.name", item["name"])
        if not name.isidentifier():
            raise SpecError(f"{where}.name must be an identifier, got {name!r}")
        if name in names:
            raise SpecError(f"{where}.name must be unique, got {name!r} twice")
        names.add(name)
        target = _string(f"{where}.field", item["field"])
        section, _, attr = target.partition(".")
        allowed = {
            "geometry": GEOMETRY_LENGTHS + ("inclination_deg", "trough_side_height"),
            "operating": OPERATING_FIELDS,
            "material": MATERIAL_OVERRIDES + MATERIAL_PARAMETERS,
        }
        if section not in allowed or attr not in allowed[section]:
            known = ", ".join(f"{s}.{a}" for s, attrs in allowed.items() for a in attrs)
            raise SpecError(f"{where}.field must be one of {known}, got {target!r}")
        low = _number(f"{where}.low", item["low"])
        high = _number(f"{where}.high", item["high"])
        if not low < high:
            raise SpecError(f"{where}.low must be < high ({high}), got {low}")
        unit = item.get("unit")
        per_si = 1.0
        is_length = (
            section == "geometry" and attr in GEOMETRY_LENGTHS + ("trough_side_height",)
        ) or attr == "particle_radius"
        if is_length:
            if unit is None:
                raise SpecError(
                    f"{where}.unit is required for the length {target} (m, mm, cm or um)"
                )
            try:
                per_si = units_per_metre(_string(f"{where}.unit", unit), field=f"{where}.unit")
            except ValueError as exc:
                raise SpecError(str(exc)) from None
        elif unit is not None:
            unit = _string(f"{where}.unit", unit)
        out.append(
            FactorSpec(name=name, field=target, low=low, high=high, unit=unit, per_si=per_si)
        )
    return tuple(out)


def _design(table, factors: tuple[FactorSpec, ...]) -> dict:
    _check_table("design", table)
    if "type" not in table:
        raise SpecError(f"design.type is required (one of {', '.join(DESIGN_TYPES)})")
    _check_choice("design.type", table["type"], DESIGN_TYPES)
    if table["type"] != "crossed":
        return dict(table)
    _check_keys("design", table, {"type", "inner", "outer"}, required=("inner", "outer"))
    names = [f.name for f in factors]
    parts: dict[str, Any] = {}
    for part in ("inner", "outer"):
        where = f"design.{part}"
        sub = table[part]
        _check_table(where, sub)
        if "type" not in sub:
            raise SpecError(f"{where}.type is required (one of {', '.join(PART_TYPES)})")
        _check_choice(f"{where}.type", sub["type"], PART_TYPES)
        sub = dict(sub)
        if "factors" in sub:
            listed = sub["factors"]
            if not isinstance(listed, list) or not listed:
                raise SpecError(f"{where}.factors must be a non-empty list of factor names")
            for name in listed:
                if name not in names:
                    raise SpecError(
                        f"{where}.factors must name [[factors]] ({', '.join(names)}), got {name!r}"
                    )
        parts[part] = sub
    outer, inner = parts["outer"], parts["inner"]
    if "factors" not in outer:
        levels = outer.get("levels")
        if not isinstance(levels, Mapping):
            raise SpecError(
                "design.outer.factors is required (the operating factors of the outer array) "
                "unless design.outer.levels is a table naming them"
            )
        outer["factors"] = list(levels)
        for name in outer["factors"]:
            if name not in names:
                raise SpecError(
                    f"design.outer.levels must name [[factors]] ({', '.join(names)}), got {name!r}"
                )
    if "factors" not in inner:
        inner["factors"] = [n for n in names if n not in outer["factors"]]
    both = [n for n in inner["factors"] if n in outer["factors"]]
    if both:
        raise SpecError(f"design: factor {both[0]!r} is in both design.inner and design.outer")
    missing = [n for n in names if n not in inner["factors"] and n not in outer["factors"]]
    if missing:
        raise SpecError(
            f"design: factor {missing[0]!r} is in neither design.inner nor design.outer"
        )
    if not inner["factors"]:
        raise SpecError("design.inner must keep at least one factor, got none")
    return {"type": "crossed", "inner": inner, "outer": outer}


def baseline_design(design: Mapping) -> bool:
    """Whether the design has baseline points (one factor at a time, alone or as inner array)."""
    if design["type"] == "ofat":
        return True
    return design["type"] == "crossed" and design["inner"]["type"] == "ofat"


def outer_factors(design: Mapping) -> list[str]:
    """The factors of a crossed design's outer array (empty for other designs)."""
    return list(design["outer"]["factors"]) if design["type"] == "crossed" else []


def _responses(table, design: Mapping) -> tuple[ResponseSpec, ...]:
    _check_table("responses", table)
    if not table:
        raise SpecError("responses must name at least one response")
    out = []
    for name, options in table.items():
        where = f"responses.{name}"
        _check_choice(f"responses key {name!r}", name, RESPONSE_FIELDS)
        if options is True or options == {}:
            options = {}
        _check_table(where, options)
        _check_keys(where, options, {"unit", "surrogate", "reduce", "normalise", "transform"})
        transform = _check_choice(
            f"{where}.transform", options.get("transform", "none"), TRANSFORMS
        )
        surrogate = _check_choice(
            f"{where}.surrogate", options.get("surrogate", "quadratic"), SURROGATES
        )
        if transform != "none" and surrogate in ("gp", "rbf", "power-law"):
            raise SpecError(
                f"{where}.transform needs a polynomial surrogate (linear, interaction, "
                f"quadratic, cubic), got surrogate {surrogate!r} with transform {transform!r}"
            )
        reduce = options.get("reduce", False)
        if not isinstance(reduce, bool):
            raise SpecError(f"{where}.reduce must be true or false, got {reduce!r}")
        unit = options.get("unit")
        normalise = options.get("normalise")
        if normalise is not None:
            _check_choice(f"{where}.normalise", normalise, NORMALISATIONS)
            if not baseline_design(design):
                raise SpecError(
                    f"{where}.normalise = 'baseline' needs a design with baseline points "
                    "(type 'ofat', or 'crossed' with an 'ofat' inner design), "
                    f"got type {design['type']!r}"
                )
        out.append(
            ResponseSpec(
                name=name,
                unit=None if unit is None else _string(f"{where}.unit", unit),
                surrogate=surrogate,
                reduce=reduce,
                normalise=normalise,
                transform=transform,
            )
        )
    return tuple(out)


def _goals(items, responses: set[str]) -> tuple[GoalSpec, ...]:
    if not isinstance(items, list):
        raise SpecError("goals must be an array of tables ([[goals]])")
    out = []
    for i, item in enumerate(items):
        where = f"goals[{i}]"
        _check_table(where, item)
        _check_keys(
            where,
            item,
            {"response", "goal", "low", "high", "target", "weight", "importance"},
            required=("response", "goal", "low", "high"),
        )
        response = _string(f"{where}.response", item["response"])
        if response not in responses:
            raise SpecError(
                f"{where}.response must be one of the [responses] "
                f"({', '.join(sorted(responses))}), got {response!r}"
            )
        kind = _check_choice(f"{where}.goal", item["goal"], GOAL_KINDS)
        low, high = _number(f"{where}.low", item["low"]), _number(f"{where}.high", item["high"])
        if not low < high:
            raise SpecError(f"{where}.low must be < high ({high}), got {low}")
        target = None
        if kind == "target":
            if "target" not in item:
                raise SpecError(f"{where}.target is required for goal = 'target'")
            target = _number(f"{where}.target", item["target"])
            if not low <= target <= high:
                raise SpecError(
                    f"{where}.target must lie in [low, high] = [{low}, {high}], got {target}"
                )
        weight = _number(f"{where}.weight", item.get("weight", 1.0))
        importance = _number(f"{where}.importance", item.get("importance", 1.0))
        for label, value in (("weight", weight), ("importance", importance)):
            if value <= 0:
                raise SpecError(f"{where}.{label} must be > 0, got {value}")
        out.append(
            GoalSpec(
                response=response,
                kind=kind,
                low=low,
                high=high,
                target=target,
                weight=weight,
                importance=importance,
            )
        )
    return tuple(out)


def _multifidelity(table, responses: tuple[ResponseSpec, ...], n_factors: int) -> MultiFidelitySpec:
    """The `[multifidelity]` table; the rules that need the design (its size, a centre point)
    are checked when the study is planned (`screwdoe.studies._multifidelity_study.check_plan`)."""
    from screwdoe.surrogate import min_high_points

    _check_table("multifidelity", table)
    _check_keys(
        "multifidelity",
        table,
        {"low", "high", "high_points", "delta", "select_on"},
        required=("low", "high"),
    )
    low = _check_choice("multifidelity.low", table["low"], FIDELITIES)
    high = _check_choice("multifidelity.high", table["high"], FIDELITIES)
    if FIDELITIES.index(high) <= FIDELITIES.index(low):
        raise SpecError(
            f"multifidelity.high must be finer than multifidelity.low ({low!r}) on the ladder "
            f"{' < '.join(FIDELITIES)}, got {high!r}"
        )
    delta = _check_choice("multifidelity.delta", table.get("delta", "auto"), DELTAS)
    need = min_high_points(delta, n_factors)
    high_points = table.get("high_points", "auto")
    if high_points != "auto":
        if isinstance(high_points, bool) or not isinstance(high_points, int):
            raise SpecError(
                f'multifidelity.high_points must be "auto" or an integer, got {high_points!r}'
            )
        if high_points < need:
            raise SpecError(
                f"multifidelity.high_points must be >= {need} (the fewest delta = {delta!r} "
                f"accepts with {n_factors} factors), got {high_points}"
            )
    names = [r.name for r in responses]
    select_on = _string("multifidelity.select_on", table.get("select_on", names[0]))
    if select_on not in names:
        raise SpecError(
            f"multifidelity.select_on must be one of the [responses] ({', '.join(names)}), "
            f"got {select_on!r}"
        )
    # a constant delta needs only low values that vary over the high points ([low, 1]), which a
    # linear low model has; "auto" fits the linear delta too, which a linear low model defeats
    if delta in ("linear", "auto"):
        for r in responses:
            if r.surrogate == "linear":
                raise SpecError(
                    f"responses.{r.name}.surrogate must have curvature (interaction, quadratic, "
                    f"cubic, gp, rbf) for multifidelity.delta = {delta!r}: rho is not "
                    "identifiable from a linear delta on a low model that is linear in the "
                    "factors; got 'linear' (or set multifidelity.delta = 'constant' or 'gp')"
                )
    return MultiFidelitySpec(
        low=low, high=high, high_points=high_points, delta=delta, select_on=select_on
    )


def _confirmation(table) -> bool:
    _check_table("confirmation", table)
    _check_keys("confirmation", table, {"enabled"})
    enabled = table.get("enabled", False)
    if not isinstance(enabled, bool):
        raise SpecError(f"confirmation.enabled must be true or false, got {enabled!r}")
    return enabled


# -- primitives ----------------------------------------------------------------------------


def _check_table(where: str, value) -> None:
    if not isinstance(value, Mapping):
        raise SpecError(f"{where} must be a table, got {type(value).__name__}")


def _check_keys(where: str, table: Mapping, allowed: set, required=()) -> None:
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in allowed:
            raise SpecError(f"unknown key {prefix}{key}; allowed: {', '.join(sorted(allowed))}")
    for key in required:
        if key not in table:
            raise SpecError(f"{prefix}{key} is required")


def _check_choice(where: str, value, choices) -> str:
    if value not in choices:
        raise SpecError(f"{where} must be one of {', '.join(choices)}, got {value!r}")
    return value


def _string(where: str, value) -> str:
    if not isinstance(value, str):
        raise SpecError(f"{where} must be a string, got {value!r}")
    return value


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise SpecError(f"{where} must be finite, got {value!r}")
    return float(value)


def _integer(where: str, value, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SpecError(f"{where} must be an integer, got {value!r}")
    if value < minimum:
        raise SpecError(f"{where} must be >= {minimum}, got {value}")
    return value


def _length(where: str, value) -> float:
    if isinstance(value, str):
        try:
            return parse_length(value, field=where)
        except ValueError as exc:
            raise SpecError(str(exc)) from None
    return _number(where, value)

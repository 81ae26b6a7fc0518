"""Calibration specifications (TOML) and their validation.

A calibration file says what was measured (targets, each with its uncertainty), which DEM
parameters may change and over which ranges, the design that explores them, the fidelity the
bulk tests run at, and the base material::

    name = "limestone-calibration"
    fidelity = "quick"           # smoke, quick, fine, paper: the bulk tests' size and scaling
    seed = 0
    replicates = 2               # extra runs at the centre of the ranges (pure error)
    confirmation_runs = 2        # bulk tests at the best set (seeds seed, seed + 1, ...), averaged
    refinements = 2              # after a missed confirmation: its runs join the fit, the best
                                 # set is solved again and confirmed, up to this many times

    [material]
    name = "limestone-powder"    # a library name or a material file (*.toml)
    output = "limestone-powder-calibrated"   # the material written (default <name>-calibrated)

    [conveyor]                   # the conveyor the preset's parcel size and stiffness are for
    screw_diameter = "160mm"     # ... as in a study's [geometry], plus its speed:
    speed_rpm = 40
    # or [scaling] scale = 2.0, youngs_modulus = 6.5e7 (both explicit)

    [[targets]]
    quantity = "angle_of_repose_deg"   # screwdoe.studies._calibration_tests.QUANTITIES
    value = 36.4
    uncertainty = 1.0            # half-width of the band of values the measurement allows
    source = "seed 002 Table 1"

    [[parameters]]
    name = "rolling_friction"
    field = ["rolling_friction", "wall_rolling_friction"]   # one value for several overrides
    low = 0.05
    high = 0.6

    [design]
    type = "lhs"                 # "lhs" (default; `points`) or "ccd" (face-centred; `center`)
    points = 16

Everything is checked here, before anything runs; a broken rule ends with one message that
names the key, the rule and the value (`SpecError`).
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from screwdoe.studies._spec import (
    FIDELITIES,
    GEOMETRY_LENGTHS,
    GEOMETRY_OTHER,
    FactorSpec,
    SpecError,
    _check_choice,
    _check_keys,
    _check_table,
    _geometry,
    _integer,
    _number,
    _string,
)

#: Material overrides a calibration may vary (screwdoe.solver.materials.BulkMaterial.replace names).
PARAMETER_FIELDS = (
    "friction",
    "rolling_friction",
    "wall_friction",
    "wall_rolling_friction",
    "restitution",
    "wall_restitution",
    "surface_energy",
    "adhesion_fraction",
    "density",
)
DESIGN_TYPES = ("lhs", "ccd")
#: surrogates of a measured quantity (screwdoe.studies._analysis.fit_response's choices)
SURROGATES = ("linear", "interaction", "quadratic", "gp")
#: coefficients of each polynomial surrogate in k parameters
_COEFFICIENTS = {
    "linear": lambda k: k + 1,
    "interaction": lambda k: 1 + k + k * (k - 1) // 2,
    "quadratic": lambda k: (k + 1) * (k + 2) // 2,
    "gp": lambda k: k + 1,
}
#: default centre points of a face-centred CCD
CCD_CENTER = 3

_TOP_KEYS = {
    "name",
    "description",
    "fidelity",
    "seed",
    "replicates",
    "confirmation_runs",
    "refinements",
    "material",
    "conveyor",
    "scaling",
    "targets",
    "parameters",
    "design",
}


@dataclass(frozen=True)
class TargetSpec:
    """One measured bulk property.

    Attributes
    ----------
    quantity : str
        A key of `screwdoe.studies._calibration_tests.QUANTITIES` (its unit is the quantity's).
    value : float
        The measurement, in the quantity's unit.
    uncertainty : float
        Half-width of the band of values consistent with the measurement (> 0), same unit;
        also the weight ``1 / uncertainty**2`` of the target in the least squares.
    source : str
        Where the value comes from.
    surrogate : str
        The model fitted to the quantity over the design (`SURROGATES`).
    """

    quantity: str
    value: float
    uncertainty: float
    source: str = ""
    surrogate: str = "quadratic"


@dataclass(frozen=True)
class ParameterSpec:
    """One DEM parameter to calibrate: ``fields`` (material overrides) all get its value."""

    name: str
    fields: tuple[str, ...]
    low: float
    high: float

    def overrides(self, value: float) -> dict[str, float]:
        """``{override: value}`` for every field."""
        return dict.fromkeys(self.fields, float(value))


@dataclass(frozen=True)
class CalibrationSpec:
    """A validated calibration. `text` is the file as written; `spec_hash` its SHA-256.

    ``conveyor`` (geometry in SI and ``speed_rpm``) or ``scaling`` (``scale``,
    ``youngs_modulus``) says how the bulk tests are coarse-grained; exactly one is set.
    """

    name: str
    description: str
    fidelity: str
    seed: int
    replicates: int
    material: dict[str, Any]
    targets: tuple[TargetSpec, ...]
    parameters: tuple[ParameterSpec, ...]
    design: dict[str, Any]
    conveyor: dict[str, Any] | None = None
    scaling: dict[str, float] | None = None
    confirmation_runs: int = 1
    refinements: int = 0
    text: str = field(repr=False, default="")

    @property
    def spec_hash(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    @property
    def factors(self) -> tuple[FactorSpec, ...]:
        """The parameters as study factors (for `studies._plan.doe_factors` and the fits)."""
        return tuple(
            FactorSpec(name=p.name, field=f"material.{p.fields[0]}", low=p.low, high=p.high,
                       unit=None)
            for p in self.parameters
        )  # fmt: skip

    @property
    def output_name(self) -> str:
        """The name of the material file written (and of the material in it)."""
        return self.material["output"]

    def target(self, quantity: str) -> TargetSpec:
        """The target of ``quantity``."""
        return next(t for t in self.targets if t.quantity == quantity)

    def with_fidelity(self, fidelity: str) -> CalibrationSpec:
        """The same calibration at another fidelity preset (the hash changes with it)."""
        _check_choice("fidelity", fidelity, FIDELITIES)
        return replace(
            self, fidelity=fidelity, text=self.text + f"\n# fidelity overridden: {fidelity}\n"
        )


def load_calibration_spec(path: str | Path) -> CalibrationSpec:
    """Read and validate a calibration file.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    SpecError
        Naming the key, the rule and the value for anything invalid.
    """
    path = Path(path)
    return parse_calibration_spec(path.read_text(encoding="utf-8"), source=str(path))


def parse_calibration_spec(text: str, *, source: str = "<spec>") -> CalibrationSpec:
    """Validate a calibration given as TOML text; see `load_calibration_spec`."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    _check_keys("", raw, _TOP_KEYS, required=("name", "material", "targets", "parameters"))
    if ("conveyor" in raw) == ("scaling" in raw):
        raise SpecError(
            "exactly one of [conveyor] (the conveyor the fidelity is resolved for) and "
            f"[scaling] (scale and youngs_modulus) must be given, got "
            f"{'both' if 'conveyor' in raw else 'neither'}"
        )
    targets = _targets(raw["targets"])
    parameters = _parameters(raw["parameters"])
    replicates = _integer("replicates", raw.get("replicates", 0), minimum=0)
    return CalibrationSpec(
        name=_string("name", raw["name"]),
        description=_string("description", raw.get("description", "")),
        fidelity=_check_choice("fidelity", raw.get("fidelity", "quick"), FIDELITIES),
        seed=_integer("seed", raw.get("seed", 0), minimum=0),
        replicates=replicates,
        material=_material(raw["material"]),
        targets=targets,
        parameters=parameters,
        design=_design(raw.get("design", {}), targets, len(parameters), replicates),
        conveyor=_conveyor(raw["conveyor"]) if "conveyor" in raw else None,
        scaling=_scaling(raw["scaling"]) if "scaling" in raw else None,
        confirmation_runs=_integer("confirmation_runs", raw.get("confirmation_runs", 1), minimum=1),
        refinements=_integer("refinements", raw.get("refinements", 0), minimum=0),
        text=text,
    )


def _material(table) -> dict:
    _check_table("material", table)
    _check_keys("material", table, {"name", "output", "overrides"}, required=("name",))
    name = _string("material.name", table["name"])
    base = Path(name).stem if name.endswith(".toml") else name
    output = _string("material.output", table.get("output", f"{base}-calibrated"))
    if not output or any(c in output for c in '/\\:"') or output.endswith(".toml"):
        raise SpecError(
            "material.output must be a name without '/', '\\', ':', '\"' or '.toml' (the file "
            f"is DIR/<output>.toml), got {output!r}"
        )
    overrides = table.get("overrides", {})
    _check_table("material.overrides", overrides)
    _check_keys("material.overrides", overrides, set(PARAMETER_FIELDS))
    fixed = {k: _number(f"material.overrides.{k}", v) for k, v in overrides.items()}
    return {"name": name, "output": output, "overrides": fixed}


def _targets(items) -> tuple[TargetSpec, ...]:
    from screwdoe.studies._calibration_tests import QUANTITIES

    if not isinstance(items, list) or not items:
        raise SpecError("targets must be a non-empty array of tables ([[targets]])")
    out, seen = [], set()
    for i, item in enumerate(items):
        where = f"targets[{i}]"
        _check_table(where, item)
        _check_keys(where, item, {"quantity", "value", "uncertainty", "source", "surrogate"},
                    required=("quantity", "value", "uncertainty"))  # fmt: skip
        quantity = _check_choice(f"{where}.quantity", item["quantity"], tuple(QUANTITIES))
        if quantity in seen:
            raise SpecError(f"{where}.quantity must be unique, got {quantity!r} twice")
        seen.add(quantity)
        q = QUANTITIES[quantity]
        value = _number(f"{where}.value", item["value"])
        if not q.low < value < q.high:
            raise SpecError(
                f"{where}.value must be in ({q.low:g}, {q.high:g}) {q.unit} for {quantity}, "
                f"got {value:g}"
            )
        uncertainty = _number(f"{where}.uncertainty", item["uncertainty"])
        if uncertainty <= 0:
            raise SpecError(f"{where}.uncertainty must be > 0 {q.unit}, got {uncertainty:g}")
        out.append(
            TargetSpec(
                quantity=quantity,
                value=value,
                uncertainty=uncertainty,
                source=_string(f"{where}.source", item.get("source", "")),
                surrogate=_check_choice(
                    f"{where}.surrogate", item.get("surrogate", "quadratic"), SURROGATES
                ),
            )
        )
    return tuple(out)


def _parameters(items) -> tuple[ParameterSpec, ...]:
    if not isinstance(items, list) or not items:
        raise SpecError("parameters must be a non-empty array of tables ([[parameters]])")
    out, names, fields = [], set(), {}
    for i, item in enumerate(items):
        where = f"parameters[{i}]"
        _check_table(where, item)
        _check_keys(where, item, {"name", "field", "low", "high"},
                    required=("name", "low", "high"))  # fmt: skip
        name = _string(f"{where}.name", item["name"])
        if not name.isidentifier():
            raise SpecError(f"{where}.name must be an identifier, got {name!r}")
        if name in names:
            raise SpecError(f"{where}.name must be unique, got {name!r} twice")
        names.add(name)
        given = item.get("field", name)
        listed = [given] if isinstance(given, str) else given
        if not isinstance(listed, list) or not listed:
            raise SpecError(
                f"{where}.field must be an override name or a list of them, got {given!r}"
            )
        for f in listed:
            _check_choice(f"{where}.field", f, PARAMETER_FIELDS)
            if f in fields:
                raise SpecError(
                    f"{where}.field {f!r} is already set by parameters[{fields[f]}]; each "
                    "override may belong to one parameter only"
                )
            fields[f] = i
        low, high = _number(f"{where}.low", item["low"]), _number(f"{where}.high", item["high"])
        if not low < high:
            raise SpecError(f"{where}.low must be < high ({high:g}), got {low:g}")
        out.append(ParameterSpec(name=name, fields=tuple(listed), low=low, high=high))
    return tuple(out)


def minimum_runs(targets: tuple[TargetSpec, ...], k: int) -> int:
    """Runs the surrogates need in k parameters: the most coefficients of any target's model
    plus one error degree of freedom."""
    return max(_COEFFICIENTS[t.surrogate](k) for t in targets) + 1


def _design(table, targets, k: int, replicates: int) -> dict:
    _check_table("design", table)
    kind = _check_choice("design.type", table.get("type", "lhs"), DESIGN_TYPES)
    if kind == "lhs":
        _check_keys("design", table, {"type", "points"})
        need = minimum_runs(targets, k)
        points = _integer("design.points", table.get("points", max(10, 2 * need)), minimum=2)
        if points + replicates < need:
            model = max(targets, key=lambda t: _COEFFICIENTS[t.surrogate](k)).surrogate
            raise SpecError(
                f"design.points must be >= {need - replicates} (a {model} surrogate in {k} "
                f"parameters has {need - 1} coefficients, plus one error degree of freedom, "
                f"less {replicates} replicates), got {points}"
            )
        return {"type": "lhs", "points": points}
    _check_keys("design", table, {"type", "center"})
    if k < 2:
        raise SpecError(f"design.type 'ccd' needs >= 2 parameters, got {k}; use 'lhs'")
    return {"type": "ccd", "center": _integer("design.center", table.get("center", CCD_CENTER),
                                              minimum=1)}  # fmt: skip


def _conveyor(table) -> dict:
    _check_table("conveyor", table)
    _check_keys("conveyor", table, set(GEOMETRY_LENGTHS) | set(GEOMETRY_OTHER) | {"speed_rpm"},
                required=("screw_diameter", "shaft_diameter", "pitch", "clearance", "length",
                          "speed_rpm"))  # fmt: skip
    geometry = _geometry({k: v for k, v in table.items() if k != "speed_rpm"})
    speed = _number("conveyor.speed_rpm", table["speed_rpm"])
    if speed <= 0:
        raise SpecError(f"conveyor.speed_rpm must be > 0 rpm, got {speed:g}")
    return {"geometry": geometry, "speed_rpm": speed}


def _scaling(table) -> dict:
    _check_table("scaling", table)
    _check_keys("scaling", table, {"scale", "youngs_modulus"}, required=("scale", "youngs_modulus"))
    out = {}
    for key, unit in (("scale", ""), ("youngs_modulus", " Pa")):
        value = _number(f"scaling.{key}", table[key])
        if not (value > 0 and math.isfinite(value)):
            raise SpecError(f"scaling.{key} must be > 0{unit}, got {value:g}")
        out[key] = value
    return out

"""From a calibration spec to the bulk-test inputs of every design point, keyed like a study's.

The preset's parcel size and stiffness are resolved once, for the reference conveyor and the base
material with the parameters at the centres of their ranges (`resolve_scaling`), and written into
every point's inputs with the tests' settings, the material entry (base name, fixed overrides and
the point's parameter values), the seed, the thread count and the solver version; a point's key
is the hash of exactly those inputs (`studies._hashing.content_key`), so a changed spec, preset or
solver never mixes old results in. The material at the centre and at each end of every range is
built before anything runs, so that a value the material refuses is named at once.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

from screwdoe.studies._calibration_spec import CalibrationSpec
from screwdoe.studies._calibration_tests import test_settings, tests_for
from screwdoe.studies._hashing import content_key
from screwdoe.studies._plan import POINT_THREADS, doe_factors, solver_version
from screwdoe.studies._spec import SpecError
from screwdoe.studies._store import PlannedPoint

#: The evaluator's name in every point's inputs (a calibration point is no conveyor point).
POINT_KIND = "calibration-bulk-tests"


@dataclass(frozen=True)
class Scaling:
    """How the bulk tests are coarse-grained: ``scale`` on the material's DEM radii, the
    particle ``youngs_modulus`` (Pa), the resulting largest ``radius`` (m) and where they come
    from (``source``)."""

    scale: float
    youngs_modulus: float
    radius: float
    source: str

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class CalibrationPlan:
    """The design, its planned points and each point's inputs (by key)."""

    design: object  # screwdoe.doe.Design
    points: tuple[PlannedPoint, ...]
    inputs: Mapping[str, Mapping]
    scaling: Scaling


def material_entry(spec: CalibrationSpec, values: Mapping[str, float]) -> dict:
    """The point's material entry: the base, its fixed overrides and the parameter values; a
    material file's content digest goes with its path (an edited file is another material)."""
    overrides = dict(spec.material["overrides"])
    for p in spec.parameters:
        overrides.update(p.overrides(values[p.name]))
    entry = {"name": spec.material["name"], "overrides": overrides}
    if entry["name"].endswith(".toml"):
        entry["sha256"] = hashlib.sha256(Path(entry["name"]).read_bytes()).hexdigest()
    return entry


def centre(spec: CalibrationSpec) -> dict[str, float]:
    """Every parameter at the centre of its range."""
    return {p.name: 0.5 * (p.low + p.high) for p in spec.parameters}


def build(spec: CalibrationSpec, values: Mapping[str, float], where: str):
    """The BulkMaterial at ``values``; SpecError "<where>: <rule>" when the material refuses."""
    from screwdoe.studies._evaluate import build_material

    try:
        return build_material(material_entry(spec, values))
    except (TypeError, ValueError) as exc:
        raise SpecError(f"{where}: {exc}") from None


def check_ranges(spec: CalibrationSpec) -> None:
    """The material at the centre of the ranges, then at each end of each range.

    Raises
    ------
    SpecError
        "material ...: ..." for the base material or its overrides; "parameters[i] (name) low =
        value: ..." for every range end the material refuses, joined by "; ".
    """
    from screwdoe.solver import materials

    name = spec.material["name"]
    if not name.endswith(".toml") and name not in materials.names():
        raise SpecError(
            f"material.name must be one of {', '.join(materials.names())} or a material file "
            f"(*.toml), got {name!r}"
        )
    mid = centre(spec)
    material = build(spec, mid, "material at the centre of the parameter ranges")
    broken = []
    for i, p in enumerate(spec.parameters):
        for end in ("low", "high"):
            value = getattr(p, end)
            try:
                build(spec, {**mid, p.name: value}, f"parameters[{i}] ({p.name}) {end} = {value:g}")
            except SpecError as exc:
                broken.append(str(exc))
    if broken:
        raise SpecError("; ".join(broken))
    if "shear" in tests_for(t.quantity for t in spec.targets) and material.bulk_density is None:
        raise SpecError(
            f"material {name!r} must give a bulk_density for a shear-box target (the box sizes "
            "its sample by it), got none"
        )


def resolve_scaling(spec: CalibrationSpec) -> Scaling:
    """The bulk tests' scale and stiffness: `[scaling]` as given, or the fidelity preset
    resolved for `[conveyor]` at its speed (`solver._fidelity.resolve`), with the parameters at
    the centres of their ranges.

    Raises
    ------
    SpecError
        "conveyor: ..." for a geometry the conveyor refuses.
    """
    material = build(spec, centre(spec), "material at the centre of the parameter ranges")
    if spec.scaling is not None:
        scale, youngs = spec.scaling["scale"], spec.scaling["youngs_modulus"]
        radius = max(p.radius for p in material.scaled(scale).phases)
        return Scaling(scale, youngs, radius, "[scaling] as given")
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import _fidelity

    try:
        conveyor = ScrewConveyor(**spec.conveyor["geometry"])
    except (TypeError, ValueError) as exc:
        raise SpecError(f"conveyor: {exc}") from None
    speed = spec.conveyor["speed_rpm"]
    resolved = _fidelity.resolve(_fidelity.get(spec.fidelity), conveyor, material, speed)
    g = spec.conveyor["geometry"]
    source = (
        f"preset {spec.fidelity!r} resolved for the conveyor D {g['screw_diameter'] * 1e3:g} mm, "
        f"d {g['shaft_diameter'] * 1e3:g} mm, pitch {g['pitch'] * 1e3:g} mm at {speed:g} rpm"
    )
    return Scaling(float(resolved.scale), float(resolved.youngs_modulus),
                   float(max(resolved.radii.values())), source)  # fmt: skip


def point_inputs(spec: CalibrationSpec, scaling: Scaling, values: Mapping[str, float],
                 seed: int) -> dict:  # fmt: skip
    """The bulk-test inputs of one parameter vector ``values`` (by parameter name)."""
    quantities = [t.quantity for t in spec.targets]
    return {
        "kind": POINT_KIND,
        "material": material_entry(spec, values),
        "scale": scaling.scale,
        "youngs_modulus": scaling.youngs_modulus,
        "tests": test_settings(spec.fidelity, quantities, scaling.radius),
        "quantities": quantities,
        "seed": int(seed),
        "numba_threads": POINT_THREADS,
        "solver_version": solver_version(),
    }


def make_design(spec: CalibrationSpec):
    """The design over the parameter ranges: a maximin Latin hypercube, or a face-centred CCD
    (every point inside the ranges)."""
    from screwdoe import doe

    factors = doe_factors(spec)
    if spec.design["type"] == "lhs":
        return doe.latin_hypercube(factors, spec.design["points"], seed=spec.seed)
    return doe.central_composite(factors, alpha="face", placement="faced",
                                 center=spec.design["center"])  # fmt: skip


def plan_calibration(spec: CalibrationSpec) -> CalibrationPlan:
    """The design points (then `replicates` extra centre runs) with their inputs and keys.

    Points with the same settings get successive seeds (spec seed, +1, ...), so replicates
    measure the pour-to-pour scatter; all other points share the spec's seed (common random
    numbers: the surrogate sees the parameters' effect, not the draws').

    Raises
    ------
    SpecError
        For a material or range end the material refuses (`check_ranges`) and a reference
        conveyor that cannot be built (`resolve_scaling`).
    """
    check_ranges(spec)
    scaling = resolve_scaling(spec)
    design = make_design(spec)
    names = [p.name for p in spec.parameters]
    natural = design.natural
    rows = [({n: float(natural.loc[i, n]) for n in names},
             {n: float(design.coded.loc[i, n]) for n in names},
             str(natural.loc[i, "point_type"]) if "point_type" in natural else None)
            for i in natural.index]  # fmt: skip
    mid = centre(spec)
    rows += [(dict(mid), dict.fromkeys(names, 0.0), "replicate")] * spec.replicates
    seen: Counter = Counter()
    points, inputs = [], {}
    for index, (values, coded, point_type) in enumerate(rows):
        signature = tuple(round(values[n], 12) for n in names)
        seed = spec.seed + seen[signature]
        seen[signature] += 1
        point = point_inputs(spec, scaling, values, seed)
        key = content_key(point)
        points.append(PlannedPoint(key=key, design_index=index, role="design", coded=coded,
                                   natural=values, seed=seed, point_type=point_type))  # fmt: skip
        inputs[key] = point
    return CalibrationPlan(design=design, points=tuple(points), inputs=inputs, scaling=scaling)

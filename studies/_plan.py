"""From a study spec to the list of simulation inputs, one per design point.

Each point's inputs hold everything that determines its result (geometry in SI, material name
with overrides, operating point, mode, fidelity, packing seed, solver version), and its key is
the hash of exactly those inputs. Every point is checked here, before anything runs (its geometry
built, its material and operating point checked as the simulation would): the material first,
then each factor's range, then every design point, so that bad input ends with one message
naming the field, the rule and the value instead of a study of failed points.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from screwdoe.studies._hashing import content_key
from screwdoe.studies._spec import SpecError, StudySpec
from screwdoe.studies._store import PlannedPoint

DESIGN_GENERATORS = {
    "ccd": "central_composite",
    "bbd": "box_behnken",
    "ff": "full_factorial",
    "frac": "fractional_factorial",
    "pb": "plackett_burman",
    "lhs": "latin_hypercube",
    "ofat": "one_factor_at_a_time",
    "grid": "level_grid",
    "crossed": "crossed",
}


@dataclass(frozen=True)
class StudyPlan:
    """The design and the inputs of every point (design points first, then replicates)."""

    design: object  # screwdoe.doe.Design
    points: tuple[PlannedPoint, ...]
    inputs: Mapping[str, Mapping]  # key -> simulation inputs

    def natural_frame(self) -> pd.DataFrame:
        """One row per planned point: design index, point type, seed and natural values."""
        return pd.DataFrame.from_records(
            [
                {
                    "design_index": p.design_index,
                    "point_type": p.point_type,
                    "seed": p.seed,
                    **p.natural,
                }
                for p in self.points
            ]
        )


def solver_version() -> str:
    """The version string that enters every point key: the package version and a digest of the
    source of the packages a point's result depends on (solver, geometry), so that results of
    edited code never mix with older ones under the same version number."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        release = version("screwdoe")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        release = "0+unknown"
    return f"{release}+src.{_source_digest()}"


@functools.cache
def _source_digest() -> str:
    from screwdoe import geometry, solver
    from screwdoe.solver._kernel_cache import source_digest

    return source_digest(*(Path(package.__file__).parent for package in (geometry, solver)))


def doe_factors(spec: StudySpec) -> list:
    """The spec's factors as screwdoe.doe.Factor objects, in the units the study file uses."""
    from screwdoe import doe

    return [doe.Factor(f.name, f.low, f.high, unit=f.unit) for f in spec.factors]


def make_design(spec: StudySpec):
    """Run the design generator named by `[design] type` with the table's other options.

    A crossed design runs its inner and outer parts' generators on their own factors
    (`[design.inner]`, `[design.outer]`) and crosses them (`screwdoe.doe.crossed`)."""
    from screwdoe import doe

    if spec.design["type"] != "crossed":
        return _generate(doe_factors(spec), spec.design, "design")
    by_name = {f.name: f for f in doe_factors(spec)}
    inner, outer = (
        _generate(
            [by_name[n] for n in spec.design[part]["factors"]],
            {k: v for k, v in spec.design[part].items() if k != "factors"},
            f"design.{part}",
        )
        for part in ("inner", "outer")
    )
    try:
        return doe.crossed(inner, outer)
    except ValueError as exc:
        raise SpecError(f"design: {exc}") from None


def _generate(factors: list, table, where: str):
    from screwdoe import doe

    options = {k: v for k, v in table.items() if k != "type"}
    generator = getattr(doe, DESIGN_GENERATORS[table["type"]])
    accepted = inspect.signature(generator).parameters
    for key in options:
        if key not in accepted:
            allowed = ", ".join(p for p in accepted if p != "factors")
            raise SpecError(
                f"unknown key {where}.{key} for type {table['type']!r}; allowed: {allowed}"
            )
    try:
        return generator(factors, **options)
    except ValueError as exc:
        raise SpecError(f"{where}: {exc}") from None


#: numba threads of every design point (see studies._evaluate): one, so that a point's result
#: does not depend on how many workers share the machine.
POINT_THREADS = 1


def point_inputs(spec: StudySpec, natural: Mapping[str, float], seed: int) -> dict:
    """Simulation inputs for one point: the baseline with the factor values applied (SI)."""
    geometry = dict(spec.geometry)
    operating = dict(spec.operating)
    material = {"name": spec.material["name"], "overrides": dict(spec.material["overrides"])}
    if material["name"].endswith(".toml"):  # a material file: its content decides the result
        material["sha256"] = hashlib.sha256(Path(material["name"]).read_bytes()).hexdigest()
    for key in ("batch_time_min",):
        if key in spec.material:
            material[key] = spec.material[key]
    for factor in spec.factors:
        value = factor.to_si(float(natural[factor.name]))
        if factor.section == "geometry":
            geometry[factor.target] = value
        elif factor.section == "operating":
            operating[factor.target] = value
        elif factor.target in material or factor.target == "batch_time_min":
            material[factor.target] = value
        else:
            material["overrides"][factor.target] = value
    inputs = {
        "geometry": geometry,
        "material": material,
        "operating": operating,
        "mode": spec.mode,
        "fidelity": spec.fidelity,
        "seed": int(seed),
        "numba_threads": POINT_THREADS,
        "solver_version": solver_version(),
    }
    if spec.inlet is not None:
        inputs["inlet"] = dict(spec.inlet)
    return inputs


def check_point(inputs: Mapping, where: str) -> None:
    """Check one point's inputs as its simulation would, without running it.

    Builds the point's ScrewConveyor and bulk material (with its overrides) and applies the
    simulation's input rules (`studies._checks.check_simulation`: speed, fill, feed rate, mode,
    fidelity, the clearance against the flight height).

    Parameters
    ----------
    inputs : mapping
        The point's simulation inputs (`point_inputs`).
    where : str
        What the point is, put in front of the message ("design point 3 (speed_rpm=-10)").

    Raises
    ------
    SpecError
        "<where>: <field> must ..., got <value>" for the first rule the point breaks.
    """
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.studies._checks import check_simulation
    from screwdoe.studies._evaluate import build_material, inlet_options

    fidelity = inputs["fidelity"]
    try:
        if isinstance(fidelity, Mapping):  # a rung of a custom resolution ladder
            from screwdoe.studies._evaluate import point_fidelity

            fidelity = point_fidelity(fidelity)
        conveyor = ScrewConveyor(**inputs["geometry"])
        material = build_material(inputs["material"])
        check_simulation(
            conveyor,
            material,
            {**inputs["operating"], **inlet_options(inputs)},
            mode=inputs["mode"],
            fidelity=fidelity,
            seed=inputs["seed"],
        )
    except (TypeError, ValueError) as exc:
        raise SpecError(f"{where}: {exc}") from None


def check_material(spec: StudySpec) -> None:
    """The study's material: a library name, and overrides the material accepts.

    Raises
    ------
    SpecError
        "material.name must be one of ..., got ..." for an unknown name (a name ending in
        ".toml" is a material file, `screwdoe.solver.materials.load`);
        "material.overrides: ..." for an override the material refuses.
    """
    from screwdoe.solver import materials
    from screwdoe.studies._evaluate import build_material

    name = spec.material["name"]
    if name not in materials.names() and not name.endswith(".toml"):
        raise SpecError(
            f"material.name must be one of {', '.join(materials.names())} or a material file "
            f"(*.toml), got {name!r}"
        )
    try:
        build_material(spec.material)
    except (TypeError, ValueError) as exc:
        raise SpecError(f"material.overrides: {exc}") from None


def check_factor_ranges(spec: StudySpec) -> None:
    """Every factor's low and high level, with the other factors at their centres.

    The centre point is checked first (a range end is only checked against a valid centre),
    then each factor's ends: a negative speed, a fill above 1 or a clearance wider than the
    flight is refused by name here, before any design point is generated. Every broken end is
    listed, since a rule between two fields (clearance against the flight height D - d) can
    break at one factor's end because of the other factor's range.

    Raises
    ------
    SpecError
        "design centre (...): ..." when the centre breaks a rule; else
        "factors[i] (name) low = value unit: ...", one such clause per broken end, joined by
        "; ".
    """
    centre = {f.name: 0.5 * (f.low + f.high) for f in spec.factors}
    label = ", ".join(f"{n}={v:g}" for n, v in centre.items())
    check_point(point_inputs(spec, centre, spec.seed), f"design centre ({label})")
    broken = []
    for i, factor in enumerate(spec.factors):
        for end in ("low", "high"):
            value = getattr(factor, end)
            unit = f" {factor.unit}" if factor.unit else ""
            where = f"factors[{i}] ({factor.name}) {end} = {value:g}{unit}"
            try:
                check_point(point_inputs(spec, {**centre, factor.name: value}, spec.seed), where)
            except SpecError as exc:
                broken.append(str(exc))
    if broken:
        raise SpecError("; ".join(broken))


def plan_study(spec: StudySpec) -> StudyPlan:
    """The design and the simulation inputs of every point.

    Points with identical factor settings (centre points, replicates) get successive packing
    seeds (spec seed, +1, +2 ...) so that replicates measure the packing-to-packing scatter
    (pure error). `replicates` adds that many extra centre runs.

    Raises
    ------
    SpecError
        Before any design is generated, for an unknown material or a refused override
        (`check_material`) and a factor level that breaks a rule (`check_factor_ranges`); then
        for design options the generator refuses, and for a design point whose inputs break a
        rule (naming the point, its values and the rule; `check_point`).
    """
    check_material(spec)
    check_factor_ranges(spec)
    design = make_design(spec)
    natural = design.natural
    names = [f.name for f in spec.factors]
    rows = [
        (
            int(i),
            {n: float(natural.loc[i, n]) for n in names},
            str(natural.loc[i, "point_type"]) if "point_type" in natural else None,
            int(natural.loc[i, "run_order"]) if "run_order" in natural else None,
        )
        for i in natural.index
    ]
    if spec.replicates:
        centre = {f.name: 0.5 * (f.low + f.high) for f in spec.factors}
        start = len(rows)
        rows += [(start + r, dict(centre), "replicate", None) for r in range(spec.replicates)]
    seen: Counter = Counter()
    points, inputs = [], {}
    for position, (index, values, point_type, run_order) in enumerate(rows):
        signature = tuple(round(values[n], 12) for n in names)
        seed = spec.seed + seen[signature]
        seen[signature] += 1
        point = point_inputs(spec, values, seed)
        label = ", ".join(f"{n}={values[n]:g}" for n in names)
        check_point(point, f"design point {position + 1} ({label})")
        key = content_key(point)
        coded = {
            f.name: float(design.coded.loc[index, f.name]) if index in design.coded.index else 0.0
            for f in spec.factors
        }
        points.append(
            PlannedPoint(
                key=key,
                design_index=position,
                role="design",
                coded=coded,
                natural=values,
                seed=seed,
                run_order=run_order,
                point_type=point_type,
            )
        )
        inputs[key] = point
    plan = StudyPlan(design=design, points=tuple(points), inputs=inputs)
    if spec.multifidelity is not None:
        from screwdoe.studies._multifidelity_study import check_plan

        check_plan(spec, plan)
    return plan

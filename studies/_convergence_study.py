"""Convergence evidence for one operating point: the same conveyor at three or more resolutions.

A convergence spec (TOML) names one conveyor, material and operating point, the responses, and
a ladder of resolutions in ``[convergence] levels``: preset names (``"quick"``, ``"fine"``) or
parcel diameters with their unit (``"8mm"``), the latter taking the numerics of ``base``
(:func:`solver._fidelity.derive`). Each level runs ``replicates`` packing seeds. The runs go
through the same resumable store and runner as studies (role ``"convergence"``), so an
interrupted run resumes and a repeated one reuses every finished level.

For each response the level means (replicate mean; standard error from the batch-means errors
and, with replicates, the seed-to-seed scatter, whichever is larger) go to
:func:`screwdoe.surrogate.assess_convergence` against the resolved largest parcel diameter: relative
change between the two finest levels, monotonicity, observed order, extrapolated value and a
grid-convergence-index band (Roache) where the sequence allows it.

Example::

    name = "seed004-centre"
    mode = "full"
    [geometry] ...
    [material]
    name = "alumina-abrasive"
    [operating]
    speed_rpm = 200
    [responses]
    power = { unit = "W" }
    [convergence]
    base = "fine"
    levels = ["smoke", "quick", "fine", "4.2mm"]
    replicates = 1
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from screwdoe.studies._spec import (
    FIDELITIES,
    MODES,
    SpecError,
    StudySpec,
    _check_choice,
    _check_keys,
    _geometry,
    _integer,
    _material,
    _operating,
    _string,
    inlet_table,
)
from screwdoe.studies._units import parse_length

_TOP_KEYS = {"name", "description", "mode", "seed", "geometry", "material", "operating", "inlet",
             "responses", "convergence"}  # fmt: skip

#: Role of the convergence runs in the store.
ROLE = "convergence"


@dataclass(frozen=True)
class Level:
    """One rung: a preset name, or a fixed largest parcel diameter (m) on ``base``'s numerics."""

    label: str
    preset: str
    parcel_diameter: float | None = None

    def fidelity(self):
        """The solver Fidelity of this rung."""
        from screwdoe.solver import _fidelity

        if self.parcel_diameter is None:
            return _fidelity.get(self.preset)
        return _fidelity.derive(self.preset, parcel_diameter=self.parcel_diameter)

    def inputs_value(self):
        """How the rung is written into a point's inputs (hashable, rebuilt by the worker)."""
        if self.parcel_diameter is None:
            return self.preset
        return {"preset": self.preset, "parcel_diameter": self.parcel_diameter}


@dataclass(frozen=True)
class ConvergenceSpec:
    """A validated convergence spec (see the module docstring)."""

    name: str
    description: str
    mode: str
    seed: int
    geometry: Mapping
    material: Mapping
    operating: Mapping
    responses: Mapping[str, str]  # name -> unit
    levels: tuple[Level, ...]
    replicates: int
    text: str = field(repr=False, default="")
    inlet: Mapping | None = None

    def as_study(self) -> StudySpec:
        """The point as a factor-less study (for the shared point-input builder)."""
        return StudySpec(
            name=self.name, description=self.description, fidelity=self.levels[0].preset,
            mode=self.mode, seed=self.seed, replicates=0, geometry=self.geometry,
            material=self.material, operating=self.operating, factors=(), design={},
            responses=(), goals=(), confirmation=False, text=self.text, inlet=self.inlet,
        )  # fmt: skip


def parse_convergence_spec(text: str, *, source: str = "<spec>") -> ConvergenceSpec:
    """Validate a convergence spec given as TOML text.

    Raises
    ------
    SpecError
        Naming the field, the rule and the value.
    """
    from screwdoe.studies._evaluate import RESPONSE_ATTRIBUTES

    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: not valid TOML: {exc}") from None
    _check_keys("", raw, _TOP_KEYS, required=("name", "geometry", "material", "operating",
                                               "responses", "convergence"))  # fmt: skip
    responses = raw["responses"]
    if not isinstance(responses, Mapping) or not responses:
        raise SpecError("responses must be a non-empty table, got " + repr(responses))
    units = {}
    for name, table in responses.items():
        _check_choice(f"responses.{name}", name, tuple(RESPONSE_ATTRIBUTES))
        units[name] = _string(f"responses.{name}.unit", dict(table).get("unit", ""))
    conv = raw["convergence"]
    _check_keys("convergence", conv, {"levels", "base", "replicates"}, required=("levels",))
    base = _check_choice("convergence.base", conv.get("base", "fine"), FIDELITIES)
    levels = _levels(conv["levels"], base)
    mode = _check_choice("mode", raw.get("mode", "periodic"), MODES)
    return ConvergenceSpec(
        name=_string("name", raw["name"]),
        description=_string("description", raw.get("description", "")),
        mode=mode,
        seed=_integer("seed", raw.get("seed", 0), minimum=0),
        geometry=_geometry(raw["geometry"]),
        material=_material(raw["material"]),
        operating=_operating(raw["operating"]),
        responses=units,
        levels=levels,
        replicates=_integer("convergence.replicates", conv.get("replicates", 1), minimum=1),
        text=text,
        inlet=inlet_table(raw.get("inlet"), mode),
    )


def load_convergence_spec(path: str | Path) -> ConvergenceSpec:
    """Read and validate a convergence spec file."""
    path = Path(path)
    return parse_convergence_spec(path.read_text(), source=str(path))


def _levels(items, base: str) -> tuple[Level, ...]:
    if not isinstance(items, list) or len(items) < 2:
        raise SpecError(f"convergence.levels must be a list of at least 2 levels, got {items!r}")
    out = []
    for i, item in enumerate(items):
        where = f"convergence.levels[{i}]"
        if isinstance(item, str) and item in FIDELITIES:
            out.append(Level(label=item, preset=item))
        else:
            if not isinstance(item, str):
                raise SpecError(f"{where} must be a preset or a length with its unit, got {item!r}")
            try:
                d = parse_length(item, field=where, require_unit=True)
            except ValueError as exc:
                raise SpecError(str(exc)) from None
            if not d > 0.0:
                raise SpecError(f"{where} must be a preset or a length > 0, got {item!r}")
            out.append(Level(label=f"{1e3 * d:.4g}mm", preset=base, parcel_diameter=d))
    if len({lv.label for lv in out}) != len(out):
        raise SpecError(f"convergence.levels must not repeat a level, got {items!r}")
    return tuple(out)


@dataclass(frozen=True)
class ConvergencePlan:
    """The runs of a convergence spec: one planned point per (level, replicate)."""

    points: tuple  # PlannedPoint
    inputs: Mapping[str, Mapping]
    parcel_diameters: tuple[float, ...]  # per level, m (resolved)


def plan_convergence(spec: ConvergenceSpec) -> ConvergencePlan:
    """Inputs of every run, each level's resolved parcel diameter; checks every run first."""
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import _fidelity
    from screwdoe.studies._hashing import content_key
    from screwdoe.studies._plan import check_point, point_inputs
    from screwdoe.studies._resolution import point_resolution
    from screwdoe.studies._store import PlannedPoint

    study = spec.as_study()
    points, inputs, diameters = [], {}, []
    for index, level in enumerate(spec.levels):
        fidelity = level.fidelity()
        base = point_inputs(study, {}, spec.seed)
        check_point({**base, "fidelity": fidelity}, f"convergence level {level.label}")
        d, _ = point_resolution(base, fidelity)
        depth = _fidelity.channel_depth(ScrewConveyor(**base["geometry"]))
        across = _fidelity.MIN_DIAMETERS_ACROSS
        if d > depth / across * (1.0 + 1e-9):
            raise SpecError(
                f"convergence.levels[{index}] must leave at least {across:g} parcels across the "
                f"{1e3 * depth:.4g} mm channel (at most {1e3 * depth / across:.4g} mm), "
                f"got {1e3 * d:.4g} mm"
            )
        diameters.append(d)
        for r in range(spec.replicates):
            point = {**point_inputs(study, {}, spec.seed + r), "fidelity": level.inputs_value()}
            key = content_key(point)
            points.append(
                PlannedPoint(
                    key=key,
                    design_index=index * spec.replicates + r,
                    role=ROLE,
                    coded={},
                    natural={"parcel_diameter_mm": 1e3 * d, "level": float(index)},
                    seed=spec.seed + r,
                    point_type=level.label,
                )
            )
            inputs[key] = point
    return ConvergencePlan(tuple(points), inputs, tuple(diameters))


@dataclass(frozen=True)
class ConvergenceOutcome:
    """What a convergence run produced: per-level table, evidence per response, files."""

    out_dir: Path
    table: pd.DataFrame
    evidence: Mapping  # response -> screwdoe.surrogate.ConvergenceEvidence
    figures: Mapping[str, Path]
    done: int
    failed: int

    def to_dict(self) -> dict:
        return {
            "out_dir": str(self.out_dir),
            "done": self.done,
            "failed": self.failed,
            "levels": self.table.to_dict(orient="records"),
            "evidence": {k: v.to_dict() for k, v in self.evidence.items()},
        }


def level_table(spec: ConvergenceSpec, plan: ConvergencePlan, frame: pd.DataFrame) -> pd.DataFrame:
    """One row per level: parcel diameter, runs done, and each response's mean and error.

    The error of a level mean is the larger of the batch-means error of the mean,
    sqrt(sum se_i^2) / n, and, with two or more replicates, the seed scatter s / sqrt(n).
    """
    rows = []
    done = frame[frame["status"] == "done"] if len(frame) else frame
    for index, level in enumerate(spec.levels):
        runs = done[done["level"] == index] if len(done) else done
        row = {"level": level.label, "parcel_diameter_mm": 1e3 * plan.parcel_diameters[index],
               "runs": int(len(runs))}  # fmt: skip
        for name in spec.responses:
            values = runs[name].astype(float).to_numpy() if name in runs else []
            errors = runs[f"{name}_stderr"].astype(float).to_numpy() if name in runs else []
            n = len(values)
            mean = float(values.mean()) if n else math.nan
            batch = math.sqrt(float((errors**2).sum())) / n if n and all(errors == errors) else 0.0
            scatter = float(values.std(ddof=1)) / math.sqrt(n) if n > 1 else 0.0
            row[name] = mean
            row[f"{name}_stderr"] = max(batch, scatter) if n else math.nan
        rows.append(row)
    return pd.DataFrame.from_records(rows)


def run_convergence(
    spec: ConvergenceSpec, out_dir: str | Path, pool, *, evaluate=None, progress: bool = True
) -> ConvergenceOutcome:
    """Run (or resume) a convergence spec in ``out_dir`` on ``pool`` and write its evidence.

    Writes ``levels.csv`` (one row per level), ``convergence.json`` (the evidence of every
    response), ``convergence.html`` and one PNG per response in ``figures/``.
    """
    from screwdoe.studies._campaign import package_versions
    from screwdoe.studies._runner import PointTask, run_points
    from screwdoe.studies._store import RunStore

    if evaluate is None:
        from screwdoe.studies._evaluate import simulate_point as evaluate
    out_dir = Path(out_dir)
    plan = plan_convergence(spec)
    with RunStore(out_dir) as store:
        store.bind_study(spec.name, spec.text, spec.as_study().spec_hash, package_versions())
        store.plan(plan.points)
        tasks = [PointTask(p.key, plan.inputs[p.key]) for p in plan.points]
        run_points(store, tasks, evaluate, pool, progress=progress, label="resolution levels")
        frame = store.points_frame(ROLE)
        counts = store.progress()
    return write_convergence(spec, plan, frame, out_dir, done=counts.done, failed=counts.failed)


def write_convergence(spec, plan, frame, out_dir: Path, *, done: int, failed: int):
    """The per-level table, the evidence per response and its files, from stored runs."""
    import json

    from screwdoe import surrogate

    table = level_table(spec, plan, frame)
    out_dir.mkdir(parents=True, exist_ok=True)
    table.to_csv(out_dir / "levels.csv", index=False)
    figures_dir = out_dir / "figures"
    figures_dir.mkdir(exist_ok=True)
    evidence, figures = {}, {}
    usable = table[table["runs"] > 0]
    for name, unit in spec.responses.items():
        if len(usable) < 3:
            evidence[name] = _Unassessed(name, f"{len(usable)} of {len(table)} levels finished; "
                                         "three or more are needed")  # fmt: skip
            continue
        try:
            ev = surrogate.assess_convergence(
                usable["parcel_diameter_mm"].to_numpy() / 1e3,
                usable[name].to_numpy(),
                usable[f"{name}_stderr"].to_numpy(),
                response=name,
                unit=unit,
            )
        except ValueError as exc:
            evidence[name] = _Unassessed(name, str(exc))
            continue
        evidence[name] = ev
        path = figures_dir / f"convergence_{name}.png"
        surrogate.plot_convergence(ev, path)
        figures[name] = path
    (out_dir / "convergence.json").write_text(
        json.dumps({k: v.to_dict() for k, v in evidence.items()}, indent=2, default=str)
    )
    _write_html(spec, table, evidence, figures, out_dir / "convergence.html")
    return ConvergenceOutcome(out_dir, table, evidence, figures, done, failed)


@dataclass(frozen=True)
class _Unassessed:
    """A response whose levels could not be assessed (the reason says why)."""

    response: str
    reason: str
    verdict: str = "not assessed"

    def to_dict(self) -> dict:
        return {"response": self.response, "verdict": self.verdict, "reason": self.reason}


#: Report box colour of each convergence verdict.
VERDICT_STATUS = {
    "monotone": "pass",
    "converged_within_noise": "pass",
    "assumed_order": "warn",
    "oscillating": "fail",
    "diverging": "fail",
    "order_failed": "fail",
    "not assessed": "warn",
}


def _write_html(spec, table: pd.DataFrame, evidence, figures, path: Path) -> None:
    from screwdoe.studies._html import HtmlDocument

    doc = HtmlDocument(f"Convergence: {spec.name}")
    if spec.description:
        doc.paragraph(spec.description)
    doc.heading("Levels")
    shown = table.rename(
        columns={"parcel_diameter_mm": "largest parcel (mm)"}
        | {n: f"{n} ({u})" for n, u in spec.responses.items()}
        | {f"{n}_stderr": f"{n} SE ({u})" for n, u in spec.responses.items()}
    )
    doc.table(shown, index=False)
    for name, ev in evidence.items():
        unit = spec.responses[name]
        doc.heading(f"{name} ({unit})")
        lines = [ev.reason]
        if getattr(ev, "relative_change", None) is not None:
            lines.append(
                f"Relative change between the two finest levels: {100 * ev.relative_change:.3g} %."
            )
        if getattr(ev, "extrapolated", None) is not None and ev.verdict == "monotone":
            lines.append(
                f"Extrapolated to zero parcel size: {ev.extrapolated:.4g} {unit}; observed order "
                f"{ev.order:.3g}; GCI of the finest level {100 * ev.gci_fine:.3g} %."
            )
        doc.verdict(VERDICT_STATUS.get(ev.verdict, "warn"), ev.verdict.replace("_", " "), lines)
        if name in figures:
            doc.figure(
                figures[name], caption=f"{name} ({unit}) against the largest parcel diameter"
            )
    doc.write(path)

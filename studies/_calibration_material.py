"""The calibrated material as a TOML file in the catalogue's format, with its provenance.

`write_material` writes ``DIR/<output>.toml``: the base material with the best set applied
(every phase, pair and wall value, as ``screwdoe.solver.materials.load`` reads them back), and a
``[calibration]`` table recording how the values were found: the spec and its hash, the commit
of the code, the fidelity and the scaling the bulk tests ran at, the parameters and their
consistent ranges, each target with the surrogates' prediction and the confirmation run's
measurement. ``screwdoe simulate --material DIR/<output>.toml``, a study's ``[material] name =
"DIR/<output>.toml"`` and ``screwdoe.solver.materials.get`` accept the file.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import time
from pathlib import Path

import screwdoe._validation as _validate
from screwdoe.studies._calibration_tests import QUANTITIES

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def code_commit() -> str:
    """The git commit of the code that ran (``+dirty`` with uncommitted changes), or
    "unknown" outside a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        git = ["git", "-C", str(root)]
        options = {"capture_output": True, "text": True, "timeout": 10, "check": True}
        head = subprocess.run([*git, "rev-parse", "HEAD"], **options).stdout.strip()
        dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], **options)
        dirty = dirty.stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty.strip() else "")


def toml_value(value) -> str:
    """One TOML value: strings quoted and escaped, floats exact (``repr``), lists and inline
    tables of those.

    Raises
    ------
    ValueError
        For a non-finite float or a type TOML cannot hold.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(_validate.finite("material file values", value))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=True)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {toml_value(v)}" for k, v in value.items()) + " }"
    if hasattr(value, "item"):
        return toml_value(value.item())
    raise ValueError(f"material file values must be TOML values, got {type(value).__name__}")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _table(header: str | None, values: dict) -> list[str]:
    lines = [header] if header else []
    lines += [f"{_key(k)} = {toml_value(v)}" for k, v in values.items() if v is not None]
    return lines + [""]


def _resistance_class(value: float) -> str:
    from screwdoe.geometry import PROGRESS_RESISTANCE_CLASSES

    for name, lam in PROGRESS_RESISTANCE_CLASSES.items():
        if lam == value:
            return name
    raise ValueError(
        f"progress_resistance must be one of the DIN 15262 classes "
        f"{dict(PROGRESS_RESISTANCE_CLASSES)} to be written, got {value!r}"
    )


def material_document(spec, material, solution, confirmation, scaling, n_points: int) -> str:
    """The TOML text of the calibrated ``material`` (a BulkMaterial with the best set applied).

    Parameters
    ----------
    spec : CalibrationSpec
    material : screwdoe.solver.materials.BulkMaterial
    solution : screwdoe.studies._calibration_fit.InverseSolution
    confirmation : screwdoe.studies._calibration_fit.ConfirmationCheck or None
    scaling : screwdoe.studies._calibration_plan.Scaling
    n_points : int
        Design points the surrogates were fitted on.
    """
    name = spec.output_name
    best = ", ".join(f"{p} {v:.4g}" for p, v in solution.best.items())
    confirmed = "no confirmation run" if confirmation is None else (
        "confirmed" if confirmation.confirmed else "NOT confirmed")  # fmt: skip
    targets = "; ".join(f"{t.quantity} {t.value:g} +- {t.uncertainty:g} "
                        f"{QUANTITIES[t.quantity].unit}" for t in spec.targets)  # fmt: skip
    values = {t.quantity: t.value for t in spec.targets}
    head = {
        "name": name,
        "cohesion_model": material.cohesion_model or "none",
        "rolling_model": material.rolling_model,
        "bulk_density": values.get("bulk_density", material.bulk_density),
        "angle_of_repose_deg": values.get("angle_of_repose_deg", material.angle_of_repose_deg),
        "progress_resistance_class": _resistance_class(material.progress_resistance),
        "coarse_graining": material.coarse_graining,
        "source": f"{material.name} ({material.source}); {best} calibrated by screwdoe "
                  f"calibrate ({spec.name}) on {targets}",
        "notes": f"{confirmed}; bulk tests at fidelity {spec.fidelity!r}, scale "
                 f"{scaling.scale:.4g}, particle E {scaling.youngs_modulus:.3g} Pa "
                 f"({scaling.source}); the [calibration] table records the run"
                 + (f"; the base material's notes: {material.notes}" if material.notes else ""),
    }  # fmt: skip
    lines = [f"# {name}: {material.name} calibrated by `screwdoe calibrate` ({spec.name}).",
             "# Written by studies._calibration_material; the [calibration] table is its record.",
             ""]  # fmt: skip
    lines += _table(None, head)
    for ref in material.references:
        lines += _table("[[references]]", {"label": ref.label, "citation": ref.citation,
                                            "gives": ref.gives})  # fmt: skip
    lines += _table("[[references]]", {
        "label": spec.name, "citation": f"screwdoe calibrate {spec.name} (spec sha256 "
        f"{spec.spec_hash[:16]}, code {code_commit()})",
        "gives": f"{', '.join(solution.best)}: calibrated on the bulk tests",
    })  # fmt: skip
    for p in material.phases:
        lines += _table("[[phases]]", {"name": p.name, "radius": p.radius, "density": p.density,
                                       "youngs_modulus": p.youngs_modulus,
                                       "poisson_ratio": p.poisson_ratio,
                                       "count_fraction": p.count_fraction,
                                       "bulk_density": p.bulk_density})  # fmt: skip
    for c in material.contacts:
        lines += _table("[[contacts]]", {"pair": [c.first, c.second], **c.coefficients()})
    w = material.wall
    lines += _table("[wall]", {"name": w.name, "density": w.density,
                               "youngs_modulus": w.youngs_modulus,
                               "poisson_ratio": w.poisson_ratio,
                               "archard_wear_coefficient": w.archard_wear_coefficient,
                               "hardness": w.hardness, "source": w.source})  # fmt: skip
    lines += _calibration_tables(spec, solution, confirmation, scaling, n_points)
    return "\n".join(lines).rstrip() + "\n"


def _calibration_tables(spec, solution, confirmation, scaling, n_points: int) -> list[str]:
    ranges = solution.ranges
    record = {
        "spec": spec.name,
        "spec_sha256": spec.spec_hash,
        "commit": code_commit(),
        "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "base_material": spec.material["name"],
        "fidelity": spec.fidelity,
        "scale": scaling.scale,
        "youngs_modulus": scaling.youngs_modulus,
        "parcel_radius": scaling.radius,
        "scaling": scaling.source,
        "design": spec.design["type"],
        "points": n_points,
        "verdict": solution.verdict.headline,
        "confirmed": None if confirmation is None else confirmation.confirmed,
        "parameters": {p: float(v) for p, v in solution.best.items()},
        "fields": {p.name: list(p.fields) for p in spec.parameters},
        "consistent_low": {p: _finite(ranges.loc[p, "consistent_low"]) for p in ranges.index},
        "consistent_high": {p: _finite(ranges.loc[p, "consistent_high"]) for p in ranges.index},
    }
    record = {k: v for k, v in record.items()
              if v is not None and not (isinstance(v, dict) and None in v.values())}  # fmt: skip
    lines = _table("[calibration]", record)
    for t in spec.targets:
        row = {"quantity": t.quantity, "unit": QUANTITIES[t.quantity].unit, "value": t.value,
               "uncertainty": t.uncertainty, "source": t.source,
               "predicted": float(solution.predictions.loc[t.quantity, "predicted"])}  # fmt: skip
        if confirmation is not None:
            c = confirmation.table.loc[t.quantity]
            row.update(confirmation=float(c["measured"]), confirmation_se=_finite(c["measured_se"]),
                       within=bool(c["within"]))  # fmt: skip
        lines += _table("[[calibration.targets]]", row)
    return lines


def _finite(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def write_material(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole, once ``screwdoe.solver.materials.load`` has read it back (a
    partial or refused file is never left under the name).

    Raises
    ------
    ValueError
        When the written file does not load.
    """
    from screwdoe.solver import materials

    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    try:
        materials.load(partial)
    except ValueError:
        partial.unlink()
        raise
    partial.replace(path)
    return path

"""The resolution guard: which responses a study's fidelity cannot resolve, before it runs.

For every planned point the chosen fidelity is resolved (cheap: no simulation) and its largest
parcel diameter is compared with the point's flight-housing clearance. Where a parcel is not
smaller than the clearance, no particle can enter the gap, so the clearance cannot act on the
flow through the gap, on the drive power or on the flight's shear intensity (seed 004 found
clearance the dominant factor of the last two). The guard says so once per study, naming the
points, the factor and the finest preset of the ladder that would resolve them; the report
carries the same flag next to the affected responses.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from screwdoe.studies._spec import RESPONSE_FIELDS

#: Responses that act through the flight-housing gap (leakage, rim drag, rim wear): every
#: conveyor response a spec can name.
GAP_RESPONSES = RESPONSE_FIELDS

#: The ladder from coarse to fine (screwdoe.solver._fidelity presets).
LADDER = ("smoke", "quick", "fine", "paper")


@dataclass(frozen=True)
class PointResolution:
    """One planned point's resolved parcel size against its clearance (lengths in m)."""

    design_index: int
    parcel_diameter: float
    clearance: float
    resolved: bool


@dataclass(frozen=True)
class ResolutionFlag:
    """Responses a study cannot resolve at its fidelity, and what would resolve them.

    Attributes
    ----------
    factor : str
        The spec factor that acts through the unresolved scale (the clearance factor's name, or
        "clearance" when the clearance is held fixed).
    fidelity : str
    points : tuple of int
        1-based design-point numbers whose parcels do not fit the gap.
    parcel_diameters : tuple of float
        Their largest parcel diameters, m.
    clearances : tuple of float
        Their clearances, m.
    responses : tuple of str
        The study's responses that act through the gap.
    remedies : tuple of (str, tuple of int)
        For each finer preset of the ladder, the flagged points it is the coarsest to resolve.
    unresolvable : tuple of int
        Flagged points no preset resolves (the material's own particles do not fit the gap).
    """

    factor: str
    fidelity: str
    points: tuple[int, ...]
    parcel_diameters: tuple[float, ...]
    clearances: tuple[float, ...]
    responses: tuple[str, ...]
    remedies: tuple[tuple[str, tuple[int, ...]], ...]
    unresolvable: tuple[int, ...]

    @property
    def remedy(self) -> str | None:
        """The coarsest preset that resolves every flagged point, or None if none does."""
        if self.unresolvable or not self.remedies:
            return None
        return self.remedies[-1][0]

    def message(self) -> str:
        """One line for the log and the report."""
        d_lo, d_hi = 1e3 * min(self.parcel_diameters), 1e3 * max(self.parcel_diameters)
        c_lo, c_hi = 1e3 * min(self.clearances), 1e3 * max(self.clearances)
        where = _number_list(self.points)
        parts = [f"fidelity {name!r} resolves {_count(pts)}" for name, pts in self.remedies]
        if self.unresolvable:
            parts.append(
                f"no preset resolves point{'s' if len(self.unresolvable) > 1 else ''} "
                f"{_number_list(self.unresolvable)} (the material's own particles do not fit "
                "the gap)"
            )
        remedy = "; ".join(parts)
        return (
            f"{', '.join(self.responses)}: the effect of {self.factor} is not resolved at "
            f"fidelity {self.fidelity!r}: at design point{'s' if len(self.points) > 1 else ''} "
            f"{where} the parcels ({_span(d_lo, d_hi)} mm) are not smaller than the clearance "
            f"({_span(c_lo, c_hi)} mm), so no particle enters the flight-housing gap; {remedy}"
        )

    def to_dict(self) -> dict:
        return {
            "factor": self.factor,
            "fidelity": self.fidelity,
            "points": list(self.points),
            "parcel_diameters": list(self.parcel_diameters),
            "clearances": list(self.clearances),
            "responses": list(self.responses),
            "remedies": {name: list(pts) for name, pts in self.remedies},
            "unresolvable": list(self.unresolvable),
            "message": self.message(),
        }


def point_resolution(inputs: Mapping, fidelity) -> tuple[float, float]:
    """(largest parcel diameter, clearance) in m of one point's inputs at ``fidelity`` (a
    preset name, a Fidelity, or a point's ``{"preset", "parcel_diameter"}`` form)."""
    from screwdoe.geometry import ScrewConveyor
    from screwdoe.solver import _fidelity
    from screwdoe.studies._evaluate import build_material, point_fidelity

    conveyor = ScrewConveyor(**inputs["geometry"])
    material = build_material(inputs["material"])
    preset = point_fidelity(fidelity)
    preset = preset if isinstance(preset, _fidelity.Fidelity) else _fidelity.get(preset)
    resolved = _fidelity.resolve(preset, conveyor, material, inputs["operating"]["speed_rpm"])
    return resolved.parcel_diameter, conveyor.clearance


def resolve_points(plan, fidelity: str) -> list[PointResolution]:
    """Every planned point's parcel size against its clearance at ``fidelity``."""
    out = []
    for point in plan.points:
        d, c = point_resolution(plan.inputs[point.key], fidelity)
        out.append(PointResolution(point.design_index, d, c, bool(d < c)))
    return out


def resolution_guard(spec, plan, fidelity: str | None = None) -> list[ResolutionFlag]:
    """The flags of a planned study (empty when every point's parcels fit its gap).

    Parameters
    ----------
    spec : studies.StudySpec
    plan : screwdoe.studies._plan.StudyPlan
    fidelity : str, optional
        Defaults to the spec's fidelity.
    """
    fidelity = fidelity or spec.fidelity
    checked = resolve_points(plan, fidelity)
    bad = [p for p in checked if not p.resolved]
    responses = tuple(r for r in _response_names(spec) if r in GAP_RESPONSES)
    if not bad or not responses:
        return []
    return [
        ResolutionFlag(
            factor=_clearance_factor(spec),
            fidelity=fidelity,
            points=tuple(p.design_index + 1 for p in bad),
            parcel_diameters=tuple(p.parcel_diameter for p in bad),
            clearances=tuple(p.clearance for p in bad),
            responses=responses,
            **_remedies(plan, fidelity, [p.design_index for p in bad]),
        )
    ]


def _remedies(plan, fidelity: str, indices: list[int]) -> dict:
    """Which finer preset is the coarsest to resolve each flagged point (1-based numbers)."""
    finer = LADDER[LADDER.index(fidelity) + 1 :] if fidelity in LADDER else LADDER
    left = set(indices)
    remedies = []
    for name in finer:
        fixed = sorted(
            p.design_index
            for p in resolve_points(plan, name)
            if p.design_index in left and p.resolved
        )
        if fixed:
            remedies.append((name, tuple(i + 1 for i in fixed)))
            left -= set(fixed)
    return {"remedies": tuple(remedies), "unresolvable": tuple(sorted(i + 1 for i in left))}


def _clearance_factor(spec) -> str:
    for factor in spec.factors:
        if factor.field == "geometry.clearance":
            return factor.name
    return "clearance"


def _response_names(spec) -> list[str]:
    responses = spec.responses
    if isinstance(responses, Mapping):
        return list(responses)
    return [getattr(r, "name", r) for r in responses]


def _count(points) -> str:
    return f"point {points[0]}" if len(points) == 1 else f"{len(points)} of them"


def _span(lo: float, hi: float) -> str:
    return f"{lo:.3g}" if abs(hi - lo) < 5e-4 else f"{lo:.3g}-{hi:.3g}"


def _number_list(numbers) -> str:
    numbers = list(numbers)
    if len(numbers) > 8:
        return ", ".join(str(n) for n in numbers[:8]) + f" and {len(numbers) - 8} more"
    return ", ".join(str(n) for n in numbers)

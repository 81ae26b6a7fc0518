"""Analytic cross-sections, areas and volumes of a screw in its housing (pure functions)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal, get_args

import pandas as pd

import screwdoe._validation as _validate

Housing = Literal["tube", "u-trough"]
"""Housing shapes: a closed round tube, or a U-trough open upward (+z)."""

HOUSINGS: tuple[str, ...] = get_args(Housing)


def check_housing(housing) -> str:
    """`housing` unchanged; ValueError unless it is one of `HOUSINGS`."""
    if housing not in HOUSINGS:
        known = ", ".join(repr(h) for h in HOUSINGS)
        raise ValueError(f"housing must be one of {known}, got {housing!r}")
    return housing


@dataclass(frozen=True)
class FreeSpace:
    """Free (conveying) space of a screw in its housing, per plane and per pitch.

    Attributes
    ----------
    housing_area : float
        Cross-section inside the housing, m2: pi R_h^2 (tube) or pi R_h^2 / 2 + 2 R_h h
        (U-trough up to the top of its sides).
    shaft_area : float
        pi d^2 / 4, m2.
    flight_area : float
        Area the flight cuts from any plane x = const, m2: an annular sector of angle
        2 pi t / p between the shaft and screw radii, pi t (R^2 - r^2) / p.
    cross_section_area : float
        housing_area - shaft_area - flight_area, m2 (the same in every plane x = const).
    volume_per_pitch : float
        cross_section_area * pitch, m3: the housing volume of one pitch minus the shaft and the
        flight volume of one pitch, pi (R^2 - r^2) t.
    """

    housing_area: float
    shaft_area: float
    flight_area: float
    cross_section_area: float
    volume_per_pitch: float

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict (SI units)."""
        return asdict(self)

    def to_frame(self) -> pd.DataFrame:
        """One row per quantity with its value and unit."""
        units = {"volume_per_pitch": "m3"}
        rows = [(k, v, units.get(k, "m2")) for k, v in self.to_dict().items()]
        return pd.DataFrame(rows, columns=["quantity", "value", "unit"]).set_index("quantity")


def housing_area(housing_inner_diameter: float, housing: str, trough_side_height=None) -> float:
    """Cross-section inside the housing, m2 (see `FreeSpace.housing_area`).

    Parameters
    ----------
    housing_inner_diameter : float
        Inner diameter of the tube, or of the U-trough's half-circle bottom, m.
    housing : {"tube", "u-trough"}
        Housing shape.
    trough_side_height : float, optional
        Height of the U-trough's vertical sides above the axis, m; required for "u-trough".

    Returns
    -------
    float
        Area, m2.

    Raises
    ------
    ValueError
        On an unknown housing, a non-positive diameter, or a missing/non-positive side height.
    """
    diameter = _validate.positive("housing_inner_diameter", housing_inner_diameter)
    check_housing(housing)
    radius = diameter / 2.0
    if housing == "tube":
        return math.pi * radius**2
    height = _validate.positive("trough_side_height", trough_side_height)
    return 0.5 * math.pi * radius**2 + 2.0 * radius * height


def free_space(
    *,
    screw_diameter: float,
    shaft_diameter: float,
    pitch: float,
    flight_thickness: float,
    housing_inner_diameter: float,
    housing: Housing = "tube",
    trough_side_height: float | None = None,
) -> FreeSpace:
    """Free cross-section area and free volume per pitch of a single-flight screw in a housing.

    The free volume per pitch is the housing cross-section times the pitch, minus the shaft
    (pi d^2/4 per unit length) and minus the flight volume of one pitch, pi (R^2 - r^2) t with
    t the axial flight thickness. Because a helical flight of axial thickness t cuts the same
    annular sector (angle 2 pi t / p) from every plane x = const, the free cross-section is the
    same everywhere and volume_per_pitch = cross_section_area * pitch exactly.

    Parameters
    ----------
    screw_diameter, shaft_diameter, pitch, flight_thickness : float
        D, d, p and the axial flight thickness t, m.
    housing_inner_diameter : float
        D + 2 * clearance for the conveyors of this package, m.
    housing : {"tube", "u-trough"}, optional
        Housing shape.
    trough_side_height : float, optional
        U-trough side height above the axis, m (only for "u-trough").

    Returns
    -------
    FreeSpace

    Raises
    ------
    ValueError
        If a value is not positive and finite, d >= D, t >= p, the housing is smaller than the
        screw, or the housing is unknown.
    """
    big = _validate.positive("screw_diameter", screw_diameter)
    small = _validate.positive("shaft_diameter", shaft_diameter)
    pitch = _validate.positive("pitch", pitch)
    thickness = _validate.positive("flight_thickness", flight_thickness)
    inner = _validate.positive("housing_inner_diameter", housing_inner_diameter)
    if small >= big:
        raise ValueError(f"shaft_diameter must be < screw_diameter ({big:g} m), got {small:g}")
    if pitch <= thickness:
        raise ValueError(f"pitch must be > flight_thickness ({thickness:g} m), got {pitch:g}")
    if inner < big:
        raise ValueError(
            f"housing_inner_diameter must be >= screw_diameter ({big:g} m), got {inner:g}"
        )
    check_housing(housing)
    if housing == "tube" and trough_side_height is not None:
        raise ValueError(
            f"trough_side_height applies only to housing 'u-trough', got {trough_side_height!r} "
            "with housing 'tube'"
        )
    area_h = housing_area(inner, housing, trough_side_height)
    outer_r, inner_r = big / 2.0, small / 2.0
    area_s = math.pi * inner_r**2
    area_f = math.pi * thickness * (outer_r**2 - inner_r**2) / pitch
    free = area_h - area_s - area_f
    return FreeSpace(
        housing_area=area_h,
        shaft_area=area_s,
        flight_area=area_f,
        cross_section_area=free,
        volume_per_pitch=free * pitch,
    )


def helicoid_area(inner_radius: float, outer_radius: float, pitch: float, angle: float) -> float:
    """Area of a helicoid annulus r <= rho <= R swept through `angle` radians.

    With k = pitch / (2 pi) the surface x = k theta has area element sqrt(rho^2 + k^2) drho dtheta,
    so A = angle/2 * [rho sqrt(rho^2 + k^2) + k^2 ln(rho + sqrt(rho^2 + k^2))] from r to R.

    Parameters
    ----------
    inner_radius, outer_radius : float
        r < R, m.
    pitch : float
        Axial advance per turn, m.
    angle : float
        Swept angle, rad (2 pi per turn).

    Returns
    -------
    float
        Area, m2.
    """
    k = pitch / (2.0 * math.pi)

    def primitive(rho: float) -> float:
        root = math.sqrt(rho * rho + k * k)
        return rho * root + k * k * math.log(rho + root)

    return 0.5 * angle * (primitive(outer_radius) - primitive(inner_radius))

"""Theoretical (volumetric) capacity of a screw conveyor and the inclination factor C."""

from __future__ import annotations

import numpy as np

import screwdoe._validation as _validate

#: Inclination correction factor C of the classical screw conveyor capacity formula
#: Q = (pi/4)(D^2 - d^2) * S * n * rho * phi * C, as pairs (inclination in degrees, C).
#: Values of the DIN 15262 style calculation method as tabulated in screw conveyor design
#: handbooks (the same table appears for LS-type conveyors in the Chinese handbooks, e.g. for
#: JB/T 7679): 0 deg -> 1.0, up to 5 deg -> 0.9, 10 -> 0.8, 15 -> 0.7, 20 -> 0.65. We read these
#: values from a manufacturer's reproduction of the handbook table; the standard's text itself was
#: not available to check. The table ends at 20 deg: steeper conveyors need a dedicated method.
INCLINATION_FACTOR_TABLE: tuple[tuple[float, float], ...] = (
    (0.0, 1.0),
    (5.0, 0.9),
    (10.0, 0.8),
    (15.0, 0.7),
    (20.0, 0.65),
)


def inclination_factor(inclination_deg: float) -> float:
    """Capacity reduction factor C for an upward inclination, from `INCLINATION_FACTOR_TABLE`.

    The handbook table is stepped ("up to 5 deg: 0.9"); read literally it jumps from 1.0 to 0.9
    at 0+ deg, which no conveyor does and which would make capacity-based responses
    discontinuous. We reproduce the tabulated values exactly at 0, 5, 10, 15 and 20 deg and
    interpolate linearly in between (e.g. 7.5 deg -> 0.85).

    Parameters
    ----------
    inclination_deg : float
        Upward inclination of the conveyor axis from the horizontal, degrees, 0 <= . <= 20.

    Returns
    -------
    float
        C, dimensionless, 1.0 at 0 deg.

    Raises
    ------
    ValueError
        If the inclination is not finite, negative, or above 20 deg (outside the table; pass an
        explicit factor to `theoretical_capacity` for steeper conveyors).
    """
    angle = _validate.non_negative("inclination_deg", inclination_deg)
    table = np.asarray(INCLINATION_FACTOR_TABLE)
    top = float(table[-1, 0])
    if angle > top:
        raise ValueError(
            f"inclination_deg must be <= {top:g} for the tabulated inclination factor, got "
            f"{angle:g}; pass inclination_factor explicitly for steeper conveyors"
        )
    return float(np.interp(angle, table[:, 0], table[:, 1]))


def theoretical_mass_flow(
    *,
    swept_area: float,
    pitch: float,
    speed_rpm: float,
    bulk_density: float,
    fill: float = 1.0,
    factor: float = 1.0,
) -> float:
    """Standard volumetric capacity Q = swept_area * pitch * n * rho_bulk * fill * C, in kg/s.

    Parameters
    ----------
    swept_area : float
        (pi/4)(D^2 - d^2), m2.
    pitch : float
        Screw pitch, m (the material advances one pitch per revolution).
    speed_rpm : float
        Screw speed, revolutions per minute, >= 0.
    bulk_density : float
        Loose bulk density, kg/m3, > 0.
    fill : float, optional
        Filling degree of the swept area, 0 < fill <= 1.
    factor : float, optional
        Inclination factor C, 0 < C <= 1.

    Returns
    -------
    float
        Mass flow, kg/s.

    Raises
    ------
    ValueError
        Naming the offending argument.
    """
    swept_area = _validate.positive("swept_area", swept_area)
    pitch = _validate.positive("pitch", pitch)
    speed_rpm = _validate.non_negative("speed_rpm", speed_rpm)
    bulk_density = _validate.positive("bulk_density", bulk_density)
    fill = _validate.in_range("fill", fill, 0.0, 1.0, open_low=True)
    factor = _validate.in_range("inclination_factor", factor, 0.0, 1.0, open_low=True)
    revolutions_per_second = speed_rpm / 60.0
    return swept_area * pitch * revolutions_per_second * bulk_density * fill * factor

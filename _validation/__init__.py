"""Parameter checks shared by every package; each message names the field, the rule and the value.

``positive("pitch", 0.0)`` raises ``ValueError("pitch must be > 0, got 0")``; a ``unit`` is
written after the bound (``"radius must be > 0 m, got -1"``). Each check returns the value as a
float (or int) so that callers validate and convert in one step. The packages import this module
and nothing imports theirs, so it sits below all of them.
"""

from __future__ import annotations

import math
import numbers


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def finite(name: str, value) -> float:
    """`value` as a float; ValueError unless it is a finite real number (bools are rejected)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def positive(name: str, value, *, unit: str = "") -> float:
    """`value` as a float; ValueError unless finite and > 0."""
    value = finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0{_unit(unit)}, got {value:g}")
    return value


def non_negative(name: str, value, *, unit: str = "") -> float:
    """`value` as a float; ValueError unless finite and >= 0."""
    value = finite(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0{_unit(unit)}, got {value:g}")
    return value


def in_range(
    name: str,
    value,
    low: float,
    high: float,
    *,
    open_low: bool = False,
    open_high: bool = False,
    unit: str = "",
) -> float:
    """`value` as a float; ValueError unless low <= value <= high (strict where `open_*`)."""
    value = finite(name, value)
    below = value <= low if open_low else value < low
    above = value >= high if open_high else value > high
    if below or above:
        interval = f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"
        raise ValueError(f"{name} must be in {interval}{_unit(unit)}, got {value:g}")
    return value


# Poisson's ratio of every particle and wall material: [0, 0.5). Isotropic elasticity allows
# (-1, 0.5), but the Rayleigh time that sets every time step (solver._scaling.rayleigh_time,
# 0.1631 nu + 0.8766) is the fit over 0 <= nu < 0.5, and no bulk solid or wall in scope is auxetic.
POISSON_RATIO_LOW = 0.0
POISSON_RATIO_HIGH = 0.5


def poisson_ratio(name: str, value) -> float:
    """`value` as a float; ValueError unless in [0, 0.5) (see ``POISSON_RATIO_LOW``)."""
    return in_range(name, value, POISSON_RATIO_LOW, POISSON_RATIO_HIGH, open_high=True)


def restitution(name: str, value) -> float:
    """`value` as a float; ValueError unless a coefficient of restitution in (0, 1]."""
    return in_range(name, value, 0.0, 1.0, open_low=True)


def probability(name: str, value) -> float:
    """`value` as a float; ValueError unless strictly inside (0, 1).

    For confidence levels and significance levels (alpha), where 0 and 1 give no interval or
    no test.
    """
    return in_range(name, value, 0.0, 1.0, open_low=True, open_high=True)


def positive_int(name: str, value, *, minimum: int = 1) -> int:
    """`value` as an int; ValueError unless it is an integer >= `minimum` (bools are rejected)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value}")
    return value

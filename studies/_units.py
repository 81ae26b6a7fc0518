"""Unit conversion at the input boundary (CLI arguments and study specs).

Inside screwdoe every quantity is SI; values typed by people may carry a unit suffix. Conversion
happens here, once, and nowhere else.
"""

from __future__ import annotations

import re

import screwdoe._validation as _validate

# units per metre; dividing by these keeps decimal inputs exact ("700mm" -> 0.7, not 0.70...01)
_UNITS_PER_METRE = {"m": 1.0, "mm": 1e3, "cm": 1e2, "um": 1e6}
_NUMBER_WITH_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*$")


def units_per_metre(unit: str, *, field: str = "unit") -> float:
    """How many `unit` make a metre ("m", "mm", "cm", "um"); ValueError naming `field` otherwise."""
    try:
        return _UNITS_PER_METRE[unit]
    except KeyError:
        known = ", ".join(sorted(_UNITS_PER_METRE))
        raise ValueError(f"{field} must be one of {known}, got {unit!r}") from None


def parse_length(text: str, *, field: str, require_unit: bool = False) -> float:
    """Parse a length such as "80mm", "0.08m" or "0.08" into metres.

    Parameters
    ----------
    text : str
        A number with an optional unit suffix (m, mm, cm, um); a bare number is metres unless
        `require_unit`.
    field : str
        Name of the quantity, used in error messages.
    require_unit : bool
        Refuse a bare number (the command line, where "80" could mean 80 mm or 80 m).

    Returns
    -------
    float
        The length, m.

    Raises
    ------
    ValueError
        Naming `field` when the text is not a finite number with a known length unit, or is a
        bare number while `require_unit`.
    """
    match = _NUMBER_WITH_UNIT.match(str(text))
    if not match:
        raise ValueError(f"{field} must be a length such as 80mm or 0.08m, got {text!r}")
    number, unit = match.group(1), match.group(2)
    if not unit and require_unit:
        raise ValueError(
            f"{field} must carry a length unit ({number}mm or {number}m), got {text!r}"
        )
    value = _validate.finite(field, float(number))
    return value / units_per_metre(unit or "m", field=f"{field} unit")


def parse_number(text: str, *, field: str) -> float:
    """Parse a finite plain number; ValueError naming `field` otherwise."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number, got {text!r}") from None
    return _validate.finite(field, value)

"""Factors: a named range with the coding between natural and coded units."""

from __future__ import annotations

import keyword
import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Factor:
    """A design factor: a name and a natural range, with coded = (x - centre) / half_range.

    Parameters
    ----------
    name : str
        Column name; a valid Python identifier (e.g. ``"speed_rpm"``, ``"clearance"``).
    low, high : float
        Natural range, ``low < high``. They map to coded -1 and +1.
    unit : str or None
        Unit label of the natural values (e.g. ``"rpm"``, ``"mm"``). A label only: the design
        stays in the units the values were given in; no conversion happens here.

    Raises
    ------
    ValueError
        If the name is not an identifier, a bound is not finite, or ``low >= high``.

    Examples
    --------
    >>> speed = Factor("speed_rpm", 150, 250)
    >>> float(speed.code(200)), float(speed.decode(1.0))
    (0.0, 250.0)
    """

    name: str
    low: float
    high: float
    unit: str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"factor name must be a valid identifier, got {self.name!r}")
        if keyword.iskeyword(self.name):
            raise ValueError(f"factor name must not be a Python keyword, got {self.name!r}")
        for field in ("low", "high"):
            value = getattr(self, field)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(
                    f"factor {self.name} {field} must be a number, got {value!r}"
                ) from None
            if not math.isfinite(number):
                raise ValueError(f"factor {self.name} {field} must be finite, got {value!r}")
            object.__setattr__(self, field, number)
        if not self.low < self.high:
            raise ValueError(
                f"factor {self.name} low must be < high ({self.high:g}), got {self.low:g}"
            )
        if self.unit is not None:
            if not isinstance(self.unit, str) or not self.unit.strip() or "," in self.unit:
                raise ValueError(
                    f"factor {self.name} unit must be a non-empty label without commas, "
                    f"got {self.unit!r}"
                )

    def natural_level(self, value, label: str) -> float:
        """``value`` as a natural level of this factor (float, within [low, high]).

        Raises
        ------
        ValueError
            ``"<label> must be a number"`` or ``"<label> must be within [low, high]"``, with
            the value given.
        """
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{label} must be a number, got {value!r}") from None
        if not (math.isfinite(v) and self.low <= v <= self.high):
            raise ValueError(f"{label} must be within [{self.low:g}, {self.high:g}], got {value!r}")
        return v

    @property
    def centre(self) -> float:
        """Centre of the range, ``(low + high) / 2`` (natural units)."""
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> float:
        """Half the range, ``(high - low) / 2`` (natural units)."""
        return 0.5 * (self.high - self.low)

    def code(self, x):
        """Coded value(s) of natural value(s).

        Parameters
        ----------
        x : float or array_like
            Natural values.

        Returns
        -------
        float or ndarray
            ``(x - centre) / half_range``; same shape as `x`.
        """
        out = (np.asarray(x, dtype=float) - self.centre) / self.half_range
        return float(out) if out.ndim == 0 else out

    def decode(self, c):
        """Natural value(s) of coded value(s).

        Parameters
        ----------
        c : float or array_like
            Coded values.

        Returns
        -------
        float or ndarray
            ``centre + c * half_range``; same shape as `c`.
        """
        c = np.asarray(c, dtype=float)
        # this form maps -1, 0, +1 to exactly low, the centre, high in floating point
        out = 0.5 * ((1.0 - c) * self.low + (1.0 + c) * self.high)
        return float(out) if out.ndim == 0 else out

    @property
    def label(self) -> str:
        """Name with unit for tables, e.g. ``"clearance [mm]"``."""
        return self.name if self.unit is None else f"{self.name} [{self.unit}]"

    def to_dict(self) -> dict:
        """JSON-ready dict (name, low, high, unit)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Factor:
        """Inverse of :meth:`to_dict`."""
        return cls(data["name"], data["low"], data["high"], data.get("unit"))


def as_factors(factors, *, minimum: int = 1, field: str = "factors") -> tuple[Factor, ...]:
    """Validate a factor list (sequence of Factor) or a factor count (int -> x1..xk in [-1, 1]).

    Raises
    ------
    ValueError
        Too few factors, duplicate names, or an element that is not a Factor.
    """
    if isinstance(factors, bool):
        raise ValueError(f"{field} must be a sequence of doe.Factor or a count, got {factors!r}")
    if isinstance(factors, int | np.integer):
        count = int(factors)
        if count < minimum:
            raise ValueError(f"{field} must number at least {minimum}, got {count}")
        return tuple(Factor(f"x{i + 1}", -1.0, 1.0) for i in range(count))
    if isinstance(factors, Factor | str):
        raise ValueError(f"{field} must be a sequence of doe.Factor, got a single {factors!r}")
    try:
        items = tuple(factors)
    except TypeError:
        raise ValueError(
            f"{field} must be a sequence of screwdoe.doe.Factor or a count, got {factors!r}"
        ) from None
    for item in items:
        if not isinstance(item, Factor):
            raise ValueError(f"{field} must contain screwdoe.doe.Factor objects, got {item!r}")
    if len(items) < minimum:
        raise ValueError(f"{field} must number at least {minimum}, got {len(items)}")
    names = [f.name for f in items]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"{field} names must be unique, got duplicates {duplicates}")
    return items

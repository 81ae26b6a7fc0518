"""Coding between natural and coded factor units: coded = (x - centre) / half_range."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

import screwdoe._validation as _validate


@dataclass(frozen=True)
class FactorCoding:
    """How one factor maps between natural and coded units.

    Parameters
    ----------
    name : str
        Column name of the factor (e.g. ``"speed_rpm"``).
    centre, half_range : float
        Coding: ``coded = (natural - centre) / half_range``; the factor's low/high map to -1/+1.
    low, high : float
        The factor's nominal range (natural units) that defines the coding.
    unit : str or None
        Unit of the natural values, for labels only.
    """

    name: str
    centre: float
    half_range: float
    low: float
    high: float
    unit: str | None = None

    def __post_init__(self):
        for field in ("centre", "half_range", "low", "high"):
            _validate.finite(f"factor {self.name} {field}", getattr(self, field))
        if not self.half_range > 0:
            raise ValueError(f"factor {self.name} high must be > low ({self.low}), got {self.high}")

    def code(self, x):
        """Coded value(s) of natural value(s) `x`."""
        return (np.asarray(x, dtype=float) - self.centre) / self.half_range

    def decode(self, c):
        """Natural value(s) of coded value(s) `c`."""
        return np.asarray(c, dtype=float) * self.half_range + self.centre

    def to_dict(self) -> dict:
        """Plain-dict form (JSON-ready)."""
        return asdict(self)

    @classmethod
    def list_from_any(cls, factors) -> list[FactorCoding]:
        """Codings of one factor or a sequence of factors (each as in :meth:`from_any`)."""
        if isinstance(factors, (str, FactorCoding)) or not isinstance(factors, Sequence):
            factors = [factors]
        return [cls.from_any(f) for f in factors]

    @classmethod
    def from_any(cls, factor) -> FactorCoding:
        """Coding of a ``screwdoe.doe.Factor``-like object (name/low/high) or of a column name.

        A plain string names a column that is already coded (centre 0, half-range 1).

        Raises
        ------
        ValueError
            If the object has no name/low/high, or high <= low.
        """
        if isinstance(factor, FactorCoding):
            return factor
        if isinstance(factor, str):
            return cls(name=factor, centre=0.0, half_range=1.0, low=-1.0, high=1.0, unit=None)
        try:
            name, low, high = str(factor.name), float(factor.low), float(factor.high)
        except AttributeError:
            raise ValueError(
                f"factors must be screwdoe.doe.Factor objects (name, low, high) or column names, "
                f"got {factor!r}"
            ) from None
        if not high > low:
            raise ValueError(f"factor {name} high must be > low ({low}), got {high}")
        unit = getattr(factor, "unit", None)
        return cls(
            name=name,
            centre=(low + high) / 2.0,
            half_range=(high - low) / 2.0,
            low=low,
            high=high,
            unit=None if unit is None else str(unit),
        )

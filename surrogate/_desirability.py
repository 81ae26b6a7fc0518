"""Derringer–Suich desirability functions and the composite desirability D.

Each goal maps a predicted response y to an individual desirability d in [0, 1]
(Derringer & Suich 1980, the forms R's ``desirability`` package and Minitab's response
optimiser use):

- ``Maximize(low, high, weight)``: d = 0 for y < low, ((y - low) / (high - low)) ** weight
  between, 1 for y > high.
- ``Minimize(low, high, weight)``: d = 1 for y < low, ((high - y) / (high - low)) ** weight
  between, 0 for y > high.
- ``Target(low, target, high, weight_low, weight_high)``: ((y - low) / (target - low)) **
  weight_low on [low, target], ((high - y) / (high - target)) ** weight_high on
  [target, high], 0 outside [low, high].
- ``InRange(low, high)``: 1 inside [low, high], 0 outside.

A weight above 1 makes a goal harder to satisfy (d falls below the linear ramp), below 1
easier. The composite desirability is Minitab's weighted geometric mean

    D = (prod_i d_i ** r_i) ** (1 / sum_i r_i)

with ``importance`` r_i > 0; equal importances give Derringer and Suich's plain geometric
mean, and D = 0 as soon as any d_i = 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

import screwdoe._validation as _validate

__all__ = ["Goal", "Maximize", "Minimize", "Target", "InRange", "composite_desirability"]


def _finite(name: str, value: float) -> float:
    """`value` through float() (so numeric strings pass), then the shared finite rule."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    return _validate.finite(name, value)


def _positive(name: str, value: float) -> float:
    return _validate.positive(name, _finite(name, value))


class Goal:
    """Base of the desirability goals: ``d = goal(y)`` and the shortfall outside the range.

    Subclasses are frozen dataclasses with ``low``, ``high`` and ``importance`` fields.
    """

    low: float
    high: float
    importance: float

    kind = "goal"

    def __call__(self, y) -> np.ndarray:
        """Individual desirability of the response values.

        Parameters
        ----------
        y : float or (n,) float
            Predicted response values, in the response's units.

        Returns
        -------
        (n,) float or float
            d in [0, 1]; NaN where y is NaN.
        """
        arr = np.asarray(y, dtype=float)
        d = self._d(arr)
        d = np.where(np.isnan(arr), np.nan, d)
        return d if arr.ndim else float(d)

    def _d(self, y: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def shortfall(self, y) -> np.ndarray:
        """How far y lies outside the range where d > 0, in response units (0 inside).

        ``Maximize`` measures only the distance below ``low`` and ``Minimize`` only the
        distance above ``high``; the two-sided goals measure both sides.
        """
        arr = np.asarray(y, dtype=float)
        out = self._shortfall(arr)
        return out if arr.ndim else float(out)

    def _shortfall(self, y: np.ndarray) -> np.ndarray:
        return np.maximum(self.low - y, 0.0) + np.maximum(y - self.high, 0.0)

    @property
    def span(self) -> float:
        """high - low: the scale used to normalise shortfalls."""
        return self.high - self.low

    def describe(self) -> str:
        """A one-line description such as ``target 5.35 in [5, 5.7]``."""
        raise NotImplementedError  # pragma: no cover - abstract

    def to_dict(self) -> dict:
        """The goal as a plain dict with its ``kind``."""
        return {"kind": self.kind, **asdict(self)}

    def _check_order(self) -> None:
        if not self.high > self.low:
            raise ValueError(
                f"{type(self).__name__} high must be > low ({self.low!r}), got {self.high!r}"
            )


@dataclass(frozen=True)
class _Ramp(Goal):
    """A one-sided goal (Maximize, Minimize): d ramps between ``low`` and ``high``.

    ``_rises`` says which way: up from 0 at ``low`` to 1 at ``high`` (Maximize), or down
    from 1 at ``low`` to 0 at ``high`` (Minimize).
    """

    low: float
    high: float
    weight: float = 1.0
    importance: float = 1.0

    _rises = True

    def __post_init__(self):
        name = type(self).__name__
        object.__setattr__(self, "low", _finite(f"{name} low", self.low))
        object.__setattr__(self, "high", _finite(f"{name} high", self.high))
        self._check_order()
        object.__setattr__(self, "weight", _positive(f"{name} weight", self.weight))
        object.__setattr__(self, "importance", _positive(f"{name} importance", self.importance))

    def _d(self, y):
        toward = y - self.low if self._rises else self.high - y
        ramp = np.clip(toward / (self.high - self.low), 0.0, 1.0)
        return ramp**self.weight

    def _shortfall(self, y):
        return np.maximum(self.low - y if self._rises else y - self.high, 0.0)

    def describe(self) -> str:
        at_low, at_high = (0, 1) if self._rises else (1, 0)
        name = type(self).__name__.lower()
        return f"{name}, {at_low} at {self.low:g}, {at_high} at {self.high:g}" + _extras(self)


@dataclass(frozen=True)
class Maximize(_Ramp):
    """Larger is better: d rises from 0 at ``low`` to 1 at ``high``.

    Parameters
    ----------
    low : float
        Lowest acceptable value (d = 0 at and below it).
    high : float
        Value at and above which the response is fully desirable (d = 1).
    weight : float, default 1
        Exponent of the ramp, > 0; above 1 the goal is harder to satisfy.
    importance : float, default 1
        Relative importance in the composite D, > 0.

    Raises
    ------
    ValueError
        When a value is not finite, ``high <= low`` or a weight/importance is not > 0.
    """

    kind = "max"
    _rises = True


@dataclass(frozen=True)
class Minimize(_Ramp):
    """Smaller is better: d falls from 1 at ``low`` to 0 at ``high``.

    Parameters
    ----------
    low : float
        Value at and below which the response is fully desirable (d = 1).
    high : float
        Highest acceptable value (d = 0 at and above it).
    weight : float, default 1
        Exponent of the ramp, > 0; above 1 the goal is harder to satisfy.
    importance : float, default 1
        Relative importance in the composite D, > 0.

    Raises
    ------
    ValueError
        When a value is not finite, ``high <= low`` or a weight/importance is not > 0.
    """

    kind = "min"
    _rises = False


@dataclass(frozen=True)
class Target(Goal):
    """Target is best: d = 1 at ``target``, falling to 0 at ``low`` and at ``high``.

    Parameters
    ----------
    low, target, high : float
        low < target < high, in the response's units.
    weight_low, weight_high : float, default 1
        Exponents of the rising (low..target) and falling (target..high) ramps, > 0.
    importance : float, default 1
        Relative importance in the composite D, > 0.

    Raises
    ------
    ValueError
        When a value is not finite, the order low < target < high fails or a
        weight/importance is not > 0.
    """

    low: float
    target: float
    high: float
    weight_low: float = 1.0
    weight_high: float = 1.0
    importance: float = 1.0

    kind = "target"

    def __post_init__(self):
        for name in ("low", "target", "high"):
            object.__setattr__(self, name, _finite(f"Target {name}", getattr(self, name)))
        if not self.target > self.low:
            raise ValueError(f"Target target must be > low ({self.low!r}), got {self.target!r}")
        if not self.high > self.target:
            raise ValueError(f"Target high must be > target ({self.target!r}), got {self.high!r}")
        for name in ("weight_low", "weight_high", "importance"):
            object.__setattr__(self, name, _positive(f"Target {name}", getattr(self, name)))

    def _d(self, y):
        rising = np.clip((y - self.low) / (self.target - self.low), 0.0, 1.0) ** self.weight_low
        falling = np.clip((self.high - y) / (self.high - self.target), 0.0, 1.0) ** self.weight_high
        return np.where(y <= self.target, rising, falling)

    def describe(self) -> str:
        text = f"target {self.target:g} in [{self.low:g}, {self.high:g}]"
        if self.weight_low != 1.0 or self.weight_high != 1.0:
            text += f", weights {self.weight_low:g}/{self.weight_high:g}"
        if self.importance != 1.0:
            text += f", importance {self.importance:g}"
        return text


@dataclass(frozen=True)
class InRange(Goal):
    """Anything inside [low, high] is fully desirable (d = 1), anything outside is not (0).

    Parameters
    ----------
    low, high : float
        The acceptable range, low < high.
    importance : float, default 1
        Relative importance in the composite D, > 0 (it only matters when d = 1, where it
        has no effect; kept for a uniform interface).

    Raises
    ------
    ValueError
        When a value is not finite, ``high <= low`` or importance is not > 0.
    """

    low: float
    high: float
    importance: float = 1.0

    kind = "range"

    def __post_init__(self):
        object.__setattr__(self, "low", _finite("InRange low", self.low))
        object.__setattr__(self, "high", _finite("InRange high", self.high))
        self._check_order()
        object.__setattr__(self, "importance", _positive("InRange importance", self.importance))

    def _d(self, y):
        return ((y >= self.low) & (y <= self.high)).astype(float)

    def describe(self) -> str:
        return f"in range [{self.low:g}, {self.high:g}]"


def _extras(goal) -> str:
    text = ""
    if goal.weight != 1.0:
        text += f", weight {goal.weight:g}"
    if goal.importance != 1.0:
        text += f", importance {goal.importance:g}"
    return text


def composite_desirability(individual: Mapping[str, object], goals: Mapping[str, Goal]):
    """Composite desirability D: the importance-weighted geometric mean of the d's.

    Parameters
    ----------
    individual : mapping of response name -> float or (n,) float
        Individual desirabilities d_i in [0, 1].
    goals : mapping of response name -> Goal
        The goals, for their importances; every goal must have an entry in `individual`.

    Returns
    -------
    float or (n,) float
        D = (prod d_i ** r_i) ** (1 / sum r_i); exactly 0 wherever any d_i is 0.

    Raises
    ------
    ValueError
        When a goal has no desirability in `individual`, or a d lies outside [0, 1].
    """
    if not goals:
        raise ValueError("goals must name at least one response, got none")
    missing = [name for name in goals if name not in individual]
    if missing:
        raise ValueError(f"individual must have a desirability for every goal, missing {missing}")
    total = sum(goal.importance for goal in goals.values())
    log_sum = 0.0
    any_zero = False
    scalar = True
    for name, goal in goals.items():
        d = np.asarray(individual[name], dtype=float)
        scalar = scalar and d.ndim == 0
        if np.any((d < 0.0) | (d > 1.0)):
            raise ValueError(f"desirability of {name} must lie in [0, 1], got {d}")
        zero = d <= 0.0
        any_zero = any_zero | zero
        with np.errstate(divide="ignore"):
            log_sum = log_sum + goal.importance * np.log(np.where(zero, 1.0, d))
    D = np.where(any_zero, 0.0, np.exp(log_sum / total))
    return float(D) if scalar else D

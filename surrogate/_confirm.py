"""Confirmation runs: simulate at the optimum and compare with the model predictions.

The comparison follows seed 004 Table 4 (predicted vs simulated, error in %). The relative
error there is taken against the prediction:

    relative error = |simulated - predicted| / |predicted| * 100 %

which reproduces both rows of Table 4 at the precision printed: mass flow 5.35 predicted vs
5.31 simulated -> 0.748 % (printed 0.75 %), shear intensity 14 vs 14.56 -> 4.00 % (printed 4 %).
Taking the simulated value as the reference instead would give 3.85 % for shear intensity,
which the paper, printing 0.75 % to two decimals, would not have shown as 4 %.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

import screwdoe._validation as _validate

__all__ = ["confirm", "Confirmation"]

_COLUMNS = [
    "predicted",
    "pi_lower",
    "pi_upper",
    "simulated",
    "error",
    "abs_error",
    "rel_error_pct",
    "inside_interval",
]


@dataclass(frozen=True, eq=False)
class Confirmation:
    """Predicted vs simulated responses at the confirmed settings.

    Attributes
    ----------
    settings : dict
        Natural factor values that were run.
    table : pandas.DataFrame
        Indexed by response; columns ``predicted``, ``pi_lower``, ``pi_upper`` (prediction
        interval, NaN when the model gives none), ``simulated``, ``error`` (simulated -
        predicted), ``abs_error``, ``rel_error_pct`` (|error| / |predicted| * 100, NaN when
        the prediction is 0) and ``inside_interval`` (pandas nullable boolean, <NA> without an
        interval).
    level : float
        Confidence level of the prediction intervals.
    raw : dict
        Everything `run` returned, including responses without a goal.
    """

    settings: dict
    table: pd.DataFrame
    level: float
    raw: dict

    @property
    def all_inside(self) -> bool | None:
        """True when every simulated value lies in its interval (None without intervals)."""
        flags = self.table["inside_interval"]
        if flags.isna().all():
            return None
        return bool(flags.fillna(False).all())

    def to_frame(self) -> pd.DataFrame:
        """The comparison table (a copy), one row per response (seed 004 Table 4 shape)."""
        return self.table.copy()

    def to_dict(self) -> dict:
        """Plain-Python form (JSON-ready: NaN and <NA> become None)."""

        def clean(v):
            if v is pd.NA or (isinstance(v, float) and math.isnan(v)):
                return None
            if isinstance(v, (bool, np.bool_)):
                return bool(v)
            return float(v)

        return {
            "settings": {k: float(v) for k, v in self.settings.items()},
            "level": float(self.level),
            "responses": {
                str(r): {c: clean(self.table.loc[r, c]) for c in self.table.columns}
                for r in self.table.index
            },
        }


def confirm(opt, run: Callable[[dict], Mapping[str, float]]) -> Confirmation:
    """Run the confirming simulation at an optimum and compare with the predictions.

    Parameters
    ----------
    opt : Optimum
        Result of `optimize` (uses ``opt.natural`` and ``opt.predictions``).
    run : callable
        ``run(natural_settings: dict[str, float]) -> dict[str, float]``: simulates at the
        settings (natural units, fixed factors included) and returns the simulated response
        values by name (or an object with ``to_dict()`` giving them, such as a
        ``screwdoe.solver.ConveyorResult``); it must return every response that has a prediction.

    Returns
    -------
    Confirmation
        Per response: predicted, prediction interval, simulated, error, absolute and
        relative error (% of the prediction) and whether the simulation fell inside the
        interval.

    Raises
    ------
    ValueError
        When `run` does not return a mapping, misses a predicted response, or returns a
        non-finite value.
    """
    settings = {str(k): float(v) for k, v in opt.natural.items()}
    simulated = run(dict(settings))
    if not isinstance(simulated, Mapping) and callable(getattr(simulated, "to_dict", None)):
        simulated = simulated.to_dict()  # e.g. a screwdoe.solver.ConveyorResult
    if not isinstance(simulated, Mapping):
        raise ValueError(
            f"run must return a mapping of response name -> value, got {type(simulated)}"
        )
    predictions = opt.predictions
    missing = [r for r in predictions.index if r not in simulated]
    if missing:
        raise ValueError(
            f"run must return every predicted response, missing {missing} "
            f"(got {sorted(map(str, simulated))})"
        )
    rows = {}
    for response in predictions.index:
        try:
            sim = float(simulated[response])
        except (TypeError, ValueError):
            raise ValueError(
                f"simulated {response} must be a number, got {simulated[response]!r}"
            ) from None
        sim = _validate.finite(f"simulated {response}", sim)
        pred = float(predictions.loc[response, "mean"])
        lower = float(predictions.loc[response, "lower"])
        upper = float(predictions.loc[response, "upper"])
        error = sim - pred
        rel = abs(error) / abs(pred) * 100.0 if pred != 0.0 else math.nan
        if math.isnan(lower) or math.isnan(upper):
            inside = pd.NA
        else:
            inside = bool(lower <= sim <= upper)
        rows[response] = [pred, lower, upper, sim, error, abs(error), rel, inside]
    table = pd.DataFrame.from_dict(rows, orient="index", columns=_COLUMNS)
    for column in _COLUMNS[:-1]:
        table[column] = table[column].astype(float)
    table["inside_interval"] = table["inside_interval"].astype("boolean")
    table.index.name = "response"
    return Confirmation(settings=settings, table=table, level=float(opt.level), raw=dict(simulated))

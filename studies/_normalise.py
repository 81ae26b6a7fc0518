"""Responses normalised to the baseline point, as in seed 002's sensitivity figures.

`[responses] name = { normalise = "baseline" }` adds the column `<name>_norm`: the response
divided by its value at the baseline point (the one-factor-at-a-time baseline). In a crossed
design the baseline is taken at the same outer settings (the same speed and fill): each
operating point is normalised by its own baseline run, so the columns show what the material
parameter alone does there. Several finished baseline runs at the same outer settings are
averaged.

The standard error `<name>_norm_stderr` is first-order propagation for two independent
simulations, ``|a / b| sqrt((se_a / a)^2 + (se_b / b)^2)``; a baseline row divided by itself is
exactly 1 with error 0. Without a finished baseline at its outer settings a row gets NaN.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from screwdoe.studies._spec import StudySpec, outer_factors


def normalised_responses(spec: StudySpec) -> list:
    """The spec's responses that are normalised."""
    return [r for r in spec.responses if r.normalise]


def add_normalised(spec: StudySpec, frame: pd.DataFrame) -> pd.DataFrame:
    """A copy of `frame` (`RunStore.points_frame`) with `<name>_norm` and `<name>_norm_stderr`
    for every normalised response; `frame` itself when there is none."""
    responses = normalised_responses(spec)
    if not responses or not len(frame):
        return frame
    out = frame.copy()
    groups = _group_keys(spec, out)
    is_base = (out["point_type"] == "baseline") & (out["status"] == "done")
    for response in responses:
        name = response.name
        values = out[name] if name in out else pd.Series(np.nan, index=out.index)
        errors = out[f"{name}_stderr"] if f"{name}_stderr" in out else values * np.nan
        ratio = pd.Series(np.nan, index=out.index, dtype=float)
        ratio_se = pd.Series(np.nan, index=out.index, dtype=float)
        for group in set(groups):
            members = groups == group
            base_rows = out.index[members & is_base & values.notna()]
            if not len(base_rows):
                continue
            b = float(values[base_rows].mean())
            se_b = _mean_error(errors[base_rows])
            for i in out.index[members]:
                a = values[i]
                if pd.isna(a) or b == 0:
                    continue
                ratio[i] = a / b
                if len(base_rows) == 1 and i == base_rows[0]:
                    ratio_se[i] = 0.0  # the baseline divided by itself
                    continue
                se_a = errors[i]
                if pd.isna(se_a) or se_b is None or a == 0:
                    continue
                ratio_se[i] = abs(a / b) * math.hypot(se_a / a, se_b / b)
        out[response.normalised_name] = ratio
        out[f"{response.normalised_name}_stderr"] = ratio_se
    return out


def _group_keys(spec: StudySpec, frame: pd.DataFrame) -> pd.Series:
    """Per row, the tuple of its outer-factor values (one group for a plain OFAT design)."""
    names = [n for n in outer_factors(spec.design) if n in frame]
    if not names:
        return pd.Series([()] * len(frame), index=frame.index, dtype=object)
    return pd.Series(
        [tuple(round(float(row[n]), 12) for n in names) for _, row in frame.iterrows()],
        index=frame.index,
        dtype=object,
    )


def _mean_error(errors: pd.Series) -> float | None:
    """Standard error of the mean of independent values with these errors (None if any is
    missing)."""
    if errors.isna().any():
        return None
    return float(np.sqrt((errors.astype(float) ** 2).sum()) / len(errors))


def sweeps(spec: StudySpec, frame: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Per swept (inner) factor: the finished baseline and sweep rows that vary it alone,
    sorted by outer settings and the factor's value."""
    outer = [n for n in outer_factors(spec.design) if n in frame]
    inner = [f.name for f in spec.factors if f.name not in outer]
    done = frame[frame["status"] == "done"]
    base = done[done["point_type"] == "baseline"]
    if not len(base):
        return {}
    reference = {n: float(base[n].iloc[0]) for n in inner}
    out = {}
    for name in inner:
        others = [n for n in inner if n != name]
        at_base = np.ones(len(done), dtype=bool)
        for n in others:
            at_base &= np.isclose(done[n].to_numpy(float), reference[n], rtol=1e-12, atol=1e-12)
        rows = done[at_base & done["point_type"].isin(["baseline", "sweep"]).to_numpy()]
        moved = ~np.isclose(rows[name].to_numpy(float), reference[name], rtol=1e-12, atol=1e-12)
        if moved.any():
            out[name] = rows.sort_values([*outer, name])
    return out

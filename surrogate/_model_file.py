"""Versioned JSON model files (never pickle: reading a model file cannot run code).

Format ``screwdoe-surrogate`` version 1, for ``model_type`` "response_surface"::

    {"format": "screwdoe-surrogate", "version": 1, "model_type": "response_surface",
     "response": {"name": ..., "unit": ...},
     "model": "quadratic" | [term names],
     "factors": [{"name", "unit", "centre", "half_range", "low", "high",
                  "fitted_min", "fitted_max"}, ...],
     "terms": [{"name": "A*B", "exponents": [1, 1, 0]}, ...],
     "constant": b0, "coefficients": [b_1, ...],          # coded units, aligned with terms
     "blocks": null | {"column": ..., "levels": [...], "effects": [...]},
     "intervals": {"xtx_inv": [[...]], "s": ..., "df_resid": ...,
                   "t_quantiles": {"0.95": ...}},       # over [constant, terms]
     "statistics": {s, r2, r2_adj, r2_pred, press, n, df_resid},
     "data": {"columns": [...], "rows": [[...], ...]}}   # the fitted runs, to refit on load

The prediction (average over blocks) is ``constant + sum_j coefficients[j] * prod_i c_i **
exponents[j][i]`` with ``c_i = (x_i - centre_i) / half_range_i``. ``surrogate.runtime`` reads
this with numpy only.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from scipy import stats

from . import _config

FORMAT = "screwdoe-surrogate"
VERSION = 1


def response_surface_document(rs) -> dict:
    """The JSON document (a dict) describing a fitted ResponseSurface."""
    nb = len(rs.block_levels_) - 1 if rs.block_levels_ else 0
    keep = [0] + list(range(1 + nb, len(rs.columns_)))
    xtx = rs.xtx_inv_[np.ix_(keep, keep)]
    blocks = None
    if nb:
        effects = [float(e) for e in rs.params_[1 : 1 + nb]]
        effects.append(-sum(effects))
        blocks = {"column": rs.blocks_, "levels": list(rs.block_levels_), "effects": effects}
    data = rs.data_
    rows = []
    for rec in data.itertuples(index=False):
        rows.append([v if isinstance(v, str) else float(v) for v in rec])
    return {
        "format": FORMAT,
        "version": VERSION,
        "model_type": "response_surface",
        "response": {"name": rs.response_, "unit": rs.response_unit},
        "model": rs.model if isinstance(rs.model, str) else list(rs.model),
        "factors": [
            {**c.to_dict(), "fitted_min": float(lo), "fitted_max": float(hi)}
            for c, lo, hi in zip(rs.factors_, rs.data_min_, rs.data_max_, strict=True)
        ],
        "terms": [
            {"name": n, "exponents": list(map(int, e))}
            for n, e in zip(rs.terms_, rs.terms_exponents_, strict=True)
        ],
        "constant": float(rs.params_[0]),
        "coefficients": [float(b) for b in rs.params_[1 + nb :]],
        "blocks": blocks,
        "intervals": {
            "xtx_inv": xtx.tolist(),
            "s": rs.s_,
            "df_resid": rs.df_resid_,
            "t_quantiles": {
                f"{lv:.2f}": float(stats.t.ppf(0.5 + lv / 2.0, rs.df_resid_))
                for lv in _config.STORED_INTERVAL_LEVELS
            },
        },
        "statistics": rs.summary().to_dict(),
        "data": {"columns": [str(c) for c in data.columns], "rows": rows},
    }


def _json_safe(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_safe(v) for v in obj]
    return obj


def write_document(doc: dict, path) -> None:
    """Write a model document as JSON (non-finite statistics as strings, valid JSON)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_json_safe(doc), indent=1, allow_nan=False) + "\n")


def write_response_surface(rs, path) -> None:
    """Write `rs` to `path` as format version 1."""
    write_document(response_surface_document(rs), path)


def read_document(path) -> dict:
    """Read and check the header of a model file.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not JSON, not a screwdoe surrogate file, or of an unsupported version.
    """
    path = Path(path)
    text = path.read_text()
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"model file {path} must be JSON, got a parse error: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(
            f"model file {path} must have format {FORMAT!r}, got "
            f"{doc.get('format') if isinstance(doc, dict) else type(doc).__name__!r}"
        )
    if doc.get("version") != VERSION:
        raise ValueError(f"model file {path} version must be {VERSION}, got {doc.get('version')!r}")
    return doc


def read_model_document(path, model_type: str) -> dict:
    """:func:`read_document`, and check that the file holds a `model_type` model.

    Raises
    ------
    ValueError
        As :func:`read_document`, or if the file's ``model_type`` is another.
    """
    doc = read_document(path)
    if doc.get("model_type") != model_type:
        raise ValueError(
            f"model file {path} model_type must be {model_type!r}, got {doc.get('model_type')!r}"
        )
    return doc


def stored_factors(doc: dict) -> list:
    """The factor codings of a model file's ``"factors"`` (list of FactorCoding).

    Raises
    ------
    KeyError, TypeError
        A missing or malformed field (callers report it with the file name).
    """
    from ._coding import FactorCoding

    return [
        FactorCoding(
            name=f["name"],
            centre=float(f["centre"]),
            half_range=float(f["half_range"]),
            low=float(f["low"]),
            high=float(f["high"]),
            unit=f.get("unit"),
        )
        for f in doc["factors"]
    ]


def read_response_surface(path):
    """Rebuild a fitted ResponseSurface from a model file (refit from the stored runs)."""
    import pandas as pd

    from ._response_surface import ResponseSurface

    doc = read_model_document(path, "response_surface")
    try:
        factors = stored_factors(doc)
        terms = [t["name"] for t in doc["terms"]]
        data = pd.DataFrame(doc["data"]["rows"], columns=doc["data"]["columns"])
        blocks = doc["blocks"]["column"] if doc.get("blocks") else None
        stored = np.array([doc["constant"], *doc["coefficients"]], dtype=float)
        response = doc["response"]["name"]
        unit = doc["response"].get("unit")
        model = doc.get("model", terms)
    except (KeyError, TypeError) as exc:
        raise ValueError(
            f"model file {path} must contain the version-1 fields, missing {exc}"
        ) from None
    import warnings

    from ._response_surface import PerfectFitWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerfectFitWarning)
        rs = ResponseSurface(terms, response_unit=unit).fit(data, response, factors, blocks=blocks)
    rs.model = model if isinstance(model, str) else list(model)
    nb = len(rs.block_levels_) - 1 if rs.block_levels_ else 0
    refit = np.concatenate([[rs.params_[0]], rs.params_[1 + nb :]])
    scale = max(1.0, float(np.max(np.abs(stored))))
    if refit.shape != stored.shape or np.max(np.abs(refit - stored)) > 1e-9 * scale:
        raise ValueError(
            f"model file {path} coefficients must match a refit of its stored "
            "data, got a mismatch (file edited or corrupted)"
        )
    return rs

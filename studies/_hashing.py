"""Content keys for design points.

A point's key is the SHA-256 of the canonical JSON of everything that determines its result
(geometry, material, operating point, fidelity, seed, solver version). A changed spec therefore
never mixes old results into a new campaign silently: changed inputs give new keys.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping

import screwdoe._validation as _validate


def canonical_json(value) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats by `repr` (exact round trip).

    Raises
    ------
    ValueError
        For non-finite floats or values JSON cannot represent.
    """
    return json.dumps(_normalise(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def content_key(value: Mapping) -> str:
    """Hex SHA-256 of `canonical_json(value)`."""
    return hashlib.sha256(canonical_json(value).encode("utf-8")).hexdigest()


def _normalise(value):
    if isinstance(value, Mapping):
        return {str(k): _normalise(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_normalise(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()  # numpy scalar
    if isinstance(value, float):
        _validate.finite("point inputs", value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise ValueError(f"point inputs must be JSON values, got {type(value).__name__}")

"""Versioned JSON model files: contents, validation, tamper detection."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rs_published_data import random_ccd
from scipy import stats

from screwdoe.surrogate import ResponseSurface
from screwdoe.surrogate._model_file import read_document, response_surface_document


@pytest.fixture(scope="module")
def rs():
    frame, factors = random_ccd(seed=8)
    return ResponseSurface("quadratic", response_unit="kg/s").fit(
        frame, "y", factors, blocks="block"
    )


def test_document_contents(rs):
    doc = response_surface_document(rs)
    assert doc["format"] == "screwdoe-surrogate" and doc["version"] == 1
    assert doc["response"] == {"name": "y", "unit": "kg/s"}
    assert [t["name"] for t in doc["terms"]] == rs.terms_
    f0 = doc["factors"][0]
    assert (f0["centre"], f0["half_range"], f0["low"], f0["high"]) == (20.0, 10.0, 10.0, 30.0)
    assert f0["fitted_min"] == pytest.approx(rs.data_min_[0])
    # (X'X)^-1 over [constant, terms]: the block column is dropped (blocks average to zero)
    X = np.delete(rs.X_, 1, axis=1)
    xtx = np.array(doc["intervals"]["xtx_inv"])
    # sub-block of the full inverse, not the inverse of the reduced matrix
    full = np.linalg.inv(rs.X_.T @ rs.X_)
    np.testing.assert_allclose(xtx, np.delete(np.delete(full, 1, 0), 1, 1), rtol=1e-9, atol=1e-14)
    assert xtx.shape == (X.shape[1], X.shape[1])
    tq = doc["intervals"]["t_quantiles"]["0.95"]
    assert tq == pytest.approx(stats.t.ppf(0.975, rs.df_resid_))
    assert doc["blocks"]["effects"][0] == pytest.approx(-doc["blocks"]["effects"][1])
    json.dumps(doc, allow_nan=False)  # strictly valid JSON


def test_read_errors(tmp_path, rs):
    p = tmp_path / "m.json"
    rs.save(p)
    assert read_document(p)["model_type"] == "response_surface"
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="must be JSON"):
        read_document(tmp_path / "bad.json")
    doc = json.loads(p.read_text())
    doc["coefficients"][0] *= 1.001
    (tmp_path / "edited.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="must match a refit"):
        ResponseSurface.load(tmp_path / "edited.json")
    with pytest.raises(FileNotFoundError):
        read_document(tmp_path / "absent.json")


def test_infinite_press_is_stored_as_text(tmp_path):
    # a run with leverage 1 (the only point at x = 3) makes PRESS infinite
    import pandas as pd

    frame = pd.DataFrame({"x": [0.0, 0, 1, 1, 3], "y": [1.0, 1.2, 2.0, 2.1, 9.0]})
    rs = ResponseSurface("quadratic").fit(frame, "y", ["x"])
    assert rs.summary().press == np.inf and rs.summary().r2_pred == -np.inf
    rs.save(tmp_path / "m.json")
    doc = json.loads((tmp_path / "m.json").read_text())
    assert doc["statistics"]["press"] == "inf"

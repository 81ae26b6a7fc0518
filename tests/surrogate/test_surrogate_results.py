"""Result dataclasses are frozen and serialise to plain Python and DataFrames."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from rs_published_data import CHEM_FACTORS, chem_react

from screwdoe.surrogate import ResponseSurface


@pytest.fixture(scope="module")
def chem():
    return ResponseSurface("quadratic").fit(chem_react(), "Yield", CHEM_FACTORS, blocks="Block")


def test_results_serialise(chem):
    results = [chem.summary(), chem.stationary_point(), chem.canonical(), chem.equation(),
               chem.predict(chem_react().head(2), interval="confidence"),
               chem.steepest_ascent([0, 1]), chem.solve_for("Time", 82, {"Temp": 175})]  # fmt: skip
    for r in results:
        json.dumps(r.to_dict())
        assert len(r.to_frame()) >= 1
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(r, dataclasses.fields(r)[0].name, None)
    pred = results[4]
    frame = pred.to_frame()
    assert list(frame.columns) == ["mean", "std", "lower", "upper"]
    np.testing.assert_allclose(frame["upper"] - frame["mean"], frame["mean"] - frame["lower"])
    can = chem.canonical().to_frame()
    assert list(can.index) == ["eigenvalue", "Time", "Temp"]

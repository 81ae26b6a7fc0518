"""screwdoe.surrogate.runtime: numpy-only loader, agreement with ResponseSurface, range checks."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from rs_published_data import CHEM_FACTORS, chem_react, random_ccd

from screwdoe.surrogate import ResponseSurface, runtime


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    frame, factors = random_ccd(seed=7)
    rs = ResponseSurface("quadratic", response_unit="kg/s").fit(frame, "y", factors, blocks="block")
    path = tmp_path_factory.mktemp("rt") / "y.json"
    rs.save(path)
    return rs, path


def test_runtime_imports_numpy_only(saved):
    _, path = saved
    code = (
        "import sys, screwdoe.surrogate.runtime as rt\n"
        f"m = rt.load({str(path)!r})\n"
        "print(m.predict({'u': 20.0, 'v': 0.3, 'w': 2.0}))\n"
        "bad = [n for n in ('statsmodels', 'sklearn', 'scipy', 'pandas', 'matplotlib')\n"
        "       if n in sys.modules]\n"
        "print(bad)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    value, bad = out.stdout.strip().splitlines()
    assert bad == "[]"
    assert np.isfinite(float(value))


def test_runtime_matches_python_predictions_and_intervals(saved):
    rs, path = saved
    model = runtime.load(path)
    rng = np.random.default_rng(0)
    lo, hi = rs.data_min_, rs.data_max_
    pts = lo + (hi - lo) * rng.uniform(size=(200, 3))
    expected = rs.predict(pts).mean
    got = model.predict_many(pts)
    np.testing.assert_allclose(got, expected, rtol=1e-13)
    for level in (0.90, 0.95):
        ref = rs.predict(pts[:5], interval="prediction", level=level)
        for i in range(5):
            iv = model.interval(dict(zip(model.factor_names, pts[i], strict=True)),
                                kind="prediction", level=level)  # fmt: skip
            assert iv.lower == pytest.approx(ref.lower[i], rel=1e-12)
            assert iv.upper == pytest.approx(ref.upper[i], rel=1e-12)
    conf = rs.predict(pts[:1], interval="confidence")
    iv = model.interval(dict(zip(model.factor_names, pts[0], strict=True)), kind="confidence")
    assert iv.upper == pytest.approx(conf.upper[0], rel=1e-12)


def test_out_of_range_warns_or_raises(saved):
    _, path = saved
    model = runtime.load(path)
    with pytest.warns(runtime.OutOfRangeWarning, match="u must be within the fitted range"):
        model.predict({"u": 99.0, "v": 0.3, "w": 2.0})
    strict = runtime.load(path, strict=True)
    with pytest.raises(ValueError, match=r"u must be within the fitted range \[.*\], got 99"):
        strict.predict({"u": 99.0, "v": 0.3, "w": 2.0})
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="u must be a finite number"):
            model.predict({"u": bad, "v": 0.3, "w": 2.0})
    with pytest.raises(ValueError, match="inputs must include 'w'"):
        model.predict({"u": 20.0, "v": 0.3})
    with pytest.raises(ValueError, match="level must be one of"):
        model.interval({"u": 20.0, "v": 0.3, "w": 2.0}, level=0.5)


def test_rejects_foreign_or_future_files(tmp_path, saved):
    _, path = saved
    doc = json.loads(path.read_text())
    doc["version"] = 2
    bad = tmp_path / "v2.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="version must be 1, got 2"):
        runtime.load(bad)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "pickle"}))
    with pytest.raises(ValueError, match="format must be"):
        runtime.load(other)


def test_blocked_model_runtime_is_block_average(tmp_path):
    rs = ResponseSurface("quadratic").fit(chem_react(), "Yield", CHEM_FACTORS, blocks="Block")
    rs.save(tmp_path / "m.json")
    m = runtime.load(tmp_path / "m.json")
    b1 = rs.predict({"Time": 86.0, "Temp": 176.0, "Block": "B1"}).mean[0]
    b2 = rs.predict({"Time": 86.0, "Temp": 176.0, "Block": "B2"}).mean[0]
    assert m.predict({"Time": 86.0, "Temp": 176.0}) == pytest.approx((b1 + b2) / 2, rel=1e-14)

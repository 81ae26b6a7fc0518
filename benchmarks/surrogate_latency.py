"""Latency of screwdoe.surrogate.runtime predictions (the controller path), per call.

Fits a five-factor quadratic (21 coefficients) to the seed 004 Table 2 design with a synthetic
noisy response (latency does not depend on the values), saves it, loads it with the numpy-only
runtime and times ``model.predict({...})`` on an in-range point.
Run: ``python benchmarks/surrogate_latency.py``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
import pandas as pd

# Seed 004 Table 2 (natural units), as in tests/surrogate.
_TABLE2 = [
    [200.0, 6.0, 77.5, 27.5, 75.0], [214.2, 4.9, 75.4, 25.4, 80.4], [185.8, 7.1, 75.4, 25.4, 80.4],
    [185.8, 4.9, 79.6, 25.4, 80.4], [214.2, 7.1, 79.6, 25.4, 80.4], [185.8, 4.9, 75.4, 29.6, 80.4],
    [214.2, 7.1, 75.4, 29.6, 80.4], [214.2, 4.9, 79.6, 29.6, 80.4], [185.8, 7.1, 79.6, 29.6, 80.4],
    [200.0, 6.0, 77.5, 20.0, 82.5], [200.0, 6.0, 70.0, 27.5, 82.5], [200.0, 2.0, 77.5, 27.5, 82.5],
    [150.0, 6.0, 77.5, 27.5, 82.5], [200.0, 6.0, 77.5, 27.5, 82.5], [250.0, 6.0, 77.5, 27.5, 82.5],
    [200.0, 10.0, 77.5, 27.5, 82.5], [200.0, 6.0, 85.0, 27.5, 82.5], [200.0, 6.0, 77.5, 35.0, 82.5],
    [185.8, 4.9, 75.4, 25.4, 84.6], [214.2, 7.1, 75.4, 25.4, 84.6], [214.2, 4.9, 79.6, 25.4, 84.6],
    [185.8, 7.1, 79.6, 25.4, 84.6], [214.2, 4.9, 75.4, 29.6, 84.6], [185.8, 7.1, 75.4, 29.6, 84.6],
    [185.8, 4.9, 79.6, 29.6, 84.6], [214.2, 7.1, 79.6, 29.6, 84.6], [200.0, 6.0, 77.5, 27.5, 90.0],
]  # fmt: skip
_NAMES = ["speed_rpm", "clearance", "D_screw", "D_shaft", "pitch"]
_RANGES = [(150, 250), (2, 10), (70, 85), (20, 35), (75, 90)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000, help="calls per repeat (20000)")
    parser.add_argument("--repeats", type=int, default=7, help="repeats (7)")
    args = parser.parse_args(argv)

    from screwdoe.surrogate import FactorCoding, ResponseSurface, runtime

    X = np.array(_TABLE2)
    rng = np.random.default_rng(0)
    coded = (X - X.mean(axis=0)) / X.std(axis=0)
    y = 3.0 + coded @ np.array([0.1, 0.4, 0.5, -0.2, 0.1]) + 0.02 * rng.standard_normal(len(X))
    data = pd.DataFrame(X, columns=_NAMES).assign(mass_flow_tph=y)
    factors = [
        FactorCoding(name=n, centre=(lo + hi) / 2, half_range=(hi - lo) / 2, low=lo, high=hi)
        for n, (lo, hi) in zip(_NAMES, _RANGES, strict=True)
    ]
    rs = ResponseSurface("quadratic", response_unit="t/h").fit(data, "mass_flow_tph", factors)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mass_flow_tph.json"
        rs.save(path)
        model = runtime.load(path)
    point = {"speed_rpm": 167.0, "clearance": 6.0, "D_screw": 77.5, "D_shaft": 27.5,
             "pitch": 82.5}  # fmt: skip
    check = rs.predict(point).mean[0]
    assert abs(model.predict(point) - check) <= 1e-12 * abs(check)
    per_call = [t / args.calls * 1e6 for t in
                timeit.repeat(lambda: model.predict(point), number=args.calls,
                              repeat=args.repeats)]  # fmt: skip
    iv = [t / 2000 * 1e6 for t in timeit.repeat(lambda: model.interval(point), number=2000,
                                                 repeat=3)]  # fmt: skip
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}")
    print(f"model: quadratic, 5 factors, {len(rs.params_)} coefficients")
    print(
        f"runtime.predict: best {min(per_call):.2f} us/call, median "
        f"{statistics.median(per_call):.2f} us/call ({args.repeats} x {args.calls} calls)"
    )
    print(f"runtime.interval (prediction, 95%): best {min(iv):.2f} us/call")

    from screwdoe.surrogate import GaussianProcess

    gp = GaussianProcess("matern", n_restarts=0).fit(data, "mass_flow_tph", factors)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gp.json"
        gp.save(path)
        gp_model = runtime.load(path)
    check = gp.predict(point).mean[0]
    assert abs(gp_model.predict(point) - check) <= 1e-10 * abs(check)
    gp_call = [t / 5000 * 1e6 for t in timeit.repeat(lambda: gp_model.predict(point), number=5000,
                                                      repeat=3)]  # fmt: skip
    print(f"runtime.predict, Gaussian process (27 training runs): best {min(gp_call):.2f} us/call")
    return 0


if __name__ == "__main__":
    sys.exit(main())

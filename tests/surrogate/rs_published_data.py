"""Published response-surface data sets, typed in with their sources (shared by the tests).

Each function returns a fresh DataFrame in natural units plus, where relevant, the coding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import seed_data


@dataclass(frozen=True)
class Factor:
    """Duck-typed stand-in for screwdoe.doe.Factor (name, low, high, unit)."""

    name: str
    low: float
    high: float
    unit: str | None = None


def chem_react() -> pd.DataFrame:
    """R package rsm, dataset ChemReact (Myers, Montgomery & Anderson-Cook 2009, RSM 3rd ed.,
    Table 7.6): CCD in 2 blocks; B1 = 2^2 factorial + 3 centre points, B2 = axial points + 3
    centre points. Coding x1 = (Time - 85)/5, x2 = (Temp - 175)/5."""
    return pd.DataFrame(
        {
            "Time": [80, 80, 90, 90, 85, 85, 85, 85, 85, 85, 92.07, 77.93, 85, 85],
            "Temp": [170, 180, 170, 180, 175, 175, 175, 175, 175, 175, 175, 175, 182.07, 167.93],
            "Block": ["B1"] * 7 + ["B2"] * 7,
            "Yield": [80.5, 81.5, 82, 83.5, 83.9, 84.3, 84, 79.7, 79.8, 79.5, 78.4, 75.6, 78.5, 77],
        }
    )


CHEM_FACTORS = [Factor("Time", 80, 90, "min"), Factor("Temp", 170, 180, "degF")]


def montgomery_11_2() -> pd.DataFrame:
    """Montgomery, Design and Analysis of Experiments (Example 11.2, Table 11.6 in the 8th ed.):
    CCD with 5 centre points, yield of a chemical process; x1 = (time - 85)/5,
    x2 = (temperature - 175)/5."""
    return pd.DataFrame(
        {
            "time": [80, 80, 90, 90, 85, 85, 85, 85, 85, 92.07, 77.93, 85, 85],
            "temp": [170, 180, 170, 180, 175, 175, 175, 175, 175, 175, 175, 182.07, 167.93],
            "y": [76.5, 77.0, 78.0, 79.5, 79.9, 80.3, 80.0, 79.7, 79.8, 78.4, 75.6, 78.5, 77.0],
        }
    )


MONTGOMERY_FACTORS = [Factor("time", 80, 90), Factor("temp", 170, 180)]


def heli() -> pd.DataFrame:
    """R package rsm, dataset heli (Box, Hunter & Hunter 2005, Statistics for Experimenters,
    2nd ed., Table 12.5): paper-helicopter CCD, 4 factors in 2 blocks, already coded; response
    `ave` is the mean flight time (centiseconds). The rsm vignette reports a saddle point."""
    x1 = [-1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, 0, 0,
          -2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]  # fmt: skip
    x2 = [-1, -1, 1, 1, -1, -1, 1, 1, -1, -1, 1, 1, -1, -1, 1, 1, 0, 0,
          0, 0, -2, 2, 0, 0, 0, 0, 0, 0, 0, 0]  # fmt: skip
    x3 = [-1, -1, -1, -1, 1, 1, 1, 1, -1, -1, -1, -1, 1, 1, 1, 1, 0, 0,
          0, 0, 0, 0, -2, 2, 0, 0, 0, 0, 0, 0]  # fmt: skip
    x4 = [-1, -1, -1, -1, -1, -1, -1, -1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0,
          0, 0, 0, 0, 0, 0, -2, 2, 0, 0, 0, 0]  # fmt: skip
    ave = [367, 369, 374, 370, 372, 355, 397, 377, 350, 373, 358, 363, 344, 355, 370, 362,
           377, 375, 361, 364, 355, 373, 361, 360, 380, 360, 370, 368, 369, 366]  # fmt: skip
    return pd.DataFrame(
        {"block": ["1"] * 18 + ["2"] * 12, "x1": x1, "x2": x2, "x3": x3, "x4": x4, "ave": ave}
    )


def codata() -> pd.DataFrame:
    """R package rsm, dataset codata (Box, Hunter & Hunter 2005, Table 10.17; sloping ridge,
    pp. 466-7): CO emissions on a replicated 3^2 design, coded x1 = (Ethanol - 0.2)/0.1,
    x2 = A.F.ratio - 15."""
    return pd.DataFrame(
        {
            "x1": [-1, -1, 0, 0, 1, 1, -1, -1, 0, 0, 1, 1, -1, -1, 0, 0, 1, 1],
            "x2": [-1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1],
            "y": [
                61.9,
                65.6,
                80.9,
                78,
                89.7,
                93.8,
                72.1,
                67.3,
                80.1,
                81.4,
                77.8,
                74.8,
                66.4,
                68.2,
                68.9,
                66,
                60.2,
                57.9,
            ],  # fmt: skip
        }
    )


def mbt() -> pd.DataFrame:
    """SAS/STAT PROC RSREG Example "A Saddle Surface Response Using Ridge Analysis" (Frankel
    1961, analysed by Myers 1976): yield of mercaptobenzothiazole vs reaction time (h) and
    temperature (deg C). SAS codes Time by (x - 12)/8 and Temp by (x - 250)/30 and reports
    response mean 79.916667, root MSE 4.615964, R-square 0.8003, a highly significant lack of
    fit and a saddle-shaped surface."""
    return pd.DataFrame(
        {
            "Time": [4.0, 20.0, 12.0, 12.0, 12.0, 12.0, 12.0, 6.3, 6.3, 17.7, 17.7, 4.0],
            "Temp": [250, 250, 250, 250, 220, 280, 250, 229, 271, 229, 271, 250],
            "MBT": [83.8, 81.7, 82.4, 82.9, 84.7, 57.9, 81.2, 81.3, 83.1, 85.3, 72.7, 82.0],
        }
    )


MBT_FACTORS = [Factor("Time", 4, 20, "h"), Factor("Temp", 220, 280, "degC")]


# Seed 004 Table 2: the 27-run CCD (natural units: N rpm, clearance/D_screw/D_shaft/pitch mm).
SEED004_TABLE2 = np.array(seed_data.SEED004_TABLE2[:, 6:])  # a writable copy
SEED004_NAMES = ["N", "clearance", "D_screw", "D_shaft", "pitch"]
SEED004_FACTORS = [
    Factor(name, low, high, unit)
    for name, (_, low, high, unit) in zip(SEED004_NAMES, seed_data.SEED004_RANGES, strict=True)
]

# Seed 004 eq. (7), mass flow [t/h] in natural units, A..E = N, clearance, D_screw, D_shaft, pitch.
SEED004_EQ7 = {
    "Constant": 24.4, "N": -0.0346, "clearance": 0.305, "D_screw": -0.048, "D_shaft": 0.003,
    "pitch": -0.468, "N*N": 4e-6, "clearance*clearance": 3e-4, "D_screw*D_screw": 1.8e-4,
    "D_shaft*D_shaft": -3.6e-4, "pitch*pitch": 0.00186, "N*clearance": 0.00136,
    "N*D_screw": 6.4e-4, "N*D_shaft": 6e-4, "N*pitch": -4.7e-4, "clearance*D_screw": -0.00753,
    "clearance*D_shaft": -0.01116, "clearance*pitch": 0.00545, "D_screw*D_shaft": -0.00484,
    "D_screw*pitch": 0.00180, "D_shaft*pitch": 0.00374,
}  # fmt: skip


def seed004_eq7_frame(noise: float = 0.0, seed: int = 0) -> pd.DataFrame:
    """Seed 004 Table 2 design with mass flow from eq. (7), plus optional Gaussian noise."""
    frame = pd.DataFrame(SEED004_TABLE2, columns=SEED004_NAMES)
    y = np.full(len(frame), SEED004_EQ7["Constant"])
    for term, coef in SEED004_EQ7.items():
        if term == "Constant":
            continue
        value = np.ones(len(frame))
        for part in term.split("*"):
            value = value * frame[part].to_numpy()
        y = y + coef * value
    rng = np.random.default_rng(seed)
    frame["mass_flow_tph"] = y + noise * rng.standard_normal(len(frame))
    return frame


def random_ccd(seed: int = 1, blocks: bool = True) -> tuple[pd.DataFrame, list]:
    """A 3-factor rotatable CCD (alpha = 1.682) in 2 blocks with 4 centre points per block and a
    known quadratic truth plus noise; factors coded over [10, 30], [0.1, 0.5], [1, 3]."""
    rng = np.random.default_rng(seed)
    cube = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    alpha = 2 ** (3 / 4)
    axial = np.vstack([np.eye(3) * alpha, -np.eye(3) * alpha])
    centre = np.zeros((4, 3))
    coded = np.vstack([cube, centre, axial, centre])
    blk = ["1"] * 12 + ["2"] * 10
    factors = [Factor("u", 10, 30), Factor("v", 0.1, 0.5), Factor("w", 1, 3)]
    natural = np.column_stack(
        [(f.low + f.high) / 2 + coded[:, i] * (f.high - f.low) / 2 for i, f in enumerate(factors)]
    )
    x1, x2, x3 = coded.T
    y = (10 + 2 * x1 - 1.5 * x2 + 0.8 * x3 - 1.2 * x1**2 - 0.6 * x2**2 + 0.5 * x1 * x2
         + 0.3 * x2 * x3 + rng.normal(0, 0.3, len(x1)))  # fmt: skip
    if blocks:
        y = y + np.where(np.array(blk) == "1", 0.7, -0.7)
    frame = pd.DataFrame(natural, columns=["u", "v", "w"])
    frame["block"] = blk
    frame["y"] = y
    return frame, factors

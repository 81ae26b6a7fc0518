"""Test data typed once from the seed papers (/work/shared/seeds/), for every test folder.

Import as ``from seed_data import ...`` (pytest's ``pythonpath`` setting in pyproject.toml puts
tests/ on sys.path).
"""

import numpy as np

from screwdoe.doe import Factor

# Seed 004 (004_04df4bd40302c91b.txt), Table 2, typed from the paper: run order, coded A-E,
# N [rpm], clearance [mm], D_screw [mm], D_shaft [mm], pitch [mm].
SEED004_TABLE2_TEXT = """
1 0 0 0 0 -2 200.0 6.0 77.5 27.5 75.0
2 1 -1 -1 -1 -1 214.2 4.9 75.4 25.4 80.4
3 -1 1 -1 -1 -1 185.8 7.1 75.4 25.4 80.4
4 -1 -1 1 -1 -1 185.8 4.9 79.6 25.4 80.4
5 1 1 1 -1 -1 214.2 7.1 79.6 25.4 80.4
6 -1 -1 -1 1 -1 185.8 4.9 75.4 29.6 80.4
7 1 1 -1 1 -1 214.2 7.1 75.4 29.6 80.4
8 1 -1 1 1 -1 214.2 4.9 79.6 29.6 80.4
9 -1 1 1 1 -1 185.8 7.1 79.6 29.6 80.4
10 0 0 0 -2 0 200.0 6.0 77.5 20.0 82.5
11 0 0 -2 0 0 200.0 6.0 70.0 27.5 82.5
12 0 -2 0 0 0 200.0 2.0 77.5 27.5 82.5
13 -2 0 0 0 0 150.0 6.0 77.5 27.5 82.5
14 0 0 0 0 0 200.0 6.0 77.5 27.5 82.5
15 2 0 0 0 0 250.0 6.0 77.5 27.5 82.5
16 0 2 0 0 0 200.0 10.0 77.5 27.5 82.5
17 0 0 2 0 0 200.0 6.0 85.0 27.5 82.5
18 0 0 0 2 0 200.0 6.0 77.5 35.0 82.5
19 -1 -1 -1 -1 1 185.8 4.9 75.4 25.4 84.6
20 1 1 -1 -1 1 214.2 7.1 75.4 25.4 84.6
21 1 -1 1 -1 1 214.2 4.9 79.6 25.4 84.6
22 -1 1 1 -1 1 185.8 7.1 79.6 25.4 84.6
23 1 -1 -1 1 1 214.2 4.9 75.4 29.6 84.6
24 -1 1 -1 1 1 185.8 7.1 75.4 29.6 84.6
25 -1 -1 1 1 1 185.8 4.9 79.6 29.6 84.6
26 1 1 1 1 1 214.2 7.1 79.6 29.6 84.6
27 0 0 0 0 2 200.0 6.0 77.5 27.5 90.0
"""
# (27, 11) float: column 0 run order, 1-5 coded A-E, 6-10 natural values.
SEED004_TABLE2 = np.array(
    [[float(v) for v in line.split()] for line in SEED004_TABLE2_TEXT.strip().splitlines()]
)
SEED004_TABLE2.setflags(write=False)

# Seed 004's factors A-E: (name, low, high, unit) in the units of Table 2.
SEED004_RANGES = (
    ("N_rpm", 150, 250, "rpm"),
    ("clearance", 2, 10, "mm"),
    ("D_screw", 70, 85, "mm"),
    ("D_shaft", 20, 35, "mm"),
    ("pitch", 75, 90, "mm"),
)
SEED004_NAMES = [name for name, *_ in SEED004_RANGES]

# Seed 004's design settings: inscribed CCD, alpha 2, half-fraction E = ABCD, one centre run,
# cube points at 0.284 of the half-range (Ansys DesignXplorer).
SEED004_CCD = {
    "alpha": 2,
    "placement": "inscribed",
    "generators": ("E=ABCD",),
    "center": 1,
    "factorial_level": 0.284,
}


def seed004_factors(speed: str = "N_rpm") -> list[Factor]:
    """Seed 004's five factors; `speed` names the first (the screw speed, rpm)."""
    (_, *first), *rest = SEED004_RANGES
    return [Factor(speed, *first)] + [Factor(*r) for r in rest]


# The two-factor part of the study specs used by the tests of studies: seed 004's speed and
# clearance ranges as [[factors]] tables.
SPEED_CLEARANCE_FACTORS_TOML = """[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 150
high = 250
unit = "rpm"

[[factors]]
name = "clearance"
field = "geometry.clearance"
low = 2
high = 10
unit = "mm"
"""

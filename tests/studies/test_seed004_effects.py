"""The transcription of seed 004's regressions (7)-(9) against the trends its text states."""

import numpy as np
import pytest
from seed004_effects import FACTORS, seed004_main_effects, seed004_predict

from screwdoe.surrogate._coding import FactorCoding


def _codings():
    # the bundled study's coding: coded +-1 at half the range from the centre (axial +-2 at
    # the range ends, studies/specs/horizontal-ccd.toml)
    ranges = {"speed_rpm": (150, 250), "clearance": (2, 10), "screw_diameter": (70, 85),
              "shaft_diameter": (20, 35), "pitch": (75, 90)}  # fmt: skip
    return [
        FactorCoding(
            name=n, centre=(lo + hi) / 2, half_range=(hi - lo) / 4, low=lo, high=hi, unit=None
        )  # fmt: skip
        for n, (lo, hi) in ranges.items()
    ]


def test_the_centre_predictions_are_seed_004s_scale():
    import pandas as pd

    centre = pd.DataFrame([dict(zip(FACTORS, (200, 6, 77.5, 27.5, 82.5), strict=True))])
    # Table 4's optimum targets 5.35 t/h; shear intensity there 10-20 W/m2
    assert seed004_predict("mass_flow_tph", centre)[0] == pytest.approx(4.83, abs=0.01)
    assert seed004_predict("power", centre)[0] == pytest.approx(68.25, abs=0.01)
    assert seed004_predict("shear_intensity", centre)[0] == pytest.approx(30.74, abs=0.01)


def test_the_main_effects_have_the_signs_seed_004_describes():
    codings = _codings()
    flow = seed004_main_effects("mass_flow_tph", codings)
    # "as clearance increases, mass flow also increases ... as the screw diameter increases, so
    # does the mass flow ... an increase in shaft diameter resulted in a decrease ... higher
    # pitch values corresponded to higher mass flow"; the screw diameter dominates (Fig. 7)
    assert flow["clearance"] > 0 and flow["screw_diameter"] > 0 and flow["pitch"] > 0
    assert flow["shaft_diameter"] < 0
    assert abs(flow["screw_diameter"]) == np.max(np.abs(flow))
    # "power ... a rapid increase as clearance decreases and angular velocity increases"
    power = seed004_main_effects("power", codings)
    assert power["clearance"] < 0 and power["speed_rpm"] > 0
    # shear intensity: a smaller clearance means more shear (the reading of Fig. 14)
    assert seed004_main_effects("shear_intensity", codings)["clearance"] < 0

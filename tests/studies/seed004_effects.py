"""Seed 004's regressions (7)-(9) and main-effect signs beside a study's fitted models.

Run as ``python tests/studies/seed004_effects.py DIR`` on the output directory of a finished
seed 004 study (`studies/specs/horizontal-ccd.toml` or its multi-fidelity variant): it prints,
per response and factor, the main effect (the change from coded -1 to +1 of the study's coding,
the other factors at the centre) of seed 004's equation and of the study's model, with the
model's 95 % interval and whether the signs agree.

The coefficients are typed from seed 004 (/work/shared/seeds/004_*.txt, relations (7), (8),
(9)): natural units, A speed [rpm], B clearance [mm], C screw diameter [mm], D shaft diameter
[mm], E pitch [mm]; mass flow [t/h], power [W], shear intensity [W/m2].
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

#: Term order of the coefficient vectors below.
TERMS = ("1", "A", "B", "C", "D", "E", "AA", "BB", "CC", "DD", "EE",
         "AB", "AC", "AD", "AE", "BC", "BD", "BE", "CD", "CE", "DE")  # fmt: skip

SEED004_EQUATIONS = {
    "mass_flow_tph": (24.4, -0.0346, 0.305, -0.048, 0.003, -0.468,
                      4e-6, 3e-4, 1.8e-4, -3.6e-4, 0.00186,
                      0.00136, 6.4e-4, 6e-4, -4.7e-4, -0.00753, -0.01116, 0.00545, -0.00484,
                      0.00180, 0.00374),
    "power": (-2136, 1.68, 3.2, 28.5, -0.6, 21.6,
              -0.00130, 0.292, -0.0754, 0.0245, -0.0526,
              -0.0533, -0.0321, -0.0151, 0.0285, 0.246, 0.181, -0.286, 0.135, -0.185, -0.099),
    "shear_intensity": (-3373, 2.02, -15.6, 44.0, 11.8, 33.9,
                        -0.00151, 0.016, -0.1149, -0.0912, -0.0905,
                        -0.0325, -0.0335, -0.0192, 0.0235, 0.230, 0.459, -0.131, 0.035,
                        -0.264, -0.102),
}  # fmt: skip

#: The study's factor names in seed 004's order A-E.
FACTORS = ("speed_rpm", "clearance", "screw_diameter", "shaft_diameter", "pitch")


def seed004_predict(response: str, natural: pd.DataFrame) -> np.ndarray:
    """Seed 004's regression for `response` at natural settings (columns `FACTORS`)."""
    coefficients = dict(zip(TERMS, SEED004_EQUATIONS[response], strict=True))
    values = {
        letter: natural[name].to_numpy(float) for letter, name in zip("ABCDE", FACTORS, strict=True)
    }
    out = np.full(len(natural), coefficients["1"])
    for term, c in coefficients.items():
        if term != "1":
            out = out + c * np.prod([values[letter] for letter in term], axis=0)
    return out


def seed004_main_effects(response: str, factors) -> pd.Series:
    """Main effect of each factor (coded -1 to +1 by `factors`' coding, others at the centre)
    in seed 004's equation; `factors` are `screwdoe.doe.Factor`-like objects with ``name`` and
    ``decode``."""
    centre = {f.name: float(f.decode(np.array([0.0]))[0]) for f in factors}
    effects = {}
    for f in factors:
        ends = pd.DataFrame([centre, centre])
        ends[f.name] = f.decode(np.array([-1.0, 1.0]))
        low, high = seed004_predict(response, ends)
        effects[f.name] = high - low
    return pd.Series(effects)


def comparison(out_dir: str | Path) -> pd.DataFrame:
    """Seed 004's main effects beside the study's driving models: the corrected models of a
    multi-fidelity study (with their 95 % intervals and the low level's effects), else the
    fitted response surfaces (the estimate's sign only)."""
    from screwdoe.studies._analysis import analyse
    from screwdoe.studies._campaign import _high_frame
    from screwdoe.studies._spec import parse_spec
    from screwdoe.studies._store import RunStore

    with RunStore(out_dir, readonly=True) as store:
        spec = parse_spec(store.study()["spec_text"], source=str(out_dir))
        analysis = analyse(spec, store.points_frame("design"), _high_frame(spec, store))
    rows = []
    for response, model in analysis.driving_models().items():
        if response not in SEED004_EQUATIONS or model is None:
            continue
        seed = seed004_main_effects(response, model.factors_)
        effects = _model_effects(model)
        for name in FACTORS:
            row = effects.loc[name]
            seed_sign = "+" if seed[name] > 0 else "-"
            rows.append({
                "response": response, "factor": name, "seed 004": seed[name],
                "seed 004 sign": seed_sign, "model": row["effect"],
                "lower": row.get("lower", np.nan), "upper": row.get("upper", np.nan),
                "model sign": row["sign"], "low level": row.get("low_effect", np.nan),
                "low sign": row.get("low_sign", ""), "agree": row["sign"] == seed_sign,
            })  # fmt: skip
    return pd.DataFrame(rows)


def _model_effects(model) -> pd.DataFrame:
    if hasattr(model, "main_effects"):
        return model.main_effects()
    rows = {}
    for f in model.factors_:
        centre = {g.name: float(g.decode(np.array([0.0]))[0]) for g in model.factors_}
        ends = pd.DataFrame([centre, centre])
        ends[f.name] = f.decode(np.array([-1.0, 1.0]))
        low, high = np.asarray(model.predict(ends).mean, dtype=float)
        rows[f.name] = {"effect": high - low, "sign": "+" if high > low else "-"}
    return pd.DataFrame.from_dict(rows, orient="index")


if __name__ == "__main__":
    pd.set_option("display.width", 200)
    print(comparison(sys.argv[1]).to_string(index=False, float_format=lambda v: f"{v:.3g}"))

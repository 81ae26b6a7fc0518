"""The Design table: frames, CSV round trip with metadata, augmentation (axial, replicate, fold)."""

import numpy as np
import pytest
from seed_data import SEED004_CCD, seed004_factors

from screwdoe.doe import (
    Design,
    box_behnken,
    central_composite,
    fractional_factorial,
    full_factorial,
    latin_hypercube,
    one_factor_at_a_time,
    plackett_burman,
)

FACTORS = seed004_factors("speed_rpm")


def _multiset(rows):
    return sorted(tuple(np.round(r, 9) + 0.0) for r in np.asarray(rows))


DESIGNS = {
    "seed004": lambda: central_composite(FACTORS, **SEED004_CCD),
    "ccd-blocked-random": lambda: central_composite(
        FACTORS[:3], alpha="orthogonal", blocks=3, center=(2, 2), randomize=True, seed=5
    ),
    "bbd": lambda: box_behnken(FACTORS[:4]),
    "frac": lambda: fractional_factorial(FACTORS, ["E=-ABC"], center=2),
    "pb": lambda: plackett_burman(FACTORS, runs=12),
    "lhs": lambda: latin_hypercube(FACTORS, 9, seed=2),
    "ofat": lambda: one_factor_at_a_time(FACTORS, {"speed_rpm": 200}, 3),
}


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_csv_round_trip_keeps_runs_and_metadata(tmp_path, name):
    d = DESIGNS[name]()
    path = d.to_csv(tmp_path / f"{name}.csv")
    back = Design.from_csv(path)
    assert back.equals(d)
    assert back.metadata == d.metadata and back.coding == d.coding
    assert back.natural.equals(d.natural) and back.coded.equals(d.coded)
    assert back.resolution == d.resolution and back.alpha == d.alpha
    text = path.read_text().splitlines()
    assert text[0] == "# screwdoe-design 1" and text[1].startswith("# {")
    assert text[2].split(",")[:4] == ["std_order", "run_order", "point_type", "block"]


def test_to_dict_is_json_ready_and_matches_the_tables():
    import json

    d = DESIGNS["frac"]()
    data = json.loads(json.dumps(d.to_dict()))
    assert len(data["runs"]) == d.n_runs
    first = data["runs"][0]
    assert first["natural"]["speed_rpm"] == d.natural.speed_rpm.iloc[0]
    assert first["coded"]["pitch"] == d.coded.pitch.iloc[0]
    assert data["metadata"]["generators"] == ["E=-ABC"]


def test_csv_keeps_seed004_metadata(tmp_path):
    back = Design.from_csv(DESIGNS["seed004"]().to_csv(tmp_path / "d.csv"))
    meta = back.metadata
    assert meta["alpha"] == 2.0 and meta["placement"] == "inscribed"
    assert meta["generators"] == ["E=ABCD"] and meta["factorial_level"] == 0.284
    assert [f.unit for f in back.factors] == ["rpm", "mm", "mm", "mm", "mm"]


def test_edited_csv_is_detected(tmp_path):
    path = DESIGNS["bbd"]().to_csv(tmp_path / "d.csv")
    lines = path.read_text().splitlines()
    cells = lines[3].split(",")
    cells[4] = str(float(cells[4]) + 1.0)  # change a natural value, not its coded twin
    lines[3] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="natural column speed_rpm must agree"):
        Design.from_csv(path)
    plain = tmp_path / "plain.csv"
    plain.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="must start with"):
        Design.from_csv(plain)
    with pytest.raises(FileNotFoundError):
        Design.from_csv(tmp_path / "missing.csv")


def test_frames_have_run_columns_then_factors():
    d = central_composite(FACTORS[:2], placement="inscribed", alpha="rotatable", center=1)
    for frame in (d.coded, d.natural, d.range_coded):
        assert frame.columns.tolist() == [
            "std_order",
            "run_order",
            "point_type",
            "block",
            "speed_rpm",
            "clearance",
        ]
    # inscribed: coded = range coding * alpha (cube +-1, axial +-alpha at the range ends)
    np.testing.assert_allclose(d.points("coded"), d.points("range") * d.alpha)
    np.testing.assert_allclose(d.natural.speed_rpm, 200 + 50 * d.range_coded.speed_rpm)
    # the quality figures use the factor coding by default; VIF does not depend on the scale
    np.testing.assert_allclose(d.vif(units="coded"), d.vif(units="range"))
    assert d.d_efficiency(units="coded") != pytest.approx(d.d_efficiency(units="range"))


def test_augment_axial_turns_a_factorial_into_the_ccd():
    cube = full_factorial(3, center=4)
    ccd = cube.augment("axial", alpha="rotatable", center=2, new_block=False)
    direct = central_composite(3, alpha="rotatable", center=(4, 2))
    assert _multiset(ccd.points()) == _multiset(direct.points())
    assert ccd.kind == "central_composite" and ccd.alpha == pytest.approx(8**0.25)
    # sequential experimentation in a new block with the orthogonal-blocking alpha
    blocked = cube.augment("axial", alpha="orthogonal", center=2)
    x = blocked.model_matrix("quadratic").drop(columns="Intercept").to_numpy()
    ind = (blocked.coded.block.to_numpy() == 2).astype(float)
    assert np.abs((ind - ind.mean()) @ x).max() < 1e-10
    with pytest.raises(ValueError, match="two-level factorial runs"):
        box_behnken(3).augment("axial")


def test_full_foldover_of_resolution_III_gives_resolution_IV():
    d = fractional_factorial(7, ["D=AB", "E=AC", "F=BC", "G=ABC"])
    folded = d.augment("foldover")
    assert folded.n_runs == 16 and folded.resolution == 4
    assert all(len(w.lstrip("-")) % 2 == 0 for w in folded.defining_relation)
    a = folded.aliases(max_order=2)
    assert all(len(c) == 1 for c in a.chains if len(c[0]) == 1)  # main effects clear
    # the defining relation matches the runs: each kept word is a constant column
    x = folded.points()
    for w in folded.defining_relation:
        sign = -1.0 if w.startswith("-") else 1.0
        col = np.prod([x[:, "ABCDEFG".index(c)] for c in w.lstrip("-")], axis=0)
        np.testing.assert_array_equal(col, sign)


def test_full_foldover_of_plackett_burman_clears_main_effects_of_interactions():
    d = plackett_burman(11).augment("foldover")
    x = d.points()
    assert d.n_runs == 24 and d.resolution == 4
    two_fi = np.column_stack([x[:, i] * x[:, j] for i in range(11) for j in range(i + 1, 11)])
    np.testing.assert_array_equal(x.T @ two_fi, 0)
    # before the fold, main effects and interactions are partially aliased (+-1/3)
    x12 = plackett_burman(11).points()
    assert np.abs(x12[:, 0] @ (x12[:, 1] * x12[:, 2])) == 4


def test_foldover_of_a_half_fraction_gives_the_full_factorial():
    d = fractional_factorial(3, ["C=AB"]).augment("foldover")
    assert d.defining_relation == () and d.resolution is None and d.generators == ()
    assert _multiset(d.points()) == _multiset(full_factorial(3).points())
    assert all(len(c) == 1 for c in d.aliases().chains)
    assert d.metadata["generators_before_foldover"] == ["C=AB"]


def test_single_factor_foldover_frees_that_factor_and_its_interactions():
    d = fractional_factorial(7, ["D=AB", "E=AC", "F=BC", "G=ABC"])
    folded = d.augment("foldover", factor="A")
    a = folded.aliases(max_order=2)
    assert a.chain("A") == ()
    assert all("A" not in w for w in folded.defining_relation)
    assert folded.metadata["foldover"] == "x1"


def test_augment_replicate_and_errors():
    d = full_factorial(2, center=1)
    r = d.augment("replicate", replicates=2)
    assert r.n_runs == 15 and sorted(set(r.coded.block)) == [1, 2, 3]
    with pytest.raises(ValueError, match="kind must be one of"):
        d.augment("mirror")
    with pytest.raises(ValueError, match="replicates must be an integer >= 1, got 0"):
        d.augment("replicate", replicates=0)


def test_constructor_validates_shapes_and_orders():
    with pytest.raises(ValueError, match=r"coded must have shape \(n, 2\)"):
        Design(FACTORS[:2], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="run_order must be a permutation"):
        Design(FACTORS[:2], np.zeros((2, 2)), run_order=[1, 1])
    with pytest.raises(ValueError, match="natural column clearance must agree"):
        Design(FACTORS[:2], np.zeros((1, 2)), natural=[[200.0, 6.5]])
    exact = Design(FACTORS[:2], [[FACTORS[0].code(187.3), 0.0]], natural=[[187.3, 6.0]])
    assert exact.natural.speed_rpm.item() == 187.3  # natural values kept as given
    with pytest.raises(ValueError, match="names must be unique"):
        Design([FACTORS[0], FACTORS[0]], np.zeros((1, 2)))


def test_summary_reports_the_figures():
    s = DESIGNS["seed004"]().summary("quadratic")
    assert s.runs == 27 and s.resolution == 5 and s.defining_relation == ("ABCDE",)
    assert s.vif is not None and s.d_efficiency > 0 and s.condition_number > 1
    assert s.to_dict()["aliases"]["resolution"] == 5
    assert s.to_frame().shape == (20, 2)
    pb = plackett_burman(FACTORS, runs=12).summary("quadratic")
    assert pb.vif is None and "not estimable" in pb.note

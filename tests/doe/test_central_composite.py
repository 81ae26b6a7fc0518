"""Central composite designs: seed 004 Table 2, pyDOE3 agreement, rotatability, orthogonality."""

import itertools

import numpy as np
import pytest
from pyDOE3 import ccdesign
from seed_data import SEED004_CCD, SEED004_NAMES, SEED004_TABLE2, seed004_factors

from screwdoe.doe import Factor, central_composite, model_terms
from screwdoe.doe._central_composite import axial_distance

TABLE = SEED004_TABLE2
NAMES = SEED004_NAMES


def seed004_design():
    return central_composite(seed004_factors(), **SEED004_CCD)


def test_seed004_table2_reproduced_exactly():
    d = seed004_design()
    coded, natural = d.coded, d.natural
    assert d.n_runs == 27
    assert coded["run_order"].tolist() == TABLE[:, 0].astype(int).tolist()
    # coded columns identical to the table, in the table's order
    np.testing.assert_array_equal(coded[NAMES].to_numpy(), TABLE[:, 1:6])
    # natural values equal to the table within its rounding (one decimal)
    np.testing.assert_allclose(natural[NAMES].to_numpy(), TABLE[:, 6:], rtol=0, atol=0.05 + 1e-9)
    assert np.all(np.round(natural[NAMES].to_numpy(), 1) == TABLE[:, 6:])
    # 16 half-fraction runs with E = ABCD, 10 axial runs at +-2, 1 centre run
    types = coded["point_type"].tolist()
    assert types.count("factorial") == 16 and types.count("axial") == 10
    assert types.count("center") == 1
    cube = coded.loc[coded.point_type == "factorial", NAMES].to_numpy()
    np.testing.assert_array_equal(cube[:, 4], np.prod(cube[:, :4], axis=1))
    assert d.resolution == 5 and d.generators == ("E=ABCD",)
    assert d.alpha == 2.0


def test_table2_order_is_lexicographic_not_minitab_standard_order():
    # The table lists the runs sorted by E, then D, C, B, A (Ansys DesignXplorer), not in
    # Minitab's standard order (cube, axial, centre): check both readings against the table.
    keys = [tuple(row[5:0:-1]) for row in TABLE]
    assert keys == sorted(keys)
    standard = central_composite(seed004_factors(), **SEED004_CCD, order="standard")
    first = standard.coded[NAMES].to_numpy()
    assert not np.array_equal(first, TABLE[:, 1:6])
    assert standard.coded["point_type"].tolist()[:16] == ["factorial"] * 16
    same_rows = sorted(map(tuple, first)) == sorted(map(tuple, TABLE[:, 1:6]))
    assert same_rows


def _multiset(rows, decimals=9):
    return sorted(tuple(np.round(r, decimals) + 0.0) for r in np.asarray(rows))


@pytest.mark.parametrize("k", [2, 3, 4])
@pytest.mark.parametrize("placement,face", [("circumscribed", "ccc"), ("inscribed", "cci")])
def test_agrees_with_pydoe3_rotatable(k, placement, face):
    ours = central_composite(k, alpha="rotatable", placement=placement, center=(4, 4))
    theirs = ccdesign(k, center=(4, 4), alpha="rotatable", face=face)
    assert _multiset(ours.points("range")) == _multiset(theirs)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_agrees_with_pydoe3_orthogonal_blocking_and_faced(k):
    # pyDOE3's "orthogonal" alpha is the orthogonal-blocking value (cube vs axial blocks)
    ours = central_composite(k, alpha="orthogonal", blocks=True, center=(3, 2))
    theirs = ccdesign(k, center=(3, 2), alpha="orthogonal", face="ccc")
    assert _multiset(ours.points("range")) == _multiset(theirs)
    faced = central_composite(k, alpha="face", placement="faced", center=(2, 1))
    assert _multiset(faced.points("range")) == _multiset(ccdesign(k, center=(2, 1), face="ccf"))


def _spv(design, x):
    """Scaled prediction variance N x'(X'X)^-1 x of the quadratic model at points x."""
    names = design.factor_names
    terms = model_terms(names, "quadratic")
    xm = design.model_matrix("quadratic").to_numpy()
    inv = np.linalg.inv(xm.T @ xm)
    from screwdoe.doe._model_terms import term_columns

    f = np.column_stack([np.ones(len(x)), term_columns(x, names, terms)])
    return design.n_runs * np.einsum("ij,jk,ik->i", f, inv, f)


def _sphere(k, r, n, rng):
    u = rng.normal(size=(n, k))
    return r * u / np.linalg.norm(u, axis=1, keepdims=True)


@pytest.mark.parametrize("k,generators", [(2, None), (3, None), (4, None), (5, ["E=ABCD"])])
def test_rotatable_alpha_gives_constant_prediction_variance_on_spheres(k, generators):
    rng = np.random.default_rng(7)
    d = central_composite(k, alpha="rotatable", generators=generators, center=(4, 2))
    assert d.alpha == pytest.approx((2 ** (k - (1 if generators else 0))) ** 0.25)
    for r in (0.5, 1.0, 1.5):
        v = _spv(d, _sphere(k, r, 200, rng))
        assert np.ptp(v) < 1e-9 * v.mean()
    # the face-centred design is not rotatable: the same check fails by far
    face = central_composite(k, alpha="face", generators=generators, center=(4, 2))
    v = _spv(face, _sphere(k, 1.0, 200, rng))
    assert np.ptp(v) > 0.05 * v.mean()


@pytest.mark.parametrize("k,center", [(2, (4, 2)), (3, (2, 3)), (4, (1, 0))])
def test_orthogonal_alpha_makes_centred_squared_columns_orthogonal(k, center):
    d = central_composite(k, alpha="orthogonal", center=center)
    n_f = 2**k
    n = n_f + 2 * k + sum(center)
    # Myers & Montgomery: alpha**2 = (sqrt(F N) - F) / 2
    assert d.alpha**2 == pytest.approx((np.sqrt(n_f * n) - n_f) / 2)
    x = d.model_matrix("quadratic").drop(columns="Intercept")
    z = (x - x.mean()).to_numpy()
    gram = z.T @ z
    off = gram - np.diag(np.diag(gram))
    assert np.abs(off).max() < 1e-10 * np.abs(gram).max()
    # rotatable alpha (a different value here) leaves the squared columns correlated
    rot = central_composite(k, alpha="rotatable", center=center)
    sq = [f"{n}*{n}" for n in rot.factor_names]
    xr = rot.model_matrix("quadratic")[sq]
    c = np.corrcoef(xr.to_numpy(), rowvar=False)
    assert abs(c[0, 1]) > 1e-3


@pytest.mark.parametrize("k,blocks,center", [(2, True, (3, 2)), (3, 3, (2, 2)), (5, 5, (1, 2))])
def test_blocked_ccd_blocks_orthogonal_to_model_terms(k, blocks, center):
    d = central_composite(k, alpha="orthogonal", blocks=blocks, center=center)
    x = d.model_matrix("quadratic").drop(columns="Intercept").to_numpy()
    block = d.coded["block"].to_numpy()
    n_blocks = blocks if not isinstance(blocks, bool) else 2
    assert sorted(set(block)) == list(range(1, n_blocks + 1))
    for b in set(block):
        indicator = (block == b).astype(float)
        indicator -= indicator.mean()
        assert np.abs(indicator @ x).max() < 1e-10, f"block {b} not orthogonal"
    # with the rotatable alpha and these centre counts, the blocks are not orthogonal
    rot = central_composite(k, alpha="rotatable", blocks=blocks, center=center)
    xr = rot.model_matrix("quadratic").drop(columns="Intercept").to_numpy()
    ind = (rot.coded["block"].to_numpy() == 1).astype(float)
    assert np.abs((ind - ind.mean()) @ xr).max() > 1e-3


def test_blocks_that_would_confound_two_factor_interactions_are_refused():
    # a 2**4 cube in 4 blocks must confound a two-factor interaction with blocks
    with pytest.raises(ValueError, match="blocks must leave"):
        central_composite(4, blocks=5)
    d = central_composite(5, blocks=5, center=(1, 1))
    assert all(len(w) >= 3 for w in d.metadata["block_generators"])


def test_minitab_standard_order_and_centre_counts():
    d = central_composite(3, alpha="rotatable", center=(4, 2))
    c = d.coded
    assert d.n_runs == 8 + 6 + 6
    assert c.point_type.tolist() == ["factorial"] * 8 + ["axial"] * 6 + ["center"] * 6
    cube = c.iloc[:8][d.factor_names].to_numpy()
    np.testing.assert_array_equal(cube[:, 0], [-1, 1] * 4)  # first factor fastest
    axial = c.iloc[8:14][d.factor_names].to_numpy()
    a = 8**0.25
    expected = np.zeros((6, 3))
    for i in range(3):
        expected[2 * i, i], expected[2 * i + 1, i] = -a, a
    np.testing.assert_allclose(axial, expected)


def test_inscribed_places_axial_at_range_ends_and_cube_inside():
    f = [Factor("speed_rpm", 150, 250), Factor("pitch", 0.075, 0.09)]
    d = central_composite(f, alpha="rotatable", placement="inscribed", center=1)
    nat = d.natural
    ax = nat[nat.point_type == "axial"]
    assert ax.speed_rpm.min() == pytest.approx(150) and ax.speed_rpm.max() == pytest.approx(250)
    cube = nat[nat.point_type == "factorial"]
    half = 50 / np.sqrt(2)
    np.testing.assert_allclose(sorted(set(cube.speed_rpm.round(9))), [200 - half, 200 + half])


def test_randomize_permutes_within_blocks_and_is_seeded():
    kw = dict(alpha="orthogonal", blocks=True, center=(2, 2), randomize=True)
    a = central_composite(3, seed=11, **kw)
    b = central_composite(3, seed=11, **kw)
    c = central_composite(3, seed=12, **kw)
    assert a.equals(b) and not a.equals(c)
    plain = central_composite(3, alpha="orthogonal", blocks=True, center=(2, 2))
    assert _multiset(a.points()) == _multiset(plain.points())
    coded = a.coded
    assert coded.run_order.tolist() == list(range(1, a.n_runs + 1))
    assert coded.block.is_monotonic_increasing  # blocks stay in sequence
    assert coded.std_order.tolist() != sorted(coded.std_order)


def test_replicates_repeat_whole_design():
    one = central_composite(2, center=(2, 1))
    two = central_composite(2, center=(2, 1), replicates=2)
    assert two.n_runs == 2 * one.n_runs
    np.testing.assert_array_equal(two.points()[: one.n_runs], one.points())
    np.testing.assert_array_equal(two.points()[one.n_runs :], one.points())


@pytest.mark.parametrize(
    "kwargs,words",
    [
        ({"alpha": "rotatible"}, ["alpha", "'rotatible'"]),
        ({"alpha": -1.0}, ["alpha", "> 0", "got -1"]),
        ({"placement": "outside"}, ["placement", "'outside'"]),
        ({"generators": ["F=ABCDE"]}, ["generators[0]", "'F'"]),
        ({"generators": ["E=ABCQ"]}, ["generators[0]", "'Q'"]),
        (
            {"placement": "inscribed", "factorial_level": 0.0},
            ["factorial_level", "(0, 1]", "got 0"],
        ),
        (
            {"placement": "inscribed", "factorial_level": 1.5},
            ["factorial_level", "(0, 1]", "got 1.5"],
        ),
        ({"factorial_level": 0.5}, ["factorial_level", "circumscribed"]),
        ({"placement": "faced"}, ["alpha", "faced", "rotatable"]),
        ({"center": -1}, ["center", "-1"]),
        ({"blocks": 4}, ["blocks", "4"]),
    ],
)
def test_errors_name_field_and_value(kwargs, words):
    with pytest.raises(ValueError) as info:
        central_composite(5, **kwargs)
    for w in words:
        assert w in str(info.value)


def test_fewer_than_two_factors_is_refused():
    with pytest.raises(ValueError, match="at least 2, got 1"):
        central_composite([Factor("speed_rpm", 150, 250)])


def test_axial_distance_rules():
    assert axial_distance(
        "spherical", k=4, n_factorial=16, n_center_cube=0, n_center_axial=0, blocked=False
    ) == pytest.approx(2.0)
    assert (
        axial_distance(
            "face", k=4, n_factorial=16, n_center_cube=0, n_center_axial=0, blocked=False
        )
        == 1.0
    )
    # k = 2, 5 centre points: orthogonal alpha is 1.078 (Myers & Montgomery formula)
    a = axial_distance(
        "orthogonal", k=2, n_factorial=4, n_center_cube=5, n_center_axial=0, blocked=False
    )
    assert a == pytest.approx(np.sqrt((np.sqrt(4 * 13) - 4) / 2))
    assert all(isinstance(v, float) for v in itertools.chain([a]))

"""`screwdoe design`: seed 004 Table 2 through the command and back, every kind, bad input."""

import numpy as np
import pytest
from seed_data import SEED004_CCD, SEED004_NAMES, SEED004_RANGES, SEED004_TABLE2, seed004_factors

from screwdoe import doe
from screwdoe.doe import Design
from screwdoe.studies.cli import main

TABLE = SEED004_TABLE2
FACTOR_ARGS = [
    arg for n, low, high, unit in SEED004_RANGES for arg in ("--factor", f"{n}={low}:{high}:{unit}")
]
NAMES = SEED004_NAMES


def test_seed004_table_round_trip_through_the_command(tmp_path, capsys):
    out = tmp_path / "design.csv"
    status = main(
        [
            "design",
            "ccd",
            *FACTOR_ARGS,
            "--generators",
            "E=ABCD",
            "--alpha",
            "2",
            "--placement",
            "inscribed",
            "--center",
            "1",
            "--factorial-level",
            "0.284",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    text = capsys.readouterr().out
    assert "27 runs" in text and "resolution: V" in text and "I = ABCDE" in text
    assert "A + BCDE" in text and "D-efficiency" in text and "VIF" in text
    d = Design.from_csv(out)
    coded, natural = d.coded, d.natural
    assert coded.run_order.tolist() == list(range(1, 28))
    np.testing.assert_array_equal(coded[NAMES].to_numpy(), TABLE[:, 1:6])
    assert np.all(np.round(natural[NAMES].to_numpy(), 1) == TABLE[:, 6:])
    assert [f.unit for f in d.factors] == ["rpm", "mm", "mm", "mm", "mm"]
    assert d.natural.clearance.max() == 10.0  # units as typed (mm), not converted
    api = doe.central_composite(seed004_factors(), **SEED004_CCD)
    assert d.equals(api)


@pytest.mark.parametrize(
    "argv,runs,kind",
    [
        (["bbd", "--center", "3"], 40 + 3, "box_behnken"),
        (["ff", "--levels", "2", "--center", "2"], 32 + 2, "full_factorial"),
        (["frac", "--resolution", "4"], 16, "fractional_factorial"),
        (["frac", "--generators", "D=AB,E=AC"], 8, "fractional_factorial"),
        (["pb", "--runs", "12"], 12, "plackett_burman"),
        (["lhs", "--runs", "12", "--seed", "4"], 12, "latin_hypercube"),
        (["ofat", "--levels", "3", "--baseline", "N_rpm=200"], 11, "one_factor_at_a_time"),
        (
            ["ccd", "--placement", "faced", "--center", "2", "--randomize", "--seed", "1"],
            32 + 10 + 2,
            "central_composite",
        ),
    ],
)
def test_every_kind_prints_and_writes_the_design(tmp_path, capsys, argv, runs, kind):
    out = tmp_path / "d.csv"
    assert main(["design", argv[0], *FACTOR_ARGS, *argv[1:], "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"{runs} runs" in text and "resolution" in text
    d = Design.from_csv(out)
    assert d.kind == kind and d.n_runs == runs
    for f in d.factors:
        nat = d.natural[f.name]
        assert nat.min() >= f.low - 1e-9 and nat.max() <= f.high + 1e-9


def test_frac_prints_the_alias_table(capsys):
    assert main(["design", "frac", *FACTOR_ARGS, "--generators", "D=AB,E=AC"]) == 0
    text = capsys.readouterr().out
    assert "resolution: III" in text and "A + BD + CE" in text


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["ccd", "--factor", "a=0:1", "--factor", "b=0:1", "--alpha", "rotatible"], "'rotatible'"),
        (["ccd", "--factor", "a=1:0", "--factor", "b=0:1"], "low must be < high"),
        (["ccd", "--factor", "a=0-1", "--factor", "b=0:1"], "'a=0-1'"),
        (["ccd", *FACTOR_ARGS, "--generators", "F=ABCDE"], "'F'"),
        (["ccd", "--factor", "a=0:1"], "at least 2, got 1"),
        (
            ["ccd", *FACTOR_ARGS, "--placement", "inscribed", "--factorial-level", "1.5"],
            "factorial_level",
        ),
        (["frac", *FACTOR_ARGS, "--resolution", "5", "--runs", "8"], "too high for the runs"),
        (["lhs", *FACTOR_ARGS], "--runs"),
        (["ccd"], "--factor"),
        (["nope", *FACTOR_ARGS], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_stderr_line(capsys, argv, needle):
    assert main(["design", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("screwdoe: error:")
    assert needle in err


def test_ofat_and_mixed_level_factorial_options(tmp_path, capsys):
    out = tmp_path / "ofat.csv"
    args = [
        "design",
        "ofat",
        "--factor",
        "speed_rpm=10:80:rpm",
        "--factor",
        "fill=0.5:0.95",
        "--baseline",
        "speed_rpm=40",
        "--levels",
        "speed_rpm=10,40,80",
        "--levels",
        "fill=0.5,0.95",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    d = Design.from_csv(out)
    nat = d.natural
    assert nat.speed_rpm.tolist() == [40.0, 10.0, 80.0, 40.0, 40.0]
    assert nat.fill.tolist() == [0.725, 0.725, 0.725, 0.5, 0.95]
    out2 = tmp_path / "ff.csv"
    assert (
        main(
            [
                "design",
                "ff",
                "--factor",
                "a=0:1",
                "--factor",
                "b=0:1",
                "--levels",
                "3,2",
                "--out",
                str(out2),
            ]
        )
        == 0
    )
    ff = Design.from_csv(out2)
    assert ff.n_runs == 6 and sorted(set(ff.natural.a)) == [0.0, 0.5, 1.0]
    # two levels of b cannot carry b*b: the default model is then the interaction model
    assert "model: interaction" in capsys.readouterr().out

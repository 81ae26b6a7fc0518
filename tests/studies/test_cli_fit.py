"""`screwdoe fit`: printed tables, model JSON and plots from a CSV; bad input exits 2."""

from __future__ import annotations

import json

import pytest

from screwdoe.studies.cli import main

# R rsm ChemReact (Myers, Montgomery & Anderson-Cook 2009, Table 7.6): CCD in two blocks.
CHEM_CSV = """Time,Temp,Block,Yield
80,170,B1,80.5
80,180,B1,81.5
90,170,B1,82
90,180,B1,83.5
85,175,B1,83.9
85,175,B1,84.3
85,175,B1,84
85,175,B2,79.7
85,175,B2,79.8
85,175,B2,79.5
92.07,175,B2,78.4
77.93,175,B2,75.6
85,182.07,B2,78.5
85,167.93,B2,77
"""

ARGS = ["--response", "Yield", "--factor", "Time=80:90", "--factor", "Temp=170:180",
        "--blocks", "Block"]  # fmt: skip


@pytest.fixture
def csv(tmp_path):
    path = tmp_path / "chem.csv"
    path.write_text(CHEM_CSV)
    return path


def test_fit_prints_tables_and_writes_model(tmp_path, csv, capsys):
    out = tmp_path / "fit"
    assert main(["fit", str(csv), *ARGS, "--no-plots", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for heading in ("Analysis of Variance", "Coded Coefficients",
                    "Regression Equation in Uncoded Units", "Model Summary"):  # fmt: skip
        assert heading in text
    for row in ("Blocks", "Lack-of-Fit", "Pure Error", "Time*Temp"):
        assert row in text
    # rsm: stationary point Time = 86.86148, Temp = 176.67190 (a maximum)
    assert "Stationary point (maximum" in text and "Time = 86.8615" in text
    assert "R-sq = 99.81%" in text and "R-sq(adj) = 99.64%" in text
    from screwdoe.surrogate import ResponseSurface

    rs = ResponseSurface.load(out / "Yield.json")
    assert rs.stationary_point().point["Temp"] == pytest.approx(176.67190, abs=5e-5)
    doc = json.loads((out / "Yield.json").read_text())
    assert doc["format"] == "screwdoe-surrogate" and doc["version"] == 1
    assert (out / "Yield_anova.csv").read_text().splitlines()[0] == (
        ",DF,Adj SS,Adj MS,F-Value,P-Value"
    )


def test_fit_reduce_and_plots(tmp_path, csv, capsys):
    out = tmp_path / "fit"
    assert main(["fit", str(csv), *ARGS, "--reduce", "--hold", "Temp=176", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # Time*Temp (p = 0.169) is removed by backward elimination at alpha = 0.05
    assert "model terms: Time, Temp, Time*Time, Temp*Temp\n" in text
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert "Yield_pareto.png" in pngs and "Yield_contour_Time_Temp.png" in pngs
    assert all((out / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--factor", "Time=90:80"], "--factor Time high must be > low"),
        (["--factor", "Time=a:b"], "--factor Time low must be a number"),
        (["--factor", "Nope=1:2"], "factor column 'Nope' must be in the data"),
        (["--factor", "Time=80:90", "--alpha", "2"], "--alpha must be in (0, 1)"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, csv, capsys, extra, message):
    args = ["fit", str(csv), "--response", "Yield", *extra, "--out", str(tmp_path / "o"),
            "--no-plots"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_missing_file_and_bad_csv(tmp_path, capsys):
    assert main(["fit", str(tmp_path / "none.csv"), *ARGS, "--out", str(tmp_path)]) == 2
    assert "file not found" in capsys.readouterr().err
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert main(["fit", str(empty), *ARGS, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "empty file" in err


def test_explicit_terms(tmp_path, csv, capsys):
    out = tmp_path / "fit"
    argv = ["fit", str(csv), *ARGS, "--terms", "Time,Temp,Time*Time", "--no-plots", "--out",
            str(out)]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "model terms: Time, Temp, Time*Time\n" in text
    assert "Temp*Temp" not in text
    assert main(["fit", str(csv), *ARGS, "--terms", "Time,Pressure", "--out", str(out)]) == 2
    assert "must use the factors" in capsys.readouterr().err

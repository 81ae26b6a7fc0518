"""`screwdoe convergence`: bad input ends with one line and exit status 2 before anything runs."""

from pathlib import Path

import pytest

from screwdoe.studies.cli import main

BUNDLED = Path(__file__).resolve().parents[2] / "studies" / "specs" / "convergence"
LEVELS = 'levels = ["smoke", "quick", "fine", "4mm"]'


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("screwdoe: error: "), err
    return err[0]


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (LEVELS, 'levels = ["fine"]', "convergence.levels must be a list of at least 2"),
        (LEVELS, 'levels = ["quick", "fine", "4"]', "convergence.levels[2] must carry a length"),
        (LEVELS, 'levels = ["quick", "fine", "40mm"]', "convergence.levels[2] must leave at least"),
        (LEVELS, 'levels = ["quick", "quick", "4mm"]', "convergence.levels must not repeat"),
        ('base = "fine"', 'base = "finest"', "convergence.base must be one of"),
        ('power = { unit = "W" }', 'drive = { unit = "W" }', "responses.drive must be one of"),
    ],
)
def test_bad_spec_is_refused_in_one_line(tmp_path, capsys, old, new, expected):
    text = (BUNDLED / "seed004-centre.toml").read_text()
    assert old in text
    spec = tmp_path / "bad.toml"
    spec.write_text(text.replace(old, new))
    assert main(["convergence", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert expected in _one_line_error(capsys)
    assert not (tmp_path / "out").exists()


def test_out_pointing_at_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "a-file"
    target.write_text("")
    assert main(["convergence", str(BUNDLED / "seed004-centre.toml"), "--out", str(target)]) == 2
    assert "--out must be a directory" in _one_line_error(capsys)

"""A reader (`screwdoe status`) that opens the store in the runner's first moments, when the file
exists but holds no tables yet, gets the same clear "not found" answer as for no file."""

import sqlite3

import pytest

from screwdoe.studies._store import STORE_FILENAME, RunStore


def test_a_store_file_without_tables_reads_as_not_there_yet(tmp_path, capsys):
    from screwdoe.studies.cli import main

    path = tmp_path / STORE_FILENAME
    sqlite3.connect(path).execute("PRAGMA journal_mode=WAL").close()  # file, no schema
    assert path.exists()
    with pytest.raises(FileNotFoundError) as info:
        RunStore(tmp_path, readonly=True)
    assert info.value.filename == str(path)
    assert main(["status", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == f"screwdoe: error: file not found: {path}\n"
    # once the runner has created it, the same reader sees an empty campaign
    RunStore(tmp_path).close()
    assert main(["status", str(tmp_path)]) == 0
    assert "0/0 design points done, 0 running, 0 pending, 0 failed" in capsys.readouterr().out

import subprocess
import sys

from screwdoe.studies.cli import main


def test_help_lists_subcommands(capsys):
    assert main([]) == 2
    out = capsys.readouterr().out
    assert "COMMAND" in out


def test_unknown_subcommand_is_one_line_and_status_2(capsys):
    assert main(["no-such-command"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("screwdoe: error:")


def test_console_script_runs_as_a_module():
    proc = subprocess.run(
        [sys.executable, "-m", "screwdoe.studies.cli", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0
    assert "usage: screwdoe" in proc.stdout

"""`studies._installation.broken_packages` names a package folder left without __init__.py by
an earlier install, which Python imports as an empty namespace ahead of the real package; the
CLI refuses to start with that one line (exit 2) instead of failing deep inside a command."""

import os
import subprocess
import sys


def _in_shadowed_env(tmp_path, code: str):
    leftover = tmp_path / "site" / "screwdoe" / "solver" / "__pycache__"
    leftover.mkdir(parents=True)
    (leftover / "_step.kernel-1.py311.nbi").write_bytes(b"stale")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    return subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )


def test_no_problem_in_this_install():
    from screwdoe.studies._installation import broken_packages

    assert broken_packages() == []


def test_a_leftover_folder_is_named(tmp_path):
    done = _in_shadowed_env(
        tmp_path,
        "from screwdoe.studies._installation import broken_packages; print(broken_packages())",
    )
    assert done.returncode == 0, done.stderr
    assert (
        "package 'screwdoe.solver'" in done.stdout
        and str(tmp_path / "site" / "screwdoe" / "solver") in done.stdout
    )
    assert "'screwdoe.geometry'" not in done.stdout and "'screwdoe.studies'" not in done.stdout


def test_cli_refuses_with_one_line(tmp_path):
    done = _in_shadowed_env(
        tmp_path,
        "import sys; from screwdoe.studies.cli import main; sys.exit(main(['status', '.']))",
    )
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "package 'screwdoe.solver'" in lines[0] and "__init__.py" in lines[0]

"""The README's two commands in the README's order: a non-editable install that compiles kernels,
then an editable install over it, then `screwdoe run` from another directory.

Before the kernels moved to a per-user cache, the first install's numba cache files stayed in
``site-packages/solver/__pycache__`` after pip uninstalled it; the empty ``solver`` folder then
shadowed the editable install and every command failed. Here, in a throwaway virtual
environment (with the system's packages visible, so nothing but screwdoe is installed):

1. ``pip install <repo>`` (non-editable), then a cached kernel compiled through that install:
   its cache files land in the per-user cache directory, none under site-packages;
2. ``pip install -e <repo>`` over it: no ``solver`` folder remains in site-packages, and
   ``solver`` imports from the repository;
3. ``screwdoe run`` of a one-factor smoke study, from a directory outside the repository,
   finishes all its points and writes the report.

The slow variant runs the study after the non-editable install as well (a cold compile of every
kernel for that install's source path: minutes).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

_TINY_SPEC = """
name = "install-check"
description = "seed 002 screw at smoke fidelity, two speeds"
fidelity = "smoke"
mode = "periodic"
seed = 0

[geometry]
screw_diameter = "160mm"
shaft_diameter = "70mm"
pitch = "75mm"
clearance = "5mm"
length = "150mm"

[material]
name = "limestone-powder"

[operating]
speed_rpm = 180
fill_level = 0.5

[[factors]]
name = "speed_rpm"
field = "operating.speed_rpm"
low = 120
high = 240
unit = "rpm"

[design]
type = "ff"
levels = 2

[responses]
mass_flow = { unit = "kg/s", surrogate = "linear" }

[confirmation]
enabled = false
"""

_COMPILE_ONE_KERNEL = """
import numpy as np
from screwdoe.solver import _neighbors
a = np.arange(6.0).reshape(3, 2)
_neighbors.permute_rows(a, np.array([2, 0, 1]), np.zeros(3, np.uint8))
assert a.tolist() == [[4.0, 5.0], [0.0, 1.0], [2.0, 3.0]], a
from screwdoe import solver
print(solver.__file__)
"""


def _run(cmd, *, cwd, env, timeout=1800):
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{cmd} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.fixture
def venv(tmp_path):
    """A virtual environment that sees the system's packages; returns its bin directory."""
    root = tmp_path / "venv"
    subprocess.run(
        [sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(root)],
        check=True,
    )
    return root / ("Scripts" if os.name == "nt" else "bin")


def _site_packages(bin_dir: Path) -> Path:
    out = subprocess.run(
        [
            str(bin_dir / "python"),
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return Path(out.stdout.strip())


def _pip_install(bin_dir: Path, *args: str, env) -> None:
    _run(
        [str(bin_dir / "python"), "-m", "pip", "install", "-q", "--no-deps", *args],
        cwd=REPO,
        env=env,
    )


def _screwdoe_run(bin_dir: Path, work: Path, env) -> None:
    spec = work / "tiny.toml"
    spec.write_text(_TINY_SPEC)
    out = work / "results"
    _run(
        [str(bin_dir / "screwdoe"), "run", str(spec), "--fidelity", "smoke", "--out", str(out)],
        cwd=work,
        env=env,
    )
    assert (out / "report.html").is_file()
    status = _run([str(bin_dir / "screwdoe"), "status", str(out)], cwd=work, env=env)
    assert re.search(r"\b0 failed", status) and "failed:" not in status, status


def _readme_order(venv: Path, tmp_path: Path, *, run_after_first_install: bool) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    first_cache = tmp_path / "first-install-cache"
    site = _site_packages(venv)
    work = tmp_path / "work"
    work.mkdir()

    # a copy, so that the non-editable build leaves no build/ folder in the repository
    source = tmp_path / "source"
    shutil.copytree(
        REPO,
        source,
        ignore=shutil.ignore_patterns(
            ".git", "build", "*.egg-info", "__pycache__", "results", ".hypothesis"
        ),
    )
    _pip_install(venv, str(source), env=env)
    first_env = {**env, "SCREWDOE_CACHE_DIR": str(first_cache)}
    printed = _run([str(venv / "python"), "-c", _COMPILE_ONE_KERNEL], cwd=work, env=first_env)
    assert Path(printed.strip()).resolve().is_relative_to(site.resolve()), printed
    if run_after_first_install:
        _screwdoe_run(venv, work, first_env)
    assert not list(site.rglob("*.nbi")) and not list(site.rglob("*.nbc"))
    assert list(first_cache.rglob("*.nbi")), "the kernel was not cached in SCREWDOE_CACHE_DIR"

    _pip_install(venv, "-e", str(REPO), env=env)
    # pip may leave the emptied namespace folder behind; no package in it may remain
    assert not list((site / "screwdoe").glob("*")), list((site / "screwdoe").rglob("*"))
    printed = _run(
        [str(venv / "python"), "-c", "from screwdoe import solver; print(solver.__file__)"],
        cwd=work,
        env=env,
    )
    assert Path(printed.strip()).resolve() == (REPO / "solver" / "__init__.py").resolve()
    if run_after_first_install:
        (work / "results").rename(work / "results-first")
    _screwdoe_run(venv, work, env)


def test_readme_install_order_keeps_commands_working(venv, tmp_path):
    _readme_order(venv, tmp_path, run_after_first_install=False)


@pytest.mark.slow
def test_readme_install_order_with_a_study_after_each_install(venv, tmp_path):
    _readme_order(venv, tmp_path, run_after_first_install=True)

"""The packages install as one namespace, screwdoe.*: pyproject's
package list names every package folder of the repository, each package imports under the
namespace from the repository, and the bare names are not installed."""

import importlib.util
import subprocess
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("_validation", "geometry", "solver", "doe", "surrogate", "studies")


def test_every_package_folder_is_listed_under_the_namespace():
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = sorted(
        ".".join(p.parent.relative_to(REPO).parts)
        for top in PACKAGES
        for p in (REPO / top).rglob("__init__.py")
        if "__pycache__" not in p.parts
    )
    assert sorted(config["packages"]) == sorted(f"screwdoe.{f}" for f in folders)
    assert config["package-dir"] == {f"screwdoe.{p}": p for p in PACKAGES}


def test_every_package_imports_under_the_namespace():
    for name in PACKAGES:
        spec = importlib.util.find_spec(f"screwdoe.{name}")
        assert spec is not None and spec.origin is not None, name
        assert Path(spec.origin).resolve() == (REPO / name / "__init__.py").resolve()


def test_the_bare_names_are_not_installed(tmp_path):
    """Outside the repository (whose root is on sys.path in a test run from it), none of the
    bare names imports from this repository: they are not installed."""
    code = (
        "import importlib.util, sys\n"
        "for name in sys.argv[2:]:\n"
        "    spec = importlib.util.find_spec(name)\n"
        "    where = spec and (spec.origin or str(list(spec.submodule_search_locations)))\n"
        "    if where and sys.argv[1] in where:\n"
        "        print(name, where)\n"
    )
    done = subprocess.run(
        [sys.executable, "-I", "-c", code, str(REPO), *PACKAGES],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""

"""Where the compiled kernels go: the rules of `solver._kernel_cache`, and that the engine's
cached kernels are loaded from (and written to) that directory, not the package."""

from pathlib import Path

import numba.core.config

from screwdoe.solver import _kernel_cache, _neighbors


def test_screwdoe_setting_wins_over_numba_setting(monkeypatch, tmp_path):
    monkeypatch.setenv("SCREWDOE_CACHE_DIR", str(tmp_path / "own"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert _kernel_cache.kernel_cache_dir() == tmp_path / "own" / "numba"


def test_numba_setting_is_used_as_given(monkeypatch, tmp_path):
    monkeypatch.delenv("SCREWDOE_CACHE_DIR", raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert _kernel_cache.kernel_cache_dir() == tmp_path / "numba"


def test_default_is_the_xdg_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("SCREWDOE_CACHE_DIR", raising=False)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(_kernel_cache.sys, "platform", "linux")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _kernel_cache.kernel_cache_dir() == tmp_path / "xdg" / "screwdoe" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert _kernel_cache.kernel_cache_dir() == Path.home() / ".cache" / "screwdoe" / "numba"


def test_engine_kernels_cache_outside_the_package():
    package = Path(_neighbors.__file__).resolve().parent
    cache = Path(numba.core.config.CACHE_DIR).resolve()
    assert not cache.is_relative_to(package)
    locator = _neighbors.permute_rows._cache._impl.locator
    cache_path = Path(locator.get_cache_path()).resolve()
    assert cache_path.is_relative_to(cache), cache_path


def _package(tmp_path, name, text):
    root = tmp_path / name / "solver"
    root.mkdir(parents=True)
    (root / "_law.py").write_text(text)
    (root / "_step.py").write_text("from ._law import f\n")
    return root


def test_any_source_change_moves_the_kernels_to_a_new_folder(tmp_path):
    """numba checks a cached kernel against its own file only; a kernel inlining `_law.f`
    must not load stale after `_law.py` changes, so the folder follows every source file."""
    before = _kernel_cache.source_digest(_package(tmp_path, "a", "def f(x):\n    return x\n"))
    after = _kernel_cache.source_digest(_package(tmp_path, "b", "def f(x):\n    return 2 * x\n"))
    same = _kernel_cache.source_digest(_package(tmp_path, "c", "def f(x):\n    return x\n"))
    assert before != after and before == same
    root = tmp_path / "cache"
    assert _kernel_cache.versioned_cache_dir(root, before) == root / f"src-{before}"
    # a worker process inherits the configured folder through NUMBA_CACHE_DIR: no nesting
    inherited = _kernel_cache.versioned_cache_dir(root / f"src-{before}", before)
    assert inherited == root / f"src-{before}"


def test_the_engine_uses_its_source_versions_folder():
    cache = Path(numba.core.config.CACHE_DIR)
    package = Path(_neighbors.__file__).resolve().parent
    own_modules = _kernel_cache.source_digest(package, subpackages=False)
    assert cache.name == f"src-{own_modules}" == f"src-{_kernel_cache.kernel_source_digest()}"


def test_a_subpackage_edit_keeps_the_kernel_folder_and_no_subpackage_defines_a_kernel(tmp_path):
    """The kernel folder follows the solver's own modules only, which is safe while the
    subpackages (bulk_tests) compile nothing: a kernel there would be cached by numba's own
    file check alone."""
    root = _package(tmp_path, "a", "def f(x):\n    return x\n")
    (root / "bulk_tests").mkdir()
    (root / "bulk_tests" / "_heap.py").write_text("A = 1\n")
    before = _kernel_cache.source_digest(root, subpackages=False)
    (root / "bulk_tests" / "_heap.py").write_text("A = 2\n")
    assert _kernel_cache.source_digest(root, subpackages=False) == before
    assert _kernel_cache.source_digest(root) != _kernel_cache.source_digest(root, subpackages=False)
    package = Path(_neighbors.__file__).resolve().parent
    subpackage_files = [p for p in package.rglob("*.py") if p.parent != package]
    assert subpackage_files, "the solver has subpackages"
    for path in subpackage_files:
        assert "numba" not in path.read_text(), f"{path} uses numba: hash it for the kernel cache"


def test_only_the_most_recent_source_versions_are_kept(tmp_path):
    import os

    for age, name in enumerate(["src-new", "src-mid", "src-old", "src-oldest"]):
        folder = tmp_path / name
        folder.mkdir()
        os.utime(folder, (1e9 - age * 1e3, 1e9 - age * 1e3))
    (tmp_path / "unrelated").mkdir()
    removed = _kernel_cache.prune_source_versions(tmp_path, keep=2)
    assert sorted(p.name for p in removed) == ["src-old", "src-oldest"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src-mid", "src-new", "unrelated"]

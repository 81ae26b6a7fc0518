"""Where numba keeps the compiled kernels: a per-user cache directory, never the package.

numba's default puts each module's cache files into the ``__pycache__`` folder beside its
source. For an installed (non-editable) screwdoe that is ``site-packages/solver/__pycache__``:
pip does not know those files, so uninstalling leaves ``site-packages/solver/`` behind as an
empty namespace package that shadows a later install. The kernels are therefore cached under
the user's cache directory instead:

1. ``SCREWDOE_CACHE_DIR`` if set (screwdoe's own setting), with the kernels in its ``numba/``;
2. else ``NUMBA_CACHE_DIR`` if the user set it (numba's own setting, used as it is);
3. else ``screwdoe/numba`` in the platform's user cache directory: ``$XDG_CACHE_HOME`` or
   ``~/.cache`` on Linux, ``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows.

Inside that directory the kernels go into ``src-<digest>``, the digest of the solver's own
modules (``solver/*.py``; not its subpackages, ``bulk_tests/``, which define no kernel: a test
checks that none of them imports numba). numba checks a cached kernel only against the file
that defines it, so a kernel that inlines a function from another module (the contact law, the
wall kernels) would load stale after that module changed; the digest folder makes any change
to a kernel module a fresh cache, and an edit to a bulk test recompiles nothing. Installs
never mix: inside it numba files each source folder's kernels under the folder's name and a
hash of its absolute path. Only the ``KEEP_SOURCE_VERSIONS`` most recently used digest folders
are kept.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

#: Digest folders (source versions) kept in the cache root; older ones are removed.
KEEP_SOURCE_VERSIONS = 4


def user_cache_root() -> Path:
    """The platform's per-user cache directory (where ``screwdoe/`` goes)."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base)
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")


def kernel_cache_dir() -> Path:
    """The directory numba's kernel cache uses for screwdoe, by the rules of the module doc."""
    own = os.environ.get("SCREWDOE_CACHE_DIR")
    if own:
        return Path(own) / "numba"
    numba_own = os.environ.get("NUMBA_CACHE_DIR")
    if numba_own:
        return Path(numba_own)
    return user_cache_root() / "screwdoe" / "numba"


def namespace_neutral(source: bytes) -> bytes:
    """Python source as it read before the packages moved under the ``screwdoe`` namespace,
    for the source digests: the ``screwdoe.`` prefix dropped (``from screwdoe.solver import x``
    -> ``from solver import x``, ``from screwdoe import doe`` -> ``import doe``). The move
    changed no code, so it changes no digest where it changed no line but the names."""
    import re

    package = rb"(?:_validation|geometry|solver|doe|surrogate|studies)"

    def bare_imports(m):  # from screwdoe import doe, studies -> import doe / import studies
        return b"\n".join(m.group(1) + b"import " + n.strip() for n in m.group(2).split(b","))

    source = re.sub(
        rb"(?m)^([ \t]*)from screwdoe import (" + package + rb"(?:, " + package + rb")*)$",
        bare_imports,
        source,
    )
    return re.sub(rb"(?<![\w.])screwdoe\.(?=" + package + rb"\b)", b"", source)


def source_digest(*package_dirs: Path, subpackages: bool = True) -> str:
    """12 hex digits of SHA-256 over the ``*.py`` files under ``package_dirs`` (their paths
    relative to each directory's parent, and their bytes), in sorted order; with
    ``subpackages=False`` only the files directly in each directory."""
    digest = hashlib.sha256()
    for root in package_dirs:
        root = Path(root)
        for path in sorted(root.rglob("*.py") if subpackages else root.glob("*.py")):
            digest.update(path.relative_to(root.parent).as_posix().encode())
            digest.update(namespace_neutral(path.read_bytes()))
    return digest.hexdigest()[:12]


def versioned_cache_dir(root: Path, digest: str) -> Path:
    """``root / src-<digest>``, or ``root`` itself if it is already that folder (a worker
    process inherits the configured path through ``NUMBA_CACHE_DIR``)."""
    leaf = f"src-{digest}"
    return root if root.name == leaf else root / leaf


def prune_source_versions(root: Path, keep: int = KEEP_SOURCE_VERSIONS) -> list[Path]:
    """Remove all but the ``keep`` most recently modified ``src-*`` folders of ``root``;
    returns the removed ones. A folder another process is still using is recompiled there."""
    if not root.is_dir():
        return []
    versions = sorted(
        (p for p in root.glob("src-*") if p.is_dir()), key=lambda p: p.stat().st_mtime
    )
    removed = versions[: max(0, len(versions) - keep)]
    for path in removed:
        shutil.rmtree(path, ignore_errors=True)
    return removed


def kernel_source_digest() -> str:
    """The digest naming this source version's kernel folder: the solver's own modules."""
    return source_digest(Path(__file__).resolve().parent, subpackages=False)


def configure_kernel_cache() -> Path:
    """Point numba's cache at this source version's folder of `kernel_cache_dir()`; call
    before any kernel is decorated.

    The environment variable is set too, so that worker processes started from here (process
    pools, Dask workers spawned locally) and numba's own re-reading of its configuration at
    each compilation use the same directory.
    """
    root = kernel_cache_dir()
    path = versioned_cache_dir(root, kernel_source_digest())
    if path != root:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)  # marks this version as the most recently used
        prune_source_versions(root)
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    from numba.core import config

    config.reload_config()
    config.CACHE_DIR = str(path)
    return path

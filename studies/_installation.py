"""A check that the installed screwdoe packages are whole before any command runs.

An earlier install can leave a package folder behind that holds no ``__init__.py`` (files pip
did not record, such as compiled caches). Python then imports that folder as an empty namespace
package ahead of the real one, and commands fail deep inside with unrelated errors. This finds
such a folder and names it.
"""

from __future__ import annotations

import importlib.util

PACKAGES = (
    "screwdoe.geometry",
    "screwdoe.solver",
    "screwdoe.doe",
    "screwdoe.surrogate",
    "screwdoe.studies",
)


def broken_packages() -> list[str]:
    """One message per screwdoe package that imports as an empty namespace package."""
    problems = []
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is None:
            problems.append(f"package '{name}' is not installed; reinstall screwdoe")
        elif spec.origin is None or spec.origin == "namespace":
            folders = ", ".join(str(p) for p in (spec.submodule_search_locations or []))
            problems.append(
                f"package '{name}' resolves to {folders}, a folder without __init__.py left "
                "by an earlier install; delete it and reinstall screwdoe"
            )
    return problems

"""screwdoe studies package: study specs, the campaign runner, the run store, reports, the CLI.

The Python API of the pipeline (`screwdoe.studies.api`): `run_study` runs or resumes a study as
``screwdoe run`` does, `load_results` reads a study directory back (`StudyResults`).
They are imported on first use (PEP 562), so that ``screwdoe --help`` and the worker
processes do not load the analysis and report code they do not need.
"""

from __future__ import annotations

import importlib

_LAZY = {
    "run_study": ".api",
    "load_results": ".api",
    "StudyResults": ".api",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

"""A bulk test run for the tests: on one numba thread, the soft contacts' overlap warnings off.

Import as ``from bulk_runs import on_one_thread`` (pytest's ``pythonpath`` setting in
pyproject.toml puts tests/ on the path).
"""

from __future__ import annotations

import warnings

import numba


def on_one_thread(test, *args, **kwargs):
    """``test(*args, **kwargs)`` on one numba thread (tens to a few thousand spheres: a second
    thread only adds waits), RuntimeWarnings ignored (soft contacts overlap a few per cent)."""
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return test(*args, **kwargs)
    finally:
        numba.set_num_threads(old)

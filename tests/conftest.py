"""Puts tests/ on sys.path so that every test folder can import the shared test data
(``seed_data``); the folders have no ``__init__.py``."""

import sys
from pathlib import Path

_TESTS = str(Path(__file__).resolve().parent)
if _TESTS not in sys.path:
    sys.path.insert(0, _TESTS)

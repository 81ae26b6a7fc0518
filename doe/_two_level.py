"""Two-level full factorials shared by the generators."""

from __future__ import annotations

import numpy as np


def yates(m: int) -> np.ndarray:
    """Two-level full factorial in standard (Yates) order, first column fastest; (2**m, m)."""
    rows = np.arange(2**m)
    return np.where((rows[:, None] >> np.arange(m)) & 1, 1.0, -1.0)

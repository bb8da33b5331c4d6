"""Read-only array copies: what a value type hands out can't be changed under it."""

from __future__ import annotations

from typing import Any

import numpy as np


def readonly_copy(a: Any, dtype: Any = None) -> np.ndarray:
    """A new array with the values of `a` (as `dtype`), its write flag cleared."""
    out = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out

"""Read-only float arrays, the form in which frozen specs and results hold their data."""

from __future__ import annotations

from typing import Any

import numpy as np


def readonly(x: Any) -> np.ndarray:
    """A float copy of an array-like that cannot be written to.

    Parameters
    ----------
    x
        Array-like of numbers.
    """
    arr = np.array(x, dtype=float)
    arr.setflags(write=False)
    return arr


def readonly_vector(x: Any) -> np.ndarray | None:
    """A flat read-only float copy of an array-like; ``None`` stays ``None``.

    Parameters
    ----------
    x
        Array-like of numbers, or ``None``.
    """
    return None if x is None else readonly(np.asarray(x, dtype=float).reshape(-1))

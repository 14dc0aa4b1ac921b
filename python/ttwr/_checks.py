"""Checks of the scripting API's arguments at the boundary: one clear error naming the argument."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["positive_count"]


def positive_count(v: Any, name: str) -> int:
    """A positive whole number argument, or a clear error."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name} must be a whole number, not {type(v).__name__}")
    if v < 1:
        raise ValueError(f"{name} must be at least 1, not {v}")
    if v >= 2**63:
        raise ValueError(f"{name} must be below 2**63, not {v}")
    return int(v)

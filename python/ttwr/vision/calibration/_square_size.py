"""Chessboard square sizes: a length with a unit, checked to be a plausible square."""

from __future__ import annotations

import math
import re

import numpy as np

from ..errors import CalibrationError

_UNIT_DIVISOR = {"mm": 1000.0, "cm": 100.0, "m": 1.0}
_LENGTH = re.compile(r"([+-]?(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?)\s*(mm|cm|m)?", re.IGNORECASE)


def _checked_square_size_m(value: object, what: str) -> float:
    """``value`` as metres if it is a plausible chessboard square (0 < s < 1 m)."""
    if isinstance(value, str):
        raise CalibrationError(
            f"{what} must be a number of metres, not the string {value!r} "
            "(parse_square_size_m() reads '25mm', '2.5cm', '0.025m')"
        )
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise CalibrationError(f"{what} must be a number of metres, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise CalibrationError(f"{what} must be a positive number of metres, got {value!r}")
    if v >= 1.0:
        # No chessboard has squares a metre wide; this is a length in millimetres (or cm).
        raise CalibrationError(
            f"{what} {v:g} is metres, and no chessboard square is 1 m or more: "
            f"write {v:g}mm or {v / 1000:g}m"
        )
    return v


def parse_square_size_m(text: str) -> float:
    """Chessboard square size in metres from ``"25mm"``, ``"2.5cm"`` or ``"0.025m"``.

    The unit is ``mm``, ``cm`` or ``m`` (any case, optionally after a space). A bare number is
    metres and must be below 1 (``"0.025"``): a bare ``"25"`` is refused with a message to write
    ``25mm`` or ``0.025m``, because no chessboard square is a metre wide and the number is almost
    certainly millimetres. Raises :class:`CalibrationError` naming the text.
    """
    m = _LENGTH.fullmatch(text.strip()) if isinstance(text, str) else None
    if m is None:
        raise CalibrationError(
            f"square size {text!r}: expected a length with a unit, e.g. 25mm, 2.5cm or 0.025m"
        )
    value = float(m.group(1))
    if m.group(2) is None:
        return _checked_square_size_m(value, "square size")
    if not math.isfinite(value) or value <= 0:
        raise CalibrationError(f"square size {text!r}: must be positive")
    # Division, not multiplication by 0.001: 25 / 1000 is exactly the double nearest 0.025.
    return _checked_square_size_m(
        value / _UNIT_DIVISOR[m.group(2).lower()], f"square size {text!r}"
    )

"""Chessboard corners in an image, and the board's own corner coordinates."""

from __future__ import annotations

import os

import cv2
import numpy as np

from ..errors import CalibrationError
from ._images import read_grey_image, to_grey_u8


def detect_chessboard(
    image: np.ndarray | str | os.PathLike[str], pattern: tuple[int, int]
) -> np.ndarray | None:
    """Sub-pixel inner corners (N, 2) of a ``pattern = (cols, rows)`` chessboard, or None.

    ``image`` is an array or an image file, converted as :func:`to_grey_u8` describes.
    """
    if isinstance(image, str | os.PathLike):
        gray = read_grey_image(image)
    else:
        gray = to_grey_u8(image, "chessboard image")
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, tuple(pattern), flags=flags)
    if not found:
        return None
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-4)
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), crit)
    return np.asarray(corners, dtype=np.float64).reshape(-1, 2)


def _object_points(pattern: tuple[int, int], square_m: float) -> np.ndarray:
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float64) * square_m
    return np.column_stack([grid, np.zeros(len(grid))])


def _checked_pattern(pattern: object) -> tuple[int, int]:
    if isinstance(pattern, tuple | list) and len(pattern) == 2:
        cols, rows = pattern
        if all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in (cols, rows)):
            if cols >= 2 and rows >= 2:
                return int(cols), int(rows)
    raise CalibrationError(
        f"pattern must be (cols, rows) inner corners, each >= 2; got {pattern!r}"
    )

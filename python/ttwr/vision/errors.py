"""Exceptions raised at the boundary of :mod:`ttwr.vision`.

All of them subclass :class:`ttwr.TtwrError` (itself a :class:`ValueError`) so callers that
only care about "bad input" to ttwr can catch one type, while tools can still tell a corrupt
calibration file from a malformed image.
"""

from __future__ import annotations

from ttwr._ttwr import TtwrError

__all__ = [
    "CalibrationError",
    "CalibrationFileError",
    "ConfigError",
    "ImageFormatError",
    "VideoSourceError",
    "VisionError",
]


class VisionError(TtwrError):
    """Base class of every error raised by :mod:`ttwr.vision` on invalid input."""


class ImageFormatError(VisionError):
    """An image has the wrong shape, dtype or size for the camera it is claimed to come from."""


class CalibrationError(VisionError):
    """A calibration could not be computed (too few views, pattern not found, degenerate points)."""


class CalibrationFileError(CalibrationError):
    """A calibration file is missing, unreadable, of an unknown version or fails validation."""


class ConfigError(VisionError):
    """A configuration value is out of its valid range."""


class VideoSourceError(VisionError):
    """A video file or camera device cannot be opened or read."""

"""What a calibration produces: the flags it ran with, its views and the calibration itself."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2

from ..camera import Camera, CameraExtrinsics, CameraIntrinsics
from ..errors import CalibrationError


@dataclass(frozen=True)
class CalibrationFlags:
    """Constraints of :func:`cv2.calibrateCamera` (all off by default).

    ``fix_aspect_ratio``: hold ``fx/fy`` at this ratio (1.0 = square pixels;
    ``cv2.CALIB_FIX_ASPECT_RATIO``); ``zero_tangent_dist``: p1 = p2 = 0
    (``cv2.CALIB_ZERO_TANGENT_DIST``); ``fix_k3``: k3 = 0 (``cv2.CALIB_FIX_K3``), advisable with
    a narrow lens or few views, where k3 only fits noise; ``rational_model``: the 8-coefficient
    model ``(k1, k2, p1, p2, k3, k4, k5, k6)`` for wide-angle lenses (``cv2.CALIB_RATIONAL_MODEL``).
    """

    fix_aspect_ratio: float | None = None
    zero_tangent_dist: bool = False
    fix_k3: bool = False
    rational_model: bool = False

    def __post_init__(self) -> None:
        r = self.fix_aspect_ratio
        if r is not None and (
            isinstance(r, bool) or not isinstance(r, int | float) or not math.isfinite(r) or r <= 0
        ):
            raise CalibrationError(f"fix_aspect_ratio must be a positive ratio fx/fy, got {r!r}")
        for name in ("zero_tangent_dist", "fix_k3", "rational_model"):
            if not isinstance(getattr(self, name), bool):
                raise CalibrationError(f"{name} must be True or False")

    @property
    def opencv_flags(self) -> int:
        """The ``flags`` argument of :func:`cv2.calibrateCamera`."""
        f = cv2.CALIB_FIX_ASPECT_RATIO if self.fix_aspect_ratio is not None else 0
        f |= cv2.CALIB_ZERO_TANGENT_DIST if self.zero_tangent_dist else 0
        f |= cv2.CALIB_FIX_K3 if self.fix_k3 else 0
        f |= cv2.CALIB_RATIONAL_MODEL if self.rational_model else 0
        return int(f)

    @property
    def dist_coeff_count(self) -> int:
        """Length of the distortion vector this model estimates (5, or 8 when rational)."""
        return 8 if self.rational_model else 5

    def describe(self) -> str:
        """The flags that are on, e.g. ``"fix_aspect_ratio=1, fix_k3"``, or ``"none"``."""
        on = [f"fix_aspect_ratio={self.fix_aspect_ratio:g}"] if self.fix_aspect_ratio else []
        on += [n for n in ("zero_tangent_dist", "fix_k3", "rational_model") if getattr(self, n)]
        return ", ".join(on) or "none"


@dataclass(frozen=True)
class UsedView:
    """A view that went into the intrinsic calibration.

    ``board_pose`` maps board coordinates (corner ``(i, j)`` at ``(i·s, j·s, 0)`` in metres) to
    the camera frame, as estimated by the calibration; ``reprojection_rms_px`` is the RMS
    distance between the detected corners and the board corners projected with that pose and the
    calibrated intrinsics.
    """

    name: str
    reprojection_rms_px: float
    board_pose: CameraExtrinsics


@dataclass(frozen=True)
class SkippedView:
    """A view left out of the intrinsic calibration, and why."""

    name: str
    reason: str


@dataclass(frozen=True)
class Calibration:
    """Intrinsics and (optionally) the camera's pose over the floor, with fit residuals.

    ``used_views``/``skipped_views`` and ``flags`` record how the intrinsics were obtained (empty
    and None for a calibration that did not come from :func:`calibrate_intrinsics`).
    """

    intrinsics: CameraIntrinsics
    extrinsics: CameraExtrinsics | None = None
    reprojection_rms_px: float | None = None
    floor_rms_m: float | None = None
    used_views: tuple[UsedView, ...] = ()
    skipped_views: tuple[SkippedView, ...] = ()
    flags: CalibrationFlags | None = None

    @property
    def image_size_px(self) -> tuple[int, int]:
        """``(width, height)`` of the images the intrinsics are valid for."""
        return self.intrinsics.size

    def camera(self) -> Camera:
        """The posed camera; raises :class:`CalibrationError` without a floor calibration."""
        if self.extrinsics is None:
            raise CalibrationError(
                "calibration has intrinsics only; run the floor calibration "
                "(python -m ttwr.vision floor ...) first"
            )
        return Camera(self.intrinsics, self.extrinsics)

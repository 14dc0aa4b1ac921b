"""Camera-based pose estimation of the tractor–trailer (paper Sec. VII.A, eq. (68)).

Synthetic camera and renderer (:mod:`.camera`, :mod:`.render`), calibration (:mod:`.calibration`),
label segmentation and pose estimation (:mod:`.segmentation`, :mod:`.estimator`), velocity
filtering (:mod:`.velocity`), logs (:mod:`.io`, :mod:`.mcap_log`) and vision-in-the-loop
simulation (:mod:`.in_the_loop`). Depends only on numpy and OpenCV (``mcap`` for MCAP logs,
matplotlib optionally for figures); from the rest of ``ttwr`` it takes ``ttwr.TtwrError`` (the
base of its errors) and Table I (the defaults of :class:`VehicleGeometry`), and the
vision-in-the-loop runner ``ttwr.Stepper`` when it is asked for the real plant.

Names are imported lazily (PEP 562): ``import ttwr.vision`` loads neither OpenCV nor the
submodules until a name is used, so ``ttwr`` users who never touch the camera pay nothing.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .calibration import (
        Calibration,
        CalibrationFlags,
        SkippedView,
        UsedView,
        calibrate_floor,
        calibrate_intrinsics,
        detect_chessboard,
        floor_homography,
        floor_points_from_chessboard,
        load_calibration,
        parse_square_size_m,
        read_grey_image,
        save_calibration,
        to_grey_u8,
    )
    from .camera import Camera, CameraExtrinsics, CameraIntrinsics, PlaneMap, look_at
    from .errors import (
        CalibrationError,
        CalibrationFileError,
        ConfigError,
        ImageFormatError,
        VideoSourceError,
        VisionError,
    )
    from .estimator import EstimatorConfig, FrameStatus, Pose, PoseEstimator, PoseResult
    from .geometry import LABELS, VehicleGeometry, label_positions, pose_from_labels, wrap_angle
    from .in_the_loop import auto_camera
    from .overlay import draw_detections
    from .render import (
        ExtraDisc,
        RenderConfig,
        SceneRenderer,
        chessboard_object_points,
        random_board_poses,
        render_chessboard,
    )
    from .segmentation import Blob, HsvRange, SegmentationConfig
    from .trajectory import slalom_trajectory
    from .velocity import VelocityEstimate, VelocityFilter, VelocityFilterConfig

__all__ = [
    "CalibrationFlags",
    "UsedView",
    "SkippedView",
    "parse_square_size_m",
    "read_grey_image",
    "to_grey_u8",
    "draw_detections",
    "auto_camera",
    "LABELS",
    "Blob",
    "Calibration",
    "CalibrationError",
    "CalibrationFileError",
    "Camera",
    "CameraExtrinsics",
    "CameraIntrinsics",
    "ConfigError",
    "EstimatorConfig",
    "ExtraDisc",
    "FrameStatus",
    "HsvRange",
    "ImageFormatError",
    "PlaneMap",
    "Pose",
    "PoseEstimator",
    "PoseResult",
    "RenderConfig",
    "SceneRenderer",
    "SegmentationConfig",
    "VehicleGeometry",
    "VelocityEstimate",
    "VelocityFilter",
    "VelocityFilterConfig",
    "VideoSourceError",
    "VisionError",
    "calibrate_floor",
    "calibrate_intrinsics",
    "chessboard_object_points",
    "detect_chessboard",
    "floor_homography",
    "floor_points_from_chessboard",
    "label_positions",
    "load_calibration",
    "look_at",
    "pose_from_labels",
    "random_board_poses",
    "render_chessboard",
    "save_calibration",
    "slalom_trajectory",
    "wrap_angle",
]

#: Where each public name lives.
_LAZY: dict[str, str] = {
    "CalibrationFlags": "calibration",
    "UsedView": "calibration",
    "SkippedView": "calibration",
    "parse_square_size_m": "calibration",
    "read_grey_image": "calibration",
    "to_grey_u8": "calibration",
    "draw_detections": "overlay",
    "auto_camera": "in_the_loop",
    "Blob": "segmentation",
    "Calibration": "calibration",
    "CalibrationError": "errors",
    "CalibrationFileError": "errors",
    "Camera": "camera",
    "CameraExtrinsics": "camera",
    "CameraIntrinsics": "camera",
    "ConfigError": "errors",
    "EstimatorConfig": "estimator",
    "ExtraDisc": "render",
    "FrameStatus": "estimator",
    "HsvRange": "segmentation",
    "ImageFormatError": "errors",
    "LABELS": "geometry",
    "PlaneMap": "camera",
    "Pose": "estimator",
    "PoseEstimator": "estimator",
    "PoseResult": "estimator",
    "RenderConfig": "render",
    "SceneRenderer": "render",
    "SegmentationConfig": "segmentation",
    "VehicleGeometry": "geometry",
    "VelocityEstimate": "velocity",
    "VelocityFilter": "velocity",
    "VelocityFilterConfig": "velocity",
    "VideoSourceError": "errors",
    "VisionError": "errors",
    "calibrate_floor": "calibration",
    "calibrate_intrinsics": "calibration",
    "chessboard_object_points": "render",
    "detect_chessboard": "calibration",
    "floor_homography": "calibration",
    "floor_points_from_chessboard": "calibration",
    "label_positions": "geometry",
    "load_calibration": "calibration",
    "look_at": "camera",
    "pose_from_labels": "geometry",
    "random_board_poses": "render",
    "render_chessboard": "render",
    "save_calibration": "calibration",
    "slalom_trajectory": "trajectory",
    "wrap_angle": "geometry",
}


_SUBMODULES = frozenset(
    (
        "calibration",
        "camera",
        "cli",
        "errors",
        "estimator",
        "geometry",
        "in_the_loop",
        "io",
        "mcap_log",
        "overlay",
        "raster",
        "render",
        "segmentation",
        "trajectory",
        "velocity",
    )
)


def __getattr__(name: str) -> Any:
    mod = _LAZY.get(name)
    if mod is not None:
        value = getattr(importlib.import_module(f".{mod}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

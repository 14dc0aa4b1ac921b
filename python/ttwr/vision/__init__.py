"""Camera-based pose estimation of the tractor–trailer (paper Sec. VII.A, eq. (68)).

Synthetic camera and renderer (:mod:`.camera`, :mod:`.render`), calibration (:mod:`.calibration`),
label segmentation and pose estimation (:mod:`.segmentation`, :mod:`.estimator`), velocity
filtering (:mod:`.velocity`), logs (:mod:`.io`, :mod:`.mcap_log`) and vision-in-the-loop
simulation (:mod:`.in_the_loop`). Depends only on numpy and OpenCV (``mcap`` for MCAP logs,
matplotlib optionally for figures); nothing else from ``ttwr`` is imported, except
``ttwr.Stepper`` by the vision-in-the-loop runner when it is asked for the real plant.
"""

from .calibration import (
    Calibration,
    calibrate_floor,
    calibrate_intrinsics,
    detect_chessboard,
    floor_homography,
    floor_points_from_chessboard,
    load_calibration,
    save_calibration,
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

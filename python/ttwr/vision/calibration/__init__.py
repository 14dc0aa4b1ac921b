"""Camera calibration: intrinsics from chessboard photos, floor pose from floor points, file I/O.

One module per concern: `_images` (views as grey images), `_chessboard` (corners), `_intrinsics`,
`_floor`, `_result` (what a calibration produces), `_square_size`, `_file_format` and
`_json_fields` (the file and its validation); this package is their public face.

Intrinsics come from photos of a chessboard given as paths, globs or numpy arrays. A view that
cannot be read, is of another size than most of the others or shows no board is skipped and
recorded with its reason (``strict=True`` raises instead); the result names the views used, each
with its reprojection error and board pose.

The floor calibration is stored as extrinsics (world→camera ``rvec``, ``tvec``, from
:func:`cv2.solvePnP`) rather than only a floor homography, because the labels lie on body tops
above the floor and the estimator needs the ray–plane intersection at any height. The
equivalent floor homography (undistorted pixels → floor X, Y) is written to the file too, for
consumers that only need the floor.

File format: JSON, ``{"format": "ttwr.vision.calibration", "version": 1, ...}``; see
:func:`save_calibration`. :func:`load_calibration` validates everything and raises
:class:`CalibrationFileError` with the file name and the offending field.
"""

from __future__ import annotations

from ._chessboard import detect_chessboard
from ._file_format import FORMAT_NAME, FORMAT_VERSION, load_calibration, save_calibration
from ._floor import calibrate_floor, floor_homography, floor_points_from_chessboard
from ._images import ImageInput, read_grey_image, to_grey_u8
from ._intrinsics import calibrate_intrinsics
from ._result import Calibration, CalibrationFlags, SkippedView, UsedView
from ._square_size import parse_square_size_m

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "Calibration",
    "CalibrationFlags",
    "ImageInput",
    "SkippedView",
    "UsedView",
    "calibrate_floor",
    "calibrate_intrinsics",
    "detect_chessboard",
    "floor_homography",
    "floor_points_from_chessboard",
    "load_calibration",
    "parse_square_size_m",
    "read_grey_image",
    "save_calibration",
    "to_grey_u8",
]

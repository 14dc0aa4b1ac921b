"""The floor calibration: the camera's pose over the floor from floor points, and its homography."""

from __future__ import annotations

import math
import os

import cv2
import numpy as np

from ..camera import Camera, CameraExtrinsics, CameraIntrinsics
from ..errors import CalibrationError
from ._chessboard import _checked_pattern, _object_points, detect_chessboard
from ._square_size import _checked_square_size_m


def floor_points_from_chessboard(
    image: np.ndarray | str | os.PathLike[str],
    pattern: tuple[int, int],
    square_size_m: float,
    origin_m: tuple[float, float] = (0.0, 0.0),
    yaw_rad: float = 0.0,
    height_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel and world points of a chessboard lying flat on the floor.

    Corners are enumerated as OpenCV does (along the ``cols`` axis first), with rows flipped if
    needed so that the board frame is right-handed with Z up; the first corner is put at
    ``origin_m`` and the board's first axis along ``yaw_rad``. OpenCV may start from either
    end of the board, so check the first corner (the CLI prints its pixel position) or use
    explicit point lists when the origin matters. ``image`` is an array or an image file (see
    :func:`to_grey_u8`); ``square_size_m`` is metres, below 1.
    """
    pattern = _checked_pattern(pattern)
    square = _checked_square_size_m(square_size_m, "square_size_m")
    px = detect_chessboard(image, pattern)
    if px is None:
        raise CalibrationError(f"chessboard {pattern[0]}x{pattern[1]} not found in floor image")
    cols, rows = pattern
    grid = px.reshape(rows, cols, 2)
    a, b = grid[0, 1] - grid[0, 0], grid[1, 0] - grid[0, 0]
    # Seen from above, a right-handed floor frame (X, Y) turns clockwise in image coordinates
    # (v points down). OpenCV's enumeration has no handedness; flip the rows if it is mirrored,
    # or solvePnP would put the camera under the floor.
    if a[0] * b[1] - a[1] * b[0] > 0:
        px = grid[::-1].reshape(-1, 2).copy()
    obj = _object_points(pattern, square)[:, :2]
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    world = obj @ np.array([[c, s], [-s, c]]) + np.asarray(origin_m, dtype=np.float64)
    return px, np.column_stack([world, np.full(len(world), height_m)])


def calibrate_floor(
    intrinsics: CameraIntrinsics, pixels: np.ndarray, world_m: np.ndarray
) -> tuple[CameraExtrinsics, float]:
    """Camera pose from ≥ 4 pixel ↔ world correspondences (world (N, 2) on the floor or (N, 3)).

    Returns the extrinsics and the RMS floor-plane residual in metres (pixels mapped back to
    their points' heights), which is the error that matters for the pose estimate.
    """
    px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    w = np.asarray(world_m, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] not in (2, 3) or len(w) != len(px):
        raise CalibrationError("world points must be (N, 2) or (N, 3) and match the pixels")
    if w.shape[1] == 2:
        w = np.column_stack([w, np.zeros(len(w))])
    if len(px) < 4 or not (np.isfinite(px).all() and np.isfinite(w).all()):
        raise CalibrationError("need at least 4 finite point correspondences")
    if np.linalg.matrix_rank(w[:, :2] - w[:, :2].mean(axis=0), tol=1e-6) < 2:
        raise CalibrationError("floor points are collinear")
    k, d = intrinsics.matrix, intrinsics.dist_array
    planar = np.ptp(w[:, 2]) < 1e-9
    pnp = cv2.SOLVEPNP_IPPE if planar else cv2.SOLVEPNP_ITERATIVE
    ok, rvec, tvec = cv2.solvePnP(w, px, k, d, flags=pnp)
    if not ok:
        raise CalibrationError("solvePnP failed")
    ok, rvec, tvec = cv2.solvePnP(w, px, k, d, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    ext = CameraExtrinsics.from_vectors(rvec, tvec)
    cam = Camera(intrinsics, ext)
    if cam.extrinsics.centre_m[2] <= w[:, 2].max():
        raise CalibrationError("floor calibration puts the camera below the points")
    err = []
    for z in np.unique(w[:, 2]):
        sel = w[:, 2] == z
        err.append(cam.pixels_to_plane(px[sel], float(z)) - w[sel, :2])
    e = np.vstack(err)
    return ext, float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def floor_homography(intrinsics: CameraIntrinsics, extrinsics: CameraExtrinsics) -> np.ndarray:
    """3×3 homography from *undistorted* pixel coordinates (same K) to floor ``(X, Y, 1)``."""
    r = extrinsics.rotation
    h = intrinsics.matrix @ np.column_stack([r[:, 0], r[:, 1], np.asarray(extrinsics.tvec_m)])
    hinv = np.linalg.inv(h)
    out: np.ndarray = hinv / hinv[2, 2]
    return out

"""Camera calibration: intrinsics from chessboards, floor pose from known floor points, file I/O.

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

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from .._atomic import finish, incomplete_path
from .camera import Camera, CameraExtrinsics, CameraIntrinsics
from .errors import CalibrationError, CalibrationFileError, ImageFormatError

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "Calibration",
    "calibrate_floor",
    "calibrate_intrinsics",
    "detect_chessboard",
    "floor_homography",
    "floor_points_from_chessboard",
    "load_calibration",
    "save_calibration",
]

FORMAT_NAME = "ttwr.vision.calibration"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class Calibration:
    """Intrinsics and (optionally) the camera's pose over the floor, with fit residuals."""

    intrinsics: CameraIntrinsics
    extrinsics: CameraExtrinsics | None = None
    reprojection_rms_px: float | None = None
    floor_rms_m: float | None = None

    def camera(self) -> Camera:
        """The posed camera; raises :class:`CalibrationError` without a floor calibration."""
        if self.extrinsics is None:
            raise CalibrationError(
                "calibration has intrinsics only; run the floor calibration "
                "(python -m ttwr.vision floor ...) first"
            )
        return Camera(self.intrinsics, self.extrinsics)


def _gray(image: np.ndarray) -> np.ndarray:
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise ImageFormatError("chessboard image must be a uint8 numpy array")
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if image.ndim == 2:
        return image
    raise ImageFormatError(f"chessboard image has shape {image.shape}; expected HxW or HxWx3")


def detect_chessboard(image: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Sub-pixel inner corners (N, 2) of a ``pattern = (cols, rows)`` chessboard, or None."""
    gray = _gray(image)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, tuple(pattern), flags=flags)
    if not found:
        return None
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-4)
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), crit)
    return corners.reshape(-1, 2).astype(np.float64)


def _object_points(pattern: tuple[int, int], square_m: float) -> np.ndarray:
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float64) * square_m
    return np.column_stack([grid, np.zeros(len(grid))])


def calibrate_intrinsics(
    images: Iterable[np.ndarray],
    pattern: tuple[int, int],
    square_m: float,
    min_views: int = 5,
) -> Calibration:
    """Intrinsics (K and k1, k2, p1, p2, k3) from chessboard views (``cv2.calibrateCamera``).

    Views where the pattern is not found are skipped; fewer than ``min_views`` usable views
    raise :class:`CalibrationError`.
    """
    if square_m <= 0 or not math.isfinite(square_m):
        raise CalibrationError("square size must be positive")
    obj = _object_points(pattern, square_m).astype(np.float32)
    img_pts, size = [], None
    for img in images:
        g = _gray(img)
        if size is None:
            size = (g.shape[1], g.shape[0])
        elif size != (g.shape[1], g.shape[0]):
            raise ImageFormatError(f"image size {g.shape[::-1]} differs from the first {size}")
        c = detect_chessboard(g, pattern)
        if c is not None:
            img_pts.append(c.astype(np.float32).reshape(-1, 1, 2))
    if size is None or len(img_pts) < min_views:
        raise CalibrationError(
            f"chessboard {pattern[0]}x{pattern[1]} found in {len(img_pts)} image(s); "
            f"need at least {min_views}"
        )
    rms, k, dist, _, _ = cv2.calibrateCamera([obj] * len(img_pts), img_pts, size, None, None)
    d = np.zeros(5)
    d[: min(5, dist.size)] = dist.ravel()[:5]
    intr = CameraIntrinsics(
        size[0],
        size[1],
        float(k[0, 0]),
        float(k[1, 1]),
        float(k[0, 2]),
        float(k[1, 2]),
        tuple(float(v) for v in d),
    )
    return Calibration(intr, None, float(rms), None)


def floor_points_from_chessboard(
    image: np.ndarray,
    pattern: tuple[int, int],
    square_m: float,
    origin_m: tuple[float, float] = (0.0, 0.0),
    yaw_rad: float = 0.0,
    height_m: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel and world points of a chessboard lying flat on the floor.

    Corners are enumerated as OpenCV does (along the ``cols`` axis first), with rows flipped if
    needed so that the board frame is right-handed with Z up; the first corner is put at
    ``origin_m`` and the board's first axis along ``yaw_rad``. OpenCV may start from either
    end of the board, so check the first corner (the CLI prints its pixel position) or use
    explicit point lists when the origin matters.
    """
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
    obj = _object_points(pattern, square_m)[:, :2]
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
    flags = cv2.SOLVEPNP_IPPE if planar else cv2.SOLVEPNP_ITERATIVE
    ok, rvec, tvec = cv2.solvePnP(w, px, k, d, flags=flags)
    if not ok:
        raise CalibrationError("solvePnP failed")
    ok, rvec, tvec = cv2.solvePnP(w, px, k, d, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    ext = CameraExtrinsics(tuple(rvec.ravel()), tuple(tvec.ravel()))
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
    return hinv / hinv[2, 2]


# -- file I/O -------------------------------------------------------------------------------------
def save_calibration(path: str | os.PathLike, calib: Calibration) -> None:
    """Write ``calib`` as versioned JSON (atomically, via a temporary file)."""
    i = calib.intrinsics
    doc: dict = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "image_size": [i.width_px, i.height_px],
        "camera_matrix": i.matrix.tolist(),
        "dist_coeffs": list(i.dist),
        "reprojection_rms_px": calib.reprojection_rms_px,
        "floor": None,
    }
    if calib.extrinsics is not None:
        doc["floor"] = {
            "rvec": list(calib.extrinsics.rvec),
            "tvec_m": list(calib.extrinsics.tvec_m),
            "homography_undistorted_px_to_floor": floor_homography(i, calib.extrinsics).tolist(),
            "rms_m": calib.floor_rms_m,
        }
    p = Path(path)
    tmp = incomplete_path(p)
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    finish(tmp, p, ok=True)


def _num_array(doc: dict, key: str, shape: tuple[int, ...], where: str) -> np.ndarray:
    if key not in doc:
        raise CalibrationFileError(f"{where}: missing field {key!r}")
    try:
        a = np.asarray(doc[key], dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise CalibrationFileError(f"{where}: field {key!r} is not numeric: {e}") from None
    if a.shape != shape:
        raise CalibrationFileError(f"{where}: field {key!r} has shape {a.shape}, expected {shape}")
    if not np.isfinite(a).all():
        raise CalibrationFileError(f"{where}: field {key!r} contains NaN or infinity")
    return a


def _opt_float(doc: dict, key: str, where: str) -> float | None:
    v = doc.get(key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
        raise CalibrationFileError(f"{where}: field {key!r} must be a non-negative number")
    return float(v)


def load_calibration(path: str | os.PathLike) -> Calibration:
    """Read and validate a calibration file written by :func:`save_calibration`."""
    where = str(path)
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise CalibrationFileError(f"{where}: calibration file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise CalibrationFileError(f"{where}: cannot read calibration file: {e}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise CalibrationFileError(
            f"{where}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})"
        ) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise CalibrationFileError(f"{where}: not a ttwr calibration (format != {FORMAT_NAME!r})")
    if doc.get("version") != FORMAT_VERSION:
        raise CalibrationFileError(
            f"{where}: unsupported version {doc.get('version')!r} (this reader: {FORMAT_VERSION})"
        )
    size = _num_array(doc, "image_size", (2,), where)
    if (size <= 0).any() or (size != np.round(size)).any():
        raise CalibrationFileError(f"{where}: image_size must be two positive integers")
    k = _num_array(doc, "camera_matrix", (3, 3), where)
    if k[0, 1] != 0 or (k[2] != [0, 0, 1]).any() or k[1, 0] != 0 or k[0, 0] <= 0 or k[1, 1] <= 0:
        raise CalibrationFileError(
            f"{where}: camera_matrix is not [[fx,0,cx],[0,fy,cy],[0,0,1]]"
            " with positive focal lengths"
        )
    dist = _num_array(doc, "dist_coeffs", (5,), where)
    intr = CameraIntrinsics(
        int(size[0]), int(size[1]), k[0, 0], k[1, 1], k[0, 2], k[1, 2], tuple(dist)
    )
    rms = _opt_float(doc, "reprojection_rms_px", where)
    floor = doc.get("floor")
    if floor is None:
        return Calibration(intr, None, rms, None)
    if not isinstance(floor, dict):
        raise CalibrationFileError(f"{where}: field 'floor' must be an object or null")
    fw = f"{where}: floor"
    rvec = _num_array(floor, "rvec", (3,), fw)
    tvec = _num_array(floor, "tvec_m", (3,), fw)
    ext = CameraExtrinsics(tuple(rvec), tuple(tvec))
    if "homography_undistorted_px_to_floor" in floor:
        h = _num_array(floor, "homography_undistorted_px_to_floor", (3, 3), fw)
        ref = floor_homography(intr, ext)
        if not np.allclose(h / h[2, 2], ref, rtol=1e-6, atol=1e-9):
            raise CalibrationFileError(
                f"{fw}: homography does not match rvec/tvec_m (file edited by hand or corrupted)"
            )
    if Camera(intr, ext).extrinsics.centre_m[2] <= 0:
        raise CalibrationFileError(f"{fw}: camera centre is not above the floor")
    return Calibration(intr, ext, rms, _opt_float(floor, "rms_m", fw))

"""Camera calibration: intrinsics from chessboard photos, floor pose from floor points, file I/O.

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

import glob
import json
import math
import os
import re
from collections import Counter
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, TypeAlias

import cv2
import numpy as np

from .._atomic import finish, incomplete_path
from .camera import DIST_COEFF_COUNTS, Camera, CameraExtrinsics, CameraIntrinsics
from .errors import CalibrationError, CalibrationFileError, ImageFormatError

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

FORMAT_NAME = "ttwr.vision.calibration"
# Version 1 gained the optional fields "views" and "calibration_flags" and 8-coefficient
# "dist_coeffs" without a bump: a reader of the first version 1 ignores the new fields, and
# rejects an 8-coefficient file with an error naming 'dist_coeffs' instead of misreading it.
FORMAT_VERSION = 1

#: What the intrinsic calibration accepts as one view: a path, a glob (``"photos/*.jpg"``) or an
#: image already in memory.
ImageInput: TypeAlias = np.ndarray | str | os.PathLike[str]


# -- results --------------------------------------------------------------------------------------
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


# -- square size ----------------------------------------------------------------------------------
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


# -- images ---------------------------------------------------------------------------------------
class _Unusable(Exception):
    """Why one view cannot be used (internal: becomes a SkippedView or, when strict, an error)."""


def _grey_or_raise(image: object) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise _Unusable(f"expected a numpy array, got {type(image).__name__}")
    if image.dtype not in (np.uint8, np.uint16):
        raise _Unusable(f"pixel type {image.dtype}; expected uint8 or uint16")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 3 and image.shape[2] in (3, 4):
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        image = cv2.cvtColor(np.ascontiguousarray(image), code)
    elif image.ndim != 2:
        raise _Unusable(f"shape {image.shape}; expected HxW, HxWx1, HxWx3 (BGR) or HxWx4 (BGRA)")
    if image.shape[0] < 2 or image.shape[1] < 2:
        raise _Unusable(f"image of {image.shape[1]}x{image.shape[0]} pixels is empty")
    if image.dtype == np.uint16:
        peak = int(image.max())
        scale = 255.0 / peak if peak > 0 else 0.0
        return np.round(image.astype(np.float64) * scale).astype(np.uint8)
    return image


def to_grey_u8(image: np.ndarray, name: str = "image") -> np.ndarray:
    """The 8-bit grey image that chessboard detection works on.

    Accepted: uint8 or uint16 pixels; HxW, HxWx1, HxWx3 (BGR, as OpenCV loads colour) or HxWx4
    (BGRA: the alpha channel is dropped). Colour becomes grey with :func:`cv2.cvtColor`'s
    weights. 16-bit grey is scaled so that its brightest pixel becomes 255 (``round(v·255/max)``),
    which keeps the whole contrast of a 10- or 12-bit sensor stored in 16 bits; corner positions
    do not depend on the grey scale. Anything else raises :class:`ImageFormatError` naming
    ``name``.
    """
    try:
        return _grey_or_raise(image)
    except _Unusable as e:
        raise ImageFormatError(f"{name}: {e}") from None


def _read_grey_or_raise(path: Path) -> np.ndarray:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _Unusable("file not found") from None
    except IsADirectoryError:
        raise _Unusable("is a directory, not an image") from None
    except OSError as e:
        raise _Unusable(f"cannot read the file: {e.strerror or e}") from None
    # imdecode rather than imread: it reports nothing on stderr and takes any path Python can open.
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED) if data else None
    if image is None:
        raise _Unusable("not a readable image (empty, truncated or of an unknown format)")
    return _grey_or_raise(image)


def read_grey_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Load an image file as 8-bit grey (converted as :func:`to_grey_u8` describes).

    Raises :class:`ImageFormatError` naming the file when it is missing, unreadable or not an
    image of a supported pixel type.
    """
    try:
        return _read_grey_or_raise(Path(path))
    except _Unusable as e:
        raise ImageFormatError(f"{os.fspath(path)}: {e}") from None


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


# -- intrinsic calibration ------------------------------------------------------------------------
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


_GLOB_CHARS = re.compile(r"[*?\[]")


def _expand_inputs(images: ImageInput | Iterable[ImageInput]) -> list[tuple[str, Any]]:
    """``(name, array | Path | None)`` per view; None for a glob that matched no file."""
    items: Iterable[Any] = [images] if isinstance(images, str | os.PathLike) else images
    out: list[tuple[str, Any]] = []
    for k, item in enumerate(items):
        if isinstance(item, np.ndarray):
            out.append((f"array[{k}]", item))
            continue
        if not isinstance(item, str | os.PathLike):
            raise CalibrationError(
                f"images[{k}]: expected a path, a glob or a numpy array, got {type(item).__name__}"
            )
        text = os.fspath(item)
        if not isinstance(text, str):
            raise CalibrationError(f"images[{k}]: a bytes path; pass it as str or pathlib.Path")
        # A glob character in the name of a file that exists is taken literally.
        if isinstance(item, str) and _GLOB_CHARS.search(text) and not Path(text).exists():
            matches = sorted(glob.glob(text, recursive=True))
            out.extend((m, Path(m)) for m in matches)
            if not matches:
                out.append((text, None))
        else:
            out.append((text, Path(text)))
    return out


def _corners_or_raise(
    source: Any, pattern: tuple[int, int], seen: dict[Path, str]
) -> tuple[tuple[int, int], np.ndarray]:
    if source is None:
        raise _Unusable("no file matches this pattern")
    if isinstance(source, Path):
        key = source.resolve()
        if key in seen:
            raise _Unusable(f"same file as {seen[key]}")
        seen[key] = str(source)
        grey = _read_grey_or_raise(source)
    else:
        grey = _grey_or_raise(source)
    corners = detect_chessboard(grey, pattern)
    if corners is None:
        raise _Unusable(f"no {pattern[0]}x{pattern[1]} chessboard found")
    return (grey.shape[1], grey.shape[0]), corners


def _collect_views(
    images: ImageInput | Iterable[ImageInput], pattern: tuple[int, int], strict: bool
) -> tuple[list[tuple[str, np.ndarray]], tuple[int, int], list[SkippedView]]:
    """Corners of the usable views, their common image size, and the skipped views in input
    order (see :func:`calibrate_intrinsics` for the rules)."""
    found: list[tuple[int, str, tuple[int, int], np.ndarray]] = []
    skipped: list[tuple[int, SkippedView]] = []
    seen: dict[Path, str] = {}
    for k, (name, source) in enumerate(_expand_inputs(images)):
        try:
            size, corners = _corners_or_raise(source, pattern, seen)
            if strict and found and size != found[0][2]:
                w, h = found[0][2]
                raise _Unusable(f"size {size[0]}x{size[1]} differs from {w}x{h} of {found[0][1]}")
        except _Unusable as e:
            if strict:
                raise CalibrationError(f"{name}: {e}") from None
            skipped.append((k, SkippedView(name, str(e))))
            continue
        found.append((k, name, size, corners))
    # The size most views share is the camera's (a stray photo from another camera must not
    # decide it by coming first); ties go to the earliest view.
    counts = Counter(size for _, _, size, _ in found)
    size = max(counts, key=lambda s: counts[s]) if counts else (0, 0)
    for k, name, s, _ in found:
        if s != size:
            reason = f"size {s[0]}x{s[1]} differs from the {size[0]}x{size[1]} of the other views"
            skipped.append((k, SkippedView(name, reason)))
    used = [(name, corners) for _, name, s, corners in found if s == size]
    return used, size, [v for _, v in sorted(skipped, key=lambda kv: kv[0])]


def _too_few_views(
    pattern: tuple[int, int], n_used: int, n_in: int, min_views: int, skipped: list[SkippedView]
) -> CalibrationError:
    msg = (
        f"chessboard {pattern[0]}x{pattern[1]} found in {n_used} image(s) of one size "
        f"({n_in} given); need at least {min_views}"
    )
    if skipped:
        listed = "; ".join(f"{s.name}: {s.reason}" for s in skipped[:5])
        more = f"; and {len(skipped) - 5} more" if len(skipped) > 5 else ""
        msg += f" (skipped {listed}{more})"
    return CalibrationError(msg)


def calibrate_intrinsics(
    images: ImageInput | Iterable[ImageInput],
    pattern: tuple[int, int],
    square_size_m: float,
    min_views: int = 5,
    *,
    strict: bool = False,
    flags: CalibrationFlags | None = None,
) -> Calibration:
    """Intrinsics (K and the distortion) from chessboard views (``cv2.calibrateCamera``).

    ``images``: paths, globs (``"photos/left*.jpg"``, sorted; ``**`` recurses) and numpy arrays
    (named ``array[k]`` by their position), or a single path or glob. Each is converted to 8-bit
    grey as :func:`to_grey_u8` describes. ``pattern`` is the board's inner corners
    ``(cols, rows)``; ``square_size_m`` its square size in metres (below 1; for a string with a
    unit use :func:`parse_square_size_m`). ``flags`` constrains the model (5 distortion
    coefficients, or 8 with ``rational_model``).

    A view is skipped, and listed in ``skipped_views`` with the reason, when its file is missing
    or unreadable, when it shows no board, when it repeats a file given before, or when its size
    differs from the size most views with a board share. With ``strict=True`` the first such
    view raises :class:`CalibrationError` with its name instead (a size differing from the first
    view's). Fewer than ``min_views`` usable views raise :class:`CalibrationError` listing the
    skipped ones.
    """
    pattern = _checked_pattern(pattern)
    square = _checked_square_size_m(square_size_m, "square_size_m")
    flags = CalibrationFlags() if flags is None else flags
    if isinstance(min_views, bool) or not isinstance(min_views, int) or min_views < 1:
        raise CalibrationError(f"min_views must be an integer >= 1, got {min_views!r}")
    used, size, skipped = _collect_views(images, pattern, strict)
    if len(used) < min_views:
        n_in = len(used) + len(skipped)
        raise _too_few_views(pattern, len(used), n_in, min_views, skipped)
    obj = _object_points(pattern, square).astype(np.float32)
    img_pts = [c.astype(np.float32).reshape(-1, 1, 2) for _, c in used]
    # Initial guesses: without CALIB_USE_INTRINSIC_GUESS OpenCV computes its own K and starts
    # from zero distortion, but keeps the fx/fy of this matrix when the aspect ratio is fixed
    # (so FIX_K3 holds k3 at 0).
    k0 = np.diag([flags.fix_aspect_ratio or 1.0, 1.0, 1.0])
    d0 = np.zeros(flags.dist_coeff_count)
    try:
        rms, k, dist, rvecs, tvecs, _, _, per_view = cv2.calibrateCameraExtended(
            [obj] * len(used), img_pts, size, k0, d0, flags=flags.opencv_flags
        )
    except cv2.error as e:
        first = str(e).strip().splitlines()[-1] if str(e).strip() else "error"
        raise CalibrationError(f"cv2.calibrateCamera failed: {first}") from None
    # With the rational model OpenCV returns 14 coefficients; the last 6 (thin prism, tilt) are
    # not estimated without their own flags and stay 0.
    d = np.asarray(dist, dtype=np.float64).ravel()[: flags.dist_coeff_count]
    intr = CameraIntrinsics(
        size[0],
        size[1],
        float(k[0, 0]),
        float(k[1, 1]),
        float(k[0, 2]),
        float(k[1, 2]),
        tuple(float(v) for v in d),
    )
    views = tuple(
        UsedView(n, float(e), CameraExtrinsics.from_vectors(r, t))
        for (n, _), e, r, t in zip(used, np.ravel(per_view), rvecs, tvecs, strict=True)
    )
    return Calibration(intr, None, float(rms), None, views, tuple(skipped), flags)


# -- floor calibration ----------------------------------------------------------------------------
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


# -- file I/O -------------------------------------------------------------------------------------
def save_calibration(path: str | os.PathLike[str], calib: Calibration) -> None:
    """Write ``calib`` as versioned JSON (atomically, via a temporary file).

    Fields: ``image_size`` ``[width, height]``, ``camera_matrix``, ``dist_coeffs`` (5 or 8),
    ``reprojection_rms_px``, ``calibration_flags`` (object or null), ``views``
    (``{"used": [{"name", "reprojection_rms_px", "board_rvec", "board_tvec_m"}], "skipped":
    [{"name", "reason"}]}``) and ``floor`` (null or ``{"rvec", "tvec_m",
    "homography_undistorted_px_to_floor", "rms_m"}``).
    """
    i = calib.intrinsics
    doc: dict[str, Any] = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "image_size": [i.width_px, i.height_px],
        "camera_matrix": i.matrix.tolist(),
        "dist_coeffs": list(i.dist),
        "reprojection_rms_px": calib.reprojection_rms_px,
        "calibration_flags": None if calib.flags is None else asdict(calib.flags),
        "views": {
            "used": [
                {
                    "name": v.name,
                    "reprojection_rms_px": v.reprojection_rms_px,
                    "board_rvec": list(v.board_pose.rvec),
                    "board_tvec_m": list(v.board_pose.tvec_m),
                }
                for v in calib.used_views
            ],
            "skipped": [{"name": v.name, "reason": v.reason} for v in calib.skipped_views],
        },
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


def _num_array(
    doc: dict[str, Any], key: str, shapes: tuple[tuple[int, ...], ...], where: str
) -> np.ndarray:
    if key not in doc:
        raise CalibrationFileError(f"{where}: missing field {key!r}")
    try:
        a = np.asarray(doc[key], dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise CalibrationFileError(f"{where}: field {key!r} is not numeric: {e}") from None
    if a.shape not in shapes:
        expected = " or ".join(str(s) for s in shapes)
        raise CalibrationFileError(
            f"{where}: field {key!r} has shape {a.shape}, expected {expected}"
        )
    if not np.isfinite(a).all():
        raise CalibrationFileError(f"{where}: field {key!r} contains NaN or infinity")
    return a


def _opt_float(doc: dict[str, Any], key: str, where: str) -> float | None:
    v = doc.get(key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
        raise CalibrationFileError(f"{where}: field {key!r} must be a non-negative number")
    return float(v)


def _object(doc: dict[str, Any], key: str, where: str) -> dict[str, Any] | None:
    v: dict[str, Any] | None = doc.get(key)
    if v is not None and not isinstance(v, dict):
        raise CalibrationFileError(f"{where}: field {key!r} must be an object or null")
    return v


def _list(doc: dict[str, Any], key: str, where: str) -> list[Any]:
    v = doc.get(key, [])
    if not isinstance(v, list):
        raise CalibrationFileError(f"{where}: field {key!r} must be a list")
    return v


def _string(doc: Any, key: str, where: str) -> str:
    v = doc.get(key) if isinstance(doc, dict) else None
    if not isinstance(v, str):
        raise CalibrationFileError(f"{where}: field {key!r} must be a string")
    return v


def _load_flags(doc: dict[str, Any], where: str) -> CalibrationFlags | None:
    raw = _object(doc, "calibration_flags", where)
    if raw is None:
        return None
    known = {f.name for f in fields(CalibrationFlags)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise CalibrationFileError(f"{where}: calibration_flags: unknown flag {unknown[0]!r}")
    try:
        return CalibrationFlags(**raw)
    except CalibrationError as e:
        raise CalibrationFileError(f"{where}: calibration_flags: {e}") from None


def _load_views(
    doc: dict[str, Any], where: str
) -> tuple[tuple[UsedView, ...], tuple[SkippedView, ...]]:
    raw = _object(doc, "views", where)
    if raw is None:
        return (), ()
    used = []
    for k, v in enumerate(_list(raw, "used", f"{where}: views")):
        w = f"{where}: views.used[{k}]"
        rms = _opt_float(v, "reprojection_rms_px", w) if isinstance(v, dict) else None
        if rms is None:
            raise CalibrationFileError(f"{w}: needs 'name', 'reprojection_rms_px' and a board pose")
        pose = CameraExtrinsics.from_vectors(
            _num_array(v, "board_rvec", ((3,),), w), _num_array(v, "board_tvec_m", ((3,),), w)
        )
        used.append(UsedView(_string(v, "name", w), rms, pose))
    skipped = []
    for k, v in enumerate(_list(raw, "skipped", f"{where}: views")):
        w = f"{where}: views.skipped[{k}]"
        skipped.append(SkippedView(_string(v, "name", w), _string(v, "reason", w)))
    return tuple(used), tuple(skipped)


def load_calibration(path: str | os.PathLike[str]) -> Calibration:
    """Read and validate a calibration file written by :func:`save_calibration`.

    Files without ``views`` or ``calibration_flags`` (written before they existed) load with
    empty views and ``flags=None``.
    """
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
    size = _num_array(doc, "image_size", ((2,),), where)
    if (size <= 0).any() or (size != np.round(size)).any():
        raise CalibrationFileError(f"{where}: image_size must be two positive integers")
    k = _num_array(doc, "camera_matrix", ((3, 3),), where)
    if k[0, 1] != 0 or (k[2] != [0, 0, 1]).any() or k[1, 0] != 0 or k[0, 0] <= 0 or k[1, 1] <= 0:
        raise CalibrationFileError(
            f"{where}: camera_matrix is not [[fx,0,cx],[0,fy,cy],[0,0,1]]"
            " with positive focal lengths"
        )
    dist = _num_array(doc, "dist_coeffs", tuple((n,) for n in DIST_COEFF_COUNTS), where)
    flags = _load_flags(doc, where)
    if flags is not None and flags.dist_coeff_count != dist.size:
        raise CalibrationFileError(
            f"{where}: dist_coeffs has {dist.size} coefficients but calibration_flags say "
            f"{flags.dist_coeff_count} (rational_model={flags.rational_model})"
        )
    intr = CameraIntrinsics(
        int(size[0]), int(size[1]), k[0, 0], k[1, 1], k[0, 2], k[1, 2], tuple(dist)
    )
    rms = _opt_float(doc, "reprojection_rms_px", where)
    used, skipped = _load_views(doc, where)
    base = Calibration(intr, None, rms, None, used, skipped, flags)
    floor = _object(doc, "floor", where)
    if floor is None:
        return base
    fw = f"{where}: floor"
    rvec = _num_array(floor, "rvec", ((3,),), fw)
    tvec = _num_array(floor, "tvec_m", ((3,),), fw)
    ext = CameraExtrinsics.from_vectors(rvec, tvec)
    if "homography_undistorted_px_to_floor" in floor:
        h = _num_array(floor, "homography_undistorted_px_to_floor", ((3, 3),), fw)
        ref = floor_homography(intr, ext)
        if not np.allclose(h / h[2, 2], ref, rtol=1e-6, atol=1e-9):
            raise CalibrationFileError(
                f"{fw}: homography does not match rvec/tvec_m (file edited by hand or corrupted)"
            )
    if Camera(intr, ext).extrinsics.centre_m[2] <= 0:
        raise CalibrationFileError(f"{fw}: camera centre is not above the floor")
    return Calibration(intr, ext, rms, _opt_float(floor, "rms_m", fw), used, skipped, flags)

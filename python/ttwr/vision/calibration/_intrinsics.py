"""The intrinsic calibration (K and the distortion) from chessboard views."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..camera import CameraExtrinsics, CameraIntrinsics
from ..errors import CalibrationError
from ._chessboard import _checked_pattern, _object_points, detect_chessboard
from ._images import ImageInput, _expand_inputs, _grey_or_raise, _read_grey_or_raise, _Unusable
from ._result import Calibration, CalibrationFlags, SkippedView, UsedView
from ._square_size import _checked_square_size_m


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

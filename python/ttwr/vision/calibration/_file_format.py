"""The calibration file: versioned JSON, written atomically and read back validated."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..._atomic import finish, incomplete_path
from ..camera import DIST_COEFF_COUNTS, Camera, CameraExtrinsics, CameraIntrinsics
from ..errors import CalibrationError, CalibrationFileError
from ._floor import floor_homography
from ._json_fields import _list, _num_array, _object, _opt_float, _string
from ._result import Calibration, CalibrationFlags, SkippedView, UsedView

FORMAT_NAME = "ttwr.vision.calibration"
# Version 1 gained the optional fields "views" and "calibration_flags" and 8-coefficient
# "dist_coeffs" without a bump: a reader of the first version 1 ignores the new fields, and
# rejects an 8-coefficient file with an error naming 'dist_coeffs' instead of misreading it.
FORMAT_VERSION = 1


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

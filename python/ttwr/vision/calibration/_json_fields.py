"""Typed fields of a calibration file's JSON, each error naming the file and the field."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import CalibrationFileError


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

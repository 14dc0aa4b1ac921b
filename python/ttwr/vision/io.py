"""Frame sources (video file, image sequence, camera device) and pose logs (CSV, NumPy).

A pose log has one row per frame with the columns of :data:`POSE_COLUMNS`; frames without a
pose have NaN state and their status in ``status`` (the :class:`FrameStatus` value).
"""

from __future__ import annotations

import csv
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._atomic import finish, incomplete_path
from .errors import VideoSourceError, VisionError
from .estimator import PoseResult
from .geometry import LABELS
from .velocity import VelocityEstimate

__all__ = [
    "POSE_COLUMNS",
    "Frame",
    "PoseCsvWriter",
    "VideoSource",
    "pose_row",
    "read_poses_csv",
    "save_poses_npz",
]

#: Column order of CSV and NumPy pose logs.
POSE_COLUMNS: tuple[str, ...] = (
    "frame",
    "t_s",
    "status",
    "x_m",
    "y_m",
    "theta1_rad",
    "theta0_rad",
    "u1_mps",
    "u2_radps",
    "u_valid",
    *(f"{lab}_{c}_px" for lab in LABELS for c in ("u", "v")),
    "message",
)
_TEXT = {"status", "message"}


@dataclass(frozen=True)
class Frame:
    """One image from a :class:`VideoSource`: index, timestamp in seconds and BGR pixels."""

    index: int
    t_s: float
    image: np.ndarray


class VideoSource:
    """Frames from a video file, an image pattern (``frames/%04d.png``) or a camera device.

    ``source`` is a path, or an int / decimal string for a device index. Timestamps come from
    the container (``CAP_PROP_POS_MSEC``) when it provides increasing ones, else from the
    frame index and ``fps`` (a video file's own rate when known, else the argument); live
    devices are stamped with the arrival time. Frames that cannot be read (a file of a sequence
    that does not decode, a video with no frame) are skipped and listed in ``unreadable``.
    """

    def __init__(self, source: str | int | os.PathLike[str], fps: float = 30.0) -> None:
        self.device = isinstance(source, int) or (isinstance(source, str) and source.isdigit())
        if not self.device and "%" not in str(source) and not Path(str(source)).exists():
            raise VideoSourceError(f"{source}: video file not found")
        self.source: int | str = int(str(source)) if self.device else str(source)
        self._cap = cv2.VideoCapture(self.source)
        if not self._cap.isOpened():
            raise VideoSourceError(f"{source}: cannot open video source")
        native = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        # Image sequences report a made-up rate (25); only trust a video container's.
        trust = not self.device and "%" not in str(source)
        self._trust_container = trust
        self._pattern = not self.device and "%" in str(source)
        self.fps = native if trust and 1.0 <= native <= 1000.0 else float(fps)
        #: (frame index, reason) of every frame that could not be read, once iterated.
        self.unreadable: list[tuple[int, str]] = []

    def __iter__(self) -> Iterator[Frame]:
        self.unreadable = []
        if self._pattern:
            yield from self._iter_pattern()
            return
        idx, last_t, t0 = 0, -math.inf, None
        while True:
            ok, img = self._cap.read()
            if not ok:
                if idx == 0:
                    self.unreadable.append((0, f"{self.source}: no readable frame"))
                return
            if self.device:
                # Live cameras: arrival time, which is what a controller would see.
                now = time.monotonic()
                t0 = now if t0 is None else t0
                t = now - t0
            else:
                t = float(self._cap.get(cv2.CAP_PROP_POS_MSEC)) / 1e3
                if not self._trust_container or not t > last_t:
                    t = idx / self.fps
                if not t > last_t:
                    t = last_t + 1.0 / self.fps
            last_t = t
            yield Frame(idx, t, img)
            idx += 1

    def _iter_pattern(self) -> Iterator[Frame]:
        """An image sequence file by file: it ends at the first missing file; a file that
        exists but does not decode (empty, truncated, not an image) is listed in
        ``unreadable`` and skipped, and the sequence goes on."""
        pattern = str(self.source)
        start = next((i for i in range(5) if Path(pattern % i).exists()), None)
        if start is None:
            self.unreadable.append((0, f"{pattern}: no file of the sequence exists"))
            return
        idx = start
        while Path(pattern % idx).exists():
            path = pattern % idx
            img = cv2.imread(path, cv2.IMREAD_COLOR)
            if img is None or img.size == 0:
                self.unreadable.append((idx - start, f"{path}: not a readable image"))
            else:
                yield Frame(idx - start, (idx - start) / self.fps, img)
            idx += 1

    def close(self) -> None:
        """Release the capture."""
        self._cap.release()

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def pose_row(frame: int, result: PoseResult, vel: VelocityEstimate | None = None) -> dict[str, Any]:
    """The log row (dict keyed by :data:`POSE_COLUMNS`) of one estimated frame."""
    q = result.pose.as_array() if result.pose is not None else np.full(4, np.nan)
    row = {
        "frame": int(frame),
        "t_s": float(result.t_s) if result.t_s is not None else math.nan,
        "status": result.status.value,
        "x_m": q[0],
        "y_m": q[1],
        "theta1_rad": q[2],
        "theta0_rad": q[3],
        "u1_mps": vel.u1_mps if vel is not None and vel.valid else math.nan,
        "u2_radps": vel.u2_radps if vel is not None and vel.valid else math.nan,
        "u_valid": int(vel is not None and vel.valid),
        "message": result.message,
    }
    for lab in LABELS:
        b = result.labels.get(lab)
        row[f"{lab}_u_px"] = b.pixel_uv[0] if b is not None else math.nan
        row[f"{lab}_v_px"] = b.pixel_uv[1] if b is not None else math.nan
    return row


class PoseCsvWriter:
    """Streams pose rows to a CSV file (header :data:`POSE_COLUMNS`); a context manager.

    The rows go to ``<stem>.incomplete.csv`` and the file is renamed to ``path`` when closed
    normally; leaving the ``with`` block on an exception keeps it as ``<stem>.partial.csv``, so
    an earlier complete file at ``path`` is never replaced by a partial one."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)
        self._tmp = incomplete_path(self._path)
        self._f = open(self._tmp, "w", newline="")  # noqa: SIM115 - closed in close()
        self._w = csv.DictWriter(self._f, fieldnames=POSE_COLUMNS)
        self._w.writeheader()

    def write(self, row: dict[str, Any]) -> None:
        """Append one row (from :func:`pose_row`)."""
        self._w.writerow(
            {
                k: (repr(float(v)) if isinstance(v, float | np.floating) else v)
                for k, v in row.items()
            }
        )

    def close(self, ok: bool = True) -> None:
        """Flush and close the file and move it into place (``ok``) or aside as partial."""
        if not self._f.closed:
            self._f.close()
            finish(self._tmp, self._path, ok)

    def __enter__(self) -> PoseCsvWriter:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(ok=exc_type is None)


def read_poses_csv(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a pose CSV back into column arrays (numeric columns as float64/int64)."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or tuple(reader.fieldnames) != POSE_COLUMNS:
            raise VisionError(f"{path}: not a ttwr pose log (unexpected header)")
        rows = list(reader)
    out: dict[str, np.ndarray] = {}
    for col in POSE_COLUMNS:
        vals = [r[col] for r in rows]
        if col in _TEXT:
            out[col] = np.array(vals, dtype=object)
        elif col in ("frame", "u_valid"):
            out[col] = np.array([int(v) for v in vals], dtype=np.int64)
        else:
            out[col] = np.array([float(v) for v in vals], dtype=np.float64)
    return out


def save_poses_npz(path: str | os.PathLike[str], rows: list[dict[str, Any]]) -> None:
    """Save rows as a compressed ``.npz`` with one array per column."""
    arrays: dict[str, Any] = {}
    for col in POSE_COLUMNS:
        vals = [r[col] for r in rows]
        arrays[col] = np.array(vals, dtype=str if col in _TEXT else np.float64)
    tmp = incomplete_path(path)
    try:
        with open(tmp, "wb") as f:  # a file object: numpy adds no extension
            np.savez_compressed(f, **arrays)
        finish(tmp, path, ok=True)
    finally:
        tmp.unlink(missing_ok=True)

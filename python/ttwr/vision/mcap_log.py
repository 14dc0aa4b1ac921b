"""MCAP logging of poses and annotated frames for Foxglove (JSON message encoding).

Two channels: :data:`POSE_TOPIC` with flat numeric fields (plottable as is; missing values are
``null``) and :data:`IMAGE_TOPIC` with ``foxglove.CompressedImage`` messages (JPEG, base64 in
JSON, as the Foxglove JSON encoding expects for ``bytes`` fields). Log and publish times are
integer nanoseconds: ``start_ns + round(t_s·1e9)``.
"""

from __future__ import annotations

import base64
import json
import math
import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from mcap.reader import make_reader
from mcap.writer import Writer

from .._atomic import finish, incomplete_path
from .errors import VisionError

__all__ = [
    "IMAGE_SCHEMA",
    "IMAGE_TOPIC",
    "POSE_SCHEMA",
    "POSE_TOPIC",
    "McapLogger",
    "read_vision_log",
]

POSE_TOPIC = "/ttwr/vision/pose"
IMAGE_TOPIC = "/ttwr/vision/image"

_NUM = {"type": ["number", "null"]}
#: JSON-schema properties of a measured or true state (q, u) in SI units, null where unknown:
#: the pose log's and the camera loop's live view's.
STATE_PROPERTIES: dict[str, Any] = {
    name: _NUM for name in ("x_m", "y_m", "theta1_rad", "theta0_rad", "u1_mps", "u2_radps")
}
#: JSON schema of the pose channel.
POSE_SCHEMA: dict[str, Any] = {
    "title": "ttwr.vision.Pose",
    "type": "object",
    "properties": {
        "frame": {"type": "integer"},
        "t_s": {"type": "number"},
        "status": {"type": "string"},
        "status_code": {
            "type": "integer",
            "description": "0 ok, 1 missing, 2 duplicate, 3 implausible",
        },
        **STATE_PROPERTIES,
        "message": {"type": "string"},
    },
}
#: JSON schema of ``foxglove.CompressedImage``.
IMAGE_SCHEMA: dict[str, Any] = {
    "title": "foxglove.CompressedImage",
    "description": "A compressed image",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
            },
        },
        "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"},
        "format": {"type": "string"},
    },
}
_STATUS_CODE = {"ok": 0, "missing_label": 1, "duplicate_label": 2, "implausible": 3}


def _json_num(v: Any) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


class McapLogger:
    """Writes pose rows and annotated frames to an MCAP file; a context manager."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        start_ns: int = 0,
        frame_id: str = "camera",
        jpeg_quality: int = 85,
    ) -> None:
        self._path = Path(path)
        self._tmp = incomplete_path(self._path)
        self._f = open(self._tmp, "wb")  # noqa: SIM115 - closed in close()
        self._w: Any = Writer(self._f)  # the mcap package has no type hints
        self._w.start(profile="", library="ttwr.vision")
        pose_schema = self._w.register_schema(
            "ttwr.vision.Pose", "jsonschema", json.dumps(POSE_SCHEMA).encode()
        )
        img_schema = self._w.register_schema(
            "foxglove.CompressedImage", "jsonschema", json.dumps(IMAGE_SCHEMA).encode()
        )
        self._pose_ch = self._w.register_channel(POSE_TOPIC, "json", pose_schema)
        self._img_ch = self._w.register_channel(IMAGE_TOPIC, "json", img_schema)
        self.start_ns = int(start_ns)
        self.frame_id = frame_id
        self.jpeg_quality = int(jpeg_quality)
        self._seq = 0
        self._last_ns = -1

    def _time_ns(self, t_s: float) -> int:
        if not math.isfinite(t_s):
            raise VisionError(f"cannot log a message at non-finite time {t_s!r}")
        ns = self.start_ns + round(t_s * 1e9)
        if ns < 0:
            raise VisionError(f"log time before 1970: t_s={t_s}, start_ns={self.start_ns}")
        return ns

    def log_pose(self, row: dict[str, Any]) -> int:
        """Log a row from :func:`ttwr.vision.io.pose_row`; returns its log time (ns)."""
        ns = self._time_ns(row["t_s"])
        msg = {
            "frame": int(row["frame"]),
            "t_s": float(row["t_s"]),
            "status": row["status"],
            "status_code": _STATUS_CODE[row["status"]],
            "message": row["message"],
            **{
                k: _json_num(row[k])
                for k in ("x_m", "y_m", "theta1_rad", "theta0_rad", "u1_mps", "u2_radps")
            },
        }
        self._w.add_message(self._pose_ch, ns, json.dumps(msg).encode(), ns, self._seq)
        self._seq += 1
        return ns

    def log_image(self, t_s: float, image: np.ndarray) -> int:
        """Log a BGR frame as a JPEG ``foxglove.CompressedImage``; returns its log time (ns)."""
        ns = self._time_ns(t_s)
        ok, jpg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:
            raise VisionError("JPEG encoding failed")
        msg = {
            "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
            "frame_id": self.frame_id,
            "data": base64.b64encode(jpg.tobytes()).decode("ascii"),
            "format": "jpeg",
        }
        self._w.add_message(self._img_ch, ns, json.dumps(msg).encode(), ns, self._seq)
        self._seq += 1
        return ns

    def close(self, ok: bool = True) -> None:
        """Finish the MCAP (summary, footer), close the file and move it from
        ``<stem>.incomplete.mcap`` into place (``ok``), or aside as ``<stem>.partial.mcap`` when
        the ``with`` block ends on an exception (a finished, readable log either way)."""
        if not self._f.closed:
            self._w.finish()
            self._f.close()
            finish(self._tmp, self._path, ok)

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(ok=exc_type is None)


def read_vision_log(path: str | os.PathLike[str]) -> list[tuple[str, int, dict[str, Any]]]:
    """All messages of a JSON-encoded vision MCAP log (what :class:`McapLogger` writes) as
    ``(topic, log_time_ns, decoded_json)``. A ttwr control log is read by
    ``ttwr.read_control_log`` instead."""
    out: list[tuple[str, int, dict[str, Any]]] = []
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            if channel.message_encoding != "json":
                raise VisionError(f"{path}: channel {channel.topic} is not JSON-encoded")
            out.append((channel.topic, int(message.log_time), json.loads(message.data)))
    return out

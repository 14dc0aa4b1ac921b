"""The messages of the camera loop's live view: topics, schemas and their one encoding each.

Every message is encoded here once, to the bytes that go on the wire (JSON for ttwr's own
schemas, protobuf for Foxglove's ``CompressedImage`` and ``FrameTransforms``); the server
(:mod:`.live`) only forwards them. Values are SI, angles in rad, missing ones ``null``; the
numbers are the loop's records (:class:`~.loop.LoopTrace`) as they are, so a client reads back
exactly what the trace holds (JSON writes a float's shortest round-trip repr).
"""

from __future__ import annotations

import json
import math
from typing import Any

import cv2
import numpy as np

from ..errors import VisionError
from ..geometry import VehicleGeometry, wrap_angle
from ..mcap_log import STATE_PROPERTIES
from .plant import FloatArray

__all__ = [
    "CONTROL_SCHEMA",
    "CONTROL_TOPIC",
    "IMAGE_TOPIC",
    "MEASURED_SCHEMA",
    "MEASURED_TOPIC",
    "TF_TOPIC",
    "TOPICS",
    "TRUE_SCHEMA",
    "TRUE_TOPIC",
    "control_message",
    "image_message",
    "measured_message",
    "tf_message",
    "true_message",
]

#: The rendered camera frame (``foxglove.CompressedImage``, protobuf), one per frame.
IMAGE_TOPIC = "/ttwr/loop/image"
#: The true state at each frame instant (``ttwr.loop.State``, JSON).
TRUE_TOPIC = "/ttwr/loop/true"
#: The measured state of each frame of a vision run and its error (``ttwr.loop.Measured``, JSON).
MEASURED_TOPIC = "/ttwr/loop/measured"
#: The true state, the reference and the torque at each control instant (JSON).
CONTROL_TOPIC = "/ttwr/loop/control"
#: ``world`` → ``trailer``, ``tractor`` (true) and ``trailer_measured``, ``tractor_measured``
#: (``foxglove.FrameTransforms``, protobuf), one per frame.
TF_TOPIC = "/tf"
#: Every topic the live view serves.
TOPICS = (IMAGE_TOPIC, TRUE_TOPIC, MEASURED_TOPIC, CONTROL_TOPIC, TF_TOPIC)

_NUM: dict[str, Any] = {"type": ["number", "null"]}
_STATE = STATE_PROPERTIES
_FRAME = {"frame": {"type": "integer"}, "t_s": {"type": "number"}}
#: JSON schema of :data:`TRUE_TOPIC`.
TRUE_SCHEMA: dict[str, Any] = {
    "title": "ttwr.loop.State",
    "type": "object",
    "properties": {**_FRAME, **_STATE},
}
#: JSON schema of :data:`MEASURED_TOPIC` (``err_*`` = measured − true, angles wrapped).
MEASURED_SCHEMA: dict[str, Any] = {
    "title": "ttwr.loop.Measured",
    "type": "object",
    "properties": {
        **_FRAME,
        "ok": {"type": "boolean", "description": "a pose was measured for this frame"},
        **_STATE,
        "err_x_m": _NUM,
        "err_y_m": _NUM,
        "err_pos_m": _NUM,
        "err_theta1_rad": _NUM,
        "err_theta0_rad": _NUM,
    },
}
_Q = ("x_m", "y_m", "theta1_rad", "theta0_rad")
_STATE_U = ("u1_mps", "u2_radps")
_Q_REF = ("x_ref_m", "y_ref_m", "theta1_ref_rad", "theta0_ref_rad")
#: JSON schema of :data:`CONTROL_TOPIC`.
CONTROL_SCHEMA: dict[str, Any] = {
    "title": "ttwr.loop.Control",
    "type": "object",
    "properties": {
        "t_s": {"type": "number"},
        **{k: _NUM for k in _Q + _Q_REF},
        "tau_r_nm": _NUM,
        "tau_l_nm": _NUM,
        "new_torque": {
            "type": "boolean",
            "description": "the controller ran (false: no measurement, the torque is held)",
        },
    },
}


def _num(v: Any) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _values(keys: tuple[str, ...], xs: FloatArray | None) -> dict[str, float | None]:
    if xs is None:
        return dict.fromkeys(keys)
    return {k: _num(v) for k, v in zip(keys, np.asarray(xs).ravel(), strict=True)}


def _json(msg: dict[str, Any]) -> bytes:
    return json.dumps(msg, allow_nan=False).encode()


def true_message(frame: int, t_s: float, q: FloatArray, u: FloatArray) -> bytes:
    """The true state ``q`` (x, y, θ1, θ0) and ``u`` (u1, u2) of frame ``frame`` at ``t_s``."""
    return _json({"frame": frame, "t_s": float(t_s), **_values(_Q, q), **_values(_STATE_U, u)})


def measured_message(
    frame: int, t_s: float, q: FloatArray | None, u: FloatArray | None, q_true: FloatArray
) -> bytes:
    """What the loop measured of frame ``frame`` (``None``: nothing) and its error from
    ``q_true``."""
    msg: dict[str, Any] = {"frame": frame, "t_s": float(t_s), "ok": q is not None}
    msg.update(_values(_Q, q))
    msg.update(_values(_STATE_U, u))
    if q is None:
        msg.update(dict.fromkeys(("err_x_m", "err_y_m", "err_pos_m")))
        msg.update(dict.fromkeys(("err_theta1_rad", "err_theta0_rad")))
    else:
        e = np.asarray(q, dtype=np.float64) - np.asarray(q_true, dtype=np.float64)
        msg["err_x_m"], msg["err_y_m"] = _num(e[0]), _num(e[1])
        msg["err_pos_m"] = _num(math.hypot(e[0], e[1]))
        msg["err_theta1_rad"] = _num(wrap_angle(float(e[2])))
        msg["err_theta0_rad"] = _num(wrap_angle(float(e[3])))
    return _json(msg)


def control_message(
    t_s: float, q: FloatArray, q_ref: FloatArray | None, tau_nm: FloatArray, new_torque: bool
) -> bytes:
    """The true state, the reference and the latched torque (τ_r, τ_l) at control instant
    ``t_s``."""
    return _json(
        {
            "t_s": float(t_s),
            **_values(_Q, q),
            **_values(_Q_REF, q_ref),
            **_values(("tau_r_nm", "tau_l_nm"), tau_nm),
            "new_torque": bool(new_torque),
        }
    )


def _stamp(time_ns: int) -> Any:
    from foxglove.messages import Timestamp

    return Timestamp(time_ns // 1_000_000_000, time_ns % 1_000_000_000)


def image_message(time_ns: int, image: np.ndarray, image_format: str, jpeg_quality: int) -> bytes:
    """A BGR frame as a ``foxglove.CompressedImage`` (``"jpeg"`` or ``"png"``) of frame
    ``camera``, stamped ``time_ns``."""
    from foxglove.messages import CompressedImage

    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if image_format == "jpeg" else []
    ok, data = cv2.imencode("." + image_format.replace("jpeg", "jpg"), image, params)
    if not ok:
        raise VisionError(f"{image_format} encoding of a camera frame failed")
    msg = CompressedImage(
        timestamp=_stamp(time_ns), frame_id="camera", data=data.tobytes(), format=image_format
    )
    return bytes(msg.encode())


def tf_message(
    time_ns: int, q_true: FloatArray, q_measured: FloatArray | None, geom: VehicleGeometry
) -> bytes:
    """``world`` → ``trailer`` (P1, θ1) and ``tractor`` (P0, θ0) of the true state, and the
    same as ``*_measured`` when a state was measured, as one ``foxglove.FrameTransforms``."""
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

    stamp = _stamp(time_ns)

    def bodies(q: FloatArray, suffix: str) -> list[Any]:
        x, y, th1, th0 = (float(v) for v in np.asarray(q).ravel()[:4])
        p0 = (
            x + geom.d1_m * math.cos(th1) + geom.d0_m * math.cos(th0),
            y + geom.d1_m * math.sin(th1) + geom.d0_m * math.sin(th0),
        )
        return [
            FrameTransform(
                timestamp=stamp,
                parent_frame_id="world",
                child_frame_id=name + suffix,
                translation=Vector3(x=px, y=py, z=0.0),
                # A yaw about +z: the quaternion (0, 0, sin(θ/2), cos(θ/2)).
                rotation=Quaternion(x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)),
            )
            for name, (px, py), th in (("trailer", (x, y), th1), ("tractor", p0, th0))
        ]

    tfs = bodies(q_true, "")
    if q_measured is not None and np.isfinite(q_measured).all():
        tfs += bodies(q_measured, "_measured")
    return bytes(FrameTransforms(transforms=tfs).encode())

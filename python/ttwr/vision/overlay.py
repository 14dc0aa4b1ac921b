"""Drawing of detections on a frame, so that logged images show what the estimator saw."""

from __future__ import annotations

import math

import cv2
import numpy as np

from .estimator import FrameStatus, PoseResult

__all__ = ["draw_detections"]

_COL = {"red": (0, 0, 255), "white": (255, 255, 255), "blue": (255, 128, 0)}
_STATUS_COL = {
    FrameStatus.OK: (0, 200, 0),
    FrameStatus.MISSING_LABEL: (0, 165, 255),
    FrameStatus.DUPLICATE_LABEL: (255, 0, 255),
    FrameStatus.IMPLAUSIBLE: (0, 0, 255),
}


def draw_detections(image: np.ndarray, result: PoseResult) -> np.ndarray:
    """A copy of ``image`` with candidates (thin boxes), chosen centroids (crosses), the
    P1→P0 segment and the status/pose text."""
    out = image.copy()
    for lab, blobs in result.candidates.items():
        for b in blobs:
            x, y, w, h = b.bbox
            cv2.rectangle(out, (x, y), (x + w - 1, y + h - 1), _COL[lab], 1)
    for lab, b in result.labels.items():
        u, v = (round(c) for c in b.pixel_uv)
        cv2.drawMarker(out, (u, v), _COL[lab], cv2.MARKER_CROSS, 10, 1)
    if result.ok and {"white", "blue", "red"} <= result.labels.keys():
        white_uv = np.array(result.labels["white"].pixel_uv)
        blue_uv = np.array(result.labels["blue"].pixel_uv)
        red_uv = np.array(result.labels["red"].pixel_uv)
        p0 = 0.5 * (white_uv + blue_uv)
        cv2.line(
            out,
            tuple(np.round(red_uv).astype(int)),
            tuple(np.round(p0).astype(int)),
            (0, 255, 255),
            1,
            cv2.LINE_AA,
        )
    text = result.status.value
    if result.pose is not None:
        p = result.pose
        text += (
            f"  x={p.x_m:+.4f} y={p.y_m:+.4f} th1={math.degrees(p.theta1_rad):+.1f}"
            f" th0={math.degrees(p.theta0_rad):+.1f}"
        )
    cv2.putText(out, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(
        out,
        text,
        (6, 18),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5,
        _STATUS_COL[result.status],
        1,
        cv2.LINE_AA,
    )
    return out

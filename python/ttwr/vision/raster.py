"""Anti-aliased polygon rasterization by supersampling, for the synthetic camera.

Sub-millimetre pose work needs label edges whose pixel values are the true area coverage; a
binary (aliased) disc shifts its centroid by up to a tenth of a pixel. Polygons are filled on an
``ss×`` finer grid with sub-pixel vertex precision (``fillPoly`` ``shift``) and box-filtered
back, which gives coverage accurate to ``1/ss²`` per pixel.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

__all__ = ["densify_polygon", "fill_polygons"]

_SHIFT = 8  # fractional bits of fillPoly vertex coordinates


def densify_polygon(vertices: np.ndarray, points_per_edge: int) -> np.ndarray:
    """Insert points along each edge of a closed polygon (N, D) so that a non-linear
    projection (lens distortion) bends the edges as it would bend the real outline."""
    v = np.asarray(vertices, dtype=np.float64)
    if points_per_edge <= 1:
        return v
    nxt = np.roll(v, -1, axis=0)
    s = np.arange(points_per_edge, dtype=np.float64)[:, None, None] / points_per_edge
    return (v[None] + s * (nxt - v)[None]).transpose(1, 0, 2).reshape(-1, v.shape[1])


def fill_polygons(
    image: np.ndarray,
    polygons: list[np.ndarray],
    color: np.ndarray | np.floating[Any],
    ss: int = 8,
) -> None:
    """Alpha-blend ``color`` into float ``image`` (H, W, C) over the union of ``polygons``.

    Each polygon is (N, 2) in pixel coordinates, pixel centres at integers (OpenCV's
    convention). Polygons containing NaN (points behind the camera) are skipped.
    """
    h, w = image.shape[:2]
    polys = [np.asarray(p, dtype=np.float64) for p in polygons]
    polys = [p for p in polys if len(p) >= 3 and np.isfinite(p).all()]
    if not polys:
        return
    allp = np.vstack(polys)
    x0 = max(math.floor(allp[:, 0].min()) - 1, 0)
    y0 = max(math.floor(allp[:, 1].min()) - 1, 0)
    x1 = min(math.ceil(allp[:, 0].max()) + 2, w)
    y1 = min(math.ceil(allp[:, 1].max()) + 2, h)
    if x1 <= x0 or y1 <= y0:
        return
    bw, bh = x1 - x0, y1 - y0
    mask = np.zeros((bh * ss, bw * ss), dtype=np.uint8)
    # Pixel (i, j) spans [i-0.5, i+0.5]; sub-pixel k of it has its centre at
    # i - 0.5 + (k + 0.5)/ss, so fine-grid coordinate = (p - origin + 0.5)·ss − 0.5.
    scale = float(1 << _SHIFT)
    origin = np.array([x0, y0], dtype=np.float64)
    pts = []
    for p in polys:
        fine = ((p - origin + 0.5) * ss - 0.5) * scale
        # Clamp far-away vertices so the int32 fixed-point coordinates cannot overflow.
        lim = 4.0 * max(bw, bh) * ss * scale
        fine = np.clip(fine, -lim, lim)
        pts.append(np.round(fine).astype(np.int32).reshape(-1, 1, 2))
    cv2.fillPoly(mask, pts, 1, lineType=cv2.LINE_8, shift=_SHIFT)
    # Exact box filter (cv2.resize would round the coverage to 8 bits).
    alpha = mask.reshape(bh, ss, bw, ss).sum(axis=(1, 3), dtype=np.int32)
    alpha = alpha.astype(np.float32) * np.float32(1.0 / (ss * ss))
    if not alpha.any():
        return
    roi = image[y0:y1, x0:x1]
    col = np.asarray(color, dtype=np.float32).reshape(1, 1, -1)
    a = alpha[..., None] if roi.ndim == 3 else alpha
    roi += a * (col - roi) if roi.ndim == 3 else a * (float(col.ravel()[0]) - roi)

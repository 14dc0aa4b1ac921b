"""Colour segmentation of the labels and sub-pixel, bias-corrected blob centroids.

Pipeline (paper Sec. VII.A, with refinements for sub-millimetre accuracy):

1. HSV thresholds per colour on a downsampled frame (or on a region of interest around the
   previous detection), connected components, and removal of blobs too small or too large for
   a label (the paper's "image restoration").
2. For each surviving blob, at full resolution: a soft coverage weight per pixel,
   ``α = ((p − B)·δ) / ((L − B)·δ)`` with ``L`` the label colour (blob core), ``B`` the local
   background (median of a ring around the blob) and ``δ`` the chroma part of ``L − B`` (its
   component orthogonal to grey) for red and blue, or ``L − B`` itself for white. Unlike a
   binary mask, ``α`` is linear in the fraction of the pixel the label covers, so edge pixels
   count by their true coverage; brightness changes cancel out, and for coloured labels any
   neutral background, whatever its grey level, gets zero weight.
3. The centroid is taken **on the label's plane**, not in the image: each pixel's plane
   position and plane footprint come from a per-pixel lookup (:class:`PlaneMap`) built through
   the full distortion model, and ``c = Σ α·A·X / Σ α·A``. This is the area centroid of the
   disc on the plane, i.e. its centre, free of the perspective/distortion bias of mapping the
   image centroid (the image of a disc's centre is not the centroid of the disc's image).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from .camera import PlaneMap
from .errors import ConfigError

__all__ = ["Blob", "HsvRange", "SegmentationConfig", "find_candidates", "refine_blob"]


@dataclass(frozen=True)
class HsvRange:
    """Inclusive OpenCV HSV bounds (H in 0–180, S and V in 0–255)."""

    lower: tuple[int, int, int]
    upper: tuple[int, int, int]

    def __post_init__(self) -> None:
        for lo, hi, top in zip(self.lower, self.upper, (180, 255, 255), strict=True):
            if not 0 <= lo <= hi <= top:
                raise ConfigError(f"invalid HSV range {self.lower}..{self.upper}")


def _default_ranges() -> dict[str, tuple[HsvRange, ...]]:
    return {
        # Red wraps around H = 0.
        "red": (HsvRange((0, 110, 60), (10, 255, 255)), HsvRange((170, 110, 60), (180, 255, 255))),
        "white": (HsvRange((0, 0, 165), (180, 60, 255)),),
        "blue": (HsvRange((100, 110, 50), (130, 255, 255)),),
    }


@dataclass(frozen=True)
class SegmentationConfig:
    """Thresholds and blob filters.

    ``min_area_px``/``max_area_px`` bound a label's image area (full-resolution pixels); when
    None they are derived from the label size and the camera (the smallest and largest
    projected label area over the view, times ``area_margin``). ``downsample`` is the factor of
    the full-frame search; ``max_candidates`` caps the blobs kept per colour.
    """

    ranges: dict[str, tuple[HsvRange, ...]] = field(default_factory=_default_ranges)
    min_area_px: float | None = None
    max_area_px: float | None = None
    area_margin: tuple[float, float] = (0.35, 2.5)
    downsample: int = 2
    max_candidates: int = 6

    def __post_init__(self) -> None:
        if self.downsample < 1 or self.max_candidates < 1:
            raise ConfigError("downsample and max_candidates must be >= 1")
        if not 0 < self.area_margin[0] <= 1 <= self.area_margin[1]:
            raise ConfigError("area_margin must be (lo <= 1, hi >= 1)")


@dataclass(frozen=True)
class Blob:
    """A candidate label: centroid in distorted pixels and on the label plane, and its area."""

    label: str
    pixel_uv: tuple[float, float]
    plane_xy_m: tuple[float, float]
    area_px: float
    bbox: tuple[int, int, int, int]


def _mask(hsv: np.ndarray, ranges: tuple[HsvRange, ...]) -> np.ndarray:
    m = np.asarray(cv2.inRange(hsv, ranges[0].lower, ranges[0].upper), dtype=np.uint8)
    for r in ranges[1:]:
        m |= np.asarray(cv2.inRange(hsv, r.lower, r.upper), dtype=np.uint8)
    return m


def find_candidates(
    image: np.ndarray,
    cfg: SegmentationConfig,
    area_px: dict[str, tuple[float, float]],
    roi: tuple[int, int, int, int] | None = None,
) -> dict[str, list[tuple[int, int, int, int]]]:
    """Bounding boxes (x, y, w, h; full-resolution pixels) of label-sized blobs per colour.

    Without ``roi`` the whole frame is searched at ``1/downsample`` resolution; with
    ``roi = (x0, y0, x1, y1)`` only that window, at full resolution. Boxes are ordered by how
    close their area is to the geometric mean of the label's ``area_px`` bounds.
    """
    h, w = image.shape[:2]
    if roi is None:
        f = cfg.downsample
        src = (
            image
            if f == 1
            else cv2.resize(image, (w // f, h // f), interpolation=cv2.INTER_NEAREST)
        )
        ox = oy = 0
    else:
        f = 1
        x0, y0, x1, y1 = roi
        src, ox, oy = image[y0:y1, x0:x1], x0, y0
    hsv = cv2.cvtColor(src, cv2.COLOR_BGR2HSV)
    out: dict[str, list[tuple[int, int, int, int]]] = {}
    for lab, (lo, hi) in area_px.items():
        target = math.sqrt(lo * hi)
        n, _, stats, _ = cv2.connectedComponentsWithStats(
            _mask(hsv, cfg.ranges[lab]), connectivity=8
        )
        boxes = []
        for i in range(1, n):
            bx, by, bw, bh, area = (int(v) for v in stats[i])
            a = area * f * f
            if lo <= a <= hi:
                box = (ox + bx * f - f, oy + by * f - f, (bw + 2) * f, (bh + 2) * f)
                boxes.append((abs(math.log(a / target)), box))
        boxes.sort(key=lambda t: t[0])
        out[lab] = [b for _, b in boxes[: cfg.max_candidates]]
    return out


_K3 = np.ones((3, 3), np.uint8)


def refine_blob(
    image: np.ndarray,
    box: tuple[int, int, int, int],
    label: str,
    cfg: SegmentationConfig,
    plane: PlaneMap,
    area_px: tuple[float, float],
    pad_px: int = 4,
) -> Blob | None:
    """Sub-pixel centroid of the blob in ``box`` on ``plane``; None if it is not a label.

    See the module docstring for the weighting; the result is rejected when the refined
    (coverage-weighted) area falls outside ``area_px`` or the label/background contrast is nil.
    """
    h, w = image.shape[:2]
    bx, by, bw, bh = box
    x0, y0 = max(bx - pad_px, 0), max(by - pad_px, 0)
    x1, y1 = min(bx + bw + pad_px, w), min(by + bh + pad_px, h)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return None
    patch = image[y0:y1, x0:x1]
    m = _mask(cv2.cvtColor(patch, cv2.COLOR_BGR2HSV), cfg.ranges[label])
    n, cc, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    if n < 2:
        return None
    # The component this box was made for is the largest inside the padded box.
    comp = (cc == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
    core = cv2.erode(comp, _K3)
    if not core.any():
        core = comp
    support = np.asarray(cv2.dilate(comp, _K3, iterations=2), dtype=np.uint8)
    ring = np.asarray(cv2.dilate(support, _K3, iterations=2), dtype=np.uint8) & (1 - support)
    pf = patch.astype(np.float32)
    if ring.sum() < 4:
        return None
    lab_col = pf[core.astype(bool)].mean(axis=0)
    bg_col = np.median(pf[ring.astype(bool)], axis=0)
    d = lab_col - bg_col
    dd = float(d @ d)
    if dd < 400.0:  # < 20 DN of contrast: not a label on a body
        return None
    # For a coloured label, measure coverage along the chroma of L − B only: a neutral
    # background (floor, body, shadow) of any grey level then has exactly zero weight, so a
    # label near the edge of its body (floor showing through the ring) is not pulled outwards.
    d_chroma = d - d.mean()
    if float(d_chroma @ d_chroma) >= 1600.0:  # ≥ 40 DN of chroma
        d = d_chroma
        dd = float(d @ d)
    alpha = ((pf - bg_col) @ (d / dd)).astype(np.float32)
    # Upper clip loose: noise on interior pixels is symmetric about the centre.
    np.clip(alpha, 0.0, 2.0, out=alpha)
    alpha *= support
    a_sum = float(alpha.sum())
    if not area_px[0] <= a_sum <= area_px[1]:
        return None
    area = plane.area_m2[y0:y1, x0:x1]
    wgt = alpha * area
    w_sum = float(wgt.sum())
    if w_sum <= 0 or not plane.valid[y0:y1, x0:x1][support.astype(bool)].all():
        return None
    px = float((wgt * plane.x_m[y0:y1, x0:x1]).sum() / w_sum)
    py = float((wgt * plane.y_m[y0:y1, x0:x1]).sum() / w_sum)
    us = np.arange(x0, x1, dtype=np.float32)
    vs = np.arange(y0, y1, dtype=np.float32)
    u = float((alpha.sum(axis=0) * us).sum() / a_sum)
    v = float((alpha.sum(axis=1) * vs).sum() / a_sum)
    return Blob(label, (u, v), (px, py), a_sum, (x0, y0, x1 - x0, y1 - y0))

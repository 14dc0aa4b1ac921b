"""Pose of the tractor–trailer from one camera frame (paper Sec. VII.A, eq. (68)).

Every frame yields a :class:`PoseResult` with a :class:`FrameStatus`; a pose is only returned
when exactly one assignment of red/white/blue blobs is consistent with the configured geometry,
so an occluded, doubled or misdetected label gives a status instead of a silently wrong pose.
"""

from __future__ import annotations

import enum
import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .calibration import load_calibration
from .camera import Camera
from .errors import ConfigError, ImageFormatError
from .geometry import LABELS, VehicleGeometry, pose_from_labels, wrap_angle
from .segmentation import Blob, SegmentationConfig, find_candidates, refine_blob

__all__ = ["EstimatorConfig", "FrameStatus", "Pose", "PoseEstimator", "PoseResult"]


class FrameStatus(enum.Enum):
    """Outcome of estimating one frame."""

    OK = "ok"
    #: At least one label has no blob (``PoseResult.missing`` says which).
    MISSING_LABEL = "missing_label"
    #: More than one blob fits a label (``PoseResult.duplicates`` says which).
    DUPLICATE_LABEL = "duplicate_label"
    #: Blobs found, but their layout contradicts the geometry (distances or hitch angle).
    IMPLAUSIBLE = "implausible"


@dataclass(frozen=True)
class Pose:
    """State ``q = (x, y, θ1, θ0)``: P1 in metres, headings in radians wrapped to [-π, π)."""

    x_m: float
    y_m: float
    theta1_rad: float
    theta0_rad: float

    def as_array(self) -> np.ndarray:
        """``np.array([x, y, θ1, θ0])``."""
        return np.array([self.x_m, self.y_m, self.theta1_rad, self.theta0_rad])


@dataclass(frozen=True)
class PoseResult:
    """Result of one frame: status, human-readable message, pose (None unless OK) and blobs.

    ``labels`` are the blobs used for the pose (or the unique ones when not OK); ``candidates``
    all label-sized blobs per colour; ``tracked`` whether the ROI search produced the result.
    """

    status: FrameStatus
    message: str
    pose: Pose | None
    labels: dict[str, Blob] = field(default_factory=dict)
    candidates: dict[str, tuple[Blob, ...]] = field(default_factory=dict)
    missing: tuple[str, ...] = ()
    duplicates: tuple[str, ...] = ()
    t_s: float | None = None
    tracked: bool = False

    @property
    def ok(self) -> bool:
        """True when a pose was estimated."""
        return self.status is FrameStatus.OK

    @property
    def pixel_centroids(self) -> dict[str, tuple[float, float]]:
        """Distorted-image centroids ``(u, v)`` of the chosen blobs, per label."""
        return {k: b.pixel_uv for k, b in self.labels.items()}


@dataclass(frozen=True)
class EstimatorConfig:
    """Geometry checks and search strategy of :class:`PoseEstimator`.

    A blob triple is consistent when ``| |w − b| − 2ℓ | ≤ wb_tol_m``,
    ``| |P0 − P1 − d0·e(θ0)| − d1 | ≤ hitch_tol_m`` and ``|θ1 − θ0| ≤ max_hitch_angle_rad``.
    ``use_d0`` applies the off-axle hitch correction of :func:`pose_from_labels` with
    ``geometry.d0_m``. With ``resolve_duplicates_by_geometry`` extra blobs of a colour are
    discarded when only one triple is consistent (distractors); otherwise any extra blob gives
    DUPLICATE_LABEL. ``roi_tracking`` searches only a window around the previous detection (at
    full resolution) and falls back to the full frame when that does not give OK; blobs outside
    the window are then not seen, which is the price of the speed.
    """

    geometry: VehicleGeometry = field(default_factory=VehicleGeometry)
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    wb_tol_m: float = 0.012
    hitch_tol_m: float = 0.02
    max_hitch_angle_rad: float = math.radians(100.0)
    use_d0: bool = True
    resolve_duplicates_by_geometry: bool = True
    roi_tracking: bool = True
    roi_margin_px: int = 30

    def __post_init__(self) -> None:
        if self.wb_tol_m <= 0 or self.hitch_tol_m <= 0 or self.roi_margin_px < 0:
            raise ConfigError("tolerances must be positive and roi_margin_px >= 0")
        if not 0 < self.max_hitch_angle_rad <= math.pi:
            raise ConfigError("max_hitch_angle_rad must be in (0, π]")


class PoseEstimator:
    """Estimates ``q = (x, y, θ1, θ0)`` from BGR frames of a calibrated camera.

    Holds tracking state (the previous detection), hence one instance per video stream;
    :meth:`reset` forgets it.
    """

    def __init__(self, camera: Camera, config: EstimatorConfig | None = None) -> None:
        self.camera = camera
        self.config = config or EstimatorConfig()
        g = self.config.geometry
        seg = self.config.segmentation
        self._planes = {lab: camera.plane_map(g.label_height_m(lab)) for lab in LABELS}
        self._area = {lab: self._area_limits(lab) for lab in LABELS}
        if seg.min_area_px is not None or seg.max_area_px is not None:
            for lab in LABELS:
                lo, hi = self._area[lab]
                self._area[lab] = (seg.min_area_px or lo, seg.max_area_px or hi)
        self._prev: dict[str, tuple[float, float]] | None = None

    @classmethod
    def from_calibration(cls, path: str, config: EstimatorConfig | None = None) -> PoseEstimator:
        """Estimator for the camera of a calibration file (see :func:`load_calibration`)."""
        return cls(load_calibration(path).camera(), config)

    def _area_limits(self, label: str) -> tuple[float, float]:
        pm = self._planes[label]
        a = pm.area_m2[pm.valid & (pm.area_m2 > 0)]
        if a.size == 0:
            raise ConfigError(f"the {label} label plane is not visible from this camera")
        disc = math.pi * self.config.geometry.label_radius_m**2
        lo_m, hi_m = self.config.segmentation.area_margin
        return (max(lo_m * disc / float(a.max()), 3.0), hi_m * disc / float(a.min()))

    def reset(self) -> None:
        """Forget the previous detection (next frame is searched in full)."""
        self._prev = None

    # -- frame --------------------------------------------------------------------------------
    def estimate(self, image: np.ndarray, t_s: float | None = None) -> PoseResult:
        """Estimate the pose in one BGR uint8 frame of the camera's size."""
        w, h = self.camera.intrinsics.size
        if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
            raise ImageFormatError("image must be a uint8 numpy array (BGR)")
        if image.shape != (h, w, 3):
            raise ImageFormatError(f"image shape {image.shape} != camera's ({h}, {w}, 3)")
        if self.config.roi_tracking and self._prev is not None:
            res = self._estimate(image, t_s, self._roi(w, h))
            if res.ok:
                self._prev = res.pixel_centroids
                return res
        res = self._estimate(image, t_s, None)
        self._prev = res.pixel_centroids if res.ok else None
        return res

    def _roi(self, w: int, h: int) -> tuple[int, int, int, int]:
        if self._prev is None:
            raise ConfigError("no previous frame to track from")
        uv = np.array(list(self._prev.values()))
        m = self.config.roi_margin_px
        x0, y0 = np.floor(uv.min(axis=0)).astype(int) - m
        x1, y1 = np.ceil(uv.max(axis=0)).astype(int) + m
        return (max(x0, 0), max(y0, 0), min(x1, w), min(y1, h))

    def _estimate(
        self, image: np.ndarray, t_s: float | None, roi: tuple[int, int, int, int] | None
    ) -> PoseResult:
        seg = self.config.segmentation
        cands: dict[str, tuple[Blob, ...]] = {}
        all_boxes = find_candidates(image, seg, self._area, roi)
        for lab in LABELS:
            boxes = all_boxes[lab]
            blobs: list[Blob] = []
            for box in boxes:
                b = refine_blob(image, box, lab, seg, self._planes[lab], self._area[lab])
                # Two coarse boxes can refine to the same blob (a split component).
                if b is not None and all(math.dist(b.pixel_uv, o.pixel_uv) > 1.0 for o in blobs):
                    blobs.append(b)
            cands[lab] = tuple(blobs)
        return self._decide(cands, t_s, roi is not None)

    # -- decision -----------------------------------------------------------------------------
    def _residuals(self, combo: tuple[Blob, Blob, Blob]) -> tuple[float, float, float, Pose]:
        g = self.config.geometry
        red, white, blue = (np.array(b.plane_xy_m) for b in combo)
        d0 = g.d0_m if self.config.use_d0 else 0.0
        q = pose_from_labels(red, white, blue, d0)
        wb = abs(float(np.linalg.norm(white - blue)) - 2.0 * g.label_offset_m)
        p0 = 0.5 * (white + blue)
        v = p0 - red - d0 * np.array([math.cos(q[3]), math.sin(q[3])])
        hitch = abs(float(np.linalg.norm(v)) - g.d1_m)
        psi = abs(float(wrap_angle(q[2] - q[3])))
        pose = Pose(float(q[0]), float(q[1]), float(wrap_angle(q[2])), float(wrap_angle(q[3])))
        return wb, hitch, psi, pose

    def _consistent(self, wb: float, hitch: float, psi: float) -> bool:
        c = self.config
        return wb <= c.wb_tol_m and hitch <= c.hitch_tol_m and psi <= c.max_hitch_angle_rad

    def _decide(
        self, cands: dict[str, tuple[Blob, ...]], t_s: float | None, tracked: bool
    ) -> PoseResult:
        unique = {k: v[0] for k, v in cands.items() if len(v) == 1}
        common: dict[str, Any] = {"candidates": cands, "t_s": t_s, "tracked": tracked}
        missing = tuple(k for k in LABELS if not cands[k])
        if missing:
            return PoseResult(
                FrameStatus.MISSING_LABEL,
                f"no blob for label(s): {', '.join(missing)}",
                None,
                unique,
                missing=missing,
                **common,
            )
        multi = tuple(k for k in LABELS if len(cands[k]) > 1)
        if multi and not self.config.resolve_duplicates_by_geometry:
            return PoseResult(
                FrameStatus.DUPLICATE_LABEL,
                f"several blobs for label(s): {', '.join(multi)}",
                None,
                unique,
                duplicates=multi,
                **common,
            )
        good = []
        best: tuple[float, float, float, float] | None = None
        for combo in itertools.product(*(cands[k] for k in LABELS)):
            red, white, blue = combo  # one blob per label, in LABELS order
            wb, hitch, psi, pose = self._residuals((red, white, blue))
            score = wb / self.config.wb_tol_m + hitch / self.config.hitch_tol_m
            if best is None or score < best[0]:
                best = (score, wb, hitch, psi)
            if self._consistent(wb, hitch, psi) and all(np.isfinite(pose.as_array())):
                good.append((combo, pose))
        if len(good) == 1:
            combo, pose = good[0]
            msg = "ok"
            if multi:
                msg = f"ok; rejected inconsistent extra blob(s) for {', '.join(multi)}"
            return PoseResult(
                FrameStatus.OK, msg, pose, dict(zip(LABELS, combo, strict=True)), **common
            )
        if len(good) > 1:
            dup = tuple(lab for i, lab in enumerate(LABELS) if len({id(c[i]) for c, _ in good}) > 1)
            return PoseResult(
                FrameStatus.DUPLICATE_LABEL,
                f"{len(good)} consistent label assignments; ambiguous label(s): {', '.join(dup)}",
                None,
                unique,
                duplicates=dup,
                **common,
            )
        if best is None:  # a label without candidates returned above
            raise ConfigError("no blob triple to assess")
        _, wb, hitch, psi = best
        g = self.config.geometry
        return PoseResult(
            FrameStatus.IMPLAUSIBLE,
            f"no blob triple fits the geometry (best: white–blue off by {wb * 1e3:.1f} mm of "
            f"{2e3 * g.label_offset_m:.0f} mm, red–P0 off by {hitch * 1e3:.1f} mm of "
            f"{g.d1_m * 1e3:.0f} mm, hitch angle {math.degrees(psi):.0f}° "
            f"(limit {math.degrees(self.config.max_hitch_angle_rad):.0f}°))",
            None,
            unique,
            **common,
        )

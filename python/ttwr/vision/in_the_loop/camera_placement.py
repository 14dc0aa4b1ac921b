"""Where the synthetic camera of a vision loop goes: straight down, high enough to see the
vehicle over the whole run."""

from __future__ import annotations

import numpy as np

from ..camera import Camera, CameraIntrinsics, look_at
from ..errors import ConfigError
from ..geometry import VehicleGeometry, label_positions
from .config import LoopConfig
from .plant import FloatArray, ReferenceFn, VisionPlant
from .trace import LoopTrace

__all__ = ["auto_camera", "frame_camera"]


def auto_camera(
    points_xy_m: FloatArray,
    hfov_deg: float = 60.0,
    margin_m: float = 0.3,
    intrinsics: CameraIntrinsics | None = None,
) -> Camera:
    """A straight-down camera (640×480) high enough to see all ``points_xy_m`` plus a margin."""
    pts = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) == 0:
        raise ConfigError("no finite trajectory points to frame")
    intr = intrinsics or CameraIntrinsics.from_fov(hfov_deg)
    lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
    centre = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    tan_h = 0.5 * intr.width_px / intr.fx_px
    tan_v = 0.5 * intr.height_px / intr.fy_px
    # 15 % extra height: barrel distortion shrinks the view towards the corners.
    height = max(half[0] / tan_h, half[1] / tan_v, 0.8) * 1.15
    return Camera(intr, look_at((centre[0], centre[1], height), (centre[0], centre[1], 0.0)))


def frame_camera(
    cfg: LoopConfig,
    st0: VisionPlant,
    perfect: LoopTrace,
    reference_fn: ReferenceFn,
) -> Camera:
    """A straight-down camera over the initial state, the reference over the run and, when it
    did not fail, the perfect-feedback trajectory (a diverging run is not chased)."""
    geom = VehicleGeometry.from_params(st0.params)
    qs: list[FloatArray] = [np.asarray(st0.q, dtype=np.float64)]
    for t in np.arange(0.0, cfg.duration_s + 1e-9, 0.05):
        qs.append(np.asarray(reference_fn(float(t)), dtype=np.float64))
    if perfect.failure is None:
        qs += perfect.q_true + perfect.frame_q_true
    pts = [p[:2] for q in qs if np.isfinite(q).all() for p in label_positions(q, geom).values()]
    return auto_camera(
        np.array(pts),
        cfg.hfov_deg,
        margin_m=cfg.margin_m,
        intrinsics=CameraIntrinsics.from_fov(cfg.hfov_deg, dist=cfg.lens_dist),
    )

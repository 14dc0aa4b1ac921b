"""Pinhole camera with OpenCV distortion, posed above the floor.

Conventions: the world (floor) frame has X, Y on the floor and Z up, in metres. The camera frame
is OpenCV's (x right, y down, z along the optical axis). Extrinsics map world to camera:
``p_cam = R @ p_world + t``. Distortion follows OpenCV's five-coefficient model
``(k1, k2, p1, p2, k3)`` or its rational model ``(k1, k2, p1, p2, k3, k4, k5, k6)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import cv2
import numpy as np

from .errors import ConfigError

__all__ = [
    "DIST_COEFF_COUNTS",
    "Camera",
    "CameraExtrinsics",
    "CameraIntrinsics",
    "PlaneMap",
    "look_at",
]


#: Distortion vector lengths accepted: OpenCV's default model and its rational model
#: (``cv2.CALIB_RATIONAL_MODEL``), the two that :mod:`.calibration` produces.
DIST_COEFF_COUNTS = (5, 8)


def _finite(name: str, *values: float) -> None:
    for v in values:
        if not math.isfinite(float(v)):
            raise ConfigError(f"{name} must be finite, got {v!r}")


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsic parameters of a pinhole camera with OpenCV radial/tangential distortion.

    ``fx_px``/``fy_px`` are focal lengths and ``cx_px``/``cy_px`` the principal point, in pixels;
    ``dist`` is ``(k1, k2, p1, p2, k3)`` or, for the rational model,
    ``(k1, k2, p1, p2, k3, k4, k5, k6)``; every OpenCV call takes the vector as it is. The
    defaults match the paper's camera (Sec. VII.A: 640×480) with a 60° horizontal field of view.
    """

    width_px: int = 640
    height_px: int = 480
    fx_px: float = 554.3
    fy_px: float = 554.3
    cx_px: float = 319.5
    cy_px: float = 239.5
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if int(self.width_px) <= 0 or int(self.height_px) <= 0:
            raise ConfigError(f"image size must be positive, got {self.width_px}x{self.height_px}")
        _finite("intrinsics", self.fx_px, self.fy_px, self.cx_px, self.cy_px, *self.dist)
        if self.fx_px <= 0 or self.fy_px <= 0:
            raise ConfigError("focal lengths must be positive")
        if len(self.dist) not in DIST_COEFF_COUNTS:
            raise ConfigError(
                f"dist has {len(self.dist)} coefficients; expected 5 (k1, k2, p1, p2, k3) "
                "or 8 (k1, k2, p1, p2, k3, k4, k5, k6)"
            )
        object.__setattr__(self, "dist", tuple(float(v) for v in self.dist))

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix K."""
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )

    @property
    def dist_array(self) -> np.ndarray:
        """Distortion coefficients as a float64 array of shape (5,) or (8,)."""
        return np.asarray(self.dist, dtype=np.float64)

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` in pixels, as OpenCV expects it."""
        return (int(self.width_px), int(self.height_px))

    @classmethod
    def from_fov(
        cls,
        hfov_deg: float = 60.0,
        width_px: int = 640,
        height_px: int = 480,
        dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0),
    ) -> CameraIntrinsics:
        """Square-pixel intrinsics with the given horizontal field of view, centred."""
        f = 0.5 * width_px / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width_px, height_px, f, f, (width_px - 1) / 2.0, (height_px - 1) / 2.0, dist)


@dataclass(frozen=True)
class CameraExtrinsics:
    """World→camera rigid transform: ``p_cam = R(rvec) @ p_world + tvec`` (metres)."""

    rvec: tuple[float, float, float]
    tvec_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.rvec) != 3 or len(self.tvec_m) != 3:
            raise ConfigError("rvec and tvec_m must have 3 components each")
        _finite("extrinsics", *self.rvec, *self.tvec_m)
        object.__setattr__(self, "rvec", tuple(float(v) for v in self.rvec))
        object.__setattr__(self, "tvec_m", tuple(float(v) for v in self.tvec_m))

    @property
    def rotation(self) -> np.ndarray:
        """Rotation matrix R (world→camera)."""
        rot: np.ndarray = cv2.Rodrigues(np.asarray(self.rvec, dtype=np.float64))[0]
        return rot

    @property
    def centre_m(self) -> np.ndarray:
        """Camera centre in world coordinates, ``-Rᵀ t``."""
        centre: np.ndarray = -self.rotation.T @ np.asarray(self.tvec_m)
        return centre

    @classmethod
    def from_rt(cls, rotation: np.ndarray, tvec_m: np.ndarray) -> CameraExtrinsics:
        """Build from a rotation matrix and a translation vector."""
        rvec = cv2.Rodrigues(np.asarray(rotation, dtype=np.float64))[0]
        return cls.from_vectors(rvec, tvec_m)

    @classmethod
    def from_vectors(cls, rvec: np.ndarray, tvec_m: np.ndarray) -> CameraExtrinsics:
        """Build from array-likes of 3 numbers each (e.g. :func:`cv2.solvePnP`'s (3, 1) output)."""
        r = np.asarray(rvec, dtype=np.float64).ravel()
        t = np.asarray(tvec_m, dtype=np.float64).ravel()
        if r.size != 3 or t.size != 3:
            raise ConfigError("rvec and tvec_m must have 3 components each")
        return cls((float(r[0]), float(r[1]), float(r[2])), (float(t[0]), float(t[1]), float(t[2])))


def look_at(
    eye_m: tuple[float, float, float],
    target_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    up: tuple[float, float, float] = (0.0, 1.0, 0.0),
) -> CameraExtrinsics:
    """Extrinsics of a camera at ``eye_m`` looking at ``target_m``.

    ``up`` is the world direction that should appear towards the top of the image; with the
    default, a camera straight above the floor shows +X to the right and +Y up, like a map.
    """
    eye = np.asarray(eye_m, dtype=np.float64)
    z = np.asarray(target_m, dtype=np.float64) - eye
    if np.linalg.norm(z) < 1e-9:
        raise ConfigError("eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        raise ConfigError("up is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rot = np.vstack([x, y, z])
    return CameraExtrinsics.from_rt(rot, -rot @ eye)


@dataclass(frozen=True)
class PlaneMap:
    """Per-pixel lookup of where each pixel centre lands on the plane ``Z = height_m``.

    ``x_m``/``y_m`` are float64 images of world coordinates; ``area_m2`` is the plane area one
    pixel covers (|Jacobian|), used to weight image moments so that a blob's centroid is the
    *plane* centroid of the label rather than the (biased) image centroid. ``valid`` is False
    where the ray misses the plane (above the horizon).
    """

    height_m: float
    x_m: np.ndarray
    y_m: np.ndarray
    area_m2: np.ndarray
    valid: np.ndarray


@dataclass(frozen=True)
class Camera:
    """A posed camera: intrinsics plus world→camera extrinsics.

    Provides projection of world points through the full distortion model and the inverse
    mapping of (distorted) pixels to a horizontal plane, which is how the estimator recovers
    floor coordinates (paper Sec. VII.A).
    """

    intrinsics: CameraIntrinsics
    extrinsics: CameraExtrinsics
    _cache: dict[float, PlaneMap] = field(
        default_factory=dict, repr=False, compare=False, hash=False
    )

    @cached_property
    def _rt(self) -> tuple[np.ndarray, np.ndarray]:
        return self.extrinsics.rotation, np.asarray(self.extrinsics.tvec_m, dtype=np.float64)

    def project(self, points_world_m: np.ndarray) -> np.ndarray:
        """Project world points (N, 3) to distorted pixel coordinates (N, 2).

        Points behind the camera get NaN so that callers cannot rasterize them by mistake.
        """
        pts = np.asarray(points_world_m, dtype=np.float64).reshape(-1, 3)
        if pts.shape[0] == 0:
            return np.zeros((0, 2))
        rot, t = self._rt
        depth = pts @ rot[2] + t[2]
        px, _ = cv2.projectPoints(
            pts,
            np.asarray(self.extrinsics.rvec),
            t,
            self.intrinsics.matrix,
            self.intrinsics.dist_array,
        )
        px = px.reshape(-1, 2)
        px[depth <= 1e-6] = np.nan
        return px

    def undistort_normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixels (N, 2) → ideal normalized image coordinates (N, 2)."""
        px = np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
        if px.shape[0] == 0:
            return np.zeros((0, 2))
        # The iterative solver with a tight criterion: the default 5 iterations leave
        # ~0.1 px residuals at the corners of a strongly distorted lens.
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-10)
        und = cv2.undistortPoints(
            px, self.intrinsics.matrix, self.intrinsics.dist_array, None, None, None, crit
        )
        return und.reshape(-1, 2)

    def pixels_to_plane(self, pixels: np.ndarray, height_m: float = 0.0) -> np.ndarray:
        """Intersect the rays of distorted pixels (N, 2) with the plane ``Z = height_m``.

        Returns (N, 2) world X, Y; NaN where the ray does not hit the plane in front of the
        camera.
        """
        norm = self.undistort_normalized(pixels)
        rot, _ = self._rt
        rays = np.column_stack([norm, np.ones(len(norm))]) @ rot  # = (Rᵀ d)ᵀ
        centre = self.extrinsics.centre_m
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (height_m - centre[2]) / rays[:, 2]
        out: np.ndarray = centre[:2] + s[:, None] * rays[:, :2]
        out[~(s > 0)] = np.nan
        return np.asarray(out, dtype=np.float64)

    def plane_map(self, height_m: float = 0.0) -> PlaneMap:
        """Per-pixel plane coordinates and pixel footprint for ``Z = height_m`` (cached)."""
        key = round(float(height_m), 9)
        if key in self._cache:
            return self._cache[key]
        w, h = self.intrinsics.size
        uu, vv = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        xy = self.pixels_to_plane(np.column_stack([uu.ravel(), vv.ravel()]), height_m)
        x = xy[:, 0].reshape(h, w)
        y = xy[:, 1].reshape(h, w)
        valid = np.isfinite(x) & np.isfinite(y)
        xs = np.where(valid, x, 0.0)
        ys = np.where(valid, y, 0.0)
        # Central differences of the pixel→plane map give the Jacobian, hence the plane area of
        # one pixel; this varies across the view with perspective, tilt and distortion.
        xu, xv = np.gradient(xs, axis=1), np.gradient(xs, axis=0)
        yu, yv = np.gradient(ys, axis=1), np.gradient(ys, axis=0)
        area = np.abs(xu * yv - xv * yu)
        area[~valid] = 0.0
        pm = PlaneMap(float(height_m), xs, ys, area, valid)
        self._cache[key] = pm
        return pm

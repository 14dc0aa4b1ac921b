"""Synthetic camera images of the tractor–trailer on a textured floor, and of chessboards.

Everything is drawn by projecting world outlines through the full distorted camera model
(:meth:`Camera.project`) and filling them with supersampled anti-aliasing, so a label's pixels
carry its true area coverage. Sensor effects (blur, gain, noise), clutter and occlusion are
optional and driven by a seeded :class:`numpy.random.Generator`, so frames are reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from .camera import Camera, CameraExtrinsics, CameraIntrinsics
from .errors import ConfigError
from .geometry import LABELS, VehicleGeometry, label_positions
from .raster import densify_polygon, fill_polygons

__all__ = [
    "LABEL_COLORS_BGR",
    "ExtraDisc",
    "RenderConfig",
    "SceneRenderer",
    "chessboard_object_points",
    "random_board_poses",
    "render_chessboard",
]

#: Nominal label colours (BGR, 0–255) of the rendered stickers.
LABEL_COLORS_BGR: dict[str, tuple[float, float, float]] = {
    "red": (40.0, 40.0, 210.0),
    "white": (235.0, 235.0, 235.0),
    "blue": (190.0, 70.0, 30.0),
}

_TRACTOR_TOP = (58.0, 56.0, 55.0)
_TRAILER_TOP = (62.0, 62.0, 60.0)
_BODY_SIDE = (36.0, 36.0, 36.0)
_WHEEL = (20.0, 20.0, 22.0)
_OCCLUDER = (96.0, 118.0, 140.0)
_WALL = (85.0, 85.0, 85.0)


@dataclass(frozen=True)
class ExtraDisc:
    """An additional coloured disc in the scene (a duplicate label, a sticker on the floor)."""

    color: str
    x_m: float
    y_m: float
    height_m: float = 0.0
    radius_m: float = 0.015


@dataclass(frozen=True)
class RenderConfig:
    """What the synthetic camera draws and which imperfections it adds.

    ``noise_std_dn`` is Gaussian sensor noise in digital numbers (0–255), ``blur_sigma_px`` an
    optical Gaussian blur, ``gain``/``offset_dn`` a brightness change. ``gain_jitter`` draws a
    per-frame gain in ``gain·[1 − j, 1 + j]``. ``n_distractors`` places label-coloured discs on
    the floor away from the vehicle; ``occlusion_prob`` covers a random label with an opaque
    blob on that fraction of frames; ``occluders`` are fixed world polygons (N, 2) drawn at 0.3 m.
    ``hidden_labels`` omits labels; ``extra_discs`` adds discs (e.g. duplicate labels).
    """

    floor_texture: bool = True
    noise_std_dn: float = 0.0
    blur_sigma_px: float = 0.0
    gain: float = 1.0
    gain_jitter: float = 0.0
    offset_dn: float = 0.0
    n_distractors: int = 0
    occlusion_prob: float = 0.0
    occluders: tuple[np.ndarray, ...] = ()
    hidden_labels: tuple[str, ...] = ()
    extra_discs: tuple[ExtraDisc, ...] = ()
    supersample: int = 8
    disc_vertices: int = 96
    seed: int = 0

    def __post_init__(self) -> None:
        if self.noise_std_dn < 0 or self.blur_sigma_px < 0 or self.gain <= 0:
            raise ConfigError("noise_std_dn and blur_sigma_px must be >= 0 and gain > 0")
        if not 0.0 <= self.occlusion_prob <= 1.0 or not 0.0 <= self.gain_jitter < 1.0:
            raise ConfigError("occlusion_prob must be in [0, 1] and gain_jitter in [0, 1)")
        if self.supersample < 1 or self.disc_vertices < 8 or self.n_distractors < 0:
            raise ConfigError("supersample >= 1, disc_vertices >= 8, n_distractors >= 0")
        for lab in self.hidden_labels:
            if lab not in LABELS:
                raise ConfigError(f"unknown label {lab!r}; expected one of {LABELS}")
        for disc in self.extra_discs:
            if disc.color not in LABEL_COLORS_BGR:
                raise ConfigError(f"unknown disc colour {disc.color!r}")


def _disc(cx: float, cy: float, z: float, r: float, n: int) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full(n, z)])


def _rect(centre: np.ndarray, heading: float, length: float, width: float) -> np.ndarray:
    """Corners (4, 2) of a rectangle with its long axis along ``heading``."""
    e = np.array([math.cos(heading), math.sin(heading)])
    n = np.array([-e[1], e[0]])
    hl, hw = 0.5 * length, 0.5 * width
    return np.array(
        [
            centre + hl * e + hw * n,
            centre - hl * e + hw * n,
            centre - hl * e - hw * n,
            centre + hl * e - hw * n,
        ]
    )


@dataclass
class SceneRenderer:
    """Renders frames of the vehicle in state ``q`` as seen by ``camera``.

    The floor background depends only on the camera and is computed once. ``render`` is
    deterministic for a given generator state; pass ``rng`` to control it, or rely on the
    renderer's own generator seeded from ``config.seed``.
    """

    camera: Camera
    geometry: VehicleGeometry = field(default_factory=VehicleGeometry)
    config: RenderConfig = field(default_factory=RenderConfig)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.config.seed)
        self._background = self._floor_image()

    # -- floor --------------------------------------------------------------------------------
    def _floor_image(self) -> np.ndarray:
        pm = self.camera.plane_map(0.0)
        h, w = pm.x_m.shape
        img = np.empty((h, w, 3), dtype=np.float32)
        if not self.config.floor_texture:
            img[:] = 100.0
        else:
            tile = 0.3
            ix = np.floor(pm.x_m / tile).astype(np.int64)
            iy = np.floor(pm.y_m / tile).astype(np.int64)
            # A hash of the tile index gives each tile its own shade without storing a map.
            hsh = (ix * 73856093) ^ (iy * 19349663) ^ (self.config.seed * 83492791)
            shade = 78.0 + (hsh % 29).astype(np.float32)
            fx = pm.x_m / tile - ix
            fy = pm.y_m / tile - iy
            grout = (np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy)) * tile) < 0.003
            shade = np.where(grout, 55.0, shade)
            shade += 6.0 * np.sin(pm.x_m * 9.0 + 1.3) * np.cos(pm.y_m * 7.0)
            img[..., 0] = shade * 0.98
            img[..., 1] = shade
            img[..., 2] = shade * 1.02
        img[~pm.valid] = _WALL
        return img

    # -- drawing helpers ----------------------------------------------------------------------
    def _fill_world(
        self, img: np.ndarray, polys_world: list[np.ndarray], color: Sequence[float]
    ) -> None:
        ss = self.config.supersample
        px = [self.camera.project(densify_polygon(p, 6)) for p in polys_world]
        fill_polygons(img, px, np.asarray(color, dtype=np.float32), ss)

    def _box(
        self, img: np.ndarray, corners_xy: np.ndarray, z0: float, z1: float, top: Sequence[float]
    ) -> None:
        bottom = np.column_stack([corners_xy, np.full(4, z0)])
        topc = np.column_stack([corners_xy, np.full(4, z1)])
        sides = [
            np.array([bottom[i], bottom[(i + 1) % 4], topc[(i + 1) % 4], topc[i]]) for i in range(4)
        ]
        self._fill_world(img, sides, _BODY_SIDE)
        self._fill_world(img, [topc], top)

    def _wheels(self, img: np.ndarray, axle_mid: np.ndarray, heading: float) -> None:
        g = self.geometry
        n = np.array([-math.sin(heading), math.cos(heading)])
        for side in (1.0, -1.0):
            c = axle_mid + side * g.b_m * n
            self._box(
                img,
                _rect(c, heading, 2 * g.r_m, g.wheel_width_m),
                0.0,
                2 * g.r_m * 0.9,
                _WHEEL,
            )

    def _label(self, img: np.ndarray, color: str, centre: np.ndarray, radius: float) -> None:
        disc = _disc(centre[0], centre[1], centre[2], radius, self.config.disc_vertices)
        px = self.camera.project(disc)
        fill_polygons(
            img, [px], np.asarray(LABEL_COLORS_BGR[color], np.float32), self.config.supersample
        )

    # -- public -------------------------------------------------------------------------------
    def render(self, q: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Render the vehicle in state ``q = (x, y, θ1, θ0)``; returns a BGR uint8 image."""
        q = np.asarray(q, dtype=np.float64).ravel()
        if q.shape != (4,) or not np.isfinite(q).all():
            raise ConfigError(f"q must be 4 finite numbers, got {q!r}")
        rng = self.rng if rng is None else rng
        cfg, g = self.config, self.geometry
        img = self._background.copy()
        x, y, th1, th0 = q
        p1 = np.array([x, y])
        hitch = p1 + g.d1_m * np.array([math.cos(th1), math.sin(th1)])
        p0 = hitch + g.d0_m * np.array([math.cos(th0), math.sin(th0)])
        labels = label_positions(q, g)

        for _ in range(cfg.n_distractors):
            self._distractor(img, p1, rng)

        # Trailer (drawn first: the tractor overlaps it at large hitch angles).
        self._wheels(img, p1, th1)
        bar = _rect(0.5 * (p1 + hitch), th1, g.d1_m, 0.016)
        self._box(img, bar, 0.02, 0.03, _BODY_SIDE)
        trailer_c = p1 + g.a1_m * np.array([math.cos(th1), math.sin(th1)])
        self._box(
            img,
            _rect(trailer_c, th1, g.trailer_length_m, g.trailer_width_m),
            0.015,
            g.trailer_label_height_m,
            _TRAILER_TOP,
        )
        if "red" not in cfg.hidden_labels:
            self._label(img, "red", labels["red"], g.label_radius_m)
        # Tractor.
        self._wheels(img, p0, th0)
        tractor_c = p0 + g.a0_m * np.array([math.cos(th0), math.sin(th0)])
        self._box(
            img,
            _rect(tractor_c, th0, g.tractor_length_m, g.tractor_width_m),
            0.015,
            g.tractor_label_height_m,
            _TRACTOR_TOP,
        )
        for lab in ("white", "blue"):
            if lab not in cfg.hidden_labels:
                self._label(img, lab, labels[lab], g.label_radius_m)

        for disc in cfg.extra_discs:
            self._label(
                img, disc.color, np.array([disc.x_m, disc.y_m, disc.height_m]), disc.radius_m
            )
        if cfg.occluders:
            polys = [
                np.column_stack([np.asarray(p, float)[:, :2], np.full(len(p), 0.3)])
                for p in cfg.occluders
            ]
            self._fill_world(img, polys, _OCCLUDER)
        if cfg.occlusion_prob > 0 and rng.random() < cfg.occlusion_prob:
            target = labels[LABELS[int(rng.integers(0, 3))]]
            blob = _disc(target[0], target[1], 0.3, 2.5 * g.label_radius_m, 24)
            self._fill_world(img, [blob], _OCCLUDER)
        return self._sensor(img, rng)

    def _distractor(self, img: np.ndarray, avoid_xy: np.ndarray, rng: np.random.Generator) -> None:
        w, h = self.camera.intrinsics.size
        for _ in range(20):
            uv = rng.uniform([0, 0], [w - 1, h - 1])
            xy = self.camera.pixels_to_plane(uv[None], 0.0)[0]
            if np.isfinite(xy).all() and np.linalg.norm(xy - avoid_xy) > 0.45:
                break
        else:
            return
        color = LABELS[int(rng.integers(0, 3))]
        r = self.geometry.label_radius_m * float(rng.uniform(0.5, 1.8))
        self._label(img, color, np.array([xy[0], xy[1], 0.0]), r)

    def _sensor(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        cfg = self.config
        if cfg.blur_sigma_px > 0:
            img = np.asarray(cv2.GaussianBlur(img, (0, 0), cfg.blur_sigma_px))
        gain = cfg.gain
        if cfg.gain_jitter > 0:
            gain *= float(rng.uniform(1.0 - cfg.gain_jitter, 1.0 + cfg.gain_jitter))
        if gain != 1.0 or cfg.offset_dn != 0.0:
            img = img * np.float32(gain) + np.float32(cfg.offset_dn)
        if cfg.noise_std_dn > 0:
            img = img + rng.normal(0.0, cfg.noise_std_dn, img.shape).astype(np.float32)
        return np.asarray(np.clip(np.rint(img), 0, 255), dtype=np.uint8)


# -- chessboards ----------------------------------------------------------------------------------
def chessboard_object_points(pattern: tuple[int, int], square_m: float) -> np.ndarray:
    """Inner-corner coordinates (N, 3) in the board frame, in OpenCV's row-major order."""
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2).astype(np.float64) * square_m
    return np.column_stack([grid, np.zeros(len(grid))])


def render_chessboard(
    intrinsics: CameraIntrinsics,
    board_pose: CameraExtrinsics,
    pattern: tuple[int, int] = (9, 6),
    square_m: float = 0.03,
    noise_std_dn: float = 0.0,
    rng: np.random.Generator | None = None,
    supersample: int = 4,
) -> np.ndarray:
    """Grey uint8 image of a chessboard with ``pattern`` inner corners (cols, rows).

    ``board_pose`` maps board coordinates (corners at ``(i·s, j·s, 0)``) to the camera frame.
    A one-square white margin surrounds the black squares, as on a printed target.
    """
    cam = Camera(intrinsics, board_pose)
    cols, rows = pattern
    w, h = intrinsics.size
    img = np.full((h, w), 70.0, dtype=np.float32)
    s = square_m
    paper = np.array(
        [
            [-2 * s, -2 * s, 0],
            [(cols + 1) * s, -2 * s, 0],
            [(cols + 1) * s, (rows + 1) * s, 0],
            [-2 * s, (rows + 1) * s, 0],
        ]
    )
    fill_polygons(img, [cam.project(densify_polygon(paper, 24))], np.float32(225.0), supersample)
    # Squares one at a time on a finer grid: corner positions are what calibration measures,
    # and a 4× grid would quantize axis-aligned edges to a quarter pixel.
    for a in range(-1, cols):
        for b in range(-1, rows):
            if (a + b) % 2 == 0:
                sq = np.array(
                    [
                        [a * s, b * s, 0],
                        [(a + 1) * s, b * s, 0],
                        [(a + 1) * s, (b + 1) * s, 0],
                        [a * s, (b + 1) * s, 0],
                    ]
                )
                fill_polygons(
                    img, [cam.project(densify_polygon(sq, 4))], np.float32(25.0), 4 * supersample
                )
    if noise_std_dn > 0:
        rng = np.random.default_rng(0) if rng is None else rng
        img += rng.normal(0.0, noise_std_dn, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def random_board_poses(
    intrinsics: CameraIntrinsics,
    n: int,
    pattern: tuple[int, int] = (9, 6),
    square_m: float = 0.03,
    rng: np.random.Generator | None = None,
    max_tilt_deg: float = 35.0,
) -> list[CameraExtrinsics]:
    """``n`` varied board poses whose whole pattern (with margin) is inside the image.

    Tilted views spread over the field of view are what make the focal lengths and the
    distortion observable in :func:`cv2.calibrateCamera`.
    """
    rng = np.random.default_rng(1) if rng is None else rng
    cols, rows = pattern
    w, h = intrinsics.size
    centre = np.array([(cols - 1) * square_m / 2, (rows - 1) * square_m / 2, 0.0])
    margin = np.array([[-2, -2], [cols + 1, -2], [cols + 1, rows + 1], [-2, rows + 1]]) * square_m
    margin = np.column_stack([margin, np.zeros(4)])
    size_m = max(cols, rows) * square_m
    poses: list[CameraExtrinsics] = []
    for _ in range(200 * n):
        if len(poses) == n:
            break
        rx, ry = np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg, 2))
        rz = np.radians(rng.uniform(-20, 20))
        rot = cv2.Rodrigues(np.array([rx, ry, rz]))[0]
        dist = intrinsics.fx_px * size_m / (w * rng.uniform(0.4, 0.75))
        offs = rng.uniform(-0.45, 0.45, 2) * dist
        t = np.array([offs[0], offs[1], dist]) - rot @ centre
        pose = CameraExtrinsics.from_rt(rot, t)
        px = Camera(intrinsics, pose).project(margin)
        if (
            np.isfinite(px).all()
            and (px[:, 0] > 2).all()
            and (px[:, 0] < w - 3).all()
            and (px[:, 1] > 2).all()
            and (px[:, 1] < h - 3).all()
        ):
            poses.append(pose)
    if len(poses) < n:
        raise ConfigError("could not place the requested number of chessboard views")
    return poses

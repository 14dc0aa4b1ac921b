"""Pose accuracy against ground truth over a sweep of poses across the field of view.

    python benches/python/vision/bench_accuracy.py [--poses 300] [--seed 0]

Cameras: straight down at 1.5 m without distortion, and tilted (~22°) with strong barrel
distortion. Conditions: clean; noisy (σ = 3 DN noise, 0.8 px blur, ±15 % gain); noisy with 8
distractor discs; and "calibrated": noisy frames from the true camera, estimated with a camera
model recovered by the calibration pipeline itself (14 rendered chessboards for the
intrinsics, one chessboard on the floor for the pose), so calibration error is included.
Prints a Markdown table (position RMS/max in mm, heading RMS in degrees, non-OK frames).
"""

from __future__ import annotations

import argparse
import math

import _bootstrap  # noqa: F401
import numpy as np

from ttwr.vision import (
    Camera,
    CameraExtrinsics,
    CameraIntrinsics,
    EstimatorConfig,
    PoseEstimator,
    RenderConfig,
    SceneRenderer,
    VehicleGeometry,
    calibrate_floor,
    calibrate_intrinsics,
    floor_points_from_chessboard,
    label_positions,
    look_at,
    random_board_poses,
    render_chessboard,
)

DIST = (-0.25, 0.08, 0.001, -0.0005, -0.01)
NOISY = RenderConfig(noise_std_dn=3.0, blur_sigma_px=0.8, gain_jitter=0.15, seed=1)
CLUTTER = RenderConfig(
    noise_std_dn=3.0, blur_sigma_px=0.8, gain_jitter=0.15, n_distractors=8, seed=2
)


def cameras() -> dict[str, Camera]:
    """The two benchmark cameras."""
    return {
        "down, no distortion": Camera(CameraIntrinsics.from_fov(60.0), look_at((0, 0, 1.5))),
        "tilted 22°, distorted": Camera(
            CameraIntrinsics(640, 480, 560.0, 556.0, 323.0, 236.5, DIST),
            look_at((0.2, -0.6, 1.5), (0.0, 0.0, 0.0)),
        ),
    }


def sweep(cam: Camera, n: int, rng: np.random.Generator, margin_px: float = 12.0) -> np.ndarray:
    """``n`` random states whose three labels all project inside the image (with a margin)."""
    g = VehicleGeometry()
    w, h = cam.intrinsics.size
    out = []
    while len(out) < n:
        uv = rng.uniform([0, 0], [w, h])
        xy = cam.pixels_to_plane(uv[None], 0.0)[0]
        th1 = rng.uniform(-math.pi, math.pi)
        q = np.array([xy[0], xy[1], th1, th1 + rng.uniform(-1.2, 1.2)])
        px = cam.project(np.array(list(label_positions(q, g).values())))
        if (
            np.isfinite(px).all()
            and (px > margin_px).all()
            and (px[:, 0] < w - margin_px).all()
            and (px[:, 1] < h - margin_px).all()
        ):
            out.append(q)
    return np.array(out)


def calibrated_camera(true: Camera) -> Camera:
    """The camera as recovered by the calibration pipeline from rendered targets."""
    intr = true.intrinsics
    poses = random_board_poses(intr, 14, rng=np.random.default_rng(3))
    imgs = [
        render_chessboard(intr, p, noise_std_dn=2.0, rng=np.random.default_rng(i))
        for i, p in enumerate(poses)
    ]
    est_intr = calibrate_intrinsics(imgs, (9, 6), 0.03).intrinsics
    r = true.extrinsics.rotation
    t = r @ np.array([-0.2, -0.15, 0.0]) + np.asarray(true.extrinsics.tvec_m)
    board = render_chessboard(intr, CameraExtrinsics.from_rt(r, t), (9, 6), 0.05, noise_std_dn=2.0)
    px, world = floor_points_from_chessboard(board, (9, 6), 0.05, origin_m=(-0.2, -0.15))
    ext, _ = calibrate_floor(est_intr, px, world)
    return Camera(est_intr, ext)


def measure(true: Camera, model: Camera, render: RenderConfig, qs: np.ndarray) -> dict:
    """Errors of the estimator (camera ``model``) on frames rendered by ``true``."""
    r = SceneRenderer(true, config=render)
    est = PoseEstimator(model, EstimatorConfig(roi_tracking=False))
    pos, head, bad = [], [], 0
    for q in qs:
        res = est.estimate(r.render(q))
        if not res.ok:
            bad += 1
            continue
        e = res.pose.as_array() - q
        pos.append(math.hypot(e[0], e[1]))
        head.extend(np.abs((e[2:] + math.pi) % (2 * math.pi) - math.pi))
    pos_a, head_a = np.array(pos), np.degrees(np.array(head))
    return {
        "pos_rms_mm": 1e3 * math.sqrt(np.mean(pos_a**2)),
        "pos_max_mm": 1e3 * pos_a.max(),
        "head_rms_deg": math.sqrt(np.mean(head_a**2)),
        "head_max_deg": head_a.max(),
        "not_ok": bad,
        "n": len(qs),
    }


def main() -> None:
    """Run the sweep and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    print(
        "| camera | condition | poses | not OK | pos RMS [mm] | pos max [mm] | "
        "heading RMS [°] | heading max [°] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, cam in cameras().items():
        qs = sweep(cam, a.poses, np.random.default_rng(a.seed))
        for cond, model, rc in (
            ("clean", cam, RenderConfig()),
            ("noisy", cam, NOISY),
            ("noisy + 8 distractors", cam, CLUTTER),
            ("noisy, calibrated model", calibrated_camera(cam), NOISY),
        ):
            m = measure(cam, model, rc, qs)
            print(
                f"| {name} | {cond} | {m['n']} | {m['not_ok']} | {m['pos_rms_mm']:.3f} | "
                f"{m['pos_max_mm']:.3f} | {m['head_rms_deg']:.3f} | {m['head_max_deg']:.3f} |"
            )


if __name__ == "__main__":
    main()

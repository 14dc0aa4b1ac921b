"""Estimator throughput on one core at 640×480.

    python benches/python/vision/bench_fps.py [--frames 300] [--repeat 3]

Frames are pre-rendered along a slalom at 0.15 m/s, 30 frames/s (noisy: σ = 3 DN, 0.8 px
blur, tilted distorted camera), so only estimation is timed: ``PoseEstimator.estimate`` plus
the velocity filter. OpenCV is limited to one thread and the process is pinned to one CPU.
Reported: frames per second from the median and the 99th-percentile per-frame time, with ROI
tracking (the default) and with a full-frame search of every frame (downsampled by 2).
"""

from __future__ import annotations

import argparse
import os
import time

import _bootstrap  # noqa: F401
import cv2
import numpy as np

from ttwr.vision import (
    Camera,
    CameraIntrinsics,
    EstimatorConfig,
    PoseEstimator,
    RenderConfig,
    SceneRenderer,
    VelocityFilter,
    look_at,
    slalom_trajectory,
)


def main() -> None:
    """Render, then time the estimator."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    cv2.setNumThreads(1)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    cam = Camera(
        CameraIntrinsics(
            640, 480, 560.0, 556.0, 323.0, 236.5, (-0.25, 0.08, 0.001, -0.0005, -0.01)
        ),
        look_at((0.2, -0.6, 1.5), (0.0, 0.0, 0.0)),
    )
    r = SceneRenderer(cam, config=RenderConfig(noise_std_dn=3.0, blur_sigma_px=0.8, seed=4))
    # Forth and back along a slalom, so the vehicle stays in view for any number of frames.
    _, q, _ = slalom_trajectory(150)
    order = [k % 300 if k % 300 < 150 else 299 - k % 300 for k in range(a.frames)]
    frames = [r.render(q[k]) for k in order]
    t = np.arange(a.frames) / 30.0
    print(
        f"OpenCV {cv2.__version__}, threads={cv2.getNumThreads()}, {a.frames} frames "
        f"640x480, best of {a.repeat}"
    )
    print("| search | frames not OK | fps (median frame) | fps (p99 frame) | mean [ms] |")
    print("|---|---|---|---|---|")
    for name, roi in (("ROI tracking", True), ("full frame (1/2 res)", False)):
        best = None
        for _ in range(a.repeat):
            est = PoseEstimator(cam, EstimatorConfig(roi_tracking=roi))
            vf = VelocityFilter()
            dts, bad = [], 0
            for tk, img in zip(t, frames, strict=True):
                t0 = time.perf_counter()
                res = est.estimate(img, tk)
                vf.update(tk, res.pose.as_array() if res.ok else None)
                dts.append(time.perf_counter() - t0)
                bad += not res.ok
            d = np.array(dts)
            if best is None or np.median(d) < np.median(best[0]):
                best = (d, bad)
        d, bad = best
        print(
            f"| {name} | {bad} | {1 / np.median(d):.0f} | {1 / np.percentile(d, 99):.0f} | "
            f"{1e3 * d.mean():.2f} |"
        )


if __name__ == "__main__":
    main()

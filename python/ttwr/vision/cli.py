"""Command line: ``python -m ttwr.vision {calibrate,floor,estimate,synth,loop} ...``."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from .._atomic import finish, incomplete_path
from .calibration import (
    Calibration,
    CalibrationFlags,
    calibrate_floor,
    calibrate_intrinsics,
    floor_points_from_chessboard,
    load_calibration,
    parse_square_size_m,
    save_calibration,
)
from .camera import Camera, CameraIntrinsics, look_at
from .errors import VisionError
from .estimator import EstimatorConfig, PoseEstimator
from .geometry import VehicleGeometry
from .in_the_loop.live_options import DEFAULT_LIVE_ADDRESS
from .io import PoseCsvWriter, VideoSource, pose_row, save_poses_npz
from .overlay import draw_detections
from .velocity import VelocityFilter

__all__ = ["build_parser", "main"]


def _pattern(s: str) -> tuple[int, int]:
    try:
        c, r = (int(v) for v in s.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"pattern must look like 9x6, got {s!r}") from None
    if c < 2 or r < 2:
        raise argparse.ArgumentTypeError("pattern needs at least 2x2 inner corners")
    return c, r


def _pair(s: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in s.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y, got {s!r}") from None
    return a, b


def _square(s: str) -> float:
    try:
        return parse_square_size_m(s)
    except VisionError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _print_views(calib: Calibration) -> None:
    n_in = len(calib.used_views) + len(calib.skipped_views)
    print(f"used {len(calib.used_views)} of {n_in} views (reprojection RMS per view):")
    for v in calib.used_views:
        print(f"  {v.name}: {v.reprojection_rms_px:.3f} px")
    for s in calib.skipped_views:
        print(f"warning: skipped {s.name}: {s.reason}", file=sys.stderr)
    if calib.skipped_views:
        print(
            f"skipped {len(calib.skipped_views)} views: "
            + ", ".join(s.name for s in calib.skipped_views)
        )


def _cmd_calibrate(a: argparse.Namespace) -> int:
    flags = CalibrationFlags(a.fix_aspect_ratio, a.zero_tangent_dist, a.fix_k3, a.rational_model)
    calib = calibrate_intrinsics(
        a.images, a.pattern, a.square, a.min_views, strict=a.strict, flags=flags
    )
    save_calibration(a.out, calib)
    _print_views(calib)
    i = calib.intrinsics
    print(
        f"{i.width_px}x{i.height_px} px: fx={i.fx_px:.2f} fy={i.fy_px:.2f} cx={i.cx_px:.2f} "
        f"cy={i.cy_px:.2f} dist={[round(v, 5) for v in i.dist]} "
        f"rms={calib.reprojection_rms_px:.3f}px flags: {flags.describe()} -> {a.out}"
    )
    return 0


def _cmd_floor(a: argparse.Namespace) -> int:
    base = load_calibration(a.calib)
    if a.points:
        px, world = _read_points(a.points)
    else:
        if a.pattern is None or a.square is None:
            raise VisionError("--image needs --pattern and --square")
        px, world = floor_points_from_chessboard(
            a.image, a.pattern, a.square, a.origin, math.radians(a.yaw_deg)
        )
        print(
            f"first corner (at origin {a.origin}) found at pixel ({px[0, 0]:.1f}, {px[0, 1]:.1f})"
        )
    ext, rms = calibrate_floor(base.intrinsics, px, world)
    calib = replace(base, extrinsics=ext, floor_rms_m=rms)
    out = a.out or a.calib
    save_calibration(out, calib)
    c = calib.camera().extrinsics.centre_m
    print(
        f"camera centre ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}) m, floor residual "
        f"{rms * 1e3:.2f} mm RMS -> {out}"
    )
    return 0


def _read_points(path: str) -> tuple[np.ndarray, np.ndarray]:
    """CSV with header u,v,X,Y[,Z] (pixels, metres)."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        px = np.array([[float(r["u"]), float(r["v"])] for r in rows])
        cols = ["X", "Y", "Z"] if rows and "Z" in rows[0] else ["X", "Y"]
        world = np.array([[float(r[c]) for c in cols] for r in rows])
    except (OSError, KeyError, ValueError) as e:
        raise VisionError(f"{path}: expected a CSV with columns u,v,X,Y[,Z]: {e}") from None
    return px, world


def _geometry(a: argparse.Namespace) -> VehicleGeometry:
    return VehicleGeometry(
        d1_m=a.d1,
        d0_m=a.d0,
        label_offset_m=a.label_offset,
        label_radius_m=a.label_radius,
        trailer_label_height_m=a.trailer_label_height,
        tractor_label_height_m=a.tractor_label_height,
    )


def _cmd_estimate(a: argparse.Namespace) -> int:
    cam = load_calibration(a.calib).camera()
    est = PoseEstimator(cam, EstimatorConfig(geometry=_geometry(a), roi_tracking=not a.no_roi))
    vf = VelocityFilter()
    rows = []
    counts: dict[str, int] = {}
    logger = None
    if a.mcap:
        from .mcap_log import McapLogger

        logger = McapLogger(a.mcap)
    try:
        with VideoSource(a.video, fps=a.fps) as src, PoseCsvWriter(a.out) as out:
            for fr in src:
                if a.max_frames is not None and fr.index >= a.max_frames:
                    break
                if fr.image.shape[:2] != (cam.intrinsics.height_px, cam.intrinsics.width_px):
                    raise VisionError(
                        f"frame {fr.index} is {fr.image.shape[1]}x"
                        f"{fr.image.shape[0]}, calibration is "
                        f"{cam.intrinsics.width_px}x{cam.intrinsics.height_px}"
                    )
                res = est.estimate(fr.image, fr.t_s)
                q_est = res.pose.as_array() if res.ok and res.pose is not None else None
                vel = vf.update(fr.t_s, q_est)
                row = pose_row(fr.index, res, vel)
                out.write(row)
                rows.append(row)
                counts[row["status"]] = counts.get(row["status"], 0) + 1
                if logger is not None:
                    logger.log_pose(row)
                    logger.log_image(fr.t_s, draw_detections(fr.image, res))
    finally:
        if logger is not None:
            logger.close()
    unreadable = src.unreadable
    if a.npz:
        save_poses_npz(a.npz, rows)
    for index, reason in unreadable:
        print(
            f"{'warning' if a.skip_unreadable else 'error'}: frame {index}: {reason}",
            file=sys.stderr,
        )
    if not rows:
        print(f"error: no readable frame in {a.video}", file=sys.stderr)
        return 2
    print(
        f"{len(rows)} frames: "
        + ", ".join(f"{k}={v}" for k, v in sorted(counts.items()))
        + f" -> {a.out}"
        + (f"; {len(unreadable)} unreadable frames skipped" if unreadable else "")
    )
    return 1 if unreadable and not a.skip_unreadable else 0


def _cmd_synth(a: argparse.Namespace) -> int:
    from .render import RenderConfig, SceneRenderer
    from .trajectory import slalom_trajectory

    outdir = Path(a.outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    intr = CameraIntrinsics.from_fov(60.0, dist=(-0.15, 0.04, 0.0, 0.0, 0.0))
    cam = Camera(intr, look_at((0.0, -0.35, 1.5), (0.0, 0.0, 0.0)))
    save_calibration(outdir / "calib.json", Calibration(intr, cam.extrinsics, 0.0, 0.0))
    geom = VehicleGeometry()
    r = SceneRenderer(
        cam,
        geom,
        RenderConfig(
            noise_std_dn=a.noise, blur_sigma_px=a.blur, n_distractors=a.distractors, seed=a.seed
        ),
    )
    t, q, u = slalom_trajectory(a.frames, 1.0 / a.fps)
    truth = outdir / "truth.csv"
    truth_tmp = incomplete_path(truth)
    with open(truth_tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["frame", "t_s", "x_m", "y_m", "theta1_rad", "theta0_rad", "u1_mps", "u2_radps"])
        for k in range(a.frames):
            frame = outdir / f"frame_{k:05d}.png"
            frame_tmp = incomplete_path(frame)
            if not cv2.imwrite(str(frame_tmp), r.render(q[k])):
                raise VisionError(f"{frame}: could not write the frame")
            finish(frame_tmp, frame, ok=True)
            w.writerow(
                # float(): numpy 2 writes a numpy scalar's repr as `np.float64(0.0)`.
                [
                    k,
                    repr(float(t[k])),
                    *(repr(float(v)) for v in q[k]),
                    *(repr(float(v)) for v in u[k]),
                ]
            )
    finish(truth_tmp, truth, ok=True)
    print(f"{a.frames} frames -> {outdir}/frame_%05d.png, calib.json, truth.csv")
    return 0


def _cmd_loop(a: argparse.Namespace) -> int:
    from .in_the_loop import LiveOptions, LoopConfig, compare_feedback, default_stepper_factory
    from .render import RenderConfig

    # Checked first: a bad --live-* value is one line before anything runs.
    live = (
        None
        if a.live is None
        else LiveOptions(
            address=a.live,
            speed=a.live_speed,
            wait_for_client_s=a.live_wait,
            image_format=a.live_format,
        )
    )

    render = RenderConfig(
        noise_std_dn=a.noise, blur_sigma_px=a.blur, gain_jitter=a.gain_jitter, seed=a.seed
    )
    timing = dict(
        period_s=a.period_ms / 1e3, latency_s=a.latency_ms / 1e3, settle_s=a.settle, render=render
    )
    if a.duration is not None:
        cfg = LoopConfig.for_duration(a.duration, **timing)
    else:
        cfg = LoopConfig(frames=a.frames, **timing)
    cmp = compare_feedback(default_stepper_factory(a.scenario, a.controller), cfg, live=live)
    md = f"controller {a.controller}, scenario {a.scenario}\n\n" + cmp.markdown()
    print(md)
    if a.markdown:
        Path(a.markdown).write_text(md)
    if a.figure and not cmp.figure(a.figure):
        print("matplotlib not installed: no figure", file=sys.stderr)
    return 0


_SQUARE_HELP = "square size with a unit: 25mm, 2.5cm, 0.025m (a bare number is metres, < 1)"


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``python -m ttwr.vision``."""
    p = argparse.ArgumentParser(
        prog="python -m ttwr.vision", description="Camera pose estimation of the tractor-trailer."
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    # In this order: it is the order of `--help`.
    _add_calibrate_parser(sub)
    _add_floor_parser(sub)
    _add_estimate_parser(sub)
    _add_synth_parser(sub)
    _add_loop_parser(sub)
    return p


def _add_calibrate_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``calibrate``: the intrinsics from chessboard photos."""
    c = sub.add_parser("calibrate", help="intrinsics from chessboard photos")
    c.add_argument(
        "images", nargs="+", help="image files or quoted globs ('photos/*.jpg', '**' recurses)"
    )
    c.add_argument("--pattern", type=_pattern, required=True, help="inner corners, e.g. 9x6")
    c.add_argument("--square", type=_square, required=True, help=_SQUARE_HELP)
    c.add_argument("--out", required=True, help="calibration file (JSON) to write")
    c.add_argument("--min-views", type=int, default=5)
    c.add_argument(
        "--strict",
        action="store_true",
        help="fail on the first unreadable, wrong-size or board-less image instead of skipping it",
    )
    c.add_argument(
        "--fix-aspect-ratio",
        type=float,  # CalibrationFlags checks that it is a positive ratio
        nargs="?",
        const=1.0,
        metavar="FX/FY",
        help="hold fx/fy at this ratio (default 1: square pixels)",
    )
    c.add_argument("--zero-tangent-dist", action="store_true", help="p1 = p2 = 0")
    c.add_argument("--fix-k3", action="store_true", help="k3 = 0 (narrow lens or few views)")
    c.add_argument(
        "--rational-model",
        action="store_true",
        help="8 distortion coefficients k1 k2 p1 p2 k3 k4 k5 k6 (wide-angle lenses)",
    )
    c.set_defaults(func=_cmd_calibrate)


def _add_floor_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``floor``: the camera pose over the floor from known floor points."""
    f = sub.add_parser("floor", help="camera pose over the floor from known floor points")
    f.add_argument("--calib", required=True, help="calibration file with intrinsics")
    src = f.add_mutually_exclusive_group(required=True)
    src.add_argument("--image", help="image of a chessboard lying on the floor")
    src.add_argument("--points", help="CSV with columns u,v,X,Y[,Z]")
    f.add_argument("--pattern", type=_pattern)
    f.add_argument("--square", type=_square, help=_SQUARE_HELP)
    f.add_argument(
        "--origin", type=_pair, default=(0.0, 0.0), help="floor X,Y [m] of the first corner"
    )
    f.add_argument("--yaw-deg", type=float, default=0.0, help="board first axis direction")
    f.add_argument("--out", help="output file (default: overwrite --calib)")
    f.set_defaults(func=_cmd_floor)


def _add_estimate_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``estimate``: the poses from a video file or camera device."""
    e = sub.add_parser("estimate", help="poses from a video file or camera device")
    e.add_argument("video", help="video file, image pattern (frame_%%05d.png) or device index")
    e.add_argument("--calib", required=True)
    e.add_argument("--out", required=True, help="poses CSV")
    e.add_argument("--mcap", help="also write poses and annotated frames to this MCAP")
    e.add_argument("--npz", help="also write poses to this .npz")
    e.add_argument("--fps", type=float, default=30.0, help="frame rate if the source has none")
    e.add_argument("--max-frames", type=int)
    e.add_argument("--no-roi", action="store_true", help="search every frame in full")
    e.add_argument(
        "--skip-unreadable",
        action="store_true",
        help="exit 0 although some frames could not be read (they are still listed)",
    )
    g = VehicleGeometry()
    e.add_argument("--d1", type=float, default=g.d1_m, help="P1 to hitch [m]")
    e.add_argument("--d0", type=float, default=g.d0_m, help="hitch to P0 [m]")
    e.add_argument("--label-offset", type=float, default=g.label_offset_m, help="ℓ [m]")
    e.add_argument("--label-radius", type=float, default=g.label_radius_m)
    e.add_argument("--trailer-label-height", type=float, default=g.trailer_label_height_m)
    e.add_argument("--tractor-label-height", type=float, default=g.tractor_label_height_m)
    e.set_defaults(func=_cmd_estimate)


def _add_synth_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``synth``: a synthetic video with ground truth."""
    s = sub.add_parser("synth", help="render a synthetic video with ground truth")
    s.add_argument("outdir")
    s.add_argument("--frames", type=int, default=90)
    s.add_argument("--fps", type=float, default=30.0)
    s.add_argument("--noise", type=float, default=2.0, help="sensor noise [DN]")
    s.add_argument("--blur", type=float, default=0.6, help="optical blur sigma [px]")
    s.add_argument("--distractors", type=int, default=0)
    s.add_argument("--seed", type=int, default=0)
    s.set_defaults(func=_cmd_synth)


def _add_loop_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``loop``: vision in the loop against perfect state feedback, optionally served live."""
    lo = sub.add_parser("loop", help="vision in the loop vs perfect state feedback")
    lo.add_argument("--latency-ms", type=float, default=10.0)
    lo.add_argument("--period-ms", type=float, default=33.0)
    lo.add_argument("--frames", type=int, default=150)
    lo.add_argument("--duration", type=float, help="simulated time [s] (overrides --frames)")
    lo.add_argument("--settle", type=float, help="start of the steady-state window [s]")
    lo.add_argument("--scenario", default="paper-ideal", help="built-in name or TOML file")
    lo.add_argument(
        "--controller",
        default="fldc",
        help="fldc (default), rafldc-sat, rafldc, ... (RAFLDC sampled at 33 ms diverges)",
    )
    lo.add_argument("--noise", type=float, default=2.0, help="sensor noise [DN]")
    lo.add_argument("--blur", type=float, default=0.6, help="optical blur sigma [px]")
    lo.add_argument("--gain-jitter", type=float, default=0.0, help="per-frame gain jitter")
    lo.add_argument("--seed", type=int, default=0)
    lo.add_argument("--figure", help="PNG to write (needs matplotlib)")
    lo.add_argument("--markdown", help="write the table to this file")
    lo.add_argument(
        "--live",
        nargs="?",
        const=DEFAULT_LIVE_ADDRESS,
        metavar="HOST:PORT",
        help=f"serve the vision run to Foxglove while it runs (default {DEFAULT_LIVE_ADDRESS}; "
        "needs pip install '.[live]')",
    )
    lo.add_argument(
        "--live-speed",
        type=float,
        default=1.0,
        help="simulated s per wall-clock s with --live (1: real time, inf: unpaced)",
    )
    lo.add_argument(
        "--live-wait",
        type=float,
        default=10.0,
        metavar="S",
        help="with --live, wait up to S s for a Foxglove client before the vision run (0: no)",
    )
    lo.add_argument("--live-format", choices=("jpeg", "png"), default="jpeg")
    lo.set_defaults(func=_cmd_loop)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the process exit status (2 on invalid input)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (VisionError, ValueError, OSError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

"""Vision in the loop on a ``ttwr.Stepper`` scenario vs perfect state feedback.

    python benches/python/vision/bench_loop.py [--duration 50] [--settle 25] [--with-20ms] \
        [--latencies-ms 0 5 10] [--figure docs/figures/vision_loop.png] [--controller fldc]

Runs the scenario (default ``paper-ideal``) with the camera in the loop at 33 ms frames, for
latency 0, 5 and 10 ms (and, with ``--with-20ms``, 20 ms frames with 10 ms latency), on clean
frames and on noisy ones (σ = 3 DN noise, 0.8 px blur, ±15 %
gain per frame), each against the perfect-state-feedback run with the same sampling. Prints a
Markdown table of tracking errors (whole run and ``t >= settle``), the vision run's deviation
from the perfect-feedback run and the estimation errors, then the same short check with
``rafldc-sat`` (which diverges when sampled at 33 ms, with or without the camera).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import _bootstrap  # noqa: F401
import numpy as np

from ttwr.vision import RenderConfig
from ttwr.vision.in_the_loop import (
    LoopConfig,
    compare_feedback,
    comparison_figure,
    default_stepper_factory,
    run_loop,
)

CLEAN = RenderConfig()
NOISY = RenderConfig(noise_std_dn=3.0, blur_sigma_px=0.8, gain_jitter=0.15, seed=1)
COLS = (
    ("dropped", "dropped", "{:d}"),
    ("pos_rms_mm", "pos RMS [mm]", "{:.2f}"),
    ("pos_max_mm", "pos max [mm]", "{:.0f}"),
    ("ss_pos_rms_mm", "pos RMS ss [mm]", "{:.3f}"),
    ("ss_pos_max_mm", "pos max ss [mm]", "{:.3f}"),
    ("ss_th1_rms_deg", "θ1 RMS ss [°]", "{:.3f}"),
    ("ss_th1_max_deg", "θ1 max ss [°]", "{:.3f}"),
    ("ss_th0_rms_deg", "θ0 RMS ss [°]", "{:.3f}"),
    ("ss_th0_max_deg", "θ0 max ss [°]", "{:.3f}"),
    ("dev_pos_rms_mm", "dev. from perfect RMS [mm]", "{:.3f}"),
    ("dev_pos_max_mm", "dev. from perfect max [mm]", "{:.2f}"),
    ("est_pos_rms_mm", "est. pos RMS [mm]", "{:.3f}"),
    ("est_heading_rms_deg", "est. heading RMS [°]", "{:.3f}"),
)


def fmt(v, spec: str) -> str:
    if isinstance(v, float) and v != v:
        return "–"
    return spec.format(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenario", default="paper-ideal")
    ap.add_argument("--controller", default="fldc")
    ap.add_argument("--duration", type=float, default=50.0, help="simulated time [s]")
    ap.add_argument("--settle", type=float, default=25.0, help="steady-state window start [s]")
    ap.add_argument("--latencies-ms", type=int, nargs="+", default=[0, 5, 10])
    ap.add_argument(
        "--with-20ms", action="store_true", help="also noisy frames every 20 ms, 10 ms latency"
    )
    ap.add_argument("--figure", help="PNG of trajectories and errors")
    args = ap.parse_args()

    make = default_stepper_factory(args.scenario, args.controller)
    runs = []
    conds = [(cond, 33, lat) for cond in ("clean", "noisy") for lat in args.latencies_ms]
    conds += [("noisy", 20, 10)] if args.with_20ms else []
    t0 = time.perf_counter()
    for cond, period_ms, lat_ms in conds:
        cfg = LoopConfig.for_duration(
            args.duration,
            period_s=period_ms / 1e3,
            latency_s=lat_ms / 1e3,
            settle_s=args.settle,
            render=CLEAN if cond == "clean" else NOISY,
        )
        lab = f"vision, {cond}, {period_ms} ms frames, {lat_ms} ms latency"
        runs.append((lab, compare_feedback(make, cfg)))
    wall = time.perf_counter() - t0
    c = runs[0][1].camera
    centre = c.extrinsics.centre_m
    print(
        f"{args.controller} on {args.scenario}, {args.duration:g} s, ss = t >= "
        f"{args.settle:g} s; camera straight down from ({centre[0]:.2f}, {centre[1]:.2f}, "
        f"{centre[2]:.2f}) m, {c.intrinsics.width_px}x{c.intrinsics.height_px}, "
        f"f = {c.intrinsics.fx_px:.0f} px\n"
    )
    head = ["feedback", *(h for _, h, _ in COLS)]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    rows, seen = [], set()
    for lab, c in runs:
        if c.config.period_s not in seen:  # one baseline per sampling period
            seen.add(c.config.period_s)
            rows.append((f"perfect state, {c.config.period_s * 1e3:.0f} ms sampling", c.rows[0]))
        rows.append((lab, c.rows[1]))
    for lab, r in rows:
        cells = [fmt(r[k], spec) for k, _, spec in COLS]
        fail = (
            "" if r["failure"] == "-" else " (fails, " + ":".join(r["failure"].split(":")[:2]) + ")"
        )
        print(f"| {lab}{fail} | " + " | ".join(cells) + " |")
    print(f"\n{len(runs)} vision runs in {wall:.0f} s wall time")
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        comparison_figure(
            [c for _, c in runs],
            args.figure,
            labels=[lab for lab, _ in runs],
            title=f"{args.controller} on {args.scenario}: vision in the loop vs perfect feedback",
        )
        print(f"figure: {args.figure}")

    # Latency alone: the true state of the frame instant, used L later (no camera).
    print("\nperfect measurements with the same latency (run_loop mode 'delayed', 33 ms):")
    for lat_ms in args.latencies_ms:
        cfg = LoopConfig.for_duration(args.duration, latency_s=lat_ms / 1e3)
        tr = run_loop(make, cfg, "delayed", reference_fn=runs[0][1].reference_fn)
        a = tr.arrays()
        ref = np.array([runs[0][1].reference_fn(t) for t in a["t_s"]])
        ss = a["t_s"] >= args.settle
        e = np.linalg.norm(a["q_true"][:, :2] - ref[:, :2], axis=1)[ss] * 1e3
        res = f"pos RMS ss {np.sqrt(np.mean(e**2)):.3f} mm" if e.size else "-"
        print(f"- {lat_ms} ms: {len(tr.t_s)} frames, failure: {tr.failure or '-'}, {res}")

    # The same loop with rafldc-sat: sampled at 33 ms it diverges in ~0.1 s either way.
    cmp = compare_feedback(
        default_stepper_factory(args.scenario, "rafldc-sat"), LoopConfig(frames=30)
    )
    print("\nrafldc-sat, 33 ms, 10 ms latency, noisy (σ 2 DN) frames, 30 frames requested:")
    for r in cmp.rows:
        print(
            f"- {r['feedback']}: {r['frames']} frames, pos max {r['pos_max_mm']:.0f} mm, "
            f"failure: {r['failure']}"
        )


if __name__ == "__main__":
    main()

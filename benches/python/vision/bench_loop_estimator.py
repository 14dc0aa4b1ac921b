"""The rendered camera loop through the core's state estimator (docs/estimator.md, §9) against
perfect feedback, and against the Rust sensor-model loop with the renderer's measured noise.

    python benches/python/vision/bench_loop_estimator.py [--duration 50] \
        [--scenarios paper-ideal paper-case1] [--latencies-ms 0 10 33] [--controller robust]

For each scenario and latency: ``robust`` sampled at 33 ms, (a) on perfect feedback, (b) through
the rendered camera (640×480, the loop's default rendering) and the state estimator
(``LoopConfig(state_estimator=True)``), (c) through the simulator's camera model with the same
latency and the noise the pipeline measures (the ``[sensors.camera]`` defaults), exposing a frame
at every control instant as the rendered loop does (a pose that arrives between two control
instants waits for the next one in both). Prints RMS e_x and e_y over the last 10 s (the
reference frame's along-track and lateral errors) and the wall time of the rendered run.
"""

from __future__ import annotations

import argparse
import math
import time

import _bootstrap  # noqa: F401
import numpy as np

import ttwr
from ttwr.vision.in_the_loop import LoopConfig, compare_feedback, default_stepper_factory


def rms_last(trace: ttwr.vision.in_the_loop.LoopTrace, start_s: float) -> tuple[float, float]:
    """RMS (e_x, e_y) [m] of a trace's control instants from ``start_s`` on."""
    a = trace.arrays()
    t, q, r = a["t_s"], a["q_true"], a["q_ref"]
    keep = (t >= start_s - 1e-9) & np.isfinite(r).all(axis=1)
    dx, dy = q[keep, 0] - r[keep, 0], q[keep, 1] - r[keep, 1]
    s, c = np.sin(r[keep, 2]), np.cos(r[keep, 2])
    ex, ey = c * dx + s * dy, -s * dx + c * dy
    if not keep.any():
        return math.nan, math.nan
    return float(np.sqrt(np.mean(ex**2))), float(np.sqrt(np.mean(ey**2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--duration", type=float, default=50.0)
    ap.add_argument("--scenarios", nargs="+", default=["paper-ideal", "paper-case1"])
    ap.add_argument("--latencies-ms", type=float, nargs="+", default=[0.0, 10.0, 33.0])
    ap.add_argument("--controller", default="robust")
    a = ap.parse_args()
    start = a.duration - 10.0
    print(
        "| scenario | latency | perfect e_x / e_y [mm] | rendered + estimator e_x / e_y [mm] "
        "| sensor model e_x / e_y [mm] | rendered − model e_y [mm] | rendered run [s] | failure |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in a.scenarios:
        for lat_ms in a.latencies_ms:
            lat = lat_ms / 1000.0
            base = ttwr.Scenario.builtin(name).replace(duration_s=a.duration)
            cfg = LoopConfig.for_duration(a.duration, latency_s=lat, state_estimator=True)
            began = time.perf_counter()
            cmp = compare_feedback(default_stepper_factory(base, a.controller), cfg)
            wall = time.perf_counter() - began
            p = rms_last(cmp.perfect, start)
            v = rms_last(cmp.vision, start)
            # The model's camera exposes at the control instants, as the rendered loop's does.
            camera = {"latency_s": lat, "rate_hz": 1.0 / cfg.period_s}
            model = ttwr.simulate(
                base.replace(sensors={"camera": camera}), controller=a.controller, mode="sampled"
            )
            w = model.window(f"{start:g}-{a.duration:g}") or model.window("40-50")
            m = (math.nan, math.nan) if w is None else (float(w["rms_ex"]), float(w["rms_ey"]))
            failure = cmp.vision.failure or cmp.perfect.failure or model.failure or "–"
            print(
                f"| {name} | {lat_ms:g} ms | {1e3 * p[0]:.2f} / {1e3 * p[1]:.2f} "
                f"| {1e3 * v[0]:.2f} / {1e3 * v[1]:.2f} | {1e3 * m[0]:.2f} / {1e3 * m[1]:.2f} "
                f"| {1e3 * (v[1] - m[1]):+.2f} | {wall:.1f} | {failure} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

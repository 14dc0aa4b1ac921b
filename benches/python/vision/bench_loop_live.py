"""Cost of serving the camera loop live: one rendered vision run, with or without ``live=``.

    python benches/python/vision/bench_loop_live.py [--frames 60] [--live]

Runs ``paper-ideal`` with FLDC through the rendered camera (640×480, the camera placed as
``compare_feedback`` would place it over the start) for ``--frames`` frames. With ``--live``
the run is served on a free port, unpaced (``speed = inf``), no client connected: what the
live view costs a run nobody watches (the frames are then not even JPEG-encoded). Time the
whole process from outside, the two variants paired, e.g. with ``/usr/bin/time`` or
``hyperfine 'python … --live' 'python …'``.
"""

from __future__ import annotations

import argparse
import math

import _bootstrap  # noqa: F401
import numpy as np

from ttwr.vision.in_the_loop import (
    LiveOptions,
    LoopConfig,
    auto_camera,
    default_stepper_factory,
    run_loop,
)


def main() -> None:
    """Run once and print the frames, the dropped frames and the final position error."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--live", action="store_true", help="serve it (no client, unpaced)")
    a = ap.parse_args()
    make = default_stepper_factory("paper-ideal", "fldc")
    cam = auto_camera(np.array([[-0.5, -1.0], [0.8, 0.5]]))
    live = LiveOptions(address="127.0.0.1:0", speed=math.inf, announce=False) if a.live else None
    trace = run_loop(make, LoopConfig(frames=a.frames), "vision", camera=cam, live=live)
    q, r = trace.q_true[-1], trace.q_ref[-1]
    err_mm = float(np.hypot(*(q[:2] - r[:2]))) * 1e3 if r is not None else math.nan
    print(f"{len(trace.frame_t_s)} frames, {trace.dropped_frames} dropped, |e| {err_mm:.2f} mm")


if __name__ == "__main__":
    main()

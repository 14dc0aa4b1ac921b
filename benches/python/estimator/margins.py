"""Margins of `robust` through the camera (docs/margin.md, "Through the camera"): the largest
camera latency and the largest probability of a lost frame with which `robust` still tracks
paper-case1 (survives the 50 s and RMS e_y over 40-50 s < 10 mm), continuous and sampled, camera
only (the default noise of 0.05 mm and 0.9 mrad, 30 Hz).

    python benches/python/estimator/margins.py [--scenario paper-case1] [--markdown]

Latencies are tried on a grid (no drops); drop probabilities on a grid at the latencies given by
--drop-latencies. A value "tracks" when its run does; the margin is the largest value of the
grid below which every value tracks, and values that track again above the first failure are
listed (tracking near the limit is chaotic in the latency).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import ttwr

TRACKING_M = 0.010
LATENCIES_S = (0.0, 0.005, 0.010, 0.015, 0.020, 0.033, 0.050, 0.066, 0.100, 0.150)
DROPS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)


def tracks(res: Any) -> tuple[bool, float]:
    """Whether a run tracks, and its RMS e_y over 40-50 s (NaN if it did not reach it)."""
    w = res.window("40-50")
    ey = float("nan") if w is None else float(w["rms_ey"])
    return bool(res.survived and w is not None and w["complete"] and ey < TRACKING_M), ey


def margin(values: tuple[float, ...], ok: list[bool]) -> tuple[float | None, list[float]]:
    """The largest grid value below which every value passes, and the passing values above the
    first failure."""
    best: float | None = None
    for v, good in zip(values, ok, strict=True):
        if not good:
            break
        best = v
    first_bad = next((i for i, good in enumerate(ok) if not good), len(ok))
    again = [v for v, good in zip(values[first_bad:], ok[first_bad:], strict=True) if good]
    return best, again


def main() -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--scenario", default="paper-case1")
    p.add_argument("--drop-latencies", type=float, nargs="+", default=[0.0, 0.033])
    a = p.parse_args()
    base = ttwr.Scenario.builtin(a.scenario)
    started = time.perf_counter()
    lines = [
        "| mode | varied | fixed | margin | tracks again above it "
        "| RMS e_y 40-50 per grid value [mm] |",
        "|---|---|---|---|---|---|",
    ]
    for mode in ("continuous", "sampled"):
        runs = [
            (base.replace(sensors={"camera": {"latency_s": lat}}), "robust", mode)
            for lat in LATENCIES_S
        ]
        results = ttwr.simulate_many(runs)
        judged = [tracks(r) for r in results]
        best, again = margin(LATENCIES_S, [j[0] for j in judged])
        cells = ", ".join(
            f"{1000 * lat:g} ms: {1000 * ey:.1f}"
            for lat, (_, ey) in zip(LATENCIES_S, judged, strict=True)
        )
        shown = "none" if best is None else f"{1000 * best:g} ms"
        above = ", ".join(f"{1000 * v:g} ms" for v in again) or "–"
        lines.append(f"| {mode} | latency | no drops | {shown} | {above} | {cells} |")
        for lat in a.drop_latencies:
            runs = [
                (
                    base.replace(sensors={"camera": {"latency_s": lat, "drop_probability": d}}),
                    "robust",
                    mode,
                )
                for d in DROPS
            ]
            judged = [tracks(r) for r in ttwr.simulate_many(runs)]
            best, again = margin(DROPS, [j[0] for j in judged])
            cells = ", ".join(
                f"{d:g}: {1000 * ey:.1f}" for d, (_, ey) in zip(DROPS, judged, strict=True)
            )
            shown = "none" if best is None else f"{best:g}"
            above = ", ".join(f"{v:g}" for v in again) or "–"
            fixed = f"latency {1000 * lat:g} ms"
            lines.append(f"| {mode} | drop probability | {fixed} | {shown} | {above} | {cells} |")
    print("\n".join(lines))
    print(f"\n{a.scenario}; {time.perf_counter() - started:.1f} s wall time")
    return 0


if __name__ == "__main__":
    sys.exit(main())

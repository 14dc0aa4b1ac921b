"""The ``robust`` controller through the camera (issue #15) vs perfect state feedback.

    python benches/python/vision/bench_loop_robust.py [--duration 50] \
        [--scenarios paper-ideal paper-case1] [--latencies-ms 0 10 33] [--predict] \
        [--encoders] [--no-diagnosis] [--figure docs/figures/vision_loop_robust.png]

``--encoders`` runs the camera loops with the robot's wheel encoders
(``LoopConfig(encoders=True)``: the velocity of the control instant, the camera's pose carried
over the latency by odometry); without it the camera loop differentiates the pose (the
``VelocityFilter``), which ``robust`` does not tolerate (below).

For every scenario and latency L: the perfect-state-feedback loop (``run_loop`` mode
``perfect``: the true state at the same control instants t_k + L, 33 ms sampling), the true
state of the frame instant used L later (mode ``delayed``: latency alone, no camera) and the
camera loop (mode ``vision``: rendered 640×480 frames, pose estimator, velocity filter), each
50 s. ``--predict`` adds the delayed and camera loops with ``LoopConfig(predict_latency=True)``
(the Smith-predictor-style compensation of ``ttwr.vision.in_the_loop.LatencyPredictor``).

Prints a Markdown table: survival, when the state first left the tracking law's region
(|e_θ1| or |ψ| > 1.2 rad, where ``robust``'s supervisor switches to recovery; from the true
state), dropped frames, RMS e_y over 40–50 s (lateral error in the reference frame, true state
at the control instants) and its difference to the perfect-feedback run of the same timing.
Then a render-free diagnosis (the true pose L late, three velocity sources) that separates the
camera's pose from its velocity.

Measured (``--predict --figure docs/figures/vision_loop_robust.png``, 2-core VM, 590 s): the
camera loop loses the path at every latency on both scenarios, 0.3–2.1 s after the start (before
the disturbance), then leaves the camera's view (frames dropped from then on). Not the latency
alone and not the pose: the true pose with the true velocity of the control instant (wheel
encoders) tracks within 1.1–3.6 mm (paper-ideal) and 1.8–7.2 mm (paper-case1) of perfect
feedback at 10–33 ms, while the true pose with the VelocityFilter's velocities is lost at 0 ms
already, and a true velocity 10 ms old costs 240 mm. ``robust`` (disturbance observer on the
measured change of ν, 33 ms velocity loop) does not tolerate lagging velocities. The latency
predictor makes the true-state-L-late loop exact on paper-ideal (10 and 33 ms) and good on
paper-case1 at 10 ms (11.9 vs 7.0 mm), not at 33 ms, and cannot repair the camera's velocities.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import _bootstrap  # noqa: F401
import numpy as np

import ttwr
from ttwr.vision.in_the_loop import (
    LoopConfig,
    LoopTrace,
    compare_feedback,
    default_stepper_factory,
    run_loop,
    scenario_reference_fn,
)
from ttwr.vision.velocity import VelocityFilter

#: The supervisor's entry thresholds (docs/robust.md §5).
RECOVERY_RAD = 1.2


def lateral_errors(t: np.ndarray, q: np.ndarray, ref: Callable[[float], np.ndarray]) -> np.ndarray:
    """e_y, e_θ1 and ψ (n, 3) of the true states ``q`` at times ``t`` against ``ref``."""
    out = np.full((len(t), 3), np.nan)
    for i, (tk, qk) in enumerate(zip(t, q, strict=True)):
        r = ref(float(tk))
        dx, dy = qk[0] - r[0], qk[1] - r[1]
        out[i, 0] = -math.sin(r[2]) * dx + math.cos(r[2]) * dy
        out[i, 1] = math.remainder(qk[2] - r[2], 2 * math.pi)
        out[i, 2] = math.remainder(qk[3] - qk[2], 2 * math.pi)
    return out


def summarise(
    tr: LoopTrace, ref: Callable[[float], np.ndarray], frames: int, window=(40.0, 50.0)
) -> dict[str, Any]:
    """Survival, first exit from the tracking region, RMS e_y over ``window`` [m]."""
    a = tr.arrays()
    t = a["t_s"]
    e = lateral_errors(t, a["q_true"], ref)
    out_of_region = (np.abs(e[:, 1]) > RECOVERY_RAD) | (np.abs(e[:, 2]) > RECOVERY_RAD)
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    dropped_t = [
        tf for tf, qe in zip(tr.frame_t_s, tr.frame_q_est, strict=False) if qe is None
    ] or [math.nan]
    return {
        "survived": tr.failure is None and len(tr.frame_t_s) == frames,
        "failure": tr.failure,
        "t_end": float(t[-1]) if len(t) else 0.0,
        "t_lost": float(t[out_of_region][0]) if out_of_region.any() else math.nan,
        "dropped": tr.dropped_frames,
        "first_dropped": float(dropped_t[0]) if tr.mode == "vision" else math.nan,
        "rms_ey": float(np.sqrt(np.mean(e[w, 0] ** 2))) if w.any() else math.nan,
        "t": t,
        "ey": e[:, 0],
        "q": a["q_true"],
    }


def diagnose(scenario: str, latency_ms: int, velocity: str, duration_s: float) -> dict[str, Any]:
    """Render-free loop: the true pose of the frame instant, ``latency_ms`` late, with the
    velocity ``velocity``: ``frame`` (true, of the frame instant), ``now`` (true, of the
    control instant: wheel encoders) or ``filter`` (the camera loop's VelocityFilter run on
    the true poses, no noise)."""
    st = ttwr.Stepper(scenario, controller="robust")
    ref = scenario_reference_fn(st)
    assert ref is not None
    vf = VelocityFilter()
    period, lat = 0.033, latency_ms / 1e3
    ts, qs, failure = [], [], None
    for _ in range(int(round(duration_s / period))):
        tf, q, u = st.t, np.array(st.q), np.array(st.u)
        v = vf.update(tf, q)
        if lat > 0:
            st.advance(lat)
        if velocity == "now":
            u = np.array(st.u)
        elif velocity == "filter":
            u = v.u if v.valid else np.zeros(2)
        out = st.control(q.tolist(), u.tolist())
        if out.failure or st.failure:
            failure = out.failure or st.failure
            break
        if period - lat > 1e-9:
            st.advance(period - lat)
        ts.append(st.t)
        qs.append(np.array(st.q))
    t = np.array(ts)
    e = lateral_errors(t, np.array(qs).reshape(-1, 4), ref)
    w = t >= 40.0
    lost = (np.abs(e[:, 1]) > RECOVERY_RAD) | (np.abs(e[:, 2]) > RECOVERY_RAD)
    return {
        "failure": failure,
        "rms_ey": float(np.sqrt(np.mean(e[w, 0] ** 2))) if w.any() else math.nan,
        "t_lost": float(t[lost][0]) if lost.any() else math.nan,
    }


def mm(v: float) -> str:
    if not math.isfinite(v):
        return "–"
    return f"{v * 1e3:.2f}" if abs(v) < 1 else f"{v:.3g} m (lost)"


def sec(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenarios", nargs="+", default=["paper-ideal", "paper-case1"])
    ap.add_argument("--controller", default="robust")
    ap.add_argument("--duration", type=float, default=50.0, help="simulated time [s]")
    ap.add_argument("--latencies-ms", type=int, nargs="+", default=[0, 10, 33])
    ap.add_argument("--predict", action="store_true", help="also with predict_latency=True")
    ap.add_argument(
        "--encoders",
        action="store_true",
        help="LoopConfig(encoders=True): encoder velocity at the control instant, odometry "
        "over the latency",
    )
    ap.add_argument("--no-diagnosis", action="store_true")
    ap.add_argument("--figure", help="PNG of lateral errors and paths")
    args = ap.parse_args()

    t_all = time.perf_counter()
    rows: list[dict[str, Any]] = []
    for sc in args.scenarios:
        make = default_stepper_factory(sc, args.controller)
        ref = scenario_reference_fn(make())
        assert ref is not None
        for lat in args.latencies_ms:
            for pred in (False, True) if args.predict else (False,):
                cfg = LoopConfig.for_duration(
                    args.duration,
                    latency_s=lat / 1e3,
                    settle_s=40.0,
                    predict_latency=pred,
                    encoders=args.encoders,
                )
                t0 = time.perf_counter()
                cmp = compare_feedback(make, cfg)
                delayed = run_loop(make, cfg, "delayed", reference_fn=ref)
                wall = time.perf_counter() - t0
                base = summarise(cmp.perfect, ref, cfg.frames)
                runs = [("delayed true state", delayed), ("camera", cmp.vision)]
                if not pred:
                    runs.insert(0, ("perfect state", cmp.perfect))
                for fb, tr in runs:
                    s = summarise(tr, ref, cfg.frames)
                    rows.append(
                        {
                            "scenario": sc,
                            "latency_ms": lat,
                            "predict": pred,
                            "feedback": fb,
                            "base_rms": base["rms_ey"],
                            "wall": wall,
                            **s,
                        }
                    )
                print(f"  {sc}, {lat} ms, predict={pred}: {wall:.0f} s", flush=True)
    wall_all = time.perf_counter() - t_all

    print(
        f"\n{args.controller}, 33 ms frames, {args.duration:g} s; RMS e_y over 40–50 s at the "
        "control instants (true state); Δ = vision/delayed minus perfect feedback of the same "
        "timing\n"
    )
    head = [
        "scenario",
        "latency [ms]",
        "feedback",
        "predictor",
        "survived 50 s",
        "first left the tracking region at [s]",
        "dropped frames (first at [s])",
        "RMS e_y 40–50 [mm]",
        "Δ to perfect [mm]",
        "within 5 mm",
    ]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        d = r["rms_ey"] - r["base_rms"]
        ok = r["survived"] and math.isfinite(d) and abs(d) <= 5e-3
        fail = "yes" if r["survived"] else f"**no** ({(r['failure'] or '')[:60]})"
        drop = "–"
        if r["feedback"] == "camera":
            drop = f"{r['dropped']}" + (
                f" ({sec(r['first_dropped'])})" if math.isfinite(r["first_dropped"]) else ""
            )
        cells = [
            r["scenario"],
            str(r["latency_ms"]),
            r["feedback"],
            "on" if r["predict"] else "off",
            fail,
            sec(r["t_lost"]),
            drop,
            mm(r["rms_ey"]),
            "–" if r["feedback"] == "perfect state" else mm(d) if math.isfinite(d) else "–",
            "–" if r["feedback"] == "perfect state" else ("yes" if ok else "**no**"),
        ]
        print("| " + " | ".join(cells) + " |")
    print(f"\n{len(rows)} rows in {wall_all:.0f} s wall time")

    if not args.no_diagnosis:
        print(
            "\nrender-free diagnosis: the true pose of the frame instant, L late, with three "
            "velocity sources (RMS e_y 40–50 [mm] / left the tracking region at [s]):\n"
        )
        print(
            "| scenario | latency [ms] | true u of the frame | true u now (encoders) | "
            "VelocityFilter on the true pose |"
        )
        print("|---|---|---|---|---|")
        for sc in args.scenarios:
            for lat in args.latencies_ms:
                cells = []
                for vel in ("frame", "now", "filter"):
                    d = diagnose(sc, lat, vel, args.duration)
                    cells.append(
                        f"{mm(d['rms_ey'])} / {sec(d['t_lost'])}"
                        + (f" (fails: {d['failure'][:40]})" if d["failure"] else "")
                    )
                print(f"| {sc} | {lat} | " + " | ".join(cells) + " |")

    if args.figure:
        figure(rows, args, args.figure)
        print(f"\nfigure: {args.figure}")


def figure(rows: list[dict[str, Any]], args: argparse.Namespace, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scs = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, ax = plt.subplots(len(scs), 3, figsize=(18, 4.8 * len(scs)), squeeze=False)
    palette = ("tab:blue", "tab:orange", "tab:red", "tab:purple", "tab:brown")
    colors = dict(zip(args.latencies_ms, palette, strict=False))
    for i, sc in enumerate(scs):
        ref = scenario_reference_fn(default_stepper_factory(sc, args.controller)())
        assert ref is not None
        rq = np.array([ref(float(t)) for t in np.arange(0.0, args.duration, 0.05)])
        done_perfect = False
        for r in (r for r in rows if r["scenario"] == sc):
            lat = r["latency_ms"]
            if r["feedback"] == "perfect state":
                if done_perfect:
                    continue
                done_perfect = True
                style: dict[str, Any] = {"color": "k", "lw": 1.6, "alpha": 0.6}
                lab = f"perfect state (L = {lat} ms)"
            elif r["feedback"] == "camera":
                style = {"color": colors.get(lat), "lw": 0.9, "ls": "--" if r["predict"] else "-"}
                lab = f"camera, L = {lat} ms" + (", predictor" if r["predict"] else "")
            elif r["predict"]:
                style = {"color": colors.get(lat), "lw": 1.2, "ls": ":"}
                lab = f"true state L late, predictor, L = {lat} ms"
            else:
                continue
            ey = np.maximum(np.abs(r["ey"]) * 1e3, 1e-3)
            ax[i, 0].semilogy(r["t"], ey, label=lab, **style)
            early = r["t"] <= 5.0
            ax[i, 1].semilogy(r["t"][early], ey[early], label=lab, **style)
            ax[i, 2].plot(r["q"][:, 0], r["q"][:, 1], label=lab, **style)
        ax[i, 2].plot(rq[:, 0], rq[:, 1], "k--", lw=0.8, label="reference")
        lo, hi = rq[:, :2].min(axis=0) - 0.6, rq[:, :2].max(axis=0) + 0.6
        ax[i, 2].set_xlim(lo[0], hi[0])
        ax[i, 2].set_ylim(lo[1], hi[1])
        ax[i, 2].set_aspect("equal")
        ax[i, 0].set_title(f"{args.controller} on {sc}: |e_y| (true state)")
        ax[i, 1].set_title(f"{sc}: the first 5 s")
        ax[i, 2].set_title(f"{sc}: P1 paths near the reference")
        for a in ax[i, :2]:
            a.set_xlabel("t [s]")
            a.set_ylabel("|e_y| [mm]")
            a.set_ylim(1e-2, 1e5)
            a.grid(True, which="both", alpha=0.3)
        ax[i, 2].set_xlabel("x [m]")
        ax[i, 2].set_ylabel("y [m]")
        ax[i, 0].legend(fontsize=6, loc="lower right", ncol=2)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()

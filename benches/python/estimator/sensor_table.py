"""The estimator's goal table (docs/estimator.md, §8): `robust` through the sensor models
against the same controller on perfect feedback, for the paper's six scenarios, both modes and
several camera latencies; RMS e_x and e_y over 40-50 s from each run's summary.

    python benches/python/estimator/sensor_table.py [--ttwr-sim target/release/ttwr-sim]
        [--latencies 0 0.010 0.033 0.066] [--encoders] [--modes continuous sampled]
        [--json out.json]

Each scenario is written out by `ttwr-sim show`, given a `[sensors.camera]` table (the
defaults: 30 Hz, 0.5 mm, 2 mrad) with the latency and, with --encoders, a
`[sensors.encoders]` table (1024 counts per revolution), and run by `ttwr-sim run`.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import subprocess
import sys
import tempfile
from pathlib import Path

SCENARIOS = (
    "paper-ideal",
    "paper-case1",
    "paper-case2",
    "paper-case3",
    "paper-case3-offaxle-only",
    "paper-case1-accel",
)
# The bound on the difference to perfect feedback [mm]: 5 on ideal/case1/accel, 10 on
# case2/case3/offaxle-only (camera only); 2 everywhere with encoders.
# Extra [sensors.camera] lines for every run (--camera), e.g. the noise.
CAMERA_EXTRA = ""
CAMERA_BOUND_MM = {"paper-case2": 10.0, "paper-case3": 10.0, "paper-case3-offaxle-only": 10.0}


def run_one(args: tuple[str, str, str, float | None, bool, str, int, str]) -> dict[str, object]:
    """One run: (ttwr-sim, scenario, mode, latency or None for perfect feedback, encoders, folder,
    seed)."""
    binary, scenario, mode, latency, encoders, folder, seed, estimator = args
    text = subprocess.run(
        [binary, "show", scenario], check=True, capture_output=True, text=True
    ).stdout
    tag = (
        "perfect"
        if latency is None
        else f"lat{round(latency * 1000)}{'-enc' if encoders else ''}-s{seed}"
    )
    name = f"{scenario}-{tag}"
    text = text.replace(f'name = "{scenario}"', f'name = "{name}"', 1)
    if latency is not None:
        text += f"\n[sensors.camera]\nlatency_s = {latency!r}\nseed = {seed}\n" + CAMERA_EXTRA
        if encoders:
            text += "\n[sensors.encoders]\ncounts_per_rev = 1024\n"
        if estimator:
            text += "\n[sensors.estimator]\n" + estimator.replace(";", "\n") + "\n"
    # One folder per run: ttwr-sim lets one run at a time write into a folder.
    own = Path(folder) / f"{name}__{mode}"
    own.mkdir()
    path = own / "scenario.toml"
    path.write_text(text)
    log = own / "run.mcap"
    summary = own / "summary.json"
    subprocess.run(
        [
            binary,
            "run",
            str(path),
            "--controller",
            "robust",
            "--mode",
            mode,
            "--out",
            str(log),
            "--compression",
            "none",
            "--summary",
            str(summary),
        ],
        check=False,
        capture_output=True,
        text=True,
    )  # a run that fails exits 1 and still writes its summary
    s = json.loads(summary.read_text())
    log.unlink(missing_ok=True)
    w = s["windows"].get("40-50") or {}
    return {
        "scenario": scenario,
        "mode": mode,
        "latency_s": latency,
        "encoders": encoders,
        "seed": seed,
        "survived": s["survived"],
        "failure": s["failure"],
        "rms_ex_mm": 1000 * w.get("rms_ex", float("nan")),
        "rms_ey_mm": 1000 * w.get("rms_ey", float("nan")),
        "estimator": s.get("estimator"),
    }


def main() -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--ttwr-sim", default="target/release/ttwr-sim")
    p.add_argument("--latencies", type=float, nargs="+", default=[0.0, 0.010, 0.033, 0.066])
    p.add_argument("--modes", nargs="+", default=["continuous", "sampled"])
    p.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    p.add_argument("--encoders", action="store_true")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--estimator", default="", help="[sensors.estimator] lines, ';'-separated")
    p.add_argument("--camera", default="", help="extra [sensors.camera] lines, ';'-separated")
    p.add_argument("--json")
    a = p.parse_args()
    global CAMERA_EXTRA
    CAMERA_EXTRA = a.camera.replace(";", "\n") + "\n" if a.camera else ""
    with tempfile.TemporaryDirectory() as folder:
        jobs = [
            (a.ttwr_sim, s, m, None, False, folder, a.seed, "")
            for s in a.scenarios
            for m in a.modes
        ]
        jobs += [
            (a.ttwr_sim, s, m, lat, a.encoders, folder, a.seed, a.estimator)
            for s in a.scenarios
            for m in a.modes
            for lat in a.latencies
        ]
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
            rows = list(pool.map(run_one, jobs))
    perfect = {(r["scenario"], r["mode"]): r for r in rows if r["latency_s"] is None}
    bound = (lambda s: 2.0) if a.encoders else (lambda s: CAMERA_BOUND_MM.get(s, 5.0))
    print(
        "| scenario | mode | perfect e_x / e_y [mm] | "
        + " | ".join(f"{round(lat * 1000)} ms e_x / e_y [mm]" for lat in a.latencies)
        + " | bound [mm] | met |"
    )
    print("|---|---|---|" + "---|" * len(a.latencies) + "---|---|")
    met_all = True
    for s in a.scenarios:
        for m in a.modes:
            base = perfect[(s, m)]
            cells, met = [], base["survived"]
            for lat in a.latencies:
                r = next(
                    x
                    for x in rows
                    if x["scenario"] == s and x["mode"] == m and x["latency_s"] == lat
                )
                if not r["survived"]:
                    cells.append(f"fails ({r['failure']})")
                    met = False
                    continue
                dx, dy = r["rms_ex_mm"] - base["rms_ex_mm"], r["rms_ey_mm"] - base["rms_ey_mm"]
                met = met and max(dx, dy) <= bound(s)
                cells.append(f"{r['rms_ex_mm']:.2f} / {r['rms_ey_mm']:.2f}")
            met_all = met_all and met
            print(
                f"| {s} | {m} | {base['rms_ex_mm']:.2f} / {base['rms_ey_mm']:.2f} | "
                + " | ".join(cells)
                + f" | {bound(s):g} | {'yes' if met else 'no'} |"
            )
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return 0 if met_all else 1


if __name__ == "__main__":
    sys.exit(main())

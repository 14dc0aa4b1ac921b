"""A sweep's memory at scale (issue 30: "A spec of 10⁹ runs is refused in ≤ 2 s with ≤ 200 MiB
RSS; a 10⁶-run sweep that is allowed keeps the client's RSS ≤ 1 GiB").

    python benches/python/sweep/scale.py [--runs 1000000 100000 10000] [--duration-s 0.02]
        [--out out/scale]

1. Refusal: ``python -m ttwr sweep`` of a spec of 8·10⁹ runs, in a child process: its wall
   time, peak RSS and exit status.
2. For each ``--runs``: a sweep of that many runs of ``paper-case1`` (``robust``, one random
   axis), each ``--duration-s`` long so that the client's own work (generating, resolving,
   batching, storing and reading back the runs) is what is measured, run in-process into a
   folder by ``python -m ttwr sweep`` in a child process: wall time and peak RSS (the child's
   ``ru_maxrss``). The client's memory should not grow with the runs beyond the table it
   returns and the keys it holds.

Prints one JSON object with every number and the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

BIG = """
scenario = "paper-case1"
controllers = ["robust"]
[[axes]]
path = "plant.m0_kg"
uniform = [0.8, 1.2]
samples = 1000000000
[[axes]]
path = "disturbance.amplitude"
values = [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8, 2.1]
"""


def allowed(runs: int, duration_s: float) -> str:
    """A sweep of ``runs`` cheap runs."""
    return f"""
scenario = "paper-case1"
controllers = ["robust"]
seed = 9
[set]
duration_s = {duration_s}
[[axes]]
path = "plant.m0_kg"
uniform = [0.8, 1.2]
samples = {runs}
"""


_CHILD = """
import json, runpy, sys, time
sys.argv = ["ttwr", "sweep", *sys.argv[1:]]
start = time.perf_counter()
try:
    runpy.run_module("ttwr", run_name="__main__")
    code = 0
except SystemExit as e:
    code = e.code
wall = time.perf_counter() - start
with open("/proc/self/status") as f:
    peak = next(line for line in f if line.startswith("VmHWM:"))
mib = round(int(peak.split()[1]) / 1024, 1)
print(json.dumps({"rc": code, "wall_s": round(wall, 2), "peak_rss_mib": mib}))
"""


def child(args: list[str]) -> dict[str, Any]:
    """Runs ``python -m ttwr sweep ARGS`` in a child: exit status, wall time and the child's own
    peak RSS (VmHWM: ``ru_maxrss`` of a child would carry the parent's peak across exec)."""
    done = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True)
    report = dict(json.loads(done.stdout.strip().splitlines()[-1]))
    report["stderr"] = done.stderr.strip()[-300:]
    return report


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, nargs="+", default=[1_000_000, 100_000, 10_000])
    ap.add_argument("--duration-s", type=float, default=0.02)
    ap.add_argument("--out", type=Path, default=Path("out/scale"))
    args = ap.parse_args()
    shutil.rmtree(args.out, ignore_errors=True)
    args.out.mkdir(parents=True)
    big = args.out / "big.toml"
    big.write_text(BIG)
    report: dict[str, Any] = {
        "refused": child([os.fspath(big), "--out", os.fspath(args.out / "big")]),
        "allowed": {},
    }
    for n in args.runs:
        spec = args.out / f"runs_{n}.toml"
        spec.write_text(allowed(n, args.duration_s))
        start = time.perf_counter()
        report["allowed"][n] = child(
            [os.fspath(spec), "--out", os.fspath(args.out / f"o{n}"), "--quiet"]
        )
        report["allowed"][n]["runs_per_s"] = round(n / (time.perf_counter() - start), 1)
        shutil.rmtree(args.out / f"o{n}", ignore_errors=True)
    report["machine"] = f"{platform.machine()} {os.cpu_count()} cores, {platform.platform()}"
    report["self_rss_mib"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

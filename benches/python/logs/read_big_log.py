"""The streaming reader on a big log, measured on this machine (not part of the test run).

    python benches/python/logs/read_big_log.py [--gib 4] [--columns t,x,y] [--record-every 10]
        [--no-full] [--dir DIR] [--keep] [--log PATH]

Writes a log of about ``--gib`` GiB of the real format: one long paper-ideal run of
``ttwr-sim run`` (zstd chunks of 512 KiB, every channel, summary and footer), its duration
chosen from the size wanted (about 0.46 MB of log per simulated second). Then, each in a
fresh child process, so that each peak RSS is the read's own:

1. ``ttwr.read_control_log(path, columns=..., record_every=...)``: the streaming read of a few
   columns, one row in N (goal: a 4 GiB log read with a peak RSS of at most 512 MiB);
2. ``ttwr.read_control_log(path)``: the full read, every field of every row (skipped with
   ``--no-full``: it needs 552 bytes of memory per row, some 5 GB for 4 GiB);

and checks that the columns of (1) are those of (2) sliced ``[::N]``, by a SHA-256 of their
bytes (with ``--no-full``, of (1) against a second streaming read of every row of those
columns). Each child reports its peak RSS (``ru_maxrss``), its RSS before the read (the
interpreter, numpy, ttwr) and its wall time. Prints one JSON object; the log is deleted unless
``--keep``. ``--log PATH`` reads an existing log instead of writing one (and keeps it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[3]

# Log bytes per simulated second of paper-ideal (FLDC) with ttwr-sim's defaults (zstd): 4.197 GB
# for 9,080 s on the dev machine (462 kB/s), rounded down so that the log is at least the size
# asked for. Only used to choose the duration; the size is measured.
BYTES_PER_S = 0.455e6

_CHILD = """
import hashlib, json, resource, sys, time
import numpy as np
import ttwr
path, columns, every, digest_every = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
names = None if columns == "*" else columns.split(",")
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
r = ttwr.read_control_log(path, columns=names, record_every=every)
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
digest_names = sys.argv[5].split(",")
digests = {
    n: hashlib.sha256(np.ascontiguousarray(r.extra[n][::digest_every]).tobytes()).hexdigest()
    for n in digest_names
}
print(json.dumps({
    "rows": len(r), "rows_logged": r.metrics["read_status"]["rows_logged"],
    "truncated": r.metrics["truncated"], "wall_s": round(wall, 3),
    "rss_before_read_mib": round(before / 1024, 1), "peak_rss_mib": round(peak / 1024, 1),
    "digests": digests,
}))
"""


def ttwr_sim() -> Path:
    """The release binary, built if missing."""
    exe = ROOT / "target" / "release" / "ttwr-sim"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "ttwr-sim"], cwd=ROOT, check=True)
    return exe


def make_log(folder: Path, gib: float) -> tuple[Path, float]:
    """A log of about ``gib`` GiB; its path and the seconds it took to write."""
    duration_s = round(gib * 2**30 / BYTES_PER_S)
    scenario = folder / "big.toml"
    scenario.write_text(f'name = "big"\nduration_s = {duration_s}.0\n')
    path = folder / "big.mcap"
    t0 = time.perf_counter()
    subprocess.run(
        [
            str(ttwr_sim()),
            "run",
            str(scenario),
            "--controller",
            "fldc",
            "--out",
            str(path),
            "--max-log-bytes",
            f"{max(2.0, 2 * gib):.0f}GiB",
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return path, time.perf_counter() - t0


def read(path: Path, columns: str, every: int, digest_every: int, digest: str) -> dict[str, Any]:
    """One read in a fresh interpreter: what it reports."""
    args = [str(path), columns, str(every), str(digest_every), digest]
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, check=True
    )
    out: dict[str, Any] = json.loads(done.stdout)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--gib", type=float, default=4.0, help="size of the log to write [GiB]")
    p.add_argument("--columns", default="t,x,y", help="fields of the streaming read")
    p.add_argument("--record-every", type=int, default=10, help="one row in N")
    p.add_argument("--no-full", action="store_true", help="skip the full read (memory)")
    p.add_argument("--dir", type=Path, default=None, help="folder of the log (default: a temp dir)")
    p.add_argument("--keep", action="store_true", help="keep the log")
    p.add_argument("--log", type=Path, default=None, help="read this log instead (kept)")
    a = p.parse_args()
    if a.log is not None:
        measure(a, a.log, 0.0)
        return
    folder = Path(tempfile.mkdtemp(prefix="ttwr-big-log-", dir=a.dir))
    path = folder / "big.mcap"
    try:
        path, write_s = make_log(folder, a.gib)
        measure(a, path, write_s)
    finally:
        if not a.keep:
            for f in folder.iterdir():
                f.unlink()
            folder.rmdir()


def measure(a: argparse.Namespace, path: Path, write_s: float) -> None:
    """The two reads of the log at ``path``, printed; exits non-zero if their rows differ."""
    size = path.stat().st_size
    cols = a.columns
    streamed = read(path, cols, a.record_every, 1, cols)
    if a.no_full:
        reference = read(path, cols, 1, a.record_every, cols)
        reference_kind = "streaming read of every row of those columns, sliced"
    else:
        reference = read(path, "*", 1, a.record_every, cols)
        reference_kind = "full read (every field of every row), sliced"
    equal = streamed["digests"] == reference["digests"]
    report = {
        "machine": f"{platform.node()} {platform.machine()}, {os.cpu_count()} cores",
        "log_bytes": size,
        "log_gib": round(size / 2**30, 3),
        "write_s": round(write_s, 1),
        "streaming": {"columns": cols, "record_every": a.record_every, **streamed},
        "reference": {"kind": reference_kind, **reference},
        "rows_equal": equal,
    }
    for r in (report["streaming"], report["reference"]):
        r.pop("digests")
    print(json.dumps(report, indent=2))
    if not equal:
        sys.exit("the streaming read's rows differ from the reference read's")


if __name__ == "__main__":
    main()

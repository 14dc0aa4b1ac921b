"""A sweep on a cluster that keeps dying (issue 30: "A 10,000-run sweep on a LocalCluster with
a worker killed every 10 s and the scheduler killed once: completes on resume, every key
once"; "A scheduler that dies mid-sweep, or a worker that runs out of memory: the client
reports it within 30 s").

    python benches/python/sweep/chaos.py [--spec examples/sweeps/monte_carlo.toml]
        [--kill-every-s 10] [--scheduler-at-s 30] [--out out/chaos]

Starts a scheduler and two single-threaded workers (``dask scheduler``, ``dask worker``: a
cluster on this machine of separate processes, as a LocalCluster's, but whose scheduler can
be killed), runs the spec on it while a worker process is killed with SIGKILL (what the
kernel's out-of-memory killer sends) every ``--kill-every-s`` seconds, and kills the
scheduler once at ``--scheduler-at-s``. Then it starts a fresh cluster and resumes, still
killing a worker every ``--kill-every-s``, until the sweep completes. Prints one JSON object:
how long the client took to say each loss, how many worker losses it said, whether the
resumed table holds every key of the spec exactly once, and the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import socket
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any

import distributed
import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import psutil

import ttwr
from ttwr.sweep import SweepSpec, SweepWarning, sweep

ROOT = Path(__file__).resolve().parents[3]


class Cluster:
    """A scheduler and two worker processes on this machine."""

    def __init__(self) -> None:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{port}"
        quiet: Any = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.scheduler = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_scheduler",
                "--port",
                str(port),
                "--dashboard-address",
                ":0",
            ],
            **quiet,
        )
        self.workers = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    self.address,
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                **quiet,
            )
            for _ in range(2)
        ]

    def kill_a_worker(self, which: int) -> bool:
        """Kills the worker process under nanny ``which`` (the nanny starts a new one)."""
        try:
            children = psutil.Process(self.workers[which % 2].pid).children()
        except psutil.Error:
            return False
        for child in children:  # the worker, not the nanny's multiprocessing resource tracker
            try:
                if "spawn_main" in " ".join(child.cmdline()):
                    child.kill()
                    return True
            except psutil.Error:
                continue
        return False

    def close(self) -> None:
        for p in [self.scheduler, *self.workers]:
            p.kill()
            p.wait()


def chaos(
    cluster: Cluster,
    every_s: float,
    scheduler_at_s: float | None,
    log: dict[str, Any],
    stop: threading.Event,
) -> None:
    """Kills a worker every ``every_s`` and the scheduler once at ``scheduler_at_s``."""
    start = time.monotonic()
    n = 0
    while not stop.wait(0.1):
        t = time.monotonic() - start
        if scheduler_at_s is not None and t >= scheduler_at_s and "scheduler_killed" not in log:
            cluster.scheduler.kill()
            log["scheduler_killed"] = time.monotonic()
        if t >= every_s * (n + 1):
            n += 1
            if cluster.kill_a_worker(n):
                log.setdefault("workers_killed", []).append(time.monotonic())


def attempt(spec: Path, out: Path, every_s: float, scheduler_at_s: float | None) -> dict[str, Any]:
    """One sweep on a fresh cluster under chaos; what happened."""
    cluster = Cluster()
    log: dict[str, Any] = {}
    stop = threading.Event()
    try:
        client = distributed.Client(cluster.address, timeout=60)
        client.wait_for_workers(2, timeout=60)
        killer = threading.Thread(target=chaos, args=(cluster, every_s, scheduler_at_s, log, stop))
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            killer.start()
            try:
                df = sweep(spec, client=client, out=out, progress=False)
                log["completed"] = True
                log["rows"] = len(df)
            except ttwr.TtwrError as e:
                log["ended"] = time.monotonic()
                log["error"] = str(e)
        stop.set()
        killer.join()
        log["worker_losses_said"] = sum(
            1
            for w in said
            if issubclass(w.category, SweepWarning) and "left the cluster" in str(w.message)
        )
        try:
            client.close(timeout=2)
        except Exception:  # the scheduler is gone: nothing to close cleanly
            pass
    finally:
        stop.set()
        cluster.close()
    if "ended" in log and "scheduler_killed" in log:
        log["scheduler_loss_said_after_s"] = round(log["ended"] - log["scheduler_killed"], 2)
    return {
        k: v for k, v in log.items() if k not in ("ended", "scheduler_killed", "workers_killed")
    } | {"workers_killed": len(log.get("workers_killed", []))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spec", type=Path, default=ROOT / "examples" / "sweeps" / "monte_carlo.toml")
    ap.add_argument("--kill-every-s", type=float, default=10.0)
    ap.add_argument("--scheduler-at-s", type=float, default=30.0)
    ap.add_argument("--out", type=Path, default=Path("out/chaos"))
    args = ap.parse_args()
    shutil.rmtree(args.out, ignore_errors=True)
    attempts = [attempt(args.spec, args.out, args.kill_every_s, args.scheduler_at_s)]
    while not attempts[-1].get("completed") and len(attempts) < 5:
        attempts.append(attempt(args.spec, args.out, args.kill_every_s, None))
    keys = {r.key for r in SweepSpec.from_toml(args.spec).iter_runs()}
    stored = pd.read_parquet(args.out / "table")
    print(
        json.dumps(
            {
                "spec": os.fspath(args.spec),
                "attempts": attempts,
                "runs": len(keys),
                "rows_stored": len(stored),
                "every_key_once": bool(stored["key"].is_unique and set(stored["key"]) == keys),
                "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.platform()}",
            },
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

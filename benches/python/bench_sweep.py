"""The sweep goals of the issue, measured on this machine (not part of the test run).

    python benches/python/bench_sweep.py [--runs 10000] [--out out/bench_sweep]

Runs the Monte Carlo of ``examples/sweeps/monte_carlo.toml`` (``--runs`` draws, 10,000 by
default) twice, each time after a warm-up sweep of a tenth of its size:

1. in-process on every core, to a Parquet folder, then its figures: the wall time (goal:
   10,000 runs in at most 8 minutes on 2 cores);
2. on a ``LocalCluster`` of as many single-threaded worker processes as cores (made by
   ``ttwr.sweep.local_cluster``, Dask's defaults with ``--dask-defaults``): the wall time
   and the throughput against 1 (goal: at least 90 %), each worker's peak RSS after the
   warm-up and after the full sweep (goal: flat), and whether the table is identical to the
   in-process one sorted by key.

Prints one JSON object with every number.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import resource
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from ttwr.plot.sweep import sweep_figures
from ttwr.sweep import SweepSpec, sweep
from ttwr.sweep.cluster import local_cluster

SPEC = Path(__file__).resolve().parents[2] / "examples" / "sweeps" / "monte_carlo.toml"


def monte_carlo(runs: int, seed: int) -> SweepSpec:
    """The example Monte Carlo with ``runs`` draws of every axis."""
    spec = SweepSpec.from_toml(SPEC)
    axes = tuple(dataclasses.replace(a, samples=runs) for a in spec.axes)
    return dataclasses.replace(spec, axes=axes, seed=seed)


def peak_rss_mib() -> float:
    """This process's peak resident set size [MiB]: ``VmHWM`` of ``/proc/self/status`` (not
    ``ru_maxrss``, which a spawned worker inherits from its parent across exec)."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed(spec: SweepSpec, out: Path, client: Any = None) -> tuple[Any, float]:
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    df = sweep(spec, client=client, out=out, progress=sys.stderr.isatty())
    return df, time.perf_counter() - start


def main() -> int:
    """Runs the benchmark and prints its JSON."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=10_000)
    p.add_argument("--out", type=Path, default=Path("out/bench_sweep"))
    p.add_argument("--dask-only", action="store_true", help="skip the in-process sweeps")
    p.add_argument(
        "--dask-defaults",
        action="store_true",
        help="a LocalCluster with Dask's default settings instead of ttwr.sweep.local_cluster",
    )
    args = p.parse_args()
    cores = os.cpu_count() or 1
    full, warm = monte_carlo(args.runs, 2024), monte_carlo(max(args.runs // 10, 1), 7)
    report: dict[str, Any] = {
        "machine": f"{platform.processor() or platform.machine()}, {cores} cores",
        "runs": args.runs,
        # The machine is shared: the load says how much of it the benchmark had.
        "load_average_1_5_15_at_start": [round(v, 2) for v in os.getloadavg()],
    }
    start = time.perf_counter()
    n = len(full.runs())
    report["expand_s"] = round(time.perf_counter() - start, 2)
    assert n == args.runs

    local: Any = None
    t_local = math.nan
    if not args.dask_only:
        _, t_warm = timed(warm, args.out / "local_warm")
        report["load_average_1_after_local_warmup"] = round(os.getloadavg()[0], 2)
        report["local_peak_rss_mib_after_warmup"] = round(peak_rss_mib(), 1)
        local, t_local = timed(full, args.out / "local")
        report["local_peak_rss_mib_after_full"] = round(peak_rss_mib(), 1)
        report["load_average_1_after_local"] = round(os.getloadavg()[0], 2)
        start = time.perf_counter()
        figures = sweep_figures(args.out / "local")
        report["local_s"] = round(t_local, 1)
        report["local_figures_s"] = round(time.perf_counter() - start, 1)
        report["local_runs_per_s"] = round(args.runs / t_local, 1)
        report["local_warmup_runs_per_s"] = round(len(warm.runs()) / t_warm, 1)
        report["figures"] = [str(f) for f in figures]
        report["survived_fraction"] = round(float(local["survived"].mean()), 4)

    import distributed

    dist: Any = distributed  # untyped
    # The LocalCluster made with ttwr's sweep settings (ttwr.sweep.cluster); --dask-defaults
    # measures Dask's own defaults instead.
    if args.dask_defaults:
        cluster = dist.LocalCluster(
            n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None
        )
    else:
        cluster = local_cluster(cores, threads_per_worker=1)
    report["dask_settings"] = "dask defaults" if args.dask_defaults else "SWEEP_DASK_CONFIG"
    with cluster, dist.Client(cluster) as client:

        def worker_rss() -> list[float]:
            rss = client.run(peak_rss_mib)
            return [round(v, 1) for v in rss.values()]

        _, _ = timed(warm, args.out / "dask_warm", client)
        report["dask_worker_peak_rss_mib_after_warmup"] = worker_rss()
        on_dask, t_dask = timed(full, args.out / "dask", client)
        report["dask_worker_peak_rss_mib_after_full"] = worker_rss()
    report["dask_s"] = round(t_dask, 1)
    report["dask_runs_per_s"] = round(args.runs / t_dask, 1)
    if local is not None:
        report["dask_throughput_vs_local"] = round(t_local / t_dask, 3)
        a = local.sort_values("key").reset_index(drop=True)
        b = on_dask.sort_values("key").reset_index(drop=True)
        report["identical_tables"] = bool(a.equals(b))
    report["load_average_1_5_15_at_end"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

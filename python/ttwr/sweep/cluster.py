"""Dask settings for sweeps, and a ``LocalCluster`` made with them.

A sweep's worker spends its time in one long GIL-free Rust call per batch; what Dask does
besides is bookkeeping that a sweep does not need at the rate Dask's defaults do it: the
workers' statistical profiler (every 10 ms), the system monitors of the scheduler, the nannies
and the workers (every 500 ms) and the event-loop health checks (every 20 ms).
:data:`SWEEP_DASK_CONFIG` turns the profiler off and slows the rest down; nothing a sweep relies
on changes (a dead worker is still noticed and its batch rescheduled, memory limits still
hold). On the 2-core development machine, the 10,000-run Monte Carlo of
``benches/python/bench_sweep.py`` on 2 single-threaded workers ran at 0.966 of the in-process
throughput with Dask's defaults and 0.989 with these settings (one run each, idle machine).

For a cluster you start yourself (``dask-jobqueue``, Kubernetes, ``dask scheduler`` by hand),
put the same keys in a Dask configuration file of the scheduler's and workers' environment
(e.g. ``~/.config/dask/ttwr.yaml``) or their environment variables
(``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` and so on): docs/sweeps.md.
"""

from __future__ import annotations

import os
from typing import Any

SWEEP_DASK_CONFIG: dict[str, Any] = {
    # The statistical profiler samples every thread's stack every 10 ms: for the dashboard's
    # profile page, which a sweep does not need.
    "distributed.worker.profile.enabled": False,
    # CPU, memory, disk and network of every process, every 500 ms by default.
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    # The event loop's "is it blocked?" check, every 20 ms by default.
    "distributed.admin.tick.interval": "500ms",
}
"""Dask configuration keys for sweeps (see the module's docstring for why)."""


def local_cluster(n_workers: int | None = None, threads_per_worker: int = 1, **kwargs: Any) -> Any:
    """A ``dask.distributed.LocalCluster`` of ``n_workers`` worker processes (default: one per
    core) with ``threads_per_worker`` threads each, started under :data:`SWEEP_DASK_CONFIG`
    (which the nannies hand on to their workers). Further keyword arguments go to
    ``LocalCluster`` (e.g. ``memory_limit``, ``dashboard_address``: None by default, which asks
    Dask for no dashboard; the scheduler's HTTP server still starts, on port 8787 or, when that
    is taken, another). Use it as a context manager, with a ``Client``::

        with local_cluster() as cluster, distributed.Client(cluster) as client:
            df = ttwr.sweep(spec, client=client, out="out/mc")
    """
    import dask
    import distributed

    dist: Any = distributed  # untyped
    if n_workers is None:
        n_workers = max((os.cpu_count() or 1) // max(threads_per_worker, 1), 1)
    kwargs.setdefault("dashboard_address", None)
    kwargs.setdefault("processes", True)
    with dask.config.set(SWEEP_DASK_CONFIG):
        return dist.LocalCluster(
            n_workers=n_workers, threads_per_worker=threads_per_worker, **kwargs
        )

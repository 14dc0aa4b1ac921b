"""The Dask layer of sweeps: batches go to the workers of a ``dask.distributed.Client``
(``LocalCluster``, ``dask-jobqueue``, Kubernetes: any scheduler), each worker runs its batch
with the Rust runner on its threads, and the rows come back as the batches finish.

A batch whose worker dies is rescheduled by Dask on another worker (``retries``); the client
stores each batch once, so every key ends up exactly once in the table.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from typing import Any

from ttwr.sweep.batch import BatchRun, run_batch

RETRIES = 3
"""How often a batch is retried after its worker died or it raised."""


def worker_batch(batch: Sequence[BatchRun], logs: str) -> list[dict[str, Any]]:
    """Runs a batch on the current Dask worker with as many threads as the worker has."""
    from distributed import get_worker

    try:
        threads = int(get_worker().state.nthreads)
    except (ValueError, AttributeError):  # not inside a worker (e.g. a local scheduler)
        threads = 1
    return run_batch(batch, logs, threads)


def batch_key(batch: Sequence[BatchRun]) -> str:
    """A Dask task key for a batch, from its runs' keys (the same batch, the same task)."""
    digest = hashlib.sha256("".join(r.key for r in batch).encode()).hexdigest()[:16]
    return f"ttwr-sweep-{digest}"


def run_on_client(
    client: Any, batches: Sequence[Sequence[BatchRun]], logs: str
) -> Iterator[list[dict[str, Any]]]:
    """Submits every batch to ``client`` and yields each one's rows as it finishes. Leaving
    the iterator early (an interrupt) cancels the batches not yet finished."""
    import distributed

    as_completed: Any = distributed.as_completed  # untyped

    futures = [
        client.submit(worker_batch, list(b), logs, key=batch_key(b), retries=RETRIES, pure=False)
        for b in batches
    ]
    try:
        for future in as_completed(futures):
            yield future.result()
            future.release()
    finally:
        client.cancel(futures)

"""The Dask layer of sweeps: batches go to the workers of a ``dask.distributed.Client``
(``LocalCluster``, ``dask-jobqueue``, Kubernetes: any scheduler), each worker runs its batch
with the Rust runner on its threads, and the rows come back as the batches finish.

Batches are submitted a window at a time (a few per worker thread), so that the client holds
the jobs of those only, however large the sweep. While they run, the client watches the
cluster every :data:`WATCH_S`: a worker that leaves (killed, out of memory, its node lost) is
said (its batch is rescheduled by Dask on another worker), a batch that killed its workers
:data:`RETRIES` times is given up and said, and a lost scheduler ends the sweep with one line
(finished batches are already stored; the next resume runs the rest, every key once).
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

from ttwr import _ttwr
from ttwr.sweep.batch import BatchRun, run_batch
from ttwr.sweep.notice import notice

RETRIES = 3
"""How often a batch is retried after its worker died or it raised."""

WATCH_S = 2.0
"""How often the client looks at the cluster while batches run (seconds)."""

BATCHES_IN_FLIGHT_PER_THREAD = 2
"""Batches submitted ahead per worker thread: one running, one queued."""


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


class LostBatches(_ttwr.TtwrError):
    """Raised at the end of a sweep whose batches could not all run (every other batch is
    stored; a resume runs the missing runs again)."""


def run_on_client(
    client: Any, batches: Iterable[Sequence[BatchRun]], logs: str, threads: int
) -> Iterator[list[dict[str, Any]]]:
    """Runs ``batches`` on ``client``'s workers, at most a window of them submitted at a time
    (``threads``: the cluster's worker threads), and yields each one's rows as it finishes.
    Leaving the iterator early (an interrupt) cancels the batches not yet finished. A batch
    given up is said as it happens and, after the others, raised as :class:`LostBatches`."""
    import distributed

    wait: Any = distributed.wait  # untyped
    window = max(2, BATCHES_IN_FLIGHT_PER_THREAD * threads)
    pending: dict[Any, Sequence[BatchRun]] = {}
    upcoming = iter(batches)
    watch = _ClusterWatch(client)
    lost = 0
    try:
        while True:
            while len(pending) < window:
                batch = next(upcoming, None)
                if batch is None:
                    break
                future = client.submit(
                    worker_batch,
                    list(batch),
                    logs,
                    key=batch_key(batch),
                    retries=RETRIES,
                    pure=False,
                )
                pending[future] = batch
            if not pending:
                break
            try:
                finished, _ = wait(list(pending), timeout=WATCH_S, return_when="FIRST_COMPLETED")
            except TimeoutError:
                finished = set()
            except Exception as e:  # a lost scheduler cancels every future: wait raises
                raise watch.lost(e) from e
            watch.look()
            for future in finished:
                batch = pending.pop(future)
                if future.status == "finished":
                    try:
                        rows = future.result()
                    except Exception as e:  # the connection to the cluster broke meanwhile
                        raise watch.lost(e) from e
                    yield rows
                elif future.status == "cancelled":
                    watch.look()  # a lost scheduler cancels every future: say that
                    raise _ttwr.TtwrError(f"sweep: a batch was cancelled on {watch.address}")
                else:
                    lost += len(batch)
                    notice(
                        f"sweep: a batch of {len(batch)} runs (from run {batch[0].position}) "
                        f"failed {RETRIES + 1} times on {watch.address}: "
                        f"{_why(future)}; its runs stay missing (rerun to retry them)"
                    )
                future.release()
    finally:
        client.cancel(list(pending))
    if lost:
        raise LostBatches(
            f"sweep: {lost} runs could not run (see the warnings above); every other run is "
            "stored: rerun the same command to retry them"
        )


class _ClusterWatch:
    """What the client sees of the cluster: its workers, and whether the scheduler answers."""

    def __init__(self, client: Any):
        self.client = client
        self.address = str(getattr(client.scheduler, "address", "the scheduler"))
        self.workers = self._workers()

    def _workers(self) -> set[str]:
        try:
            return set(self.client.scheduler_info(n_workers=-1).get("workers", {}))
        except TypeError:  # an older distributed without n_workers
            return set(self.client.scheduler_info().get("workers", {}))
        except Exception:
            return set()

    def lost(self, error: BaseException) -> _ttwr.TtwrError:
        """The error to end the sweep with after the client lost touch with the cluster
        (``error``): the scheduler's loss if the client has seen it within a watch period."""
        deadline = time.monotonic() + WATCH_S
        while str(getattr(self.client, "status", "running")) == "running":
            if time.monotonic() > deadline:
                text = str(error).strip().splitlines()
                return _ttwr.TtwrError(
                    f"sweep: lost touch with the Dask cluster at {self.address} "
                    f"({type(error).__name__}: {text[0] if text else ''}); finished batches are "
                    "stored: rerun the same command to resume"
                )
            time.sleep(0.1)
        try:
            self.look()
        except _ttwr.TtwrError as e:
            return e
        raise AssertionError("unreachable: look() raises once the client is not running")

    def look(self) -> None:
        """Says every worker that left since the last look; raises when the scheduler is gone."""
        status = str(getattr(self.client, "status", "running"))
        if status != "running":
            raise _ttwr.TtwrError(
                f"sweep: lost the Dask scheduler at {self.address} (client {status}); finished "
                "batches are stored: rerun the same command to resume"
            )
        now = self._workers()
        for gone in sorted(self.workers - now):
            notice(
                f"sweep: worker {gone} left the cluster (killed, out of memory or its machine "
                "lost); its batch runs again on another worker"
            )
        self.workers = now


def _why(future: Any) -> str:
    try:
        e = future.exception(timeout=1)
    except Exception as err:  # the exception itself cannot be fetched
        return type(err).__name__
    name = type(e).__name__
    if name == "KilledWorker":
        return "it killed its worker each time (out of memory?)"
    text = str(e).strip().splitlines()
    return f"{name}: {text[0]}" if text else name

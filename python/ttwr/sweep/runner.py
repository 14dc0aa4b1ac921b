"""``ttwr.sweep``: expands a spec into runs, skips the keys its output folder already holds,
runs the rest in batches (in-process on every core, or on a Dask cluster) and streams each
finished batch to the Parquet store."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, TypeVar

import pandas as pd  # type: ignore[import-untyped,unused-ignore]

from ttwr.sweep.batch import BatchRun, run_batch
from ttwr.sweep.progress import progress_bar
from ttwr.sweep.spec import SweepRun, SweepSpec, as_spec
from ttwr.sweep.store import SweepStore, arrow_rows, frame

_T = TypeVar("_T")

BATCHES_PER_THREAD = 32
"""Batches per worker thread: enough that the last batches keep every thread busy to the end."""

MIN_BATCH = 8
"""Runs per batch at least (a batch costs milliseconds of scheduling; a run about 50 ms)."""

MAX_BATCH = 1000
"""Runs per batch at most (a batch's rows are held until it ends)."""


LOCAL_BATCHES = 10
"""Batches of an in-process sweep: each ends with its slowest run while the other threads
wait, so few and large, and still enough that an interruption loses at most a tenth."""


def batch_size_for(runs: int, threads: int) -> int:
    """The runs per batch of a sweep of ``runs`` on a cluster of ``threads`` threads in all."""
    size = math.ceil(runs / max(threads, 1) / BATCHES_PER_THREAD)
    return max(MIN_BATCH, min(MAX_BATCH, size))


def local_batch_size_for(runs: int, threads: int) -> int:
    """The runs per batch of an in-process sweep of ``runs`` on ``threads`` threads."""
    size = math.ceil(runs / LOCAL_BATCHES)
    return max(MIN_BATCH, 8 * max(threads, 1), min(MAX_BATCH, size))


def batches(runs: Sequence[_T], size: int) -> Iterator[list[_T]]:
    """``runs`` in consecutive batches of ``size``."""
    for start in range(0, len(runs), size):
        yield list(runs[start : start + size])


def sweep(
    spec: SweepSpec | Mapping[str, Any] | str | os.PathLike[str],
    *,
    client: Any = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    workers: int | None = None,
) -> pd.DataFrame:
    """Runs a sweep and returns its table, one row per run ordered by ``run`` (the run's
    position in the spec): ``key``, ``run``, ``controller``, ``mode``, one column per axis,
    ``survived``, ``failure``, ``t_end``, ``gamma_hat_0..3`` and ``<window>/<metric>``.

    ``spec``: a :class:`SweepSpec`, its tables or a TOML path; every run is resolved and
    validated before anything runs. ``client``: a ``dask.distributed.Client`` to run the
    batches on its workers (default: in-process on ``workers`` threads, all cores when None).
    ``out``: the output folder; finished batches are stored there as Parquet as they end, and
    a sweep re-run with the same spec and ``out`` runs only the keys missing there (a folder
    of another sweep is an error). Logs (``spec.logs``) need ``out``. ``progress``: a tqdm bar
    with runs/s and ETA on stderr. ``df.attrs`` says how many runs ``ran`` and were ``reused``.
    """
    s = as_spec(spec)
    runs = s.runs()
    store = None if out is None else SweepStore(out, s.to_dict())
    if s.logs != "none" and store is None:
        raise ValueError(f"logs = {s.logs!r} needs an output folder (out=)")
    if s.logs != "none" and store is not None:
        store.prepare_logs()
    done = set() if store is None else set(store.done)
    todo = [_batch_run(r, store) for r in runs if r.key not in done]
    collected: list[Any] = []  # Arrow tables of the batches, without a store
    with progress_bar(len(runs), len(runs) - len(todo), enabled=progress) as bar:
        if client is None:
            _run_local(s, todo, store, workers, bar, collected)
        else:
            from ttwr.sweep.distributed import run_on_client

            size = s.batch_size or batch_size_for(len(todo), _client_threads(client))
            for rows in run_on_client(client, list(batches(todo, size)), s.logs):
                _keep(rows, store, collected)
                bar.update(len(rows))
    df = _result(runs, store, collected)
    df.attrs["ran"] = len(todo)
    df.attrs["reused"] = len(runs) - len(todo)
    return df


def _run_local(
    spec: SweepSpec,
    todo: list[BatchRun],
    store: SweepStore | None,
    workers: int | None,
    bar: Any,
    collected: list[Any],
) -> None:
    threads = workers or os.cpu_count() or 1
    size = spec.batch_size or local_batch_size_for(len(todo), threads)
    for batch in batches(todo, size):
        rows = run_batch(batch, spec.logs, workers, lambda: bar.update(1))
        _keep(rows, store, collected)


def _keep(rows: list[dict[str, Any]], store: SweepStore | None, collected: list[Any]) -> None:
    """Stores a finished batch (or keeps it in memory without a store)."""
    if store is not None:
        store.write(rows)
    else:
        collected.append(arrow_rows(rows))


def _result(
    runs: Sequence[SweepRun], store: SweepStore | None, collected: list[Any]
) -> pd.DataFrame:
    """The sweep's table: the store's rows of this spec's keys, or the rows kept in memory."""
    if store is None:
        return frame(collected)
    from ttwr.sweep.store import read_table

    df = read_table(store.folder)
    keys = {r.key for r in runs}
    return df[df["key"].isin(keys)].reset_index(drop=True) if len(df) else df


def _batch_run(run: SweepRun, store: SweepStore | None) -> BatchRun:
    log = None if store is None else store.log_path(run.key)
    return BatchRun(run.key, run.index, run.values, run.job(), log)


def _client_threads(client: Any) -> int:
    """The worker threads of a Dask client's cluster in all (at least 1)."""
    try:
        return max(1, int(sum(client.nthreads().values())))
    except Exception:  # a client without workers yet: size as for one thread
        return 1

"""``ttwr.sweep``: counts a spec's runs, validates them, measures one and says the plan, then
generates the runs batch by batch, skips the keys its output folder already holds, runs the
rest (in-process on every core, or on a Dask cluster) and streams each finished batch to the
Parquet store."""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, TypeVar

import pandas as pd  # type: ignore[import-untyped,unused-ignore]

from ttwr._progress import Progress
from ttwr.sweep.batch import BatchRun, run_batch
from ttwr.sweep.schema import conform, table_schema
from ttwr.sweep.sizing import MAX_RUNS, SweepPlan, check_size
from ttwr.sweep.spec import SweepRun, SweepSpec, as_spec
from ttwr.sweep.store import SweepStore, frame, read_table, stored_keys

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


def batches(runs: Iterable[_T], size: int) -> Iterator[list[_T]]:
    """``runs`` (any iterable, consumed lazily) in consecutive batches of ``size``."""
    it = iter(runs)
    while batch := list(itertools.islice(it, size)):
        yield batch


def sweep(
    spec: SweepSpec | Mapping[str, Any] | str | os.PathLike[str],
    *,
    client: Any = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    workers: int | None = None,
    max_runs: int = MAX_RUNS,
    columns: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Runs a sweep and returns its table, one row per run ordered by ``run`` (the run's
    position in the spec): ``key``, ``run``, ``controller``, ``mode``, one column per axis,
    ``survived``, ``failure``, ``t_end``, ``gamma_hat_0..3`` and ``<window>/<metric>``.

    ``spec``: a :class:`SweepSpec`, its tables or a TOML path. Its runs are counted first (a
    sweep of more than ``max_runs`` is refused before any is generated), then every run is
    resolved and validated before anything runs, one run is measured and the plan is said
    (:class:`SweepPlan`; on stderr with ``progress``); runs are generated batch by batch, so
    memory does not grow with the sweep's size. ``client``: a ``dask.distributed.Client`` to
    run the batches on its workers (default: in-process on ``workers`` threads, all cores
    when None). ``out``: the output folder, locked while the sweep runs; finished batches are
    stored there as Parquet as they end, a damaged or foreign file found there is moved to
    ``out/quarantine`` and said, and a sweep re-run with the same spec and ``out`` runs only
    the keys missing there (a folder of another sweep is an error). Logs (``spec.logs``) need
    ``out``. ``progress``: the plan and a tqdm bar with runs/s and ETA on stderr.
    ``df.attrs`` says how many runs ``ran`` and were ``reused``.
    """
    s = as_spec(spec)
    check_size(s.count(), max_runs)
    if s.logs != "none" and out is None:
        raise ValueError(f"logs = {s.logs!r} needs an output folder (out=)")
    base = s.base()
    schema = table_schema(s, base)
    threads = _threads(client, workers)
    with contextlib.ExitStack() as stack:
        store = None
        if out is not None:
            store = stack.enter_context(SweepStore(out, s.to_dict(), schema))
            if s.logs != "none":
                store.prepare_logs()
        done: set[str] = set() if store is None else store.done
        plan, pilot, first_rows = _plan(s, done, threads, schema, store)
        collected: list[Any] = []  # Arrow tables of the batches, without a store
        if progress:
            print(plan.describe(), file=sys.stderr, flush=True)
        keep = _Keeper(store, schema, collected, first_rows)
        todo = (
            _batch_run(r, store)
            for r in s.iter_runs()
            if r.key not in done and (pilot is None or r.key != pilot.key)
        )
        with Progress(plan.runs, "sweep", unit="run", initial=plan.stored, enabled=progress) as bar:
            bar.update(len(first_rows))
            if client is None:
                size = s.batch_size or local_batch_size_for(max(plan.to_run - 1, 0), threads)
                for batch in batches(todo, size):
                    keep(run_batch(batch, s.logs, workers, lambda: bar.update(1)))
            else:
                from ttwr.sweep.distributed import run_on_client

                size = s.batch_size or batch_size_for(max(plan.to_run - 1, 0), threads)
                for rows in run_on_client(client, batches(todo, size), s.logs, threads):
                    keep(rows)
                    bar.update(len(rows))
            keep([])  # the measured run's row, when no batch was left to carry it
        if store is not None:
            df = read_table(store.folder, columns=columns)
        else:
            df = frame(collected)
            if columns is not None and len(df):
                df = df[list(dict.fromkeys(["key", "run", *columns]))]
    # The folder was repaired when it was opened: nothing skipped, nothing repeated.
    df.attrs = {"ran": plan.to_run, "reused": plan.stored}
    return df


def plan(
    spec: SweepSpec | Mapping[str, Any] | str | os.PathLike[str],
    *,
    client: Any = None,
    out: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    max_runs: int = MAX_RUNS,
) -> SweepPlan:
    """What :func:`sweep` would do with the same arguments, without doing it: the runs are
    counted and validated, one run is measured (not stored), and ``out`` is only read
    (nothing in it is changed or locked)."""
    s = as_spec(spec)
    check_size(s.count(), max_runs)
    schema = table_schema(s)
    done = set() if out is None else stored_keys(out)
    return _plan(s, done, _threads(client, workers), schema, None)[0]


def _plan(
    spec: SweepSpec, done: set[str], threads: int, schema: Any, store: SweepStore | None
) -> tuple[SweepPlan, SweepRun | None, list[dict[str, Any]]]:
    """Validates every run, measures the first not in ``done`` (with its log when ``store``
    asks for one) and returns the plan, that run and its rows (empty when nothing is to run)."""
    to_run, pilot = _survey(spec, done)
    if pilot is None:
        return SweepPlan(spec.count(), spec.count(), 0, threads), None, []
    logs = spec.logs if store is not None else "none"
    run_s, rows = _measure(_batch_run(pilot, store), logs)
    row_bytes = conform(rows, schema).nbytes
    plan = SweepPlan(spec.count(), spec.count() - to_run, to_run, threads, run_s, row_bytes)
    return plan, pilot, rows


def _survey(spec: SweepSpec, done: set[str]) -> tuple[int, SweepRun | None]:
    """Resolves and validates every run (keeping none): how many are not in ``done``, and the
    first of those (the one to measure)."""
    to_run = 0
    first: SweepRun | None = None
    for run in spec.iter_runs():
        if run.key not in done:
            to_run += 1
            if first is None:
                first = run
    return to_run, first


def _measure(run: BatchRun, logs: str) -> tuple[float, list[dict[str, Any]]]:
    """Runs one run alone and returns its wall time and its row."""
    start = time.perf_counter()
    rows = run_batch([run], logs, 1)
    return time.perf_counter() - start, rows


class _Keeper:
    """Stores each finished batch (or keeps it in memory without a store); the measured run's
    row goes with the first batch, so it costs no part of its own."""

    def __init__(
        self, store: SweepStore | None, schema: Any, collected: list[Any], first: list[Any]
    ):
        self.store, self.schema, self.collected, self.first = store, schema, collected, first

    def __call__(self, rows: list[dict[str, Any]]) -> None:
        rows = self.first + rows
        self.first = []
        if not rows:
            return
        if self.store is not None:
            self.store.write(rows)
        else:
            self.collected.append(conform(rows, self.schema))


def _batch_run(run: SweepRun, store: SweepStore | None) -> BatchRun:
    log = None if store is None else store.log_path(run.key)
    return BatchRun(run.key, run.index, run.values, run.job(), log)


def _threads(client: Any, workers: int | None) -> int:
    """The threads the sweep runs on: the cluster's worker threads, or ``workers``, or every
    core."""
    if client is None:
        return workers or os.cpu_count() or 1
    return _client_threads(client)


def _client_threads(client: Any) -> int:
    """The worker threads of a Dask client's cluster in all (at least 1)."""
    try:
        return max(1, int(sum(client.nthreads().values())))
    except Exception:  # a client without workers yet: size as for one thread
        return 1

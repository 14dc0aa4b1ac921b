"""One batch of sweep runs on the GIL-free Rust runner, and its rows of the results table.

The same function runs a batch in-process and on a Dask worker: a batch is a list of
:class:`BatchRun` (plain, picklable), the result a list of row dicts.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

from ttwr import _ttwr
from ttwr._defaults import window_metrics

WINDOW_METRICS = tuple(m for m in window_metrics() if m != "max_abs_tau_cmd")
"""The scalar metrics of each window of ``summary.json``, from the Rust side's one list
(``max_abs_tau_cmd``, a pair, adds two columns, ``_r`` and ``_l``)."""


class BatchRun(NamedTuple):
    """One run of a batch: its key and position, swept values, job (scenario document,
    controller, mode) and where its log goes when one is written (or None)."""

    key: str
    position: int
    values: dict[str, Any]
    job: dict[str, Any]
    log_path: str | None


def run_summaries(
    jobs: Sequence[Mapping[str, Any]],
    workers: int | None = None,
    progress: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """The ``summary.json`` entry of each job (GIL released, ``workers`` threads, all cores when
    None); a job that cannot run gives an entry whose ``failure`` says why."""
    out = _ttwr.run_summaries(json.dumps(list(jobs), allow_nan=False), workers, progress)
    return list(json.loads(out))


def run_batch(
    batch: Sequence[BatchRun],
    logs: str,
    workers: int | None = None,
    progress: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """Runs a batch and returns its rows. ``logs``: ``all`` logs every run, ``failed`` reruns
    the runs that did not survive with a log (runs are deterministic: the same run again),
    ``none`` writes none."""
    jobs = [dict(r.job, mcap=r.log_path if logs == "all" else None) for r in batch]
    summaries = run_summaries(jobs, workers, progress)
    if logs == "failed":
        failed = [i for i, s in enumerate(summaries) if not s.get("survived")]
        again = [dict(batch[i].job, mcap=batch[i].log_path) for i in failed]
        if again:
            run_summaries(again, workers)
    return [row(r, s) for r, s in zip(batch, summaries, strict=True)]


def row(run: BatchRun, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The table row of a run: key, position, controller, mode, swept values, survived,
    failure, t_end, γ̂ and every window's metrics as ``<window>/<metric>`` (NaN for a window
    the run has no metrics of)."""
    out: dict[str, Any] = {
        "key": run.key,
        "run": run.position,
        "controller": run.job["controller"],
        "mode": run.job["mode"],
    }
    out.update(run.values)
    out["survived"] = bool(summary.get("survived", False))
    failure = summary.get("failure")
    out["failure"] = None if failure is None else str(failure)
    out["t_end"] = _number(summary.get("t_end"))
    gamma = summary.get("gamma_hat") or [math.nan] * 4
    for i, g in enumerate(gamma):
        out[f"gamma_hat_{i}"] = _number(g)
    windows = summary.get("windows") or {}
    for w in run.job["scenario"].get("windows", []):
        name = window_name(w)
        metrics = windows.get(name) or {}
        for m in WINDOW_METRICS:
            out[f"{name}/{m}"] = _metric(m, metrics.get(m))
        tau = metrics.get("max_abs_tau_cmd") or [math.nan, math.nan]
        out[f"{name}/max_abs_tau_cmd_r"] = _number(tau[0])
        out[f"{name}/max_abs_tau_cmd_l"] = _number(tau[1])
    return out


def window_name(window: Sequence[float]) -> str:
    """A window ``[start_s, end_s]`` as ``summary.json`` names it (``0-50``, ``2.5-10``)."""
    return f"{_bound(window[0])}-{_bound(window[1])}"


def _bound(v: float) -> str:
    """A window bound as ``summary.json`` names it (``0``, ``25``, ``2.5``)."""
    return f"{int(v)}" if float(v).is_integer() else f"{v}"


def _number(v: Any) -> float:
    """A metric as a float; a missing or non-finite one (JSON null) is NaN."""
    return math.nan if v is None else float(v)


def _metric(name: str, v: Any) -> Any:
    if name == "complete":
        return None if v is None else bool(v)
    if name == "samples":
        return -1 if v is None else int(v)
    return _number(v)

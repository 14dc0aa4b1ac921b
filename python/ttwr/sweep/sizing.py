"""A sweep's size, known before it runs: how many runs, how many are already stored, how long
the rest should take (from one measured run) and how large the table will be; and the limit
over which a sweep is refused before anything is generated."""

from __future__ import annotations

import dataclasses

from ttwr import _ttwr

MAX_RUNS = 1_000_000
"""The most runs a sweep may have unless the limit is raised (``--max-runs``, ``max_runs=``):
a spec with a typo in ``samples`` is refused in milliseconds instead of filling the disk."""


def check_size(runs: int, max_runs: int) -> None:
    """Refuses a sweep of more than ``max_runs`` runs, with one line naming the option."""
    if isinstance(max_runs, bool) or not isinstance(max_runs, int) or max_runs < 1:
        raise _ttwr.TtwrError(
            f"sweep: `max_runs` must be a whole number of at least 1, not {max_runs!r}"
        )
    if runs > max_runs:
        raise _ttwr.TtwrError(
            f"sweep: {runs:,} runs is over the limit of {max_runs:,} runs; check the axes' "
            "`samples` and counts, or raise the limit (--max-runs N, or max_runs=N)"
        )


@dataclasses.dataclass(frozen=True)
class SweepPlan:
    """What a sweep will do: ``runs`` in all, ``stored`` already in its folder, ``to_run``,
    on ``threads`` threads; ``run_s`` the wall time of one measured run (None when nothing is
    to run) and ``row_bytes`` the size of its row in memory."""

    runs: int
    stored: int
    to_run: int
    threads: int
    run_s: float | None = None
    row_bytes: int | None = None

    @property
    def estimate_s(self) -> float | None:
        """The estimated wall time of the runs to do (one measured run × runs / threads)."""
        if self.run_s is None:
            return None
        return self.run_s * self.to_run / max(self.threads, 1)

    @property
    def table_bytes(self) -> int | None:
        """The estimated size of the whole table in memory (as :func:`read_table` holds it);
        its Parquet files are usually smaller (compressed)."""
        return None if self.row_bytes is None else self.row_bytes * self.runs

    def describe(self) -> str:
        """The plan in one line, as the command line prints it."""
        head = f"sweep: {self.runs:,} runs ({self.stored:,} stored, {self.to_run:,} to run)"
        if self.to_run == 0 or self.run_s is None:
            return head + ": nothing to run"
        est = self.estimate_s or 0.0
        table = self.table_bytes or 0
        return (
            f"{head} on {self.threads} threads: about {_duration(est)} "
            f"(one run took {_duration(self.run_s)}), a table of about {_size(table)} in memory"
        )


def _duration(s: float) -> str:
    if s < 1.0:
        return f"{s * 1e3:.0f} ms"
    if s < 120.0:
        return f"{s:.0f} s"
    if s < 7200.0:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _size(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover

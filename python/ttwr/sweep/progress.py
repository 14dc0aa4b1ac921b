"""The progress bar of sweeps and of :func:`ttwr.simulate_many`: tqdm on stderr, with runs/s
and the ETA."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from tqdm import tqdm  # type: ignore[import-untyped,unused-ignore]


class _NoBar:
    """Stands in for the bar when progress is off."""

    def update(self, n: int = 1) -> None:
        """Counts nothing."""


def run_bar(total: int, initial: int = 0) -> Any:
    """A tqdm bar on stderr over ``total`` runs of which ``initial`` are done."""
    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, smoothing=0.1)


@contextlib.contextmanager
def progress_bar(total: int, initial: int = 0, *, enabled: bool = True) -> Iterator[Any]:
    """A bar over ``total`` runs of which ``initial`` are already done (closed on exit), or a
    stand-in with the same ``update`` when ``enabled`` is False."""
    if not enabled:
        yield _NoBar()
        return
    bar = run_bar(total, initial)
    try:
        yield bar
    finally:
        bar.close()

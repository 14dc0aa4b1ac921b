"""The metric windows of a sweep's runs: fitted to the runs' duration, and the two a figure or
a table reports (the rule of ``ttwr-sim``'s summary table, ``reported_windows`` in
``crates/ttwr-sim/src/run/mod.rs``).

A scenario's windows are written for its duration (``paper-case1``: 0–50, 25–50 and 40–50 s of
a 50 s run). A sweep that shortens the runs (``set.duration_s = 30``) would keep windows the
runs never reach: 40–50 s would have no samples in any run (all NaN) and 0–50 s would cover
only 0–30 s while saying 0–50. :func:`fitted_windows` scales such windows onto the duration.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

BOUND_DECIMALS = 3
"""Decimals a fitted window bound is rounded to [s]: a millisecond, the plant's step, so that a
bound reads ``8.333`` and not ``8.333333333333334`` in the window's name."""


def fitted_windows(windows: Sequence[Sequence[float]], duration_s: float) -> list[list[float]]:
    """``windows`` ([start_s, end_s] each) as they fit a run of ``duration_s``: unchanged when
    every window ends within the run, else every bound scaled by ``duration_s`` / (the latest
    end), so that the latest window ends with the run and each keeps its place in it (0–50,
    25–50, 40–50 for 30 s: 0–30, 15–30, 24–30: the whole run, its second half, its last fifth).
    Windows that become equal are kept once (the core refuses a window listed twice). A
    ``duration_s`` that is not positive (or NaN) leaves them as they are."""
    pairs = [[float(w[0]), float(w[1])] for w in windows]
    if not pairs:
        return pairs
    end = max(w[1] for w in pairs)
    # A duration that is not positive is left to the core's validation, which names it
    # (scaled windows would draw the error onto `windows` instead).
    if end <= duration_s or end <= 0.0 or not duration_s > 0.0:
        return pairs
    out: list[list[float]] = []
    for start, stop in pairs:
        # Multiply before dividing: 25 * 30 / 50 is exactly 15, 25 * (30 / 50) is not.
        fitted = [
            round(start * duration_s / end, BOUND_DECIMALS),
            round(stop * duration_s / end, BOUND_DECIMALS),
        ]
        if fitted not in out:
            out.append(fitted)
    return out


def window_bounds(name: str) -> tuple[float, float] | None:
    """A window's name (``0-50``, ``2.5-10``) as its bounds [s], or None if it is not one."""
    start, sep, end = name.partition("-")
    if not sep:
        return None
    try:
        return float(start), float(end)
    except ValueError:
        return None


def reported_windows(names: Iterable[str]) -> tuple[str, str] | None:
    """The two windows a summary reports among ``names``: the widest (earliest start, then
    latest end: the whole run) and the latest (latest start, then latest end: the settled end),
    as ``ttwr-sim``'s table picks them; None when no name is a window."""
    bounds = [(n, b) for n in names if (b := window_bounds(n)) is not None]
    if not bounds:
        return None
    widest = min(bounds, key=lambda nb: (nb[1][0], -nb[1][1]))
    latest = max(bounds, key=lambda nb: (nb[1][0], nb[1][1]))
    return widest[0], latest[0]


def window_label(name: str) -> str:
    """A window's name as a figure says it: ``0-50`` → ``0–50 s`` (a name that is not a window
    is returned as it is)."""
    bounds = window_bounds(name)
    if bounds is None:
        return name
    start, end = (f"{b:g}" for b in bounds)
    return f"{start}–{end} s"

"""The margin search: a grid over the amplitude A, then a batched bisection per controller and
mode between the last passing grid point below the first failure and that failure."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import ttwr

from .criteria import survives
from .runs import (
    BASE_SCENARIO,
    CASE1_AMPLITUDE,
    CONTROLLERS,
    MODES,
    Pair,
    Point,
    PointCache,
    run_cached,
)


@dataclass
class Margin:
    """The search result of one controller and mode."""

    controller: str
    mode: str
    #: Largest survived A below the first failure [N·m]; None if the smallest grid A failed.
    margin: float | None
    #: Smallest failed A found above ``margin`` (``margin < failed_above <= margin + tol``
    #: after bisection); None if every grid point survived.
    failed_above: float | None
    #: Survived grid amplitudes above the first failed grid point (non-monotone survival).
    survived_above: list[float] = field(default_factory=list)
    #: Every run of this controller and mode, sorted by amplitude.
    points: list[Point] = field(default_factory=list)

    def point(self, amplitude: float | None) -> Point | None:
        """The run at ``amplitude``, if one was made."""
        if amplitude is None:
            return None
        for p in self.points:
            if abs(p.amplitude - amplitude) < 1e-9:
                return p
        return None


def grid(step: float = 0.05, a_max: float = 2.0) -> list[float]:
    """0, step, …, a_max (rounded to 1e-9 so that e.g. 0.65 is exactly on it)."""
    n = int(round(a_max / step))
    return [round(i * step, 9) for i in range(n + 1)]


def search(
    pairs: Iterable[Pair] | None = None,
    amplitudes: Sequence[float] | None = None,
    *,
    tol: float = 0.01,
    extra: Sequence[float] = (CASE1_AMPLITUDE,),
    ok: Callable[[Point], bool] = survives,
    base: str | ttwr.Scenario = BASE_SCENARIO,
    workers: int | None = None,
    progress: bool = False,
    cache: PointCache | None = None,
) -> dict[Pair, Margin]:
    """The margin of every ``(controller, mode)`` (default: :data:`CONTROLLERS` ×
    :data:`MODES`) over ``amplitudes`` (default :func:`grid`), refined by batched bisection to
    ``tol`` [N·m]. ``ok`` says whether a run passes (default: :func:`survives`; see
    :func:`tracks`). ``extra`` amplitudes are run too (for the table, not the search). Runs
    already in ``cache`` (keyed ``(controller, mode, amplitude)``) are not repeated."""
    pairs = list(pairs) if pairs is not None else [(c, m) for c in CONTROLLERS for m in MODES]
    amps = sorted(set(grid() if amplitudes is None else [round(float(a), 9) for a in amplitudes]))
    if not amps:
        raise ValueError("no amplitude to try")
    if tol <= 0:
        raise ValueError("tol must be > 0")
    kw: dict[str, Any] = {"base": base, "workers": workers, "progress": progress}
    allamps = sorted(set(amps) | {round(float(a), 9) for a in extra})
    runs = [(c, m, a) for c, m in pairs for a in allamps]
    res = _margins_on_grid(pairs, run_cached(runs, cache, **kw), amps, ok)
    _bisect(res, tol, ok, cache, kw)
    for mg in res.values():
        mg.points.sort(key=lambda p: p.amplitude)
    return res


def _margins_on_grid(
    pairs: list[Pair], pts: list[Point], amps: list[float], ok: Callable[[Point], bool]
) -> dict[Pair, Margin]:
    """Per pair, the bracket the grid points ``amps`` give (the ``extra`` amplitudes among
    ``pts`` are kept as points but do not move it)."""
    by_pair: dict[Pair, list[Point]] = {p: [] for p in pairs}
    for p in pts:
        by_pair[(p.controller, p.mode)].append(p)
    res: dict[Pair, Margin] = {}
    for pair, ps in by_pair.items():
        on_grid = [p for p in ps if any(abs(p.amplitude - a) < 1e-12 for a in amps)]
        first_fail = next((i for i, p in enumerate(on_grid) if not ok(p)), None)
        if first_fail is None:
            res[pair] = Margin(*pair, margin=on_grid[-1].amplitude, failed_above=None)
        else:
            res[pair] = Margin(
                *pair,
                margin=on_grid[first_fail - 1].amplitude if first_fail > 0 else None,
                failed_above=on_grid[first_fail].amplitude,
                survived_above=[p.amplitude for p in on_grid[first_fail + 1 :] if ok(p)],
            )
        res[pair].points = list(ps)
    return res


def _bisect(
    res: dict[Pair, Margin],
    tol: float,
    ok: Callable[[Point], bool],
    cache: PointCache | None,
    kw: dict[str, Any],
) -> None:
    """Halve every bracket of ``res`` wider than ``tol``, in place, until none is: all pairs
    at once, one :func:`run_cached` batch per round."""
    while True:
        todo = [
            (pair, round(0.5 * (m.margin + m.failed_above), 9))
            for pair, m in res.items()
            if m.margin is not None
            and m.failed_above is not None
            and m.failed_above - m.margin > tol + 1e-12
        ]
        if not todo:
            break
        new = run_cached([(c, m, a) for (c, m), a in todo], cache, **kw)
        for (pair, a), p in zip(todo, new, strict=True):
            mg = res[pair]
            mg.points.append(p)
            if ok(p):
                mg.margin = a
            else:
                mg.failed_above = a

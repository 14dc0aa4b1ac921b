"""The runs of the margin search: case 1 at a given disturbance amplitude, simulated in batches
of which only the metrics are kept."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import ttwr

CONTROLLERS: tuple[str, ...] = ("fldc", "rafldc-sat", "robust")
MODES: tuple[str, ...] = ("continuous", "sampled")
BASE_SCENARIO = "paper-case1"
#: Amplitude of the built-in case 1 [N·m].
CASE1_AMPLITUDE = 0.65
#: Runs per ``simulate_many`` call: each result holds ~10 MB of arrays (50,000 rows), so a
#: batch is submitted in chunks of this many runs and only the metrics are kept.
CHUNK = 48

#: ``(controller, mode)``.
Pair = tuple[str, str]


@dataclass(frozen=True)
class Point:
    """One run at amplitude ``amplitude`` [N·m]."""

    controller: str
    mode: str
    amplitude: float
    survived: bool
    t_end: float
    failure: str | None
    #: RMS e_y over 40–50 s [m] (over 40 s–t_end if the run stopped inside it), or None.
    rms_ey_40_50: float | None
    #: Whether the 40–50 s window is complete (the run reached 50 s).
    window_complete: bool


#: The runs already made, keyed ``(controller, mode, amplitude rounded to 1e-9)``.
PointCache = dict[tuple[str, str, float], Point]


def scenario_at(amplitude: float, base: str | ttwr.Scenario = BASE_SCENARIO) -> ttwr.Scenario:
    """``base`` with ``disturbance.amplitude`` = ``amplitude`` (shape, onset, level kept)."""
    s = ttwr.Scenario.resolve(base)
    dist = dict(s["disturbance"])
    dist["amplitude"] = float(amplitude)
    return s.replace(name=f"{s.name}-A{amplitude:.5f}", disturbance=dist)


def run_points(
    runs: Sequence[tuple[str, str, float]],
    *,
    base: str | ttwr.Scenario = BASE_SCENARIO,
    workers: int | None = None,
    progress: bool = False,
) -> list[Point]:
    """Simulate every ``(controller, mode, amplitude)`` with :func:`ttwr.simulate_many`
    (in chunks of :data:`CHUNK` runs, keeping only the metrics); results in input order."""
    out: list[Point] = []
    for k in range(0, len(runs), CHUNK):
        chunk = runs[k : k + CHUNK]
        batch = [
            {"scenario": scenario_at(a, base), "controller": c, "mode": m} for c, m, a in chunk
        ]
        results = ttwr.simulate_many(batch, workers=workers, progress=progress)
        for (c, m, a), r in zip(chunk, results, strict=True):
            w = r.window("40-50")
            out.append(
                Point(
                    controller=c,
                    mode=m,
                    amplitude=float(a),
                    survived=r.survived,
                    t_end=float(r.metrics["t_end"]),
                    failure=r.failure,
                    rms_ey_40_50=None if w is None else float(w["rms_ey"]),
                    window_complete=bool(w is not None and w.get("complete", False)),
                )
            )
        # The results hold the arrays: dropped before the next chunk runs.
        del results
    return out


def run_cached(
    runs: Sequence[tuple[str, str, float]], cache: PointCache | None, **kw: Any
) -> list[Point]:
    """:func:`run_points` (``kw`` passed on) for the runs not yet in ``cache``, each run once;
    every run's point, in input order. Without a cache every run is made."""
    if cache is None:
        return run_points(runs, **kw)
    key = [(c, m, round(a, 9)) for c, m, a in runs]
    missing = [k for k in dict.fromkeys(key) if k not in cache]
    for k, p in zip(missing, run_points(missing, **kw), strict=True):
        cache[k] = p
    return [cache[k] for k in key]

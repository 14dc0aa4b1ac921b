"""``ttwr.simulate`` against the unlogged Rust run in the same process (not part of the tests).

    python benches/python/bench_simulate.py [--rounds 7]

The 50 s ``paper-ideal`` FLDC continuous run three ways, taking turns round by round: through
``ttwr.simulate`` (every plant step recorded into numpy arrays, and with ``record_every=10``),
and as the Rust runner's summary-only run (``ttwr.sweep.batch.run_summaries``, one job on one
thread: the unlogged run, no record). Prints the median and min wall time of each and the
ratios to the Rust run (the issue's aim: ``simulate`` at most 1.15×).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import ttwr
from ttwr.sweep.batch import run_summaries


def main() -> int:
    """Times the three ways and prints one JSON object."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=7)
    args = p.parse_args()
    doc = json.loads(ttwr.Scenario.builtin("paper-ideal").to_json())
    job = {"scenario": doc, "controller": "fldc", "mode": "continuous", "mcap": None}
    ways: dict[str, Callable[[], object]] = {
        "rust_unlogged": lambda: run_summaries([job], workers=1),
        "simulate": lambda: ttwr.simulate("paper-ideal", controller="fldc"),
        "simulate_record_every_10": lambda: ttwr.simulate(
            "paper-ideal", controller="fldc", record_every=10
        ),
    }
    times: dict[str, list[float]] = {name: [] for name in ways}
    for way in ways.values():  # warm-up
        way()
    for r in range(args.rounds):
        order = list(ways) if r % 2 == 0 else list(reversed(ways))
        for name in order:
            start = time.perf_counter()
            ways[name]()
            times[name].append(time.perf_counter() - start)
    base = statistics.median(times["rust_unlogged"])
    report = {
        name: {
            "median_ms": round(statistics.median(t) * 1e3, 1),
            "min_ms": round(min(t) * 1e3, 1),
            "median_vs_rust_unlogged": round(statistics.median(t) / base, 3),
        }
        for name, t in times.items()
    }
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

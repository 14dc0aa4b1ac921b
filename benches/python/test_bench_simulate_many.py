"""Throughput of `ttwr.simulate_many` on one worker against every core (pytest-benchmark).

Run: `.venv/bin/python -m pytest benches/python/test_bench_simulate_many.py --benchmark-only`
(or with `-s` to print the speed-up). Eight 20 s `paper-ideal` FLDC runs per round.
"""

from __future__ import annotations

import os

import pytest

import ttwr

RUNS = 8
SCENARIO = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=20.0, windows=[[0.0, 20.0]])
_times: dict[int, float] = {}


@pytest.mark.parametrize("workers", [1, os.cpu_count() or 1])
def test_simulate_many_throughput(benchmark, workers: int) -> None:  # type: ignore[no-untyped-def]
    runs = [(SCENARIO, "fldc")] * RUNS
    results = benchmark.pedantic(
        ttwr.simulate_many, args=(runs,), kwargs={"workers": workers}, rounds=5, iterations=1
    )
    assert all(r.survived for r in results)
    _times[workers] = benchmark.stats.stats.min
    if len(_times) == 2:
        one, many = _times[1], _times[max(_times)]
        print(
            f"\nsimulate_many: {RUNS / one:.1f} runs/s on 1 worker, {RUNS / many:.1f} runs/s on "
            f"{max(_times)} workers: speed-up {one / many:.2f}x"
        )

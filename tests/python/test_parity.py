"""The Python API and the `ttwr-sim` binary give the same metrics for the same runs."""

from __future__ import annotations

import json
from pathlib import Path

import ttwr


def test_simulate_matches_the_binary(paper_out: Path) -> None:
    binary = json.loads((paper_out / "summary.json").read_text())
    runs = [(b["scenario"], b["controller"], b["mode"]) for b in binary]
    ours = ttwr.simulate_many(runs)
    for b, r in zip(binary, ours, strict=True):
        assert r.metrics == b, f"{b['scenario']} / {b['controller']}"


def test_read_control_log_matches_the_binary_summary(paper_out: Path) -> None:
    binary = json.loads((paper_out / "summary.json").read_text())
    b = next(
        x for x in binary if x["scenario"] == "paper-case1" and x["controller"] == "rafldc-sat"
    )
    back = ttwr.read_control_log(paper_out / "paper-case1__rafldc-sat__continuous.mcap")
    assert back.metrics["windows"] == b["windows"] and back.metrics["failure"] == b["failure"]

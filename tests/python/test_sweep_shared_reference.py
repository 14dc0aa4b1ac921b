"""The reference shared by the runs of a batch (docs/sweep-reference-cache.md): a batch whose
runs share their trajectories gives each run the very ``summary.json`` entry (the same JSON
text) that it gives run alone, where nothing is shared."""

from __future__ import annotations

import json
from typing import Any

from ttwr import _ttwr
from ttwr.sweep import SweepSpec

# Two trajectories (the paper path's R) × two plants, every controller, both modes: 32 runs,
# each trajectory's 16 interleaved with the other's.
MIXED: dict[str, Any] = {
    "scenario": "paper-case1",
    "controllers": ["fldc", "rafldc", "rafldc-sat", "robust"],
    "modes": ["continuous", "sampled"],
    "seed": 5,
    "set": {"duration_s": 4.0, "disturbance.onset_s": 1.0},
    "axes": [
        {"path": "plant.m0_kg", "values": [0.8, 1.1]},
        {"path": "trajectory.r", "values": [20.0, 18.0]},
    ],
}


def test_a_shared_batch_gives_each_run_its_summary_alone() -> None:
    jobs = [r.job() for r in SweepSpec.from_dict(MIXED).runs()]
    assert len(jobs) == 32
    assert len({json.dumps(j["scenario"]["trajectory"], sort_keys=True) for j in jobs}) == 2
    batch = json.loads(_ttwr.run_summaries(json.dumps(jobs), 2, None))
    for job, entry in zip(jobs, batch, strict=True):
        # A batch of one shares nothing.
        (alone,) = json.loads(_ttwr.run_summaries(json.dumps([job]), 1, None))
        assert json.dumps(entry) == json.dumps(alone), (job["controller"], job["mode"])
    assert any(e["survived"] for e in batch) and not all(e["survived"] for e in batch)

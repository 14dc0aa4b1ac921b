"""Logs cut short (a killed run) read back chunk by chunk, marked truncated; hostile bytes raise
TtwrError, never abort the interpreter; recover_mcap rewrites a cut log as a valid one."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

import ttwr


@pytest.fixture(scope="module")
def long_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ttwr.SimResult]:
    path = tmp_path_factory.mktemp("logs") / "run.mcap"
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=12.0)
    ttwr.simulate(s, controller="fldc", mcap=path)
    return path, ttwr.read_control_log(path)


def test_a_cut_log_gives_its_complete_chunks_marked_truncated(
    long_log: tuple[Path, ttwr.SimResult], tmp_path: Path
) -> None:
    path, full = long_log
    assert full.metrics["truncated"] is False
    assert full.metrics["read_status"]["complete"] is True
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 3 // 4])
    part = ttwr.read_control_log(cut)
    assert part.metrics["truncated"] is True
    assert 0 < len(part) < len(full)
    assert "truncated" in part.metrics["failure"]
    np.testing.assert_array_equal(part.q, full.q[: len(part)])
    n = ttwr.recover_mcap(cut)
    fixed = ttwr.read_control_log(tmp_path / "cut.recovered.mcap")
    assert fixed.metrics["truncated"] is False and len(fixed) == len(part)
    assert n == part.metrics["read_status"]["messages"]
    assert fixed.metrics["metadata"]["recovery"]["source_complete"] == "false"


def test_hostile_bytes_raise_ttwr_error_or_read_truncated(
    long_log: tuple[Path, ttwr.SimResult], tmp_path: Path
) -> None:
    path, full = long_log
    data = path.read_bytes()
    rng = random.Random(7)
    target = tmp_path / "hostile.mcap"
    outcomes = {"read": 0, "error": 0}
    for trial in range(60):
        if trial % 3 == 0:
            b = data[: rng.randrange(len(data))]
        elif trial % 3 == 1:
            mutable = bytearray(data)
            for _ in range(rng.randint(1, 8)):
                mutable[rng.randrange(len(mutable))] ^= rng.randint(1, 255)
            b = bytes(mutable)
        else:
            b = b"\x89MCAP0\r\n" + rng.randbytes(rng.randrange(10_000))
        target.write_bytes(b)
        try:
            r = ttwr.read_control_log(target)
        except ttwr.TtwrError as e:
            assert "hostile.mcap" in str(e)
            outcomes["error"] += 1
        else:
            assert len(r) <= len(full)
            outcomes["read"] += 1
    assert outcomes["read"] > 0 and outcomes["error"] > 0

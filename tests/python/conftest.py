"""Shared fixtures of the Python test suite."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def ttwr_sim_binary() -> Path:
    """The release `ttwr-sim` binary, built if the test command has not built it yet."""
    exe = ROOT / "target" / "release" / "ttwr-sim"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "ttwr-sim"], cwd=ROOT, check=True, env=os.environ
        )
    return exe


@pytest.fixture(scope="session")
def paper_out(tmp_path_factory: pytest.TempPathFactory, ttwr_sim_binary: Path) -> Path:
    """A `ttwr-sim paper` output folder (24 runs, MCAP logs and summary.json)."""
    out = tmp_path_factory.mktemp("paper")
    subprocess.run([str(ttwr_sim_binary), "paper", "--out", str(out)], check=True)
    return out

"""A sweep's size before it runs: counted without generating, refused over the limit with
little memory, generated lazily with the same draws as generated whole, and its plan."""

from __future__ import annotations

import copy
import itertools
import json
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ttwr
from ttwr.sweep import MAX_RUNS, Axis, SweepSpec, plan, sweep
from ttwr.sweep.paths import set_path, with_path

BILLION = """
scenario = "paper-case1"
controllers = ["robust"]
[[axes]]
path = "plant.m0_kg"
uniform = [0.8, 1.2]
samples = 1000000000
[[axes]]
path = "disturbance.amplitude"
values = [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8, 2.1]
"""


def test_a_billion_runs_are_counted_not_generated() -> None:
    spec = SweepSpec.from_toml(BILLION)
    assert spec.count() == 8 * 10**9 > MAX_RUNS
    # The first runs come without the rest being made: memory for a chunk, not the sweep.
    tracemalloc.start()
    first = list(itertools.islice(spec.iter_runs(chunk=64), 200))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert [r.index for r in first[:3]] == [0, 1, 2] and len({r.key for r in first}) == 200
    assert peak < 64 * 2**20, peak


_PEAK_OF_CLI = """
import runpy, sys
sys.argv = ["ttwr", *sys.argv[1:]]
try:
    runpy.run_module("ttwr", run_name="__main__")
except SystemExit as e:
    code = e.code
else:
    code = 0
with open("/proc/self/status") as f:
    peak = next(line for line in f if line.startswith("VmHWM:"))
print(peak.split()[1], file=sys.stdout)
sys.exit(code)
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads its peak from /proc")
def test_a_billion_runs_are_refused_in_one_line_with_little_memory(tmp_path: Path) -> None:
    spec = tmp_path / "big.toml"
    spec.write_text(BILLION)
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            _PEAK_OF_CLI,
            "sweep",
            os.fspath(spec),
            "--out",
            os.fspath(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "8,000,000,000 runs is over the limit of 1,000,000" in lines[0]
    assert "--max-runs" in lines[0]
    assert not (tmp_path / "o").exists()
    # The child's own peak (VmHWM of its address space; ru_maxrss of a child would carry the
    # parent's peak across exec).
    peak_kib = int(done.stdout.strip().splitlines()[-1])
    assert peak_kib <= 200 * 1024, peak_kib


def test_the_limit_is_an_option_and_bad_limits_are_named() -> None:
    small = {
        "scenario": "paper-case1",
        "axes": [{"path": "plant.m0_kg", "linspace": [0.9, 1.1, 5]}],
    }
    with pytest.raises(ttwr.TtwrError, match="5 runs is over the limit of 4"):
        sweep(small, max_runs=4, progress=False)
    with pytest.raises(ttwr.TtwrError, match="`max_runs` must be a whole number"):
        sweep(small, max_runs=0, progress=False)


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(["uniform", "normal", "loguniform", "linspace", "logspace", "values"]),
    n=st.integers(1, 300),
    size=st.integers(1, 70),
    seed=st.integers(0, 2**32),
)
def test_values_drawn_in_chunks_are_the_values_drawn_whole(
    kind: str, n: int, size: int, seed: int
) -> None:
    args: dict[str, tuple[Any, ...]] = {
        "uniform": (0.5, 2.0),
        "normal": (1.0, 0.3),
        "loguniform": (0.01, 10.0),
        "linspace": (-1.0, 3.0, n),
        "logspace": (-2.0, 1.0, n),
        "values": tuple(range(n)),
    }
    axis = Axis(
        "plant.m0_kg",
        kind,
        args[kind],
        samples=n if kind in ("uniform", "normal", "loguniform") else None,
    )
    rng = np.random.default_rng([seed, 3])
    whole: Any = {
        "uniform": lambda: rng.uniform(0.5, 2.0, n),
        "normal": lambda: rng.normal(1.0, 0.3, n),
        "loguniform": lambda: np.exp(rng.uniform(np.log(0.01), np.log(10.0), n)),
        "linspace": lambda: np.linspace(-1.0, 3.0, n),
        "logspace": lambda: np.logspace(-2.0, 1.0, n),
        "values": lambda: list(range(n)),
    }[kind]()
    chunked = [v for c in axis.chunks(seed, 3, size=size) for v in c]
    assert chunked == [v if kind == "values" else float(v) for v in whole]
    assert axis.count == n


PATHS = ["plant.m0_kg", "initial.q", "initial.q[2]", "disturbance", "controller.sample_period_s"]


@settings(max_examples=40, deadline=None)
@given(path=st.sampled_from(PATHS), value=st.floats(-5, 5))
def test_with_path_is_set_path_on_a_copy_and_leaves_the_base_alone(path: str, value: float) -> None:
    base = ttwr.Scenario.resolve("paper-case1").to_dict()
    frozen = json.dumps(base, sort_keys=True)
    if path == "initial.q":
        new: Any = [value] * len(base["initial"]["q"])
    elif path == "disturbance":
        new = {"amplitude": value}
    else:
        new = value
    expected = copy.deepcopy(base)
    set_path(expected, path, new)
    assert with_path(base, path, new) == expected
    assert json.dumps(base, sort_keys=True) == frozen


def test_lazy_runs_are_the_runs_and_every_controller_shares_a_point() -> None:
    spec = SweepSpec.from_dict(
        {
            "scenario": "paper-case1",
            "controllers": ["fldc", "robust"],
            "modes": ["continuous", "sampled"],
            "axes": [
                {"path": "plant.m0_kg", "uniform": [0.9, 1.1], "samples": 5},
                {"path": "disturbance.amplitude", "values": [0.0, 0.5]},
            ],
        }
    )
    lazy = list(spec.iter_runs(chunk=3))
    runs = spec.runs()
    assert sorted(r.index for r in lazy) == list(range(spec.count())) == [r.index for r in runs]
    assert len({r.key for r in runs}) == 40
    points = spec.points()
    for r in runs:  # run i is controller-mode (i // 10) at point i % 10
        assert r.values == points[r.index % 10]


def test_the_plan_counts_what_is_stored_and_changes_nothing(tmp_path: Path) -> None:
    spec = {
        "scenario": "paper-case1",
        "set": {"duration_s": 1.0},
        "axes": [{"path": "plant.m0_kg", "linspace": [0.9, 1.1, 4]}],
    }
    out = tmp_path / "o"
    first = plan(spec, out=out, workers=2)
    assert (first.runs, first.stored, first.to_run, first.threads) == (4, 0, 4, 2)
    assert first.run_s is not None and first.run_s > 0 and first.table_bytes
    assert "4 runs (0 stored, 4 to run) on 2 threads: about" in first.describe()
    assert not out.exists()
    sweep(
        {**spec, "axes": [{"path": "plant.m0_kg", "linspace": [0.9, 1.1, 4]}]},
        out=out,
        progress=False,
    )
    done = plan(spec, out=out)
    assert (done.stored, done.to_run) == (4, 0) and done.describe().endswith("nothing to run")
    dry = subprocess.run(
        [
            sys.executable,
            "-m",
            "ttwr",
            "sweep",
            os.fspath(_write(tmp_path, spec)),
            "--out",
            os.fspath(out),
            "--dry-run",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert dry.stdout.strip() == "sweep: 4 runs (4 stored, 0 to run): nothing to run"


def test_the_plan_is_said_before_the_runs(capsys: pytest.CaptureFixture[str]) -> None:
    spec = {
        "scenario": "paper-case1",
        "set": {"duration_s": 1.0},
        "axes": [{"path": "plant.m0_kg", "values": [1.0, 1.1]}],
    }
    sweep(spec, progress=True, workers=1)
    err = capsys.readouterr().err
    assert err.startswith("sweep: 2 runs (0 stored, 2 to run) on 1 threads: about ")


def _write(folder: Path, spec: dict[str, Any]) -> Path:
    axis = spec["axes"][0]
    text = (
        f'scenario = "{spec["scenario"]}"\n[set]\nduration_s = {spec["set"]["duration_s"]}\n'
        f'[[axes]]\npath = "{axis["path"]}"\nlinspace = {axis["linspace"]}\n'
    )
    path = folder / "spec.toml"
    path.write_text(text)
    return path

"""Sweeps on a real Dask ``LocalCluster`` (2 worker processes, 1 thread each): the same table
as in-process, a worker killed mid-sweep, the client interrupted mid-sweep and the sweep
re-run, a failing run as a row."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]
import pytest

import ttwr
import ttwr.sweep.distributed as sweep_dask
from ttwr.sweep import LostBatches, SweepWarning, read_table, sweep

distributed: Any = pytest.importorskip("distributed")

# 2 controllers x 6 x 4 = 48 runs of 8 s (paper-ideal survives them): a few seconds on 2 cores.
LONG: dict[str, Any] = {
    "scenario": "paper-ideal",
    "controllers": ["fldc", "rafldc-sat"],
    "seed": 5,
    "set": {"duration_s": 8.0},
    "axes": [
        {"path": "plant.m0_kg", "uniform": [0.7, 1.1], "samples": 6},
        {"path": "plant.d0_m", "linspace": [0.0, 0.03, 4]},
    ],
    "batch_size": 2,
}


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _sorted(df: pd.DataFrame) -> pd.DataFrame:
    return df.sort_values("key").reset_index(drop=True)


def test_dask_gives_the_identical_table_as_in_process(client: Any, tmp_path: Path) -> None:
    short = {**LONG, "set": {"duration_s": 2.0}}
    on_dask = sweep(short, client=client, out=tmp_path, progress=False)
    local = sweep(short, progress=False)
    assert on_dask.attrs["ran"] == 48
    pd.testing.assert_frame_equal(_sorted(on_dask), _sorted(local))
    pd.testing.assert_frame_equal(on_dask, local)  # both ordered by run


def test_a_worker_killed_mid_sweep_every_key_exactly_once(client: Any, tmp_path: Path) -> None:
    pids = list(client.run(os.getpid).values())
    table = tmp_path / "table"
    killed: list[int] = []

    def kill_one_when_started() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if table.is_dir() and len(list(table.glob("part-*.parquet"))) >= 2:
                killed.append(len(list(table.glob("part-*.parquet"))))
                os.kill(pids[0], signal.SIGKILL)
                return
            time.sleep(0.005)

    killer = threading.Thread(target=kill_one_when_started)
    killer.start()
    with pytest.warns(SweepWarning, match="left the cluster"):
        df = sweep(LONG, client=client, out=tmp_path, progress=False)
    killer.join()
    assert killed and killed[0] < 24, "the worker was not killed mid-sweep"
    assert len(df) == 48 and df["key"].is_unique
    stored = pd.concat([pq.read_table(p).to_pandas() for p in table.glob("part-*.parquet")])
    assert len(stored) == 48 and stored["key"].is_unique
    client.wait_for_workers(2, timeout=60)


_INTERRUPTED = """
import sys, distributed
from ttwr.sweep import sweep
spec = {spec!r}
if __name__ == "__main__":
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    with cluster, distributed.Client(cluster) as c:
        try:
            sweep(spec, client=c, out=sys.argv[1], progress=False)
        except KeyboardInterrupt:
            sys.exit(130)
"""


def test_client_interrupted_then_rerun_runs_only_missing_keys(client: Any, tmp_path: Path) -> None:
    script = tmp_path / "run.py"
    script.write_text(_INTERRUPTED.format(spec=LONG))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, str(script), str(out)], env=env)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((out / "table").glob("part-*.parquet"))) >= 3:
                break
            time.sleep(0.005)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 130, "the sweep ended before it could be interrupted"
    finally:
        if proc.poll() is None:
            proc.kill()
    # Only whole Parquet files are left, each readable.
    assert not list((out / "table").glob("*.tmp"))
    stored_before = read_table(out)
    assert 0 < len(stored_before) < 48 and stored_before["key"].is_unique
    df = sweep(LONG, client=client, out=out, progress=False)
    assert df.attrs == {"ran": 48 - len(stored_before), "reused": len(stored_before)}
    assert len(df) == 48 and df["key"].is_unique
    assert set(stored_before["key"]) <= set(df["key"])


def test_a_failing_run_is_a_row_on_dask_and_its_worker_writes_its_log(
    client: Any, tmp_path: Path
) -> None:
    spec = {
        "scenario": "paper-ideal",
        "controllers": ["fldc"],
        "set": {"duration_s": 1.0},
        # 1e300 m passes validation (positions are unbounded); the controller's inputs become
        # non-finite at once.
        "axes": [{"path": "initial.q[0]", "values": [0.0, 1e300, 0.1]}],
        "batch_size": 3,
        "logs": "failed",
    }
    df = sweep(spec, client=client, out=tmp_path, progress=False)
    assert list(df["survived"]) == [True, False, True]
    assert "non-finite" in df["failure"].iloc[1]
    assert [p.stem for p in (tmp_path / "logs").glob("*.mcap")] == [df["key"].iloc[1]]


def _worker_settings() -> dict[str, Any]:
    import dask

    from ttwr.sweep.cluster import SWEEP_DASK_CONFIG

    return {key: dask.config.get(key) for key in SWEEP_DASK_CONFIG}


def test_local_cluster_hands_the_sweep_settings_to_its_workers(tmp_path: Path) -> None:
    from ttwr.sweep import SWEEP_DASK_CONFIG, local_cluster

    short = {**LONG, "set": {"duration_s": 1.0}}
    with local_cluster(2) as cluster, distributed.Client(cluster) as c:
        assert len(cluster.workers) == 2
        settings = list(c.run(_worker_settings).values())
        assert settings == [SWEEP_DASK_CONFIG, SWEEP_DASK_CONFIG]
        assert SWEEP_DASK_CONFIG["distributed.worker.profile.enabled"] is False
        on_dask = sweep(short, client=c, out=tmp_path, progress=False)
    pd.testing.assert_frame_equal(on_dask, sweep(short, progress=False))


def test_the_documented_dask_settings_are_the_ones_local_cluster_uses() -> None:
    import re

    import dask
    import yaml  # type: ignore[import-untyped,unused-ignore]

    from ttwr.sweep import SWEEP_DASK_CONFIG

    doc = (Path(__file__).parents[2] / "docs" / "sweeps.md").read_text(encoding="utf-8")
    block = re.search(r"```yaml\n(.*?)```", doc, re.S)
    assert block, "docs/sweeps.md has no yaml block"
    documented = dask.config.expand_environment_variables(yaml.safe_load(block.group(1)))
    for key, value in SWEEP_DASK_CONFIG.items():
        node: Any = documented
        for part in key.split("."):
            node = node[part]
        assert node == value, key
        env = "DASK_" + "__".join(key.upper().replace("-", "_").split("."))
        assert f"{env}={value}" in doc, env


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_scheduler_killed_mid_sweep_is_said_and_a_resume_completes(tmp_path: Path) -> None:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--port",
            str(port),
            "--dashboard-address",
            ":0",
        ],
        **quiet,
    )
    workers = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                address,
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            **quiet,
        )
        for _ in range(2)
    ]
    out = tmp_path / "out"

    def kill_scheduler_mid_sweep() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if len(list((out / "table").glob("part-*.parquet"))) >= 2:
                scheduler.kill()
                return
            time.sleep(0.005)

    try:
        c = distributed.Client(address, timeout=60)
        c.wait_for_workers(2, timeout=60)
        killer = threading.Thread(target=kill_scheduler_mid_sweep)
        killer.start()
        with pytest.raises(ttwr.TtwrError, match=f"lost the Dask scheduler at {address}"):
            sweep(LONG, client=c, out=out, progress=False)
        killer.join()
        c.close(timeout=2)
    finally:
        for p in [scheduler, *workers]:
            p.kill()
            p.wait()
    stored = read_table(out)
    assert 0 < len(stored) < 48, "the scheduler was not killed mid-sweep"
    df = sweep(LONG, out=out, progress=False)
    assert df.attrs == {"ran": 48 - len(stored), "reused": len(stored)}
    assert len(df) == 48 and df["key"].is_unique
    assert len(pd.read_parquet(out / "table")) == 48


def test_a_batch_that_fails_on_every_try_is_said_the_rest_stored_and_a_resume_runs_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    short = {**LONG, "set": {"duration_s": 1.0}}
    doomed = sweep(short, progress=False)["key"].iloc[7]
    real = sweep_dask.run_batch

    def out_of_memory_on_one(batch: Any, logs: str, threads: Any = None) -> Any:
        if any(r.key == doomed for r in batch):
            raise MemoryError("worker ran out of memory")
        return real(batch, logs, threads)

    monkeypatch.setattr(sweep_dask, "run_batch", out_of_memory_on_one)
    out = tmp_path / "out"
    with distributed.Client(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as c:
        with pytest.warns(SweepWarning, match=r"a batch of 2 runs .* failed 4 times .*MemoryError"):
            with pytest.raises(LostBatches, match="2 runs could not run"):
                sweep(short, client=c, out=out, progress=False)
    monkeypatch.setattr(sweep_dask, "run_batch", real)
    assert len(read_table(out)) == 46
    df = sweep(short, out=out, progress=False)
    assert df.attrs == {"ran": 2, "reused": 46} and df["key"].is_unique

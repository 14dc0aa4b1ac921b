"""Sweeps in-process: the table, the Parquet store and its resume, logs, failing runs as rows,
the command line and the figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]
import pytest

import ttwr
import ttwr.sweep
from ttwr.__main__ import main
from ttwr.sweep import SweepSpec, read_table, sweep
from ttwr.sweep.batch import run_summaries

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"

SMALL: dict[str, Any] = {
    "scenario": "paper-case1",
    "controllers": ["fldc", "rafldc-sat"],
    "seed": 3,
    "set": {"duration_s": 3.0, "disturbance.onset_s": 0.0},
    "axes": [
        {"path": "disturbance.amplitude", "values": [0.0, 0.3]},
        {"path": "plant.m0_kg", "uniform": [0.8, 1.0], "samples": 2},
    ],
    "batch_size": 3,
}


def test_the_issue_sweep_runs_one_row_per_run_with_the_summary_metrics() -> None:
    # ttwr.sweep is callable (type checkers see the module: ttwr.sweep.sweep is the function).
    df = ttwr.sweep(EXAMPLES / "issue.toml", progress=False)  # type: ignore[operator]
    assert len(df) == 24 and df["key"].is_unique and list(df["run"]) == list(range(24))
    spec = SweepSpec.from_toml(EXAMPLES / "issue.toml")
    # Each row is that run's summary: the same numbers as simulate() of its scenario.
    for i in (0, 17):
        run = spec.runs()[i]
        row = df.iloc[i]
        assert row["key"] == run.key
        one = ttwr.simulate(
            ttwr.Scenario(**run.scenario), controller=ttwr.Controller(run.controller)
        )
        m = one.metrics
        assert bool(row["survived"]) == m["survived"] and row["t_end"] == m["t_end"]
        if m["failure"] is None:
            assert pd.isna(row["failure"])
        else:
            assert row["failure"] == m["failure"]
        # The 30 s runs' windows are paper-case1's 0-50, 25-50, 40-50 fitted to 30 s.
        assert row["0-30/rms_ey"] == m["windows"]["0-30"]["rms_ey"]
        assert row["0-30/max_abs_tau_cmd_l"] == m["windows"]["0-30"]["max_abs_tau_cmd"][1]
        assert row["gamma_hat_0"] == m["gamma_hat"][0]
    # The undisturbed runs survive their 30 s.
    calm = df[df["disturbance.amplitude"] == 0.0]
    assert calm["survived"].all() and (calm["t_end"] == 30.0).all()


def test_out_folder_stores_parquet_and_a_rerun_runs_nothing(tmp_path: Path) -> None:
    out = tmp_path / "sw"
    df = sweep(SMALL, out=out, progress=False)
    assert df.attrs == {"ran": 8, "reused": 0}
    parts = sorted((out / "table").glob("part-*.parquet"))
    assert len(parts) == 3  # batches of 3: 3 + 3 + 2
    assert sum(pq.read_table(p).num_rows for p in parts) == 8
    again = sweep(SMALL, out=out, progress=False)
    assert again.attrs == {"ran": 0, "reused": 8}
    pd.testing.assert_frame_equal(again, df)
    assert len(list((out / "table").glob("part-*"))) == 3
    pd.testing.assert_frame_equal(read_table(out), df)


def test_an_interrupted_sweep_resumes_only_the_missing_keys(tmp_path: Path) -> None:
    out = tmp_path / "sw"
    full = sweep(SMALL, out=out, progress=False)
    parts = sorted((out / "table").glob("part-*.parquet"))
    lost = pq.read_table(parts[1]).column("key").to_pylist()
    parts[1].unlink()
    # A write the interruption cut short leaves only a temporary file: removed, never read.
    (out / "table" / "part-cut.parquet.tmp").write_bytes(b"PAR1 half")
    again = sweep(SMALL, out=out, progress=False)
    assert again.attrs == {"ran": len(lost), "reused": 8 - len(lost)}
    assert not list((out / "table").glob("*.tmp"))
    stored = read_table(out)
    assert stored["key"].is_unique and len(stored) == 8
    pd.testing.assert_frame_equal(stored, full)


def test_a_write_interrupted_mid_file_leaves_no_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "sw"
    real_write = pq.write_table
    calls: list[int] = []

    def interrupted_on_the_second_part(table: Any, where: Any, **kw: Any) -> None:
        calls.append(1)
        if len(calls) == 2:
            Path(where).write_bytes(b"PAR1 half")  # what a write cut short leaves
            raise KeyboardInterrupt
        real_write(table, where, **kw)

    monkeypatch.setattr(pq, "write_table", interrupted_on_the_second_part)
    with pytest.raises(KeyboardInterrupt):
        sweep(SMALL, out=out, progress=False)
    assert not list((out / "table").glob("*.tmp"))
    assert len(list((out / "table").glob("part-*.parquet"))) == 1
    monkeypatch.setattr(pq, "write_table", real_write)
    again = sweep(SMALL, out=out, progress=False)
    # The first part holds the first batch and the run measured before it (3 + 1).
    assert again.attrs == {"ran": 8 - 4, "reused": 4}


def test_a_folder_of_another_sweep_is_refused(tmp_path: Path) -> None:
    sweep(SMALL, out=tmp_path, progress=False)
    other = {**SMALL, "seed": 4}
    with pytest.raises(ttwr.TtwrError, match="holds another sweep"):
        sweep(other, out=tmp_path, progress=False)


def test_failing_runs_are_rows_with_their_failure_and_the_batch_is_kept(tmp_path: Path) -> None:
    spec = {
        "scenario": "paper-ideal",
        "controllers": ["fldc"],
        "set": {"duration_s": 2.0},
        # 3.0 rad: a hitch angle the controller refuses at t = 0; 1e300 m: validation lets it
        # through (positions are not bounded), the controller's inputs become non-finite.
        "axes": [
            {"path": "initial.q[3]", "values": [1.2566370614359172, 3.0]},
            {"path": "initial.q[0]", "values": [0.0, 1e300]},
        ],
        "batch_size": 4,
        "logs": "failed",
    }
    df = sweep(spec, out=tmp_path, progress=False)
    assert len(df) == 4
    ok = df[(df["initial.q[3]"] < 2) & (df["initial.q[0]"] == 0.0)]
    assert ok["survived"].all() and ok["failure"].isna().all() and (ok["t_end"] == 2.0).all()
    bad = df[~df.index.isin(ok.index)]
    assert (~bad["survived"]).all() and len(bad) == 3
    assert bad["failure"].str.contains("jackknife|non-finite").all()
    assert bad["failure"].str.contains("non-finite").any()
    # logs = "failed": a log for each failed run, none for the one that survived.
    logs = {p.stem for p in (tmp_path / "logs").glob("*.mcap")}
    assert logs == set(bad["key"])
    log = ttwr.read_control_log(tmp_path / "logs" / f"{bad['key'].iloc[0]}.mcap")
    assert log.metrics["survived"] is False


def test_a_job_that_cannot_be_set_up_is_an_entry_not_a_lost_batch() -> None:
    good = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=1.0).to_dict()
    nan_mass = {**good, "plant": {**good["plant"], "m0_kg": None}}
    jobs: list[dict[str, Any]] = [
        {"scenario": good, "controller": "fldc", "mode": "continuous"},
        {"scenario": nan_mass, "controller": "fldc", "mode": "continuous"},
        {"scenario": good, "controller": "pid", "mode": "continuous"},
        {"controller": "fldc", "mode": "continuous"},
        {"scenario": good, "controller": "fldc", "mode": "continuous"},
    ]
    out = run_summaries(jobs, 2)
    assert [e["survived"] for e in out] == [True, False, False, False, True]
    assert "m0_kg" in out[1]["failure"]
    assert "unknown controller `pid`" in out[2]["failure"]
    assert "no `scenario`" in out[3]["failure"]
    with pytest.raises(ttwr.TtwrError, match="JSON list"):
        ttwr._ttwr.run_summaries("{", None, None)


def test_logs_need_an_output_folder() -> None:
    with pytest.raises(ValueError, match="needs an output folder"):
        sweep({**SMALL, "logs": "all"}, progress=False)


def test_logs_all_writes_every_run(tmp_path: Path) -> None:
    spec = {**SMALL, "controllers": ["fldc"], "axes": SMALL["axes"][:1], "logs": "all"}
    df = sweep(spec, out=tmp_path, progress=False)
    assert {p.stem for p in (tmp_path / "logs").glob("*.mcap")} == set(df["key"])


def test_progress_bar_reports_runs_per_second(capsys: pytest.CaptureFixture[str]) -> None:
    sweep(SMALL, progress=True)
    err = capsys.readouterr().err
    assert "8/8" in err and "run/s" in err


def test_command_line_runs_resumes_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "small.toml"
    spec.write_text(
        'scenario = "paper-case1"\ncontrollers = ["fldc", "rafldc-sat"]\nseed = 1\n'
        "[set]\nduration_s = 2.0\n"
        '[[axes]]\npath = "disturbance.amplitude"\nvalues = [0.0, 0.5]\n'
        '[[axes]]\npath = "controller.sample_period_s"\nlogspace = [-3, -2, 2]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "8 runs (8 ran, 0 already stored)" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    assert "8 runs (0 ran, 8 already stored)" in capsys.readouterr().out
    assert main(["plot", str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert sorted(Path(w).name for w in written) == [
        "hist_rms_ey.png",
        "map_rms_ey.png",
        "map_rms_ey_latest.png",  # 2 s runs: the widest window 0-2 s, the latest 1.6-2 s
        "map_survived.png",
    ]
    assert all(Path(w).stat().st_size > 5000 for w in written)
    spec.write_text('[[axes]]\npath = "plant.mass"\nvalues = [1.0]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o2"), "--quiet"]) == 2
    assert "unknown scenario field `plant.mass`" in capsys.readouterr().err
    assert json.loads((out / "sweep.json").read_text())["spec"]["seed"] == 1


def test_batch_sizes_keep_scheduling_small_and_every_thread_busy() -> None:
    from ttwr.sweep.runner import batch_size_for, batches, local_batch_size_for

    # 10,000 runs on 2 worker threads: 64 batches of 157 runs (~6 s each), not 10,000 tasks.
    assert batch_size_for(10_000, 2) == 157
    assert batch_size_for(24, 2) == 8 and batch_size_for(10**7, 2) == 1000
    assert local_batch_size_for(10_000, 2) == 1000 and local_batch_size_for(24, 2) == 16
    parts = list(batches(list(range(10)), 4))
    assert parts == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]

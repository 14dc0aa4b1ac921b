"""MCAP logs of ttwr-sim read back with an independent reader (the Python `mcap` package and
google.protobuf through mcap-protobuf-support): message counts, times, schemas, metadata."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import ttwr


def _read(path: Path):  # type: ignore[no-untyped-def]
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        controls = [
            (msg.log_time, decoded)
            for _, _, msg, decoded in reader.iter_decoded_messages(topics=["/ttwr/control"])
        ]
    return summary, metadata, controls


def test_every_paper_log_is_complete_and_timed(paper_out: Path) -> None:
    summary = json.loads((paper_out / "summary.json").read_text())
    assert len(summary) == 24
    for run in summary:
        path = paper_out / f"{run['scenario']}__{run['controller']}__{run['mode']}.mcap"
        with open(path, "rb") as f:
            reader = make_reader(f)
            s = reader.get_summary()
            assert s is not None, f"{path.name} was not finished"
            counts = {
                s.channels[cid].topic: n for cid, n in s.statistics.channel_message_counts.items()
            }
            schemas = {
                s.channels[cid].topic: s.schemas[s.channels[cid].schema_id].name
                for cid in s.channels
            }
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        # the 0-50 window exists iff at least one sample was logged
        logged = run["windows"]["0-50"] is not None
        expected = round(run["t_end"] / 1e-3) + 1 if logged else 0
        assert counts.get("/ttwr/control", 0) == expected, path.name
        assert schemas["/tf"] == "foxglove.FrameTransforms"
        assert schemas["/scene"] == "foxglove.SceneUpdate"
        assert schemas["/ttwr/control"] == "ttwr.ControlLoop"
        assert json.loads(metadata["result"]["survived"]) == run["survived"]
        assert metadata["ttwr"]["scenario"] == run["scenario"]
        assert "toml" in metadata["scenario_toml"]


def test_control_messages_decode_with_google_protobuf(
    tmp_path: Path, ttwr_sim_binary: Path
) -> None:
    out = tmp_path / "ideal.mcap"
    subprocess.run(
        [str(ttwr_sim_binary), "run", "paper-ideal", "--controller", "fldc", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    _, metadata, controls = _read(out)
    assert len(controls) == 50_001
    times = [t for t, _ in controls]
    assert times == [k * 1_000_000 for k in range(50_001)], "integer ns from the step counter"
    first, last = controls[0][1], controls[-1][1]
    assert first.t == 0.0 and last.t == pytest.approx(50.0)
    assert first.x == pytest.approx(0.35) and first.y == pytest.approx(-0.58)
    assert [f.name for f in type(first).DESCRIPTOR.fields] == ttwr.FIELDS
    back = ttwr.read_control_log(out)
    assert back.q[-1, 0] == last.x and back.tau_cmd[-1, 1] == last.tau_cmd_l
    assert metadata["ttwr"]["controller"] == "fldc"


def test_zstd_logs_read_back_with_both_readers(tmp_path: Path, ttwr_sim_binary: Path) -> None:
    out = tmp_path / "ideal-zstd.mcap"
    command = [str(ttwr_sim_binary), "run", "paper-ideal", "--controller", "fldc", "--out"]
    subprocess.run([*command, str(out), "--compression", "zstd"], check=True, capture_output=True)
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        decoded = reader.iter_decoded_messages(topics=["/ttwr/control"])
        first = next(iter(decoded))[3]
    back = ttwr.read_control_log(out)
    assert back.q.shape[0] == 50_001
    assert back.q[0, 0] == first.x and back.tau_cmd[0, 1] == first.tau_cmd_l

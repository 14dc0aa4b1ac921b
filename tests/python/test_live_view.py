"""``ttwr.simulate(..., live=...)``: a real WebSocket client (``websockets``, the Foxglove
protocol ``foxglove.sdk.v1``) subscribes before the first message (``live_wait_s``) and receives
every ``/ttwr/control`` message of the run, in order, with the log's log times and bytes (the
log read back with the independent ``mcap`` reader); the result is the same as without
``live``; a bad ``live``/``speed`` is one clear error naming the keyword."""

from __future__ import annotations

import socket
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader

import ttwr
from foxglove_ws_client import FoxgloveClient


def _free_port() -> int:
    """A port free on the loopback now (the OS picks it)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _log_messages(path: Path, topic: str) -> list[tuple[int, bytes]]:
    """(log time [ns], bytes) of every message of ``topic`` in the log, in file order."""
    with path.open("rb") as f:
        return [
            (m.log_time, bytes(m.data))
            for _, ch, m in make_reader(f).iter_messages(log_time_order=False)
            if ch.topic == topic
        ]


def test_a_subscribed_client_gets_every_control_message(tmp_path: Path) -> None:
    port = _free_port()
    scenario = ttwr.Scenario.resolve("paper-ideal").replace(duration_s=5.0)
    log = tmp_path / "live.mcap"
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["result"] = ttwr.simulate(
                scenario, mcap=log, live=f"127.0.0.1:{port}", speed=5, live_wait_s=60
            )
        except BaseException as e:  # re-raised by the test
            out["error"] = e

    runner = threading.Thread(target=run)
    runner.start()
    client = FoxgloveClient(
        f"ws://127.0.0.1:{port}", ["/ttwr/control"], connect_timeout_s=60
    ).start()
    assert client.wait(120), "the server did not end the connection after the run"
    assert client.error is None, client.error
    control = client.channels["/ttwr/control"]
    assert control["encoding"] == "protobuf"
    assert control["schemaName"] == "ttwr.ControlLoop"
    received = client.messages["/ttwr/control"]
    runner.join(timeout=60)
    assert not runner.is_alive()
    if "error" in out:
        raise out["error"]
    want = _log_messages(log, "/ttwr/control")
    assert len(want) == 5001
    assert len(received) == len(want)
    assert received == want
    # The result is the run's, live or not.
    plain = ttwr.simulate(scenario, mcap=tmp_path / "plain.mcap")
    assert np.array_equal(out["result"].q, plain.q)
    assert (tmp_path / "plain.mcap").read_bytes() == log.read_bytes()


@pytest.mark.parametrize(
    ("kw", "word"),
    [
        ({"live": "localhost"}, "live="),
        ({"live": "127.0.0.1:0", "speed": 0}, "speed="),
        ({"live": "127.0.0.1:0", "speed": "fast"}, "speed="),
        ({"live": "127.0.0.1:0", "live_wait_s": -1.0}, "live_wait_s="),
    ],
)
def test_bad_live_keywords_name_the_keyword(kw: dict[str, Any], word: str) -> None:
    with pytest.raises(ttwr.TtwrError, match=f"invalid {word}"):
        ttwr.simulate("paper-ideal", **kw)


def test_an_address_in_use_is_one_clear_error() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        addr = f"127.0.0.1:{taken.getsockname()[1]}"
        with pytest.raises(ttwr.TtwrError, match=f"live= {addr}: address in use"):
            ttwr.simulate("paper-ideal", live=addr)


def test_a_run_with_sensors_serves_the_estimator_channels_as_logged(tmp_path: Path) -> None:
    # The live view serves every channel of the log: with [sensors] also the estimate and the
    # camera poses, byte for byte as the log has them.
    port = _free_port()
    scenario = (
        ttwr.Scenario.resolve("paper-ideal")
        .replace(duration_s=2.0)
        .replace(sensors={"camera": {"latency_s": 0.033}})
    )
    log = tmp_path / "sensed.mcap"
    topics = ["/ttwr/control", "/ttwr/estimate", "/ttwr/camera"]
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["result"] = ttwr.simulate(
                scenario,
                controller="robust",
                mode="sampled",
                mcap=log,
                live=f"127.0.0.1:{port}",
                speed=4,
                live_wait_s=60,
            )
        except BaseException as e:  # re-raised by the test
            out["error"] = e

    runner = threading.Thread(target=run)
    runner.start()
    client = FoxgloveClient(f"ws://127.0.0.1:{port}", topics, connect_timeout_s=60).start()
    assert client.wait(120), "the server did not end the connection after the run"
    runner.join(timeout=60)
    assert client.error is None, client.error
    if "error" in out:
        raise out["error"]
    for topic in topics:
        want = _log_messages(log, topic)
        assert want, f"the log has no {topic}"
        assert client.messages[topic] == want, topic

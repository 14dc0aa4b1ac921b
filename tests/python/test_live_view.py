"""``ttwr.simulate(..., live=...)``: a real WebSocket client (``websockets``, the Foxglove
protocol ``foxglove.sdk.v1``) subscribes before the first message (``live_wait_s``) and receives
every ``/ttwr/control`` message of the run, in order, with the log's log times and bytes (the
log read back with the independent ``mcap`` reader); the result is the same as without
``live``; a bad ``live``/``speed`` is one clear error naming the keyword."""

from __future__ import annotations

import json
import socket
import struct
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader

import ttwr

websockets_sync = pytest.importorskip("websockets.sync.client")
websockets_exceptions = pytest.importorskip("websockets.exceptions")


def _free_port() -> int:
    """A port free on the loopback now (the OS picks it)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _connect(uri: str, deadline_s: float) -> Any:
    """A Foxglove client of ``uri``, retried until the server listens (it starts in the run)."""
    end = time.monotonic() + deadline_s
    while True:
        try:
            return websockets_sync.connect(
                uri, subprotocols=["foxglove.sdk.v1"], open_timeout=5, max_size=None
            )
        except OSError:
            if time.monotonic() > end:
                raise
            time.sleep(0.05)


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
    received: list[tuple[int, bytes]] = []
    with _connect(f"ws://127.0.0.1:{port}", 60) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        control = None
        while control is None:
            msg = json.loads(ws.recv(timeout=30))
            if msg.get("op") == "advertise":
                for c in msg["channels"]:
                    if c["topic"] == "/ttwr/control":
                        control = c
        assert control["encoding"] == "protobuf"
        assert control["schemaName"] == "ttwr.ControlLoop"
        sub = {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": control["id"]}]}
        ws.send(json.dumps(sub))
        try:
            while True:
                frame = ws.recv(timeout=30)
                if isinstance(frame, bytes) and frame[:1] == b"\x01":
                    sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
                    assert sub_id == 7
                    received.append((log_time, frame[13:]))
        except websockets_exceptions.ConnectionClosed:
            pass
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

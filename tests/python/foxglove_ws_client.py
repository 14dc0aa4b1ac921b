"""A Foxglove WebSocket protocol client for tests, written from the protocol, not from the SDK.

It speaks what the Foxglove app speaks (subprotocol ``foxglove.sdk.v1``): reads ``serverInfo``
and ``advertise`` (JSON text frames), sends one ``subscribe`` op with a subscription id per
channel, and reads binary ``messageData`` frames: opcode ``0x01``, u32 subscription id, u64 log
time (ns), little-endian, then the payload. Payloads are decoded with the schema the server
advertised: JSON as JSON, protobuf through the advertised ``FileDescriptorSet``.
"""

from __future__ import annotations

import asyncio
import base64
import json
import socket
import struct
import threading
from collections.abc import Iterable
from typing import Any
from urllib.parse import urlsplit

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
_HEADER = struct.Struct("<BIQ")


class FoxgloveClient:
    """Connects to ``url`` in a thread, subscribes to ``topics`` (all of them: once every one
    is advertised) and collects ``(log_time_ns, payload)`` per topic.

    ``disconnect_after``: drop the connection (no close handshake) after that many messages.
    ``stall``: after subscribing, stop reading the socket at all (a client that never reads),
    on a socket with a 4 kB receive buffer (set before connecting, so that the TCP window
    stays that small): what the server writes then piles up on its side.
    ``connect_timeout_s``: keep trying to connect for that long (a server that starts inside
    the run being watched is not listening yet).
    """

    def __init__(
        self,
        url: str,
        topics: Iterable[str],
        disconnect_after: int | None = None,
        stall: bool = False,
        connect_timeout_s: float = 0.0,
    ) -> None:
        self.url = url
        self.connect_timeout_s = connect_timeout_s
        self.topics = set(topics)
        self.disconnect_after = disconnect_after
        self.stall = stall
        self.server_info: dict[str, Any] = {}
        self.channels: dict[str, dict[str, Any]] = {}
        self.messages: dict[str, list[tuple[int, bytes]]] = {t: [] for t in self.topics}
        self.subscribed = threading.Event()
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._main, daemon=True)

    def start(self) -> FoxgloveClient:
        """Connect and start reading (in the background)."""
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        """Close the connection and wait for the thread."""
        self._stop.set()
        self._thread.join(timeout_s)

    def wait(self, timeout_s: float) -> bool:
        """Wait for the server to end the connection (the run it serves ended); whether it
        did within ``timeout_s``."""
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def count(self) -> int:
        """Messages received so far, over every topic."""
        return sum(len(v) for v in self.messages.values())

    def decoded(self, topic: str) -> list[tuple[int, Any]]:
        """The messages of ``topic`` decoded with the schema the server advertised for it."""
        ch = self.channels[topic]
        if ch["encoding"] == "json":
            return [(t, json.loads(p)) for t, p in self.messages[topic]]
        assert ch["encoding"] == "protobuf" and ch["schemaEncoding"] == "protobuf", ch
        fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(ch["schema"]))
        pool = descriptor_pool.DescriptorPool()
        for fd in fds.file:
            pool.Add(fd)
        cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(ch["schemaName"]))
        return [(t, cls.FromString(p)) for t, p in self.messages[topic]]

    def _main(self) -> None:
        try:
            asyncio.run(self._run())
        except BaseException as e:  # noqa: BLE001 - reported to the test through .error
            self.error = e

    async def _connect(self, sock: socket.socket | None) -> Any:
        """The connection, retried on a refused connect until ``connect_timeout_s`` is over."""
        loop = asyncio.get_running_loop()
        end = loop.time() + self.connect_timeout_s
        while True:
            try:
                return await websockets.connect(
                    self.url,
                    subprotocols=[websockets.Subprotocol(SUBPROTOCOL)],
                    max_size=None,
                    sock=sock,
                )
            except OSError:
                if sock is not None or loop.time() > end:
                    raise
                await asyncio.sleep(0.05)

    async def _run(self) -> None:
        sock = None
        if self.stall:
            where = urlsplit(self.url)
            sock = socket.socket()
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            sock.connect((where.hostname, where.port))
        async with await self._connect(sock) as ws:
            assert ws.subprotocol == SUBPROTOCOL, ws.subprotocol
            by_sub: dict[int, str] = {}
            while not self._stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.05)
                except TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "serverInfo":
                        self.server_info = msg
                    elif msg["op"] == "advertise":
                        for ch in msg["channels"]:
                            self.channels[ch["topic"]] = ch
                        if not by_sub and self.topics <= set(self.channels):
                            by_sub = dict(enumerate(sorted(self.topics)))
                            subs = [
                                {"id": i, "channelId": self.channels[t]["id"]}
                                for i, t in by_sub.items()
                            ]
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                            self.subscribed.set()
                            if self.stall:
                                # Never read again: the server's writes pile up in the socket
                                # buffers and then in its per-client queue.
                                ws.transport.pause_reading()
                                while not self._stop.is_set():
                                    await asyncio.sleep(0.05)
                                ws.transport.abort()
                                return
                    continue
                op, sub_id, log_time_ns = _HEADER.unpack_from(frame)
                assert op == MESSAGE_DATA, op
                self.messages[by_sub[sub_id]].append((log_time_ns, bytes(frame[_HEADER.size :])))
                if self.disconnect_after is not None and self.count() >= self.disconnect_after:
                    ws.transport.abort()  # gone, as a closed laptop lid is: no close frame
                    return

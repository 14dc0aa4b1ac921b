"""The camera loop served live to Foxglove (foxglove-sdk's WebSocket server, ``live`` extra).

:class:`LoopLive` binds the server when it is made (an address in use fails there, before any
run) and serves the topics of :mod:`.live_messages`. The loop calls :meth:`LoopLive.frame` and
:meth:`LoopLive.control` where it appends to its :class:`~.loop.LoopTrace`, with the very values
it records; nothing the loop computes depends on the server. Logging a message never blocks:
foxglove-sdk queues it per client and drops the oldest data of a client that does not keep up
(``message_backlog_size``), so a slow or vanished viewer cannot slow or stop the run, and the
trace is the same with or without a viewer.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ConfigError
from ..geometry import VehicleGeometry
from .live_messages import (
    CONTROL_SCHEMA,
    CONTROL_TOPIC,
    IMAGE_TOPIC,
    MEASURED_SCHEMA,
    MEASURED_TOPIC,
    TF_TOPIC,
    TRUE_SCHEMA,
    TRUE_TOPIC,
    control_message,
    image_message,
    measured_message,
    tf_message,
    true_message,
)
from .live_options import LiveOptions, live_options
from .plant import FloatArray

if TYPE_CHECKING:
    import foxglove

__all__ = ["LoopLive", "open_live", "serving"]

_INSTALL = "live= needs foxglove-sdk: pip install '.[live]' (or pip install 'ttwr[live]')"


def _foxglove() -> Any:
    try:
        import foxglove
    except ImportError:
        raise ConfigError(_INSTALL) from None
    return foxglove


class _Subscriptions:
    """foxglove-sdk server listener: sets ``event`` on a client's first subscription."""

    def __init__(self) -> None:
        self.event = threading.Event()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        """A client subscribed to ``channel``."""
        self.event.set()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        """A client unsubscribed or left: nothing to do, the run goes on."""


class LoopLive:
    """A Foxglove WebSocket server of camera-loop runs; a context manager (stops the server).

    One instance may serve several runs in turn (each :meth:`begin` restarts the pacing and the
    time stamps). Log times are ``start_ns + round(t_s·1e9)`` with ``start_ns`` the wall-clock
    time of :meth:`begin`.
    """

    def __init__(self, options: LiveOptions) -> None:
        fg = _foxglove()
        self.options = options
        host, port = options.host_port()
        self._context: foxglove.Context = fg.Context()
        self._listener = _Subscriptions()
        try:
            self._server = fg.start_server(
                name="ttwr camera loop",
                host=host,
                port=port,
                context=self._context,
                server_listener=self._listener,
            )
        except RuntimeError as e:
            # foxglove-sdk says "FoxgloveError: Failed to bind port: Address already in use …".
            reason = str(e).split(": ", 1)[-1]
            raise ConfigError(
                f"live: cannot serve on {options.address}: {reason}; another program holds "
                "it: give another address (port 0: any free one)"
            ) from None
        self.port: int = int(self._server.port)
        self.host = host
        ch = fg.Channel
        pb = fg.messages
        self._image = ch(
            IMAGE_TOPIC,
            schema=_pb_schema(pb.CompressedImage),
            context=self._context,
            message_encoding="protobuf",
        )
        self._tf = ch(
            TF_TOPIC,
            schema=_pb_schema(pb.FrameTransforms),
            context=self._context,
            message_encoding="protobuf",
        )
        self._true = ch(
            TRUE_TOPIC, schema=TRUE_SCHEMA, context=self._context, message_encoding="json"
        )
        self._measured = ch(
            MEASURED_TOPIC, schema=MEASURED_SCHEMA, context=self._context, message_encoding="json"
        )
        self._control = ch(
            CONTROL_TOPIC, schema=CONTROL_SCHEMA, context=self._context, message_encoding="json"
        )
        self._geom = VehicleGeometry()
        self._start_ns = 0
        self._start_wall_s = 0.0
        self._closed = False
        if options.announce:
            print(
                f"live: serving the camera loop on ws://{host}:{self.port} "
                "(Foxglove: Open connection, layout foxglove/ttwr-camera.layout.json)",
                file=sys.stderr,
            )

    @property
    def url(self) -> str:
        """The server's ``ws://HOST:PORT``."""
        return f"ws://{self.host}:{self.port}"

    def begin(self, geom: VehicleGeometry) -> None:
        """Start serving a run of a vehicle of geometry ``geom``: wait for a viewer (the
        options' ``wait_for_client_s``), then start the clock of pacing and time stamps."""
        self._geom = geom
        wait_s = self.options.wait_for_client_s
        if wait_s > 0 and not self._listener.event.is_set():
            if self.options.announce:
                print(
                    f"live: waiting up to {wait_s:g} s for a client on {self.url}", file=sys.stderr
                )
            if self._listener.event.wait(wait_s):
                # A viewer subscribes topic by topic; the first one starts the grace period.
                time.sleep(self.options.subscribe_grace_s)
        self._start_ns = time.time_ns()
        self._start_wall_s = time.monotonic()

    def _time_ns(self, t_s: float) -> int:
        return self._start_ns + round(t_s * 1e9)

    def _pace(self, t_s: float) -> None:
        if self.options.paced:
            ahead_s = self._start_wall_s + t_s / self.options.speed - time.monotonic()
            if ahead_s > 0:
                time.sleep(ahead_s)

    def frame(
        self,
        k: int,
        t_s: float,
        q_true: FloatArray,
        u_true: FloatArray,
        measured: tuple[FloatArray | None, FloatArray | None] | None = None,
        image: np.ndarray | None = None,
    ) -> None:
        """Serve frame ``k`` at ``t_s``: the true state, what was ``measured`` (``(q, u)``,
        ``None`` where nothing was; the whole ``measured`` is ``None`` in runs that measure
        nothing) and the rendered ``image``. Paced: returns when ``t_s`` is due."""
        self._pace(t_s)
        ns = self._time_ns(t_s)
        self._true.log(true_message(k, t_s, q_true, u_true), log_time=ns)
        q_meas = None
        if measured is not None:
            q_meas, u_meas = measured
            self._measured.log(measured_message(k, t_s, q_meas, u_meas, q_true), log_time=ns)
        self._tf.log(tf_message(ns, q_true, q_meas, self._geom), log_time=ns)
        if image is not None and self._image.has_sinks():  # encoding costs: only if watched
            opts = self.options
            data = image_message(ns, image, opts.image_format, opts.jpeg_quality)
            self._image.log(data, log_time=ns)

    def control(
        self,
        t_s: float,
        q_true: FloatArray,
        q_ref: FloatArray | None,
        tau_nm: FloatArray,
        new_torque: bool,
    ) -> None:
        """Serve control instant ``t_s``: the true state, the reference and the torque."""
        msg = control_message(t_s, q_true, q_ref, tau_nm, new_torque)
        self._control.log(msg, log_time=self._time_ns(t_s))

    def close(self) -> None:
        """Stop the server (clients are disconnected); idempotent."""
        if not self._closed:
            self._closed = True
            self._server.stop()

    def __enter__(self) -> LoopLive:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _pb_schema(message_type: Any) -> Any:
    return message_type.get_schema()


def open_live(live: bool | str | LiveOptions | LoopLive | None) -> tuple[LoopLive | None, bool]:
    """``live=`` of a loop entry point as a server and whether the caller owns it (closes it):
    an open :class:`LoopLive` is used as it is, anything else goes through
    :func:`~.live_options.live_options`."""
    if isinstance(live, LoopLive):
        return live, False
    options = live_options(live)
    return (None, False) if options is None else (LoopLive(options), True)


@contextlib.contextmanager
def serving(live: bool | str | LiveOptions | LoopLive | None) -> Iterator[LoopLive | None]:
    """The server of ``live=`` (:func:`open_live`) for the duration of a ``with`` block, closed
    at its end when the block opened it (an open :class:`LoopLive` given by the caller stays
    open)."""
    server, owned = open_live(live)
    try:
        yield server
    finally:
        if owned and server is not None:
            server.close()

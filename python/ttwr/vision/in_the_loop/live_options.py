"""The settings of the camera loop's live view, checked where they enter (``live=``, the CLI)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError

__all__ = ["DEFAULT_LIVE_ADDRESS", "LiveOptions", "live_options"]

#: Where ``live=True`` serves: the Foxglove app's default WebSocket address.
DEFAULT_LIVE_ADDRESS = "127.0.0.1:8765"


@dataclass(frozen=True)
class LiveOptions:
    """Serve a camera-loop run to Foxglove over its WebSocket protocol while it runs.

    ``address`` is ``HOST:PORT`` (port 0: any free port, see ``LoopLive.port``).
    ``speed`` paces the run: simulated seconds per wall-clock second (1: real time, 2: twice as
    fast; ``math.inf``: as fast as the loop runs, unpaced). ``wait_for_client_s`` gives a
    viewer time to connect: the served run starts when a client has subscribed to a channel
    (then ``subscribe_grace_s`` more, for its other subscriptions), or after this long without
    one (0: do not wait). Frames go as ``image_format`` ``"jpeg"`` (``jpeg_quality``) or
    ``"png"`` (lossless, larger). ``announce`` prints the address to stderr when serving starts.
    """

    address: str = DEFAULT_LIVE_ADDRESS
    speed: float = 1.0
    wait_for_client_s: float = 0.0
    subscribe_grace_s: float = 0.2
    image_format: str = "jpeg"
    jpeg_quality: int = 85
    announce: bool = True

    def __post_init__(self) -> None:
        self.host_port()  # a bad address fails here, before any run
        speed_ok = isinstance(self.speed, int | float) and not isinstance(self.speed, bool)
        if not (speed_ok and self.speed > 0):
            raise ConfigError(
                f"live speed must be > 0 (1 = real time, inf = unpaced), got {self.speed!r}"
            )
        for name in ("wait_for_client_s", "subscribe_grace_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"live {name} must be a finite number >= 0, got {v!r}")
        if self.image_format not in ("jpeg", "png"):
            raise ConfigError(
                f"live image_format must be 'jpeg' or 'png', got {self.image_format!r}"
            )
        if not (isinstance(self.jpeg_quality, int) and 1 <= self.jpeg_quality <= 100):
            raise ConfigError(
                f"live jpeg_quality must be an int in 1..100, got {self.jpeg_quality!r}"
            )

    @property
    def paced(self) -> bool:
        """Whether the run is slowed to ``speed`` (not for ``speed = inf``)."""
        return math.isfinite(self.speed)

    def host_port(self) -> tuple[str, int]:
        """``address`` as ``(host, port)``; a :class:`ConfigError` naming it if it is not one."""
        host, sep, port = str(self.address).rpartition(":")
        host = host[1:-1] if host.startswith("[") and host.endswith("]") else host  # [::1]:8765
        if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ConfigError(
                f"live address must be HOST:PORT with a port in 0..65535 "
                f"(e.g. {DEFAULT_LIVE_ADDRESS}), got {self.address!r}"
            )
        return host, int(port)


def live_options(live: bool | str | LiveOptions | None) -> LiveOptions | None:
    """``live=`` as options: ``None``/``False`` none, ``True`` the defaults
    (:data:`DEFAULT_LIVE_ADDRESS`, real time), a string that address, or the options given."""
    if live is None or live is False:
        return None
    if live is True:
        return LiveOptions()
    if isinstance(live, str):
        return LiveOptions(address=live)
    if isinstance(live, LiveOptions):
        return live
    raise ConfigError(
        f"live must be True, an address 'HOST:PORT' or LiveOptions, got {type(live).__name__}"
    )

"""The one progress report of ttwr: ``python -m ttwr plot`` (files), sweeps and
:func:`ttwr.simulate_many` (runs).

On a terminal (and with tqdm installed) it is a tqdm bar: the current file's name, or the runs
per second and the ETA. Anywhere else (a pipe, a log file, CI) it is plain lines, so that a log
says what was done and a redirected stderr never fills with carriage returns: one line per file,
or for runs one line every ``line_every_s`` seconds and one at the end.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from typing import Any, TextIO


class Progress:
    """Counts ``total`` steps of ``what`` (``"reading"``, ``"sweep"``) on ``stream`` (stderr).

    ``unit`` names a step (``"file"`` or ``"run"``), ``initial`` the steps already done (a
    resumed sweep), ``enabled=False`` reports nothing. ``line_every_s`` spaces the plain lines
    of steps without a name (runs); steps with a name (files) get a line each.
    """

    def __init__(
        self,
        total: int,
        what: str,
        *,
        unit: str = "file",
        initial: int = 0,
        stream: TextIO | None = None,
        enabled: bool = True,
        line_every_s: float = 5.0,
    ) -> None:
        self.total = total
        self.what = what
        self.unit = unit
        self.done = initial
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.line_every_s = line_every_s
        self._start_s = time.monotonic()
        self._started_at = initial
        self._last_line_s = self._start_s
        self._lined_at = initial
        self._bar: Any = _tqdm_bar(self) if enabled else None

    @property
    def is_bar(self) -> bool:
        """Whether a tqdm bar (rather than plain lines) reports the steps."""
        return self._bar is not None

    def step(self, item: str | None = None, n: int = 1) -> None:
        """``n`` more steps done; ``item`` names the one just done (a file), if any."""
        self.done += n
        if not self.enabled:
            return
        if self._bar is not None:
            if item is not None:
                # the bar has one line: the file's name, not its whole path
                self._bar.set_postfix_str(os.path.basename(item), refresh=False)
            self._bar.update(n)
            return
        if item is not None:
            width = len(str(self.total))
            self._write(f"{self.what} {self.done:>{width}}/{self.total} {item}")
            self._lined_at = self.done
        else:
            now = time.monotonic()
            if now - self._last_line_s >= self.line_every_s:
                self._write_count(now)

    def update(self, n: int = 1) -> None:
        """``n`` more unnamed steps (tqdm's name for :meth:`step`)."""
        self.step(None, n)

    def close(self) -> None:
        """Ends the bar, or writes the last count of unnamed steps not yet on a line."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.enabled and self.done != self._lined_at:
            self._write_count(time.monotonic())
        self.enabled = False

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _write_count(self, now: float) -> None:
        """``sweep 120/1,000 (12 %), 45.1 run/s, ETA 20 s`` at the time ``now``."""
        rate = (self.done - self._started_at) / max(now - self._start_s, 1e-9)
        share = f" ({100 * self.done / self.total:.0f} %)" if self.total else ""
        left = self.total - self.done
        eta = f", ETA {left / rate:.0f} s" if rate > 0 and left > 0 else ""
        self._write(
            f"{self.what} {self.done:,}/{self.total:,}{share}, {rate:.3g} {self.unit}/s{eta}"
        )
        self._last_line_s = now
        self._lined_at = self.done

    def _write(self, line: str) -> None:
        self.stream.write(line + "\n")
        self.stream.flush()


def _tqdm_bar(p: Progress) -> Any:
    """A tqdm bar for ``p`` on its stream when that is a terminal and tqdm is installed, else
    None."""
    isatty = getattr(p.stream, "isatty", None)
    if not (callable(isatty) and isatty()):
        return None
    try:
        tqdm = importlib.import_module("tqdm")
    except ImportError:
        return None
    columns, lines = _terminal_size(p.stream)
    return tqdm.tqdm(
        total=p.total,
        initial=p.done,
        desc=p.what,
        unit=p.unit,
        file=p.stream,
        ncols=columns,
        nrows=lines,
        smoothing=0.1,
    )


def _terminal_size(stream: TextIO) -> tuple[int, int]:
    """The terminal's (columns, lines), 80 × 24 where it reports none: a pseudo-terminal may
    say 0 × 0, and tqdm then hides its bar as if it were outside the screen."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        return 80, 24
    return size.columns or 80, size.lines or 24

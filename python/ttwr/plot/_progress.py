"""Progress of ``python -m ttwr plot``: one step per file read or written.

On a terminal (and with tqdm installed) it is a tqdm bar naming the current file; anywhere
else (a pipe, a log file, CI) it is one plain line per file, so that a log says what was done
and a redirected stderr never fills with carriage returns.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any, TextIO


class Progress:
    """Counts ``total`` steps of ``what`` (e.g. ``"reading"``) on ``stream`` (stderr)."""

    def __init__(self, total: int, what: str, stream: TextIO | None = None) -> None:
        self.total = total
        self.what = what
        self.done = 0
        self.stream: TextIO = sys.stderr if stream is None else stream
        self._bar: Any = _tqdm_bar(total, what, self.stream)

    @property
    def is_bar(self) -> bool:
        """Whether a tqdm bar (rather than plain lines) reports the steps."""
        return self._bar is not None

    def step(self, item: str) -> None:
        """One more file done: ``item`` names it."""
        self.done += 1
        if self._bar is not None:
            # the bar has one line: the file's name, not its whole path
            self._bar.set_postfix_str(os.path.basename(item), refresh=False)
            self._bar.update(1)
            return
        width = len(str(self.total))
        self.stream.write(f"{self.what} {self.done:>{width}}/{self.total} {item}\n")
        self.stream.flush()

    def close(self) -> None:
        """Ends the bar (plain lines need no end)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _tqdm_bar(total: int, what: str, stream: TextIO) -> Any:
    """A tqdm bar on ``stream`` when it is a terminal and tqdm is installed, else None."""
    isatty = getattr(stream, "isatty", None)
    if not (callable(isatty) and isatty()):
        return None
    try:
        tqdm = importlib.import_module("tqdm")
    except ImportError:
        return None
    columns, lines = _terminal_size(stream)
    return tqdm.tqdm(total=total, desc=what, unit="file", file=stream, ncols=columns, nrows=lines)


def _terminal_size(stream: TextIO) -> tuple[int, int]:
    """The terminal's (columns, lines), 80 × 24 where it reports none: a pseudo-terminal may
    say 0 × 0, and tqdm then hides its bar as if it were outside the screen."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        return 80, 24
    return size.columns or 80, size.lines or 24

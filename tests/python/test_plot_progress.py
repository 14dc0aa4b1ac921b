"""ttwr's one progress report: for ``plot``, a tqdm bar on a terminal and one plain line per file
elsewhere; for runs (sweeps, ``simulate_many``), spaced lines with the rate and a last line."""

from __future__ import annotations

import importlib
import io
import os
import pty
import subprocess
import sys

import pytest

from ttwr._progress import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_not_a_terminal_gets_one_plain_line_per_file() -> None:
    out = io.StringIO()
    with Progress(3, "drawing", stream=out) as p:
        for name in ("a.png", "b.png", "c.png"):
            p.step(name)
        assert not p.is_bar
    assert out.getvalue().splitlines() == [
        "drawing 1/3 a.png",
        "drawing 2/3 b.png",
        "drawing 3/3 c.png",
    ]
    assert "\r" not in out.getvalue()


def test_a_terminal_gets_a_tqdm_bar() -> None:
    importlib.import_module("tqdm")  # a dependency of ttwr: missing, this test fails
    out = _Terminal()
    with Progress(2, "reading", stream=out) as p:
        assert p.is_bar
        p.step("one.mcap")
        p.step("two.mcap")
    text = out.getvalue()
    assert "reading" in text and "2/2" in text and "two.mcap" in text and "\r" in text


def test_a_pseudo_terminal_that_reports_no_size_still_shows_the_bar() -> None:
    # a fresh pseudo-terminal reports 0 × 0, as `script` and some CI runners give; tqdm alone
    # would then hide its bar as if it were off-screen
    master, slave = pty.openpty()
    code = (
        "from ttwr._progress import Progress\n"
        "with Progress(2, 'drawing') as p:\n"
        "    p.step('/some/folder/one.png')\n"
        "    p.step('/some/folder/two.png')\n"
    )
    try:
        subprocess.run([sys.executable, "-c", code], stderr=slave, check=True, timeout=60)
    finally:
        os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the other side is closed and everything was read
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    text = b"".join(chunks).decode("utf-8", "replace")
    assert "drawing: 100%" in text and "2/2" in text and "two.png" in text
    assert "/some/folder" not in text, "the bar names the file, not its whole path"


def test_a_terminal_without_tqdm_still_gets_plain_lines(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "tqdm", None)  # makes `import tqdm` fail
    out = _Terminal()
    with Progress(1, "reading", stream=out) as p:
        assert not p.is_bar
        p.step("x.mcap")
    assert out.getvalue() == "reading 1/1 x.mcap\n"


def test_runs_off_a_terminal_get_spaced_lines_and_a_last_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    clock = iter([0.0, 1.0, 6.0, 7.0, 8.0])
    monkeypatch.setattr("ttwr._progress.time.monotonic", lambda: next(clock))
    out = io.StringIO()
    with Progress(10, "sweep", unit="run", initial=2, stream=out, line_every_s=5.0) as p:
        p.update(2)  # t = 1 s: too soon for a line
        p.update(2)  # t = 6 s: a line, 4 runs in 6 s
        p.update(4)  # t = 7 s: too soon
    lines = out.getvalue().splitlines()
    assert lines == [
        "sweep 6/10 (60 %), 0.667 run/s, ETA 6 s",
        "sweep 10/10 (100 %), 1 run/s",
    ]


def test_disabled_progress_writes_nothing() -> None:
    out = _Terminal()
    with Progress(3, "sweep", unit="run", stream=out, enabled=False) as p:
        assert not p.is_bar
        p.update(3)
        p.step("x.png")
    assert out.getvalue() == ""


def test_a_resumed_sweep_starts_its_bar_at_the_runs_done() -> None:
    out = _Terminal()
    with Progress(8, "sweep", unit="run", initial=5, stream=out) as p:
        assert p.is_bar
        p.update(3)
    text = out.getvalue()
    assert "8/8" in text and "run/s" in text

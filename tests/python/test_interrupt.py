"""Ctrl-C (SIGINT) during ttwr.simulate_many and ttwr.simulate in a real Python process: a
KeyboardInterrupt at once, the logs of the runs in flight finished and marked interrupted,
no other log touched; and SIGKILL leaves a recoverable .incomplete log."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ttwr

# The runs are long enough that none ends before the signal (0.5 s after the first log starts, and
# up to 30 s on a loaded machine): a logged 600 s run took 0.6 s once the log writer got faster.
SCRIPT = """
import sys, ttwr
out, many = sys.argv[1], sys.argv[2] == "many"
s = ttwr.Scenario.builtin("paper-ideal").replace(
    name="long", duration_s=1500.0, windows=[[0.0, 1500.0]]
)
print("start", flush=True)
if many:
    runs = [{"scenario": s, "controller": "fldc", "mcap": f"{out}/run{i}.mcap"} for i in range(6)]
    ttwr.simulate_many(runs, workers=2, record_every=1000)
else:
    ttwr.simulate(s, controller="fldc", mcap=f"{out}/run0.mcap", record_every=1000)
print("finished", flush=True)
"""


def _start(tmp_path: Path, kind: str) -> subprocess.Popen[str]:
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(tmp_path), kind],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell's background job starts with SIGINT ignored, which Python then keeps.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert p.stdout is not None and p.stdout.readline().strip() == "start"
    t0 = time.monotonic()
    while not list(tmp_path.glob("*.incomplete.mcap")):
        assert time.monotonic() - t0 < 30, "no log started"
        time.sleep(0.01)
    time.sleep(0.5)
    return p


@pytest.mark.parametrize("kind", ["many", "one"])
def test_ctrl_c_raises_keyboard_interrupt_and_finishes_the_logs(tmp_path: Path, kind: str) -> None:
    p = _start(tmp_path, kind)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert time.monotonic() - sent < 5, "the interrupt took effect at once"
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err
    logs = sorted(tmp_path.iterdir())
    names = [q.name for q in logs]
    assert all(n.endswith(".interrupted.mcap") for n in names), names
    assert len(names) == (2 if kind == "many" else 1), names
    for q in logs:
        r = ttwr.read_control_log(q)
        assert r.metrics["truncated"] is False and r.metrics["interrupted"] is True
        assert 0 < r.metrics["t_end"] < 1500 and len(r) > 0
        assert r.window("0-1500") is None and len(r.metrics["gamma_hat"]) == 4


def test_sigkill_leaves_recoverable_logs(tmp_path: Path) -> None:
    p = _start(tmp_path, "many")
    p.kill()
    p.communicate(timeout=30)
    partial = sorted(tmp_path.glob("*.incomplete.mcap"))
    assert len(partial) == 2
    rows = 0
    for q in partial:
        r = ttwr.read_control_log(q)
        assert r.metrics["truncated"] is True
        rows += len(r)
    assert rows > 0

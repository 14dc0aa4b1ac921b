"""The .pyi stub matches the native module (mypy.stubtest)."""

from __future__ import annotations

import subprocess
import sys


def test_stub_matches_the_native_module() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "ttwr._ttwr"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr

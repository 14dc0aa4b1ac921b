"""What marks a folder as a sweep's output folder (no dependency beyond the standard library,
so that ``python -m ttwr plot`` can tell without the ``sweep`` extra)."""

from __future__ import annotations

import os
from pathlib import Path

SPEC_FILE = "sweep.json"
"""The file that marks a folder as a sweep's and holds its spec."""


def is_sweep_folder(folder: str | os.PathLike[str]) -> bool:
    """Whether ``folder`` is a sweep's output folder."""
    return (Path(folder) / SPEC_FILE).is_file()

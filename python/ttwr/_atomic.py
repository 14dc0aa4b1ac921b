"""Outputs that are either complete or absent: every file is written under a temporary name in
its own folder (``<stem>.incomplete<suffix>``, the spelling of ``ttwr-sim`` too) and renamed
into place once complete (``os.replace`` is atomic on one file system), so an interrupted or
failing run never replaces an earlier complete output with a partial one. A stream that ends in
an error is kept as ``<stem>.partial<suffix>`` beside the earlier output, for inspection,
instead of being renamed over it."""

from __future__ import annotations

import os
from pathlib import Path


def incomplete_path(path: str | os.PathLike[str]) -> Path:
    """The temporary name of ``path`` while it is being written: ``<stem>.incomplete<suffix>``
    in the same folder (the suffix is kept so that writers that choose the format by extension,
    such as OpenCV's, still do)."""
    p = Path(path)
    return p.with_name(f"{p.stem}.incomplete{p.suffix}")


def partial_path(path: str | os.PathLike[str]) -> Path:
    """Where an output that ended in an error is kept: ``<stem>.partial<suffix>``."""
    p = Path(path)
    return p.with_name(f"{p.stem}.partial{p.suffix}")


def finish(tmp: str | os.PathLike[str], path: str | os.PathLike[str], ok: bool) -> None:
    """Renames the complete ``tmp`` to ``path`` (``ok``) or keeps it as the partial output."""
    os.replace(tmp, path if ok else partial_path(path))

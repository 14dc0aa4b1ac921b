"""Control logs read back (:func:`read_control_log`, chunk by chunk, the columns chosen) and
recovered (:func:`recover_mcap`)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ttwr import _ttwr
from ttwr._checks import positive_count
from ttwr.result import FIELD_GROUPS, SimResult

__all__ = ["read_control_log", "recover_mcap"]


def read_control_log(
    path: str | os.PathLike[str],
    *,
    columns: Iterable[str] | None = None,
    record_every: int = 1,
) -> SimResult:
    """Reads a control log written by ``ttwr-sim`` or :func:`simulate` back into a
    :class:`SimResult` (the reader is the Rust ``ttwr_sim::log::read_control_log_with``).

    Rows are the logged control loops (every plant step in continuous mode, every sample in
    sampled mode). Every logged field is also in ``SimResult.extra`` by its name
    (``ttwr.FIELDS``); the MCAP metadata is in ``metrics["metadata"]``.

    The file is read chunk by chunk, never whole: the memory is one chunk (512 KiB in a
    ``ttwr-sim`` log) plus the arrays returned, each value held once. The result's grouped
    arrays (``q``, ``q_ref``, ``e``, ``u``, ``u_c``, ``tau_cmd``, ``tau``, ``gamma_hat``) are
    built from the columns read, each column moved into its group and freed at once, and
    ``extra[name]`` of a grouped field is that column of its group (a view: writing one writes
    the other); a grouped array is (n, k) in Fortran order, each column contiguous (its values
    are those of a row-major stack; ``np.ascontiguousarray`` for row-major memory). So a read
    takes 8 bytes per row for ``t``, for each field read outside the groups, and for each column
    of a grouped array at least one of whose fields was read: 552 bytes per row with every
    field. For a long log, ask for less:

    - ``columns``: the field names (of ``ttwr.FIELDS``) to read; ``t`` is always read (it
      indexes the rows). ``extra`` then holds only those fields. An array of the result whose
      fields were none of them read is NaN: a read-only view of one NaN (``np.broadcast_to``)
      that takes no memory, of the usual shape; one partly read has NaN in its other columns,
      which take memory like the columns read (``x`` and ``y`` alone cost the four columns of
      ``q``). An unknown name raises :class:`TtwrError` naming it and listing the fields.
    - ``record_every``: keep one logged control loop in N (rows 0, N, 2N, ... of a read that
      keeps every row), a whole number ≥ 1.

    The defaults read every field of every row, as before. ``metrics["read_status"]["rows"]`` is
    the rows kept, ``["rows_logged"]`` the control loops the file held.

    A log without footer (a killed run) is read chunk by chunk: every complete chunk comes
    back, ``metrics["truncated"]`` is then True and ``metrics["read_status"]`` says what was
    found (``complete``, ``problem``, ``rows``, ``messages``, ``chunks``, ``damaged_chunks``).
    Any other unreadable file raises :class:`TtwrError`.
    """
    names = None if columns is None else ["t", *_field_names(columns)]
    every = positive_count(record_every, "record_every")
    md, cols, status = _ttwr.read_control_log(os.fspath(path), names, every)
    rows = int(status["rows"])
    groups, extra = _grouped(cols, rows)
    result = md.get("result", {})
    metrics: dict[str, Any] = {k: json.loads(v) for k, v in result.items()}
    if not metrics:
        ttwr_md = md.get("ttwr", {})
        metrics = {
            "scenario": ttwr_md.get("scenario"),
            "controller": ttwr_md.get("controller"),
            "mode": ttwr_md.get("mode"),
            "survived": False,
            "failure": (
                f"log is truncated: {status['problem']}"
                if status["truncated"]
                else "log has no result metadata"
            ),
            "windows": {},
        }
    metrics["metadata"] = md
    metrics["truncated"] = bool(status["truncated"])
    metrics["read_status"] = dict(status)
    return SimResult(
        t=extra["t"],
        q=groups["q"],
        q_ref=groups["q_ref"],
        u=groups["u"],
        u_c=groups["u_c"],
        tau_cmd=groups["tau_cmd"],
        tau=groups["tau"],
        gamma_hat=groups["gamma_hat"],
        e=groups["e"],
        metrics=metrics,
        extra=extra,
    )


def _grouped(
    cols: dict[str, NDArray[np.float64]], rows: int
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
    """The grouped arrays of a read's :class:`SimResult` (``FIELD_GROUPS``) and its ``extra``,
    from the columns ``cols`` read (emptied of the grouped ones), every value held once.

    A group of which some field was read is one (k, n) block, returned transposed (an (n, k)
    array in Fortran order): each column read is copied into its row of the block and freed at
    once (``cols.pop``: the native columns are Rust's buffers handed to numpy without a copy, and
    this is their last reference), so that the memory never exceeds the result's by more than
    the one column being copied; its fields not read are NaN. ``extra[name]`` of a grouped field
    is its row of the block. A group none of whose fields was read is a read-only NaN broadcast
    (no memory). The other fields stay the arrays read.
    """
    order = list(cols)
    views: dict[str, NDArray[np.float64]] = {}
    groups: dict[str, NDArray[np.float64]] = {}
    for attr, fields in FIELD_GROUPS.items():
        if not any(f in cols for f in fields):
            groups[attr] = np.broadcast_to(np.float64(np.nan), (rows, len(fields)))
            continue
        block = np.empty((len(fields), rows))
        for i, f in enumerate(fields):
            if f in cols:
                block[i] = cols.pop(f)  # the column's last reference: freed here
                views[f] = block[i]
            else:
                block[i] = np.nan
        groups[attr] = block.T
    return groups, {n: views[n] if n in views else cols[n] for n in order}


def _field_names(columns: Iterable[str]) -> list[str]:
    """The field names of ``columns``, refusing a lone string (its letters would be read as
    names) and anything but strings."""
    if isinstance(columns, (str, bytes)):
        raise TypeError(f"columns must be a list of field names, not {type(columns).__name__}")
    names = list(columns)
    for n in names:
        if not isinstance(n, str):
            raise TypeError(f"columns must be field names (str), not {type(n).__name__}")
    return names


def recover_mcap(path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> int:
    """Rewrites a log that a killed run left without footer as a finished, valid MCAP file at
    ``out`` (default: ``<name>.recovered.mcap`` beside it), keeping every complete chunk, and
    returns the number of messages kept (as ``ttwr-sim recover``)."""
    src = os.fspath(path)
    dst = os.fspath(out) if out is not None else _recovered_name(src)
    return int(_ttwr.recover_mcap(src, dst))


def _recovered_name(src: str) -> str:
    root, ext = os.path.splitext(src)
    return f"{root}.recovered{ext or '.mcap'}"

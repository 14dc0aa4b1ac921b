"""The Parquet parts of a sweep's table: how one is named and written, and how one is checked
before its rows are trusted.

A part is named after its keys (``part-<16 hex digits of the SHA-256 of its sorted keys>``),
carries the sweep's id in its metadata and a checksum on every page. A part is *intact* when it
reads whole with every page checksum verified, has the table's key columns, unique non-null
keys that hash to its name and, when it says which sweep it belongs to, this sweep's id. Any
other file (truncated, overwritten, renamed, copied from another sweep, not Parquet at all) is
damaged or foreign, and is named with the reason.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]

from ttwr.sweep.schema import SWEEP_ID_KEY

PART_NAME = re.compile(r"^part-[0-9a-f]{16}\.parquet$")
"""The file name of a part."""

TMP_SUFFIX = ".tmp"
"""The suffix of a part being written (renamed to its name when whole). Not the package's
``<stem>.incomplete<suffix>`` (``ttwr._atomic``) on purpose: a table folder is read by globbing
``*.parquet`` (pyarrow.dataset, DuckDB), which must not pick up a part half-written."""

_KEY_COLUMNS = {"key": pa.string(), "run": pa.int64(), "survived": pa.bool_()}


def part_name(keys: Iterable[str]) -> str:
    """The file name of the part holding ``keys``."""
    digest = hashlib.sha256("".join(sorted(keys)).encode()).hexdigest()[:16]
    return f"part-{digest}.parquet"


@dataclasses.dataclass
class PartCheck:
    """What checking one file of a table folder found: its ``table`` when intact (else
    None) and the ``problem`` otherwise; ``legacy`` for an intact part written before parts
    carried their sweep's id."""

    path: Path
    table: Any = None
    problem: str | None = None
    legacy: bool = False


def check_part(path: Path, sweep_id: str | None, columns: Sequence[str] | None = None) -> PartCheck:
    """Checks one file of a table folder (``sweep_id``: the folder's, or None not to compare).
    ``columns``: read only these (and ``key`` and ``run``, which the checks need; a column the
    part lacks is left out); every page read is checked against its checksum."""
    if not PART_NAME.match(path.name):
        return PartCheck(path, problem="not a part of this table (unexpected name)")
    if not path.is_file():
        return PartCheck(path, problem="not a regular file")
    try:
        if columns is None:
            table = pq.read_table(path, page_checksum_verification=True)
        else:
            present = set(pq.read_schema(path).names)
            wanted = [c for c in dict.fromkeys(["key", "run", *columns]) if c in present]
            table = pq.read_table(path, columns=wanted, page_checksum_verification=True)
    except (OSError, pa.ArrowException, ValueError, IndexError) as e:
        return PartCheck(path, problem=f"unreadable Parquet: {_first_line(e)}")
    for column, kind in _KEY_COLUMNS.items():
        missing = column not in table.schema.names
        if missing and columns is not None and column not in ("key", "run"):
            continue  # not asked for
        if missing or table.schema.field(column).type != kind:
            return PartCheck(path, problem=f"no `{column}` column of type {kind}")
    keys = table.column("key").to_pylist()
    if None in keys or len(set(keys)) != len(keys):
        return PartCheck(path, problem="null or repeated keys")
    if part_name(keys) != path.name:
        return PartCheck(path, problem="its keys are not the ones its name was made of")
    found = (table.schema.metadata or {}).get(SWEEP_ID_KEY)
    if found is not None and sweep_id is not None and found.decode(errors="replace") != sweep_id:
        return PartCheck(path, problem="a part of another sweep")
    return PartCheck(path, table=table, legacy=found is None)


def write_part(folder: Path, table: Any, sweep_id: str) -> Path:
    """Writes ``table`` as the part of its keys in ``folder`` (to a temporary name, renamed
    when whole; page checksums on) and returns its path."""
    keys = table.column("key").to_pylist()
    final = folder / part_name(keys)
    tmp = final.with_name(final.name + TMP_SUFFIX)
    metadata = dict(table.schema.metadata or {})
    metadata[SWEEP_ID_KEY] = sweep_id.encode()
    try:
        pq.write_table(table.replace_schema_metadata(metadata), tmp, write_page_checksum=True)
        os.replace(tmp, final)
    except BaseException:
        # Interrupted (Ctrl-C lands here as KeyboardInterrupt) or failed mid-write: the
        # half-written file goes, so the folder holds only whole parts. A killed process
        # leaves it to the next sweep of the folder, which removes it.
        tmp.unlink(missing_ok=True)
        raise
    return final


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__

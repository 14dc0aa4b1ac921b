"""A sweep's output folder: the spec (``sweep.json``), the results as a Parquet dataset of one
file per finished batch (``table/part-*.parquet``: :mod:`ttwr.sweep.parts`), the MCAP logs
(``logs/<key>.mcap``) and what was found damaged (``quarantine/``).

Opening a folder for a sweep takes its lock (one sweep at a time), checks every file of the
table and repairs what it can: a damaged or foreign file is moved to ``quarantine/`` and named
(its runs are missing, so they run again), rows whose key another part already holds are
removed from the later part, and a part of an older layout is rewritten with the table's
schema. After that the folder holds every key at most once, in parts of one schema.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
import pyarrow.compute as pc  # type: ignore[import-untyped,unused-ignore]

from ttwr import _ttwr
from ttwr.sweep.folder import SPEC_FILE, is_sweep_folder
from ttwr.sweep.lock import FolderLock
from ttwr.sweep.notice import notice
from ttwr.sweep.parts import TMP_SUFFIX, check_part, write_part
from ttwr.sweep.schema import conform

__all__ = ["SweepStore", "frame", "is_sweep_folder", "read_spec", "read_table", "stored_keys"]

TABLE_DIR = "table"
"""The Parquet dataset's folder."""

LOG_DIR = "logs"
"""The MCAP logs' folder."""

QUARANTINE_DIR = "quarantine"
"""Where damaged or foreign files of the table are moved."""


class SweepStore:
    """The output folder of one sweep, held (locked) from opening to :meth:`close`. Opening
    it with a spec checks that the folder holds that sweep (or none yet), removes the temporary
    files of an interrupted write, checks and repairs the table and reads which keys are done.
    ``schema``: the table's (:func:`ttwr.sweep.schema.table_schema`)."""

    def __init__(self, folder: str | os.PathLike[str], spec: Mapping[str, Any], schema: Any):
        self.folder = Path(folder)
        self.table_dir = self.folder / TABLE_DIR
        self.log_dir = self.folder / LOG_DIR
        self.schema = schema
        self.table_dir.mkdir(parents=True, exist_ok=True)
        self._lock = FolderLock(self.folder).acquire()
        try:
            self.sweep_id = self._claim(dict(spec))
            self.done: set[str] = set()
            for entry in sorted(self.table_dir.iterdir()):
                self._admit(entry)
        except BaseException:
            self._lock.release()
            raise

    def close(self) -> None:
        """Releases the folder for the next sweep."""
        self._lock.release()

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def _claim(self, spec: dict[str, Any]) -> str:
        """Writes the sweep's record, or checks it against the folder's; returns the sweep's id
        (a hash of the record, which every part carries)."""
        path = self.folder / SPEC_FILE
        record = json.loads(json.dumps({"spec": spec, "ttwr_version": _ttwr.__version__}))
        if path.is_file():
            try:
                found = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise _ttwr.TtwrError(f"{path}: unreadable sweep record: {e}") from e
            if found != record:
                raise _ttwr.TtwrError(
                    f"{path}: this folder holds another sweep (a different spec or ttwr "
                    "version); use another output folder"
                )
        else:
            tmp = path.with_name(path.name + TMP_SUFFIX)
            tmp.write_text(json.dumps(record, indent=1), encoding="utf-8")
            os.replace(tmp, path)
        return sweep_id(record)

    def _admit(self, entry: Path) -> None:
        """Takes the keys of one file of the table, after checking (and where needed
        repairing) it; a file that cannot be trusted goes to quarantine."""
        if entry.name.endswith(TMP_SUFFIX) and entry.is_file():
            entry.unlink()  # a write that a killed sweep left unfinished (we hold the lock)
            return
        check = check_part(entry, self.sweep_id)
        if check.problem is not None:
            self._quarantine(entry, check.problem)
            return
        table = check.table
        repeated = _held_by(table, self.done)
        dropped = pc.sum(repeated).as_py() or 0
        if dropped:
            table = table.filter(pc.invert(repeated))
        same_schema = table.schema.remove_metadata().equals(self.schema)
        if dropped or check.legacy or not same_schema:
            try:
                table = _cast(table, self.schema)
            except (pa.ArrowException, ValueError) as e:
                self._quarantine(entry, f"columns that do not fit this sweep's table ({e})")
                return
            if table.num_rows:
                written = write_part(self.table_dir, table, self.sweep_id)
            else:
                written = None
            if written != entry:
                entry.unlink()
            if dropped:
                notice(
                    f"sweep: {entry}: {dropped} rows whose keys another part holds were removed"
                    + (f" (kept: {written.name})" if written is not None else " (part removed)")
                )
        self.done.update(table.column("key").to_pylist())

    def _quarantine(self, entry: Path, problem: str) -> None:
        """Moves a file the table cannot trust to ``quarantine/`` and says so."""
        target_dir = self.folder / QUARANTINE_DIR
        target_dir.mkdir(exist_ok=True)
        target = target_dir / entry.name
        n = 1
        while target.exists():
            target = target_dir / f"{entry.name}.{n}"
            n += 1
        try:
            shutil.move(os.fspath(entry), os.fspath(target))
        except OSError as e:
            raise _ttwr.TtwrError(f"sweep: {entry}: {problem}; cannot move it aside: {e}") from e
        notice(f"sweep: {entry}: {problem}; moved to {target}; its runs will run again")

    def log_path(self, key: str) -> str:
        """Where the MCAP log of run ``key`` goes (``logs/`` is created when a log is asked
        for: :meth:`prepare_logs`)."""
        return os.fspath(self.log_dir / f"{key}.mcap")

    def prepare_logs(self) -> None:
        """Creates the logs folder."""
        self.log_dir.mkdir(parents=True, exist_ok=True)

    def write(self, rows: Sequence[Mapping[str, Any]]) -> int:
        """Writes the rows whose key is not yet stored as one part (atomically); returns how
        many were new."""
        new = [r for r in rows if r["key"] not in self.done]
        if not new:
            return 0
        write_part(self.table_dir, conform(new, self.schema), self.sweep_id)
        self.done.update(str(r["key"]) for r in new)
        return len(new)


def sweep_id(record: Mapping[str, Any]) -> str:
    """The id of a sweep: 16 hex digits of the SHA-256 of its ``sweep.json`` record."""
    text = json.dumps(record, sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def read_table(
    folder: str | os.PathLike[str],
    *,
    columns: Sequence[str] | None = None,
    strict: bool = False,
) -> pd.DataFrame:
    """Every intact row of a sweep folder, ordered by run, as a DataFrame; nothing in the folder
    is changed. ``columns``: only these columns (``key`` and ``run`` always come first; an
    unknown name is an error naming it): what a table of millions of runs needs in memory (a
    whole row is about 550 bytes as Arrow, as much again while it becomes a DataFrame). A
    damaged or foreign file is skipped and named (a :class:`SweepWarning`), a row whose key an
    earlier part holds is dropped and counted; ``df.attrs["skipped"]`` lists the skipped files
    and ``df.attrs["duplicates"]`` counts the dropped rows. ``strict``: raise
    :class:`ttwr.TtwrError` on the first of either instead."""
    if columns is not None and (
        isinstance(columns, str) or not all(isinstance(c, str) for c in columns)
    ):
        raise TypeError(f"columns must be a list of column names, not {columns!r}")
    root = Path(folder)
    if not is_sweep_folder(root):
        raise _ttwr.TtwrError(f"{root}: not a sweep folder (no {SPEC_FILE})")
    try:
        record = json.loads((root / SPEC_FILE).read_text(encoding="utf-8"))
        folder_id: str | None = sweep_id(record)
    except (OSError, ValueError, TypeError):
        folder_id = None  # read_spec says what is wrong with it; the rows may still be good
    table_dir = root / TABLE_DIR
    entries = sorted(table_dir.iterdir()) if table_dir.is_dir() else []
    tables: list[Any] = []
    skipped: list[str] = []
    seen: set[str] = set()
    duplicates = 0
    for entry in entries:
        if entry.name.endswith(TMP_SUFFIX):
            continue  # a part being written by the sweep that holds the folder
        check = check_part(entry, folder_id, columns)
        if check.problem is not None:
            if strict:
                raise _ttwr.TtwrError(f"sweep: {entry}: {check.problem}")
            notice(f"sweep: {entry}: {check.problem}; skipped")
            skipped.append(entry.name)
            continue
        table = check.table
        repeated = _held_by(table, seen)
        count = pc.sum(repeated).as_py() or 0
        if count:
            if strict:
                raise _ttwr.TtwrError(f"sweep: {entry}: {count} rows repeat keys of another part")
            notice(f"sweep: {entry}: {count} rows repeat keys of another part; dropped")
            duplicates += count
            table = table.filter(pc.invert(repeated))
        seen.update(table.column("key").to_pylist())
        tables.append(table)
    known = {name for t in tables for name in t.schema.names}
    df = frame(tables)
    if columns is not None:
        unknown = [c for c in columns if c not in known] if known else []
        if unknown:
            raise _ttwr.TtwrError(
                f"sweep: {root}: no columns {unknown} in its table (it has: {sorted(known)})"
            )
        if len(df):
            df = df[list(dict.fromkeys(["key", "run", *columns]))]
    df.attrs["skipped"] = skipped
    df.attrs["duplicates"] = duplicates
    return df


def frame(parts: list[Any]) -> pd.DataFrame:
    """One DataFrame from Arrow tables, ordered by the run's position in the sweep. The list
    is emptied: each table's memory is handed to the DataFrame as it is converted, so a table
    of a million rows is not held twice (sorted in Arrow only when the parts are not already
    in order)."""
    tables = sorted(
        (t.replace_schema_metadata(None) for t in parts if t.num_rows),
        key=lambda t: pc.min(t.column("run")).as_py(),
    )
    parts.clear()
    if not tables:
        return pd.DataFrame()
    table = pa.concat_tables(tables, promote_options="default")
    del tables
    runs = table.column("run")
    if len(runs) > 1 and not pc.all(pc.less_equal(runs[:-1], runs[1:])).as_py():
        table = table.take(pc.sort_indices(runs))
    df = table.to_pandas(split_blocks=True, self_destruct=True)
    return df.reset_index(drop=True)


def read_spec(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The spec tables stored in a sweep folder."""
    path = Path(folder) / SPEC_FILE
    try:
        return dict(json.loads(path.read_text(encoding="utf-8"))["spec"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise _ttwr.TtwrError(f"{path}: not a readable sweep record: {e}") from e


def _held_by(table: Any, keys: set[str]) -> Any:
    """A boolean mask of the rows of ``table`` whose key is in ``keys``."""
    return pa.array([k in keys for k in table.column("key").to_pylist()], pa.bool_())


def _cast(table: Any, schema: Any) -> Any:
    """``table`` with exactly ``schema``'s columns and types (a missing column is null); a
    column the schema does not have, or one that does not cast, is an error."""
    extra = sorted(set(table.schema.names) - set(schema.names))
    if extra:
        raise ValueError(f"{extra} are not columns of it")
    columns = [
        table.column(f.name).cast(f.type)
        if f.name in table.schema.names
        else pa.nulls(table.num_rows, f.type)
        for f in schema
    ]
    return pa.Table.from_arrays(columns, schema=schema)


def stored_keys(folder: str | os.PathLike[str]) -> set[str]:
    """The keys of the intact parts of a sweep folder, read only (an absent folder has none):
    what a resume would not run again."""
    table_dir = Path(folder) / TABLE_DIR
    if not table_dir.is_dir():
        return set()
    keys: set[str] = set()
    for entry in sorted(table_dir.iterdir()):
        if entry.name.endswith(TMP_SUFFIX):
            continue
        check = check_part(entry, None)
        if check.table is not None:
            keys.update(check.table.column("key").to_pylist())
    return keys

"""A sweep's output folder: the spec (``sweep.json``), the results as a Parquet dataset of one
file per finished batch (``table/part-*.parquet``, each written to a temporary name and renamed,
so a killed sweep leaves only whole files) and the MCAP logs (``logs/<key>.mcap``)."""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]

from ttwr import _ttwr
from ttwr.sweep.folder import SPEC_FILE, is_sweep_folder

__all__ = ["SweepStore", "arrow_rows", "frame", "is_sweep_folder", "read_spec", "read_table"]

TABLE_DIR = "table"
"""The Parquet dataset's folder."""

LOG_DIR = "logs"
"""The MCAP logs' folder."""

_TMP_SUFFIX = ".tmp"


class SweepStore:
    """The output folder of one sweep. Opening it with a spec checks that the folder holds
    that sweep (or none yet), removes the temporary files of an interrupted write and reads
    which keys are done."""

    def __init__(self, folder: str | os.PathLike[str], spec: Mapping[str, Any]):
        self.folder = Path(folder)
        self.table_dir = self.folder / TABLE_DIR
        self.log_dir = self.folder / LOG_DIR
        self.table_dir.mkdir(parents=True, exist_ok=True)
        self._claim(dict(spec))
        for stale in self.table_dir.glob(f"*{_TMP_SUFFIX}"):
            stale.unlink()
        self.done: set[str] = set()
        for part in self.parts():
            self.done.update(pq.read_table(part, columns=["key"]).column("key").to_pylist())

    def _claim(self, spec: dict[str, Any]) -> None:
        path = self.folder / SPEC_FILE
        record = {"spec": spec, "ttwr_version": _ttwr.__version__}
        if path.is_file():
            try:
                found = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise _ttwr.TtwrError(f"{path}: unreadable sweep record: {e}") from e
            if found != json.loads(json.dumps(record)):
                raise _ttwr.TtwrError(
                    f"{path}: this folder holds another sweep (a different spec or ttwr "
                    "version); use another output folder"
                )
            return
        tmp = path.with_name(path.name + _TMP_SUFFIX)
        tmp.write_text(json.dumps(record, indent=1), encoding="utf-8")
        os.replace(tmp, path)

    def parts(self) -> list[Path]:
        """The finished Parquet files, by name."""
        return sorted(self.table_dir.glob("part-*.parquet"))

    def log_path(self, key: str) -> str:
        """Where the MCAP log of run ``key`` goes (``logs/`` is created when a log is asked
        for: :meth:`prepare_logs`)."""
        return os.fspath(self.log_dir / f"{key}.mcap")

    def prepare_logs(self) -> None:
        """Creates the logs folder."""
        self.log_dir.mkdir(parents=True, exist_ok=True)

    def write(self, rows: Sequence[Mapping[str, Any]]) -> int:
        """Writes the rows whose key is not yet stored as one Parquet file (atomically);
        returns how many were new."""
        new = [r for r in rows if r["key"] not in self.done]
        if not new:
            return 0
        keys = sorted(str(r["key"]) for r in new)
        name = "part-" + hashlib.sha256("".join(keys).encode()).hexdigest()[:16] + ".parquet"
        final = self.table_dir / name
        tmp = final.with_name(final.name + _TMP_SUFFIX)
        try:
            pq.write_table(arrow_rows(new), tmp)
            os.replace(tmp, final)
        except BaseException:
            # Interrupted (Ctrl-C lands here as KeyboardInterrupt) or failed mid-write: the
            # half-written file goes, so the folder holds only whole parts. A killed process
            # leaves it to the next open, which removes it.
            tmp.unlink(missing_ok=True)
            raise
        self.done.update(keys)
        return len(new)


def read_table(folder: str | os.PathLike[str]) -> pd.DataFrame:
    """Every stored row of a sweep folder, ordered by run, as a DataFrame."""
    table_dir = Path(folder) / TABLE_DIR
    return frame(pq.read_table(p) for p in sorted(table_dir.glob("part-*.parquet")))


def arrow_rows(rows: Sequence[Mapping[str, Any]]) -> Any:
    """Rows as an Arrow table (the one conversion of rows, stored or kept in memory)."""
    return pa.Table.from_pylist([dict(r) for r in rows])


def frame(parts: Iterable[Any]) -> pd.DataFrame:
    """One DataFrame from Arrow tables, ordered by the run's position in the sweep."""
    tables = [t for t in parts if t.num_rows]
    if not tables:
        return pd.DataFrame()
    df = pa.concat_tables(tables, promote_options="default").to_pandas()
    return df.sort_values("run", kind="stable").reset_index(drop=True)


def read_spec(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The spec tables stored in a sweep folder."""
    path = Path(folder) / SPEC_FILE
    try:
        return dict(json.loads(path.read_text(encoding="utf-8"))["spec"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise _ttwr.TtwrError(f"{path}: not a readable sweep record: {e}") from e

"""A sweep folder that something happened to: damaged, foreign and repeated parts, two sweeps
at once, a killed holder, parts of an older layout, and one schema for every Parquet reader."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]
import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
import pyarrow.dataset as ds  # type: ignore[import-untyped,unused-ignore]
import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]
import pytest

import ttwr
from ttwr.sweep import SweepWarning, read_table, sweep
from ttwr.sweep.lock import LOCK_FILE, FolderLock
from ttwr.sweep.parts import part_name

REPO = Path(__file__).resolve().parents[2]

SPEC: dict[str, Any] = {
    "scenario": "paper-case1",
    "controllers": ["fldc", "robust"],
    "seed": 5,
    "set": {"duration_s": 2.0, "disturbance.onset_s": 0.0},
    # 0.65 N·m keeps every run alive, 40 N·m makes FLDC fail: a batch of survivors has an
    # all-null `failure` column, another has failures.
    "axes": [
        {"path": "disturbance.amplitude", "values": [0.65, 40.0]},
        {"path": "plant.m0_kg", "uniform": [0.9, 1.1], "samples": 3},
    ],
    "batch_size": 3,
}


def _parts(out: Path) -> list[Path]:
    return sorted((out / "table").glob("part-*.parquet"))


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    """A finished sweep folder (kept untouched: tests copy it) and its table."""
    out = tmp_path_factory.mktemp("sweep") / "pristine"
    df = sweep(SPEC, out=out, progress=False)
    assert len(df) == 12 and len(_parts(out)) >= 4
    return out, df


def _copy(pristine: tuple[Path, pd.DataFrame], tmp_path: Path) -> Path:
    out = tmp_path / "sw"
    shutil.copytree(pristine[0], out)
    return out


def _resume(out: Path) -> tuple[pd.DataFrame, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        df = sweep(SPEC, out=out, progress=False)
    return df, [str(w.message) for w in caught if issubclass(w.category, SweepWarning)]


def _same_rows(df: pd.DataFrame, pristine: pd.DataFrame) -> None:
    assert df["key"].is_unique
    pd.testing.assert_frame_equal(df, pristine)


def _truncate(p: Path) -> None:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])


def _overwrite(p: Path) -> None:
    data = bytearray(p.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 16] = bytes(range(16))
    p.write_bytes(bytes(data))


def _not_parquet(p: Path) -> None:
    p.write_text("a note somebody saved here\n")


DAMAGE = {"truncated": _truncate, "overwritten": _overwrite, "not-parquet": _not_parquet}


@pytest.mark.parametrize("how", sorted(DAMAGE))
def test_a_damaged_part_is_named_moved_aside_and_its_runs_run_again(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path, how: str
) -> None:
    out = _copy(pristine, tmp_path)
    victim = _parts(out)[1]
    lost = pq.read_table(victim, columns=["key"]).column("key").to_pylist()
    DAMAGE[how](victim)
    # read_table skips it, says so, and returns every other row.
    with pytest.warns(SweepWarning, match=victim.name):
        partial = read_table(out)
    assert partial.attrs["skipped"] == [victim.name]
    assert set(partial["key"]) == set(pristine[1]["key"]) - set(lost)
    with pytest.raises(ttwr.TtwrError, match=victim.name):
        read_table(out, strict=True)
    # A resume moves it aside, names it, and runs exactly its runs again.
    df, said = _resume(out)
    assert any(victim.name in m and "quarantine" in m for m in said), said
    assert (out / "quarantine" / victim.name).is_file()
    assert df.attrs == {"ran": len(lost), "reused": 12 - len(lost)}
    _same_rows(df, pristine[1])


def test_a_part_replaced_by_another_and_a_foreign_file_are_caught(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path
) -> None:
    out = _copy(pristine, tmp_path)
    parts = _parts(out)
    shutil.copy(parts[0], parts[2])  # parts[2] now holds parts[0]'s rows under its own name
    (out / "table" / "notes.txt").write_text("not a part")
    (out / "table" / "part-0000000000000000.parquet").mkdir()
    df, said = _resume(out)
    for name in (parts[2].name, "notes.txt", "part-0000000000000000.parquet"):
        assert any(name in m for m in said), (name, said)
    _same_rows(df, pristine[1])
    assert sorted(p.name for p in (out / "table").iterdir()) == [p.name for p in _parts(out)]


def test_a_part_of_another_sweep_is_foreign(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path
) -> None:
    other = tmp_path / "other"
    sweep({**SPEC, "seed": 6}, out=other, progress=False)
    out = _copy(pristine, tmp_path)
    stranger = _parts(other)[0]
    shutil.copy(stranger, out / "table" / stranger.name)
    df, said = _resume(out)
    assert any(stranger.name in m and "another sweep" in m for m in said), said
    _same_rows(df, pristine[1])


def test_repeated_keys_are_dropped_by_the_reader_and_removed_by_a_resume(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path
) -> None:
    out = _copy(pristine, tmp_path)
    # What two sweeps running at once left before the lock: a part whose keys overlap
    # another's, validly named and of this sweep.
    first_path, second_path = _parts(out)[:2]
    first, second = pq.read_table(first_path), pq.read_table(second_path)
    both = pa.concat_tables([first.slice(0, 2), second])
    pq.write_table(both, out / "table" / part_name(both.column("key").to_pylist()))
    second_path.unlink()
    assert sum(pq.read_table(p).num_rows for p in _parts(out)) == 12 + 2
    with pytest.warns(SweepWarning, match="repeat keys"):
        df = read_table(out)
    assert df.attrs["duplicates"] == 2 and df["key"].is_unique and len(df) == 12
    with pytest.raises(ttwr.TtwrError, match="repeat keys"):
        read_table(out, strict=True)
    again, said = _resume(out)
    assert any("another part holds" in m for m in said), said
    _same_rows(again, pristine[1])
    # Any Parquet reader now sees every key once.
    assert pd.read_parquet(out / "table")["key"].is_unique


def test_every_part_has_the_one_schema_any_parquet_reader_reads_it(
    pristine: tuple[Path, pd.DataFrame],
) -> None:
    out, df = pristine
    schemas = {pq.read_schema(p).remove_metadata() for p in _parts(out)}
    assert len(schemas) == 1
    nulls = [
        pq.read_table(p).column("failure").null_count == pq.read_table(p).num_rows
        for p in _parts(out)
    ]
    assert any(nulls) and not all(nulls)  # some batches have no failure at all
    (schema,) = schemas
    assert schema.field("failure").type == pa.string()
    # 2 s runs: paper-case1's 0-50 window fitted to 0-2.
    assert schema.field("0-2/complete").type == pa.bool_()
    by_pandas = pd.read_parquet(out / "table")
    assert len(by_pandas) == 12 and set(by_pandas["key"]) == set(df["key"])
    by_dataset = ds.dataset(out / "table", format="parquet").to_table()
    assert by_dataset.num_rows == 12 and by_dataset.schema.remove_metadata() == schema
    duckdb = pytest.importorskip("duckdb")
    path = os.fspath(out / "table" / "*.parquet")
    query = f"select count(*), count(failure) from read_parquet('{path}')"
    ((count, failed),) = duckdb.connect().execute(query).fetchall()
    assert count == 12 and failed == int((~df["survived"]).sum())


def test_a_part_of_the_older_layout_is_rewritten_with_the_schema(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path
) -> None:
    out = _copy(pristine, tmp_path)
    part = _parts(out)[0]
    # The layout before: types inferred per batch (an all-null column as Arrow's null type),
    # no sweep id, no checksums.
    rows = pq.read_table(part).to_pylist()
    for r in rows:
        r["failure"] = None
    pq.write_table(pa.Table.from_pylist(rows), part)
    assert pq.read_schema(part).field("failure").type == pa.null()
    df, _ = _resume(out)
    assert df.attrs["ran"] == 0
    assert pq.read_schema(part).field("failure").type == pa.string()
    assert b"ttwr.sweep_id" in (pq.read_schema(part).metadata or {})


def test_a_second_sweep_into_a_held_folder_is_refused_naming_the_holder(
    pristine: tuple[Path, pd.DataFrame], tmp_path: Path
) -> None:
    out = _copy(pristine, tmp_path)
    with FolderLock(out):
        with pytest.raises(
            ttwr.TtwrError, match=rf"in use by another sweep \(pid {os.getpid()} on"
        ):
            sweep(SPEC, out=out, progress=False)
    # Released: the lock file is gone and the next sweep runs.
    assert not (out / LOCK_FILE).exists()
    assert sweep(SPEC, out=out, progress=False).attrs["reused"] == 12


def test_a_killed_holder_leaves_the_folder_free(tmp_path: Path) -> None:
    code = (
        "import sys, time\n"
        "from ttwr.sweep.lock import FolderLock\n"
        "FolderLock(sys.argv[1]).acquire()\n"
        "print('held', flush=True)\n"
        "time.sleep(60)\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", code, os.fspath(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(ttwr.TtwrError, match=f"pid {holder.pid}"):
            FolderLock(tmp_path).acquire()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    with FolderLock(tmp_path):  # the kernel released it with the process
        pass


def test_the_command_line_says_damage_in_one_line_each(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(_toml(SPEC))
    out = tmp_path / "cli"
    command = [sys.executable, "-m", "ttwr", "sweep", os.fspath(spec), "--out", os.fspath(out)]
    first = subprocess.run([*command, "--quiet"], capture_output=True, text=True, check=True)
    victim = _parts(out)[0]
    _truncate(victim)
    again = subprocess.run([*command, "--quiet"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    lines = again.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: sweep: ") and victim.name in lines[0]
    assert "12 runs" in first.stdout and "12 runs" in again.stdout


def _toml(spec: dict[str, Any]) -> str:
    """The test spec as TOML (flat enough to write by hand)."""
    lines = [
        f'scenario = "{spec["scenario"]}"',
        "controllers = [" + ", ".join(f'"{c}"' for c in spec["controllers"]) + "]",
        f"seed = {spec['seed']}",
        f"batch_size = {spec['batch_size']}",
        "[set]",
        *(f'"{k}" = {v}' for k, v in spec["set"].items()),
    ]
    for axis in spec["axes"]:
        lines.append("[[axes]]")
        for k, v in axis.items():
            lines.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v}")
    return "\n".join(lines) + "\n"


def test_a_table_is_read_by_columns_and_an_unknown_column_is_named(
    pristine: tuple[Path, pd.DataFrame],
) -> None:
    out, df = pristine
    some = read_table(out, columns=["survived", "0-2/rms_ey"])
    assert list(some.columns) == ["key", "run", "survived", "0-2/rms_ey"]
    pd.testing.assert_frame_equal(some, df[list(some.columns)])
    with pytest.raises(ttwr.TtwrError, match=r"no columns \['0-2/rms_yy'\]"):
        read_table(out, columns=["0-2/rms_yy"])
    again = sweep(SPEC, out=out, progress=False, columns=["t_end"])
    assert list(again.columns) == ["key", "run", "t_end"] and again.attrs["reused"] == 12

"""The streaming log reader: a read of some columns and one row in N is a slice of the full read
(complete and cut logs), the result keeps its shape (NaN where nothing was read), each value is
held once (``extra`` views the grouped arrays; the default read is the native columns bit for
bit), bad arguments are one-line errors, damaged bytes still raise TtwrError, and the memory of a
read does not grow with the file, nor hold its columns twice (peak RSS of a child process)."""

from __future__ import annotations

import json
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import ttwr

GROUPS = {
    "q": ("x", "y", "th1", "th0"),
    "q_ref": ("xr", "yr", "th1r", "th0r"),
    "e": ("ex", "ey", "eth1", "eth0"),
    "u": ("u1", "u2"),
    "u_c": ("u1c", "u2c"),
    "tau_cmd": ("tau_cmd_r", "tau_cmd_l"),
    "tau": ("tau_r", "tau_l"),
    "gamma_hat": ("gamma0", "gamma1", "gamma2", "gamma3"),
}


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A complete 8 s log (about nine chunks) and the same cut at two thirds."""
    folder = tmp_path_factory.mktemp("stream")
    path = folder / "run.mcap"
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=8.0)
    ttwr.simulate(s, controller="fldc", mcap=path)
    data = path.read_bytes()
    cut = folder / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    return path, cut


@pytest.mark.parametrize("which", ["complete", "cut"])
@pytest.mark.parametrize("every", [1, 3, 1000, 10**9])
def test_columns_and_record_every_are_slices_of_the_full_read(
    logs: tuple[Path, Path], which: str, every: int
) -> None:
    path = logs[0] if which == "complete" else logs[1]
    full = ttwr.read_control_log(path)
    assert full.metrics["truncated"] is (which == "cut")
    some = ttwr.read_control_log(path, columns=["y", "tau_l", "gamma2"], record_every=every)
    assert list(some.extra) == ["t", "y", "tau_l", "gamma2"]
    assert len(some) == len(range(0, len(full), every))
    for name in some.extra:
        np.testing.assert_array_equal(some.extra[name], full.extra[name][::every])
    np.testing.assert_array_equal(some.t, full.t[::every])
    # Partly read groups: the columns read, NaN in the others.
    np.testing.assert_array_equal(some.q[:, 1], full.q[::every, 1])
    assert np.isnan(some.q[:, [0, 2, 3]]).all()
    np.testing.assert_array_equal(some.tau[:, 1], full.tau[::every, 1])
    np.testing.assert_array_equal(some.gamma_hat[:, 2], full.gamma_hat[::every, 2])
    # Groups not read at all: NaN of the usual shape, read-only, and no memory.
    for attr in ("q_ref", "e", "u", "u_c", "tau_cmd"):
        a = getattr(some, attr)
        assert a.shape == (len(some), len(GROUPS[attr])), attr
        assert np.isnan(a).all() and not a.flags.writeable and a.strides == (0, 0), attr
    status = some.metrics["read_status"]
    assert status["rows"] == len(some)
    assert status["rows_logged"] == len(full)
    assert some.metrics["truncated"] == full.metrics["truncated"]
    assert some.metrics["survived"] == full.metrics["survived"]
    assert len(some.to_pandas()) == len(some)


def test_the_defaults_read_every_field_of_every_row(logs: tuple[Path, Path]) -> None:
    path, _ = logs
    full = ttwr.read_control_log(path)
    again = ttwr.read_control_log(path, columns=list(ttwr.FIELDS), record_every=1)
    assert list(full.extra) == list(ttwr.FIELDS) == list(again.extra)
    for attr in ("t", *GROUPS):
        np.testing.assert_array_equal(getattr(again, attr), getattr(full, attr))
        assert getattr(full, attr).flags.writeable
    assert full.metrics["read_status"]["rows"] == full.metrics["read_status"]["rows_logged"]


def test_only_t_is_read_when_no_column_is_asked_for(logs: tuple[Path, Path]) -> None:
    path, _ = logs
    r = ttwr.read_control_log(path, columns=[], record_every=10)
    assert list(r.extra) == ["t"]
    assert r.q.shape == (len(r), 4) and np.isnan(r.q).all()


def _owners(r: ttwr.SimResult) -> dict[int, np.ndarray]:
    """The buffers that hold the result's values: each array's last numpy base, by id (the
    native columns own theirs through a Rust container, not an array), NaN broadcasts left out.
    """
    owners: dict[int, np.ndarray] = {}
    for a in [r.t, *(getattr(r, g) for g in GROUPS), *r.extra.values()]:
        if a.size and not any(a.strides):
            continue
        while isinstance(a.base, np.ndarray):
            a = a.base
        owners[id(a)] = a
    return owners


@pytest.mark.parametrize(
    ("columns", "held"),
    [
        # t + the 4 columns of q + tau's 2 + gamma_hat's 4 (q and gamma_hat partly read).
        (["y", "tau_l", "gamma2"], 1 + 4 + 2 + 4),
        (["t", "x", "y"], 1 + 4),
        (["rho", "eps1"], 3),
        (None, len(ttwr.FIELDS)),
    ],
)
def test_each_value_is_held_once_and_extra_views_its_group(
    logs: tuple[Path, Path], columns: list[str] | None, held: int
) -> None:
    path, _ = logs
    r = ttwr.read_control_log(path, columns=columns)
    for attr, fields in GROUPS.items():
        group = getattr(r, attr)
        for i, f in enumerate(fields):
            if f in r.extra:
                assert np.shares_memory(r.extra[f], group), f
                assert r.extra[f].flags.c_contiguous, f
                np.testing.assert_array_equal(r.extra[f], group[:, i])
    # No value twice: the buffers behind the result add up to 8 bytes per row and column held
    # (the fields read, and the unread columns of a partly read group).
    assert sum(a.nbytes for a in _owners(r).values()) == 8 * len(r) * held
    if "y" in r.extra:  # writing a field writes its group (they are one array)
        r.extra["y"][0] = 123.0
        assert r.q[0, 1] == 123.0


def test_the_default_read_is_the_native_columns_bit_for_bit(logs: tuple[Path, Path]) -> None:
    for path in logs:
        _, cols, _ = ttwr._ttwr.read_control_log(str(path), None, 1)
        full = ttwr.read_control_log(path)
        assert list(full.extra) == list(cols) == list(ttwr.FIELDS)
        for name, col in cols.items():
            assert full.extra[name].tobytes() == col.tobytes(), name
        for attr, fields in GROUPS.items():
            stacked = np.stack([cols[f] for f in fields], axis=1)
            a = getattr(full, attr)
            assert a.shape == stacked.shape and a.dtype == stacked.dtype, attr
            assert np.ascontiguousarray(a).tobytes() == stacked.tobytes(), attr


@pytest.mark.parametrize(
    ("kwargs", "error", "text"),
    [
        ({"columns": ["x", "speed"]}, ttwr.TtwrError, "unknown column `speed`: the fields are t,"),
        ({"columns": "x"}, TypeError, "columns must be a list of field names, not str"),
        ({"columns": [1]}, TypeError, "columns must be field names (str), not int"),
        ({"record_every": 0}, ValueError, "record_every must be at least 1, not 0"),
        ({"record_every": -3}, ValueError, "record_every must be at least 1, not -3"),
        ({"record_every": 2.5}, TypeError, "record_every must be a whole number, not float"),
        ({"record_every": True}, TypeError, "record_every must be a whole number, not bool"),
    ],
)
def test_bad_arguments_are_one_line_errors(
    logs: tuple[Path, Path], kwargs: dict[str, object], error: type[Exception], text: str
) -> None:
    with pytest.raises(error) as caught:
        ttwr.read_control_log(logs[0], **kwargs)  # type: ignore[arg-type]
    assert str(caught.value).startswith(text)
    assert "\n" not in str(caught.value)


def test_the_native_reader_refuses_record_every_zero(logs: tuple[Path, Path]) -> None:
    with pytest.raises(ttwr.TtwrError, match="record_every must be an integer ≥ 1, got 0"):
        ttwr._ttwr.read_control_log(str(logs[0]), None, 0)


def test_damaged_bytes_still_raise_ttwr_error_with_columns(
    logs: tuple[Path, Path], tmp_path: Path
) -> None:
    data = logs[0].read_bytes()
    rng = random.Random(11)
    target = tmp_path / "damaged.mcap"
    outcomes = {"read": 0, "error": 0}
    for trial in range(30):
        if trial % 2 == 0:
            b = data[: rng.randrange(200)]
        else:
            mutable = bytearray(data)
            for _ in range(rng.randint(1, 6)):
                mutable[rng.randrange(len(mutable))] ^= rng.randint(1, 255)
            b = bytes(mutable)
        target.write_bytes(b)
        try:
            r = ttwr.read_control_log(target, columns=["x"], record_every=5)
        except ttwr.TtwrError as e:
            assert "damaged.mcap" in str(e)
            outcomes["error"] += 1
        else:
            assert r.q.shape[1] == 4
            outcomes["read"] += 1
    assert outcomes["read"] > 0 and outcomes["error"] > 0


_CHILD = textwrap.dedent(
    """
    import json, os, resource, sys
    import ttwr

    def kib(field):
        # /proc's VmRSS (now) and VmHWM (peak) are this process's own; ru_maxrss also counts
        # the parent that spawned it (kept across exec), so it is the fallback without /proc.
        if not os.path.exists("/proc/self/status"):
            return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith(field + ":"))

    columns, every = sys.argv[2].split(","), int(sys.argv[3])
    before = kib("VmRSS")
    r = ttwr.read_control_log(sys.argv[1], columns=columns, record_every=every)
    after = kib("VmHWM")
    print(json.dumps({"before_kib": before, "after_kib": after, "rows": len(r)}))
    """
)


@pytest.fixture(scope="module")
def long_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """600 s of paper-ideal: a log of about 280 MB, 600,001 rows."""
    path = tmp_path_factory.mktemp("long") / "long.mcap"
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=600.0)
    ttwr.simulate(s, controller="fldc", mcap=path)
    return path


def _grown(path: Path, columns: str, every: int) -> tuple[int, int]:
    """How much a child's peak RSS grew reading ``path`` [bytes], over its RSS before the read
    (its peak before, without ``/proc``), and the rows it read."""
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, str(path), columns, str(every)],
        capture_output=True,
        text=True,
        check=True,
    )
    m = json.loads(done.stdout)
    return (m["after_kib"] - m["before_kib"]) * 1024, int(m["rows"])


def test_reading_a_long_log_holds_a_small_part_of_it(long_log: Path) -> None:
    # A reader that held the file (as before the streaming one) would raise the child's peak
    # RSS by about its size.
    size = long_log.stat().st_size
    assert size > 200e6
    grown, rows = _grown(long_log, "x,y", 1000)
    assert rows == 601
    # ru_maxrss is a peak (monotonic): the growth bounds what the read added. A few chunks
    # (512 KiB each) and the decoder are a few MB; a tenth of the file is far above that.
    assert grown < size / 10, f"peak RSS grew by {grown / 1e6:.1f} MB reading {size / 1e6:.0f} MB"


@pytest.mark.parametrize(
    ("columns", "bound"),
    [
        # The result is t and the 4 columns of q (5 columns of 4.8 MB); holding x, y besides
        # q (as before) would be at least 7.
        ("t,x,y", 7.0),
        # 5 columns, and the last one moved into q held twice while it is copied: 6; holding
        # the 4 besides q would be at least 9.
        ("x,y,th1,th0", 8.0),
    ],
)
def test_a_read_of_every_row_holds_its_columns_once(
    long_log: Path, columns: str, bound: float
) -> None:
    # The decoder and a few chunks are about 2.5 MB, half a column.
    grown, rows = _grown(long_log, columns, 1)
    assert rows == 600_001
    column = 8 * rows
    assert grown < bound * column, f"peak RSS grew by {grown / column:.2f} columns of {column} B"

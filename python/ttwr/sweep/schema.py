"""The one Arrow schema of a sweep's table, fixed by its spec before any run: every Parquet
part of a sweep has exactly these columns with exactly these types, so that any Parquet reader
(``pandas.read_parquet``, ``pyarrow.dataset``, DuckDB) reads the folder as one table. A batch in
which a column has no value (every run survived, so ``failure`` is all null) writes that column
as a null column of its type, not as Arrow's null type, which the other parts would contradict.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Mapping, Sequence
from typing import Any

import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]

from ttwr import _ttwr
from ttwr.sweep.batch import WINDOW_METRICS, window_name
from ttwr.sweep.paths import get_path, with_path
from ttwr.sweep.spec import SweepSpec

SWEEP_ID_KEY = b"ttwr.sweep_id"
"""The Parquet metadata key of a part that names the sweep it belongs to (a hash of the
folder's ``sweep.json`` record): a part copied from another sweep's folder is told apart."""

_METRIC_TYPES = {"complete": pa.bool_(), "samples": pa.int64()}


def table_schema(spec: SweepSpec, base: Mapping[str, Any] | None = None) -> Any:
    """The schema of the table of ``spec``: ``key``, ``run``, ``controller``, ``mode``, the
    axes' columns (typed from the axis: a grid of numbers is float64 or int64, draws and relative
    values float64, lists of numbers list<float64>), ``survived``, ``failure``, ``t_end``,
    ``gamma_hat_0..3`` and every window's metrics. ``base``: the spec's base document, if
    already resolved."""
    data = dict(spec.base() if base is None else base)
    fields: list[tuple[str, Any]] = [
        ("key", pa.string()),
        ("run", pa.int64()),
        ("controller", pa.string()),
        ("mode", pa.string()),
    ]
    fields += [(a.column, _axis_type(spec, i, data)) for i, a in enumerate(spec.axes)]
    fields += [("survived", pa.bool_()), ("failure", pa.string()), ("t_end", pa.float64())]
    fields += [(f"gamma_hat_{i}", pa.float64()) for i in range(4)]
    for name in _window_names(spec, data):
        fields += [(f"{name}/{m}", _METRIC_TYPES.get(m, pa.float64())) for m in WINDOW_METRICS]
        fields += [(f"{name}/max_abs_tau_cmd_{w}", pa.float64()) for w in ("r", "l")]
    return pa.schema(fields)


def conform(rows: Sequence[Mapping[str, Any]], schema: Any) -> Any:
    """Rows as an Arrow table of ``schema`` (a column a row lacks is null); a row with a column
    the schema does not have is an error naming it (a silent drop would lose data)."""
    names = set(schema.names)
    for r in rows:
        extra = sorted(set(r) - names)
        if extra:
            raise _ttwr.TtwrError(
                f"sweep: row {r.get('key')} has columns {extra} outside its table"
            )
    return pa.Table.from_pylist([dict(r) for r in rows], schema=schema)


def _axis_type(spec: SweepSpec, position: int, base: dict[str, Any]) -> Any:
    """The column type of axis ``position``."""
    axis = spec.axes[position]
    if axis.relative:
        value = get_path(base, axis.path)
        return pa.list_(pa.float64()) if isinstance(value, list) else pa.float64()
    if axis.kind != "values":
        return pa.float64()
    try:
        kind = pa.array(list(axis.args)).type
    except (pa.ArrowException, OverflowError, TypeError, ValueError):  # one type a column
        raise _ttwr.TtwrError(
            f"sweep axis `{axis.path}`: `values` must be of one kind that fits a table column "
            f"(numbers within 64 bits, strings, booleans or lists of numbers), not "
            f"{list(axis.args)!r}"
        ) from None
    if pa.types.is_list(kind) and pa.types.is_integer(kind.value_type):
        return pa.list_(pa.float64())
    return kind


def _window_names(spec: SweepSpec, base: dict[str, Any]) -> list[str]:
    """The window names of every run: the base's, and those the axes that sweep ``windows``
    give (in the order first met)."""
    names: dict[str, None] = {}
    swept = [(i, a) for i, a in enumerate(spec.axes) if a.path.split(".")[0].startswith("windows")]
    grids = [a.values(spec.seed, i) for i, a in swept]
    combos: Any = itertools.product(*grids)  # no swept windows: one combination, the base
    if spec.combine == "zip" and grids:
        combos = zip(*grids, strict=True)
    for combo in combos:
        data = base
        for (_, axis), value in zip(swept, combo, strict=True):
            data = with_path(data, axis.path, value)
        normalized = json.loads(_ttwr.normalize_scenario(json.dumps(data, allow_nan=False)))
        for w in normalized.get("windows", []):
            names[window_name(w)] = None
    return list(names)

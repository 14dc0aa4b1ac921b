"""Reading a summary's JSON field by field: each value checked against its type, a wrong,
missing or unknown field a :class:`ttwr.TtwrError` naming it as the file writes it
(``windows.25-50.rms_ey``, ``plan.goal_error[1]``). Shared by the typed summaries of
:mod:`ttwr.summary` and :mod:`ttwr.plan_summary`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import fields
from typing import Any, TypeVar

from ttwr._ttwr import TtwrError

_T = TypeVar("_T")


def _field(table: Mapping[str, Any], key: str, kind: type[_T], where: str) -> _T:
    """``table[key]`` as a ``kind`` (an int is a float too; a bool is neither)."""
    name = f"{where}.{key}" if where else key
    if key not in table:
        raise TtwrError(f"summary field `{name}` is missing")
    return _value(table[key], kind, name)


def _value(value: Any, kind: type[_T], name: str) -> _T:
    """``value`` as a ``kind``; a mismatch is an error naming the field ``name``."""
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:
            raise TtwrError(f"summary field `{name}`: {value} is out of a float's range") from None
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise TtwrError(
            f"summary field `{name}`: expected {kind.__name__}, not {type(value).__name__}"
        )
    return value


def _metric(table: Mapping[str, Any], key: str, where: str) -> float:
    """A window metric: a number, or null where the simulator's value was NaN (JSON has none)."""
    if table.get(key, 0.0) is None:
        return math.nan
    return _field(table, key, float, where)


def _numbers(table: Mapping[str, Any], key: str, count: int, where: str) -> list[float]:
    """``table[key]``, a list of ``count`` numbers, each named by its index when it is wrong."""
    name = f"{where}.{key}" if where else key
    if key not in table:
        raise TtwrError(f"summary field `{name}` is missing")
    values = table[key]
    if not (isinstance(values, list | tuple) and len(values) == count):
        raise TtwrError(f"summary field `{name}`: expected {count} numbers")
    return [_value(v, float, f"{name}[{i}]") for i, v in enumerate(values)]


def _optional_str(table: Mapping[str, Any], key: str, where: str) -> str | None:
    """``table[key]``: a string or null (absent reads as null)."""
    value = table.get(key)
    if value is not None and not isinstance(value, str):
        at = f"{where}." if where else ""
        raise TtwrError(f"summary field `{at}{key}`: expected a string or null")
    return value


def _load(path: str | os.PathLike[str]) -> Any:
    """The JSON of a ``summary.json`` file; a file that is not JSON is an error naming it."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise TtwrError(f"{os.fspath(path)}: not a readable summary.json: {e}") from e


def _scalars(
    kind: type, table: Mapping[str, Any], where: str, skip: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Every field of the dataclass ``kind`` whose type is ``str``, ``int``, ``bool``, ``float``
    (null reads as NaN) or ``str | None``, read from ``table``; the fields in ``skip`` and
    those of other types are the caller's."""
    simple: dict[str, type] = {"str": str, "int": int, "bool": bool}
    values: dict[str, Any] = {}
    for f in fields(kind):
        if f.name in skip:
            continue
        if f.type == "float":
            values[f.name] = _metric(table, f.name, where)
        elif f.type == "str | None":
            values[f.name] = _optional_str(table, f.name, where)
        elif str(f.type) in simple:
            values[f.name] = _field(table, f.name, simple[str(f.type)], where)
    return values


def _none_for_nan(value: float) -> float | None:
    """How the simulator writes a NaN: null."""
    return None if math.isnan(value) else value


def _as_written(summary: Any, **parts: Any) -> dict[str, Any]:
    """The dataclass ``summary`` as its file writes it: every field in order, a NaN float as
    None, the fields in ``parts`` (tuples and nested summaries, already as written) replaced."""
    out: dict[str, Any] = {}
    for f in fields(summary):
        value = getattr(summary, f.name)
        out[f.name] = _none_for_nan(value) if isinstance(value, float) else value
    out.update(parts)
    return out


def _no_unknown(table: Mapping[str, Any], known: set[str], where: str) -> None:
    """A key the summary does not define is an error naming it (a misspelt field)."""
    unknown = sorted(set(table) - known)
    if unknown:
        at = f" in `{where}`" if where else ""
        raise TtwrError(f"unknown summary field(s) {unknown}{at}: expected {sorted(known)}")


def _fields_of(value: Any, kind: type, where: str) -> Mapping[str, Any]:
    """``value`` as a table holding only fields of the dataclass ``kind``."""
    table = _table(value, where or "summary")
    _no_unknown(table, {f.name for f in fields(kind)}, where)
    return table


def _table(value: Any, where: str) -> Mapping[str, Any]:
    """``value`` as a table of the summary."""
    if not isinstance(value, Mapping):
        raise TtwrError(f"summary field `{where}`: expected a table, not {type(value).__name__}")
    return value

"""Dotted paths into a scenario document: ``plant.m0_kg``, ``disturbance.amplitude``,
``initial.q`` (the whole list) or ``initial.q[2]`` (one element)."""

from __future__ import annotations

import difflib
import functools
import re
from typing import Any

from ttwr import _ttwr

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")

Step = str | int


@functools.lru_cache(maxsize=1024)
def _steps(path: str) -> tuple[Step, ...]:
    """The keys and indices of ``path``, or an error naming it (cached: a sweep resolves the
    same few paths for every point)."""
    steps: list[Step] = []
    for part in path.split("."):
        m = _PART.match(part)
        if m is None:
            raise _ttwr.TtwrError(
                f"invalid scenario field path `{path}`: expected names joined by dots, each "
                "with optional [index] (e.g. `plant.m0_kg`, `initial.q[2]`)"
            )
        steps.append(m.group(1))
        steps.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(steps)


def _unknown(path: str, here: Any, key: Step) -> _ttwr.TtwrError:
    if isinstance(key, int) or not isinstance(here, dict):
        return _ttwr.TtwrError(f"unknown scenario field `{path}`: no element {key!r} there")
    close = difflib.get_close_matches(key, list(here), n=1)
    parent = path[: path.rfind(key)]
    hint = (
        f"; did you mean `{parent}{close[0]}`?" if close else f" (fields here: {', '.join(here)})"
    )
    return _ttwr.TtwrError(f"unknown scenario field `{path}`{hint}")


def _child(here: Any, step: Step, path: str) -> Any:
    """``here[step]``, or an error naming ``path``."""
    if isinstance(step, int):
        if isinstance(here, list) and step < len(here):
            return here[step]
    elif isinstance(here, dict) and step in here:
        return here[step]
    raise _unknown(path, here, step)


def get_path(data: dict[str, Any], path: str) -> Any:
    """The value at ``path`` in a scenario document, or an error naming the path."""
    here: Any = data
    for step in _steps(path):
        here = _child(here, step, path)
    return here


def has_path(data: dict[str, Any], path: str) -> bool:
    """Whether the document has a value at ``path`` (an optional field left at its default,
    such as ``allow_implausible``, has none)."""
    try:
        get_path(data, path)
    except _ttwr.TtwrError:
        return False
    return True


def unknown_field(data: dict[str, Any], path: str) -> _ttwr.TtwrError:
    """The error of a path the scenario format does not have, naming the closest field."""
    steps = _steps(path)
    here: Any = data
    for step in steps[:-1]:
        here = _child(here, step, path)
    return _unknown(path, here, steps[-1])


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Sets the field at ``path`` to ``value``, in place; a table value for a table field
    updates its keys (deep), any other value replaces the field. Every table on the way must
    exist; the last key may be missing (an optional field: the core rejects unknown ones)."""
    steps = _steps(path)
    here: Any = data
    for step in steps[:-1]:
        here = _child(here, step, path)
    last = steps[-1]
    if isinstance(last, int):
        _child(here, last, path)
    elif not isinstance(here, dict):
        raise _unknown(path, here, last)
    current = here.get(last) if isinstance(here, dict) else here[last]
    if isinstance(value, dict) and isinstance(current, dict):
        for k, v in value.items():
            set_path(data, f"{path}.{k}", v)
    else:
        here[last] = value


def with_path(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of ``data`` with the field at ``path`` set as :func:`set_path` sets it, which
    copies only the tables and lists on the path and shares the rest with ``data`` (a sweep
    resolves millions of points from one base document: a deep copy each would cost more than
    the rest of the resolution)."""
    steps = _steps(path)
    current = get_path(data, path) if has_path(data, path) else None
    if isinstance(value, dict) and isinstance(current, dict):
        out = data
        for k, v in value.items():
            out = with_path(out, f"{path}.{k}", v)
        return out
    replaced: dict[str, Any] = _replaced(data, steps, value, path)
    return replaced


def _replaced(here: Any, steps: tuple[Step, ...], value: Any, path: str) -> Any:
    """``here`` copied with the element at ``steps`` replaced by ``value``."""
    step, rest = steps[0], steps[1:]
    if isinstance(step, int):
        _child(here, step, path)
        copy_list = list(here)
        copy_list[step] = value if not rest else _replaced(here[step], rest, value, path)
        return copy_list
    if not isinstance(here, dict):
        raise _unknown(path, here, step)
    copy_dict = dict(here)
    copy_dict[step] = value if not rest else _replaced(_child(here, step, path), rest, value, path)
    return copy_dict

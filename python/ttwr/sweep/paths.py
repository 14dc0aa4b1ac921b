"""Dotted paths into a scenario document: ``plant.m0_kg``, ``disturbance.amplitude``,
``initial.q`` (the whole list) or ``initial.q[2]`` (one element)."""

from __future__ import annotations

import difflib
import re
from typing import Any

from ttwr import _ttwr

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def _steps(path: str) -> list[str | int]:
    """The keys and indices of ``path``, or an error naming it."""
    steps: list[str | int] = []
    for part in path.split("."):
        m = _PART.match(part)
        if m is None:
            raise _ttwr.TtwrError(
                f"invalid scenario field path `{path}`: expected names joined by dots, each "
                "with optional [index] (e.g. `plant.m0_kg`, `initial.q[2]`)"
            )
        steps.append(m.group(1))
        steps.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return steps


def _unknown(path: str, here: dict[str, Any], key: str) -> _ttwr.TtwrError:
    close = difflib.get_close_matches(key, list(here), n=1)
    hint = f"; did you mean `{close[0]}`?" if close else f" (fields here: {', '.join(here)})"
    return _ttwr.TtwrError(f"unknown scenario field `{path}`{hint}")


def get_path(data: dict[str, Any], path: str) -> Any:
    """The value at ``path`` in a scenario document, or an error naming the path."""
    here: Any = data
    for step in _steps(path):
        if isinstance(step, int):
            if not isinstance(here, list) or step >= len(here):
                raise _ttwr.TtwrError(
                    f"unknown scenario field `{path}`: index {step} is out of range"
                )
        elif not isinstance(here, dict) or step not in here:
            raise _unknown(path, here if isinstance(here, dict) else {}, step)
        here = here[step]
    return here


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Sets the field at ``path`` (which must exist) to ``value``, in place; a table value
    for a table field updates its keys (deep), any other value replaces the field."""
    steps = _steps(path)
    get_path(data, path)
    here: Any = data
    for step in steps[:-1]:
        here = here[step]
    last = steps[-1]
    if isinstance(value, dict) and isinstance(here[last], dict):
        for k, v in value.items():
            set_path(data, f"{path}.{k}", v)
    else:
        here[last] = value

"""The axes of a sweep: which scenario field varies (its dotted path) and over which values —
a grid (a list, ``linspace``, ``logspace``) or random draws (``uniform``, ``normal``,
``loguniform``) from one seeded generator per axis."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from ttwr import _ttwr

GRID_KINDS = ("values", "linspace", "logspace")
"""The keys of an axis table that give a grid."""

RANDOM_KINDS = ("uniform", "normal", "loguniform")
"""The keys of an axis table that give random draws (with ``samples``)."""

DRAW_CHUNK = 65536
"""Values of an axis generated at a time (:meth:`Axis.chunks`)."""

AXIS_KEYS = frozenset({*GRID_KINDS, *RANDOM_KINDS, "path", "samples", "seed", "relative", "name"})
"""Every key an axis table may have."""


def _error(where: str, what: str) -> _ttwr.TtwrError:
    return _ttwr.TtwrError(f"sweep {where}: {what}")


def _pair(v: Any, where: str, key: str) -> tuple[float, float]:
    """Two finite numbers ``[a, b]``, or an error naming the key."""
    ok = isinstance(v, Sequence) and not isinstance(v, str) and len(v) == 2
    if not ok or not all(_is_number(x) and math.isfinite(x) for x in v):
        raise _error(where, f"`{key}` must be two finite numbers [a, b], not {v!r}")
    return float(v[0]), float(v[1])


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _count(v: Any, where: str, key: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise _error(where, f"`{key}` must be a whole number of at least 1, not {v!r}")
    return v


@dataclasses.dataclass(frozen=True)
class Axis:
    """One swept scenario field.

    ``path``: the field's dotted path (``plant.m0_kg``, ``initial.q[2]``); ``kind``: one of
    :data:`GRID_KINDS` or :data:`RANDOM_KINDS`; ``args``: the list (``values``), ``[start, stop,
    n]`` (``linspace``, ``logspace``: exponents of ten), ``[low, high]`` (``uniform``,
    ``loguniform``) or ``[mean, std]`` (``normal``); ``samples``: how many draws (random kinds);
    ``seed``: this axis's own seed (default: the sweep's, mixed with the axis's position);
    ``relative``: the values multiply the base scenario's value instead of replacing it (the
    table's column holds the resulting value);
    ``name``: the column of the results table (default: the path).
    """

    path: str
    kind: str
    args: tuple[Any, ...]
    samples: int | None = None
    seed: int | None = None
    relative: bool = False
    name: str | None = None

    @property
    def column(self) -> str:
        """The results table's column of this axis."""
        return self.name or self.path

    @property
    def is_random(self) -> bool:
        """Whether the values are random draws."""
        return self.kind in RANDOM_KINDS

    @property
    def count(self) -> int:
        """How many values the axis has, known without generating them."""
        if self.kind == "values":
            return len(self.args)
        if self.kind in ("linspace", "logspace"):
            return int(self.args[2])
        return self.samples or 1

    def values(self, sweep_seed: int, position: int) -> list[Any]:
        """The axis's values; random draws come from a generator seeded by ``seed`` or by
        (``sweep_seed``, ``position``), so adding an axis does not change another's draws."""
        return [v for chunk in self.chunks(sweep_seed, position) for v in chunk]

    def chunks(self, sweep_seed: int, position: int, size: int = DRAW_CHUNK) -> Iterator[list[Any]]:
        """The axis's values (:meth:`values`) in consecutive lists of at most ``size``: random
        draws are made a chunk at a time from the one generator, which gives the same numbers as
        drawing them all at once (a generator's stream does not depend on how it is cut), so an
        axis of a billion samples costs memory for one chunk."""
        if self.kind == "values":
            for start in range(0, len(self.args), size):
                yield list(self.args[start : start + size])
            return
        if self.kind in ("linspace", "logspace"):
            start, stop, n = self.args
            for first in range(0, n, size):
                idx = np.arange(first, min(first + size, n))
                yield [float(v) for v in _grid_slice(self.kind, start, stop, n, idx)]
            return
        seed = [self.seed] if self.seed is not None else [sweep_seed, position]
        rng = np.random.default_rng(seed)
        a, b = self.args
        left = self.samples or 1
        while left > 0:
            k = min(size, left)
            left -= k
            if self.kind == "uniform":
                drawn = rng.uniform(a, b, k)
            elif self.kind == "normal":
                drawn = rng.normal(a, b, k)
            else:
                drawn = np.exp(rng.uniform(math.log(a), math.log(b), k))
            yield [float(v) for v in drawn]

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], index: int) -> Axis:
        """An axis from its TOML table (``[[axes]]`` number ``index``, from 0), or an error
        naming the axis and the key."""
        where = f"axes[{index}]"
        if not isinstance(table, Mapping):
            raise _error(where, f"must be a table, not {type(table).__name__}")
        unknown = sorted(set(table) - AXIS_KEYS)
        if unknown:
            raise _error(where, f"unknown keys {unknown} (accepted: {sorted(AXIS_KEYS)})")
        path = table.get("path")
        if not isinstance(path, str) or not path:
            raise _error(where, "needs `path`, the dotted path of a scenario field")
        where = f"axis `{path}`"
        kinds = [k for k in (*GRID_KINDS, *RANDOM_KINDS) if k in table]
        if len(kinds) != 1:
            raise _error(where, f"needs exactly one of {[*GRID_KINDS, *RANDOM_KINDS]}, has {kinds}")
        kind = kinds[0]
        raw = table[kind]
        samples = table.get("samples")
        if kind in RANDOM_KINDS:
            samples = _count(samples, where, "samples")
        elif samples is not None:
            raise _error(where, f"`samples` is for random draws, not `{kind}`")
        args = _arguments(kind, raw, where)
        seed = table.get("seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise _error(where, f"`seed` must be a whole number of at least 0, not {seed!r}")
        relative = table.get("relative", False)
        if not isinstance(relative, bool):
            raise _error(where, f"`relative` must be true or false, not {relative!r}")
        name = table.get("name")
        if name is not None and (not isinstance(name, str) or not name):
            raise _error(where, f"`name` must be a non-empty string, not {name!r}")
        return cls(path, kind, args, samples, seed, relative, name)


def _arguments(kind: str, raw: Any, where: str) -> tuple[Any, ...]:
    """The checked arguments of an axis of ``kind``."""
    if kind == "values":
        if not isinstance(raw, Sequence) or isinstance(raw, str) or not raw:
            raise _error(where, f"`values` must be a non-empty list, not {raw!r}")
        return tuple(raw)
    if kind in ("linspace", "logspace"):
        ok = isinstance(raw, Sequence) and not isinstance(raw, str) and len(raw) == 3
        if not ok:
            raise _error(where, f"`{kind}` must be [start, stop, count], not {raw!r}")
        start, stop = _pair(raw[:2], where, kind)
        return (start, stop, _count(raw[2], where, f"{kind}[2] (the count)"))
    a, b = _pair(raw, where, kind)
    if kind == "normal" and b < 0:
        raise _error(where, f"`normal` is [mean, std] with std >= 0, not {list(raw)}")
    if kind != "normal" and a > b:
        raise _error(where, f"`{kind}` is [low, high] with low <= high, not {list(raw)}")
    if kind == "loguniform" and a <= 0:
        raise _error(where, f"`loguniform` bounds must be positive, not {list(raw)}")
    return (a, b)


def _grid_slice(kind: str, start: float, stop: float, n: int, idx: Any) -> Any:
    """Elements ``idx`` of ``np.linspace(start, stop, n)`` (or ``np.logspace``) without the
    whole array, by numpy's own formula (``start + i * step``, the last point exactly
    ``stop``), so that a grid cut into chunks equals the grid (tested)."""
    if n == 1:
        lin = np.full(len(idx), float(start))
    else:
        step = (stop - start) / (n - 1)
        lin = idx * step + start
        lin[idx == n - 1] = stop
    return lin if kind == "linspace" else np.power(10.0, lin)

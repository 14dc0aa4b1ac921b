"""A sweep's description (:class:`SweepSpec`, from TOML or Python) and its expansion into runs
(:class:`SweepRun`), each with a stable key."""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import os
import sys
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from ttwr import _ttwr
from ttwr._defaults import default_controller
from ttwr.names import controller_name, mode_name
from ttwr.scenario import Scenario, _dumps, _nonfinite
from ttwr.sweep.axes import Axis
from ttwr.sweep.paths import get_path, has_path, set_path, unknown_field, with_path
from ttwr.sweep.windows import fitted_windows

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

SPEC_KEYS = frozenset(
    {"scenario", "controllers", "modes", "seed", "set", "axes", "combine", "logs", "batch_size"}
)
"""Every top-level key of a sweep TOML."""

LOG_CHOICES = ("none", "failed", "all")
"""Which runs write an MCAP log."""

RESOLVE_CHUNK = 1024
"""Points resolved at a time by :meth:`SweepSpec.iter_runs`."""

COMBINE_CHOICES = ("product", "zip")
"""How the axes combine: every combination, or the i-th value of each axis together."""


def _error(what: str) -> _ttwr.TtwrError:
    return _ttwr.TtwrError(f"sweep: {what}")


@dataclasses.dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its position ``index``, stable ``key``, the swept ``values`` (by
    column), the controller and mode, and the resolved scenario document."""

    index: int
    key: str
    values: dict[str, Any]
    controller: str
    mode: str
    scenario: dict[str, Any]

    def job(self, mcap: str | None = None) -> dict[str, Any]:
        """The run as a job of :func:`ttwr._ttwr.run_summaries`."""
        return {
            "scenario": self.scenario,
            "controller": self.controller,
            "mode": self.mode,
            "mcap": mcap,
        }


def run_key(scenario: Mapping[str, Any], controller: str, mode: str) -> str:
    """The stable key of a run: a hash of its resolved scenario, controller, mode and the
    ttwr version (16 hex digits)."""
    text = json.dumps(
        [scenario, controller, mode, _ttwr.__version__], sort_keys=True, allow_nan=False
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A sweep: a base ``scenario`` (a built-in name, a TOML path or a :class:`Scenario`),
    ``controllers`` × ``modes``, fixed overrides ``set`` (dotted path or nested tables → value),
    ``axes`` (:class:`Axis`), how they ``combine`` (``product`` or ``zip``), one ``seed`` for
    every random axis, which runs write a log (``logs``: ``none``, ``failed``, ``all``) and the
    runs per batch (``batch_size``, default: chosen from the sweep's size)."""

    scenario: str | Scenario = "paper-case1"
    controllers: tuple[str, ...] = (default_controller(),)
    modes: tuple[str, ...] = ("continuous",)
    seed: int = 0
    set: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    axes: tuple[Axis, ...] = ()
    combine: str = "product"
    logs: str = "none"
    batch_size: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "controllers", tuple(self.controllers))
        object.__setattr__(self, "modes", tuple(self.modes))
        object.__setattr__(self, "axes", tuple(self.axes))
        if not self.controllers or not self.modes:
            raise _error("`controllers` and `modes` must each name at least one")
        for key, names, check in (
            ("controllers", self.controllers, controller_name),
            ("modes", self.modes, mode_name),
        ):
            for name in names:
                try:
                    check(name)
                except (_ttwr.TtwrError, TypeError) as e:
                    raise _error(f"`{key}`: {e}") from e
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise _error(f"`seed` must be a whole number of at least 0, not {self.seed!r}")
        if self.combine not in COMBINE_CHOICES:
            raise _error(f"`combine` must be one of {list(COMBINE_CHOICES)}, not {self.combine!r}")
        if self.logs not in LOG_CHOICES:
            raise _error(f"`logs` must be one of {list(LOG_CHOICES)}, not {self.logs!r}")
        b = self.batch_size
        if b is not None and (isinstance(b, bool) or not isinstance(b, int) or b < 1):
            raise _error(f"`batch_size` must be a whole number of at least 1, not {b!r}")
        if not isinstance(self.set, Mapping):
            raise _error(f"`set` must be a table, not {type(self.set).__name__}")
        columns = [a.column for a in self.axes]
        reserved = {"controller", "mode"} | set(RESULT_COLUMNS)
        for c in columns:
            if columns.count(c) > 1 or c in reserved:
                raise _error(f"axis column `{c}` is used twice (give the axis a `name`)")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base_dir: str | None = None) -> SweepSpec:
        """A spec from its TOML tables; a relative scenario path is relative to ``base_dir``."""
        unknown = sorted(set(data) - SPEC_KEYS)
        if unknown:
            raise _error(f"unknown keys {unknown} (accepted: {sorted(SPEC_KEYS)})")
        scenario = data.get("scenario", "paper-case1")
        if not isinstance(scenario, str):
            raise _error(f"`scenario` must be a built-in name or a TOML path, not {scenario!r}")
        if base_dir and scenario.endswith(".toml") and not os.path.isabs(scenario):
            scenario = os.path.join(base_dir, scenario)
        axes = data.get("axes", [])
        if not isinstance(axes, list):
            raise _error("`axes` must be an array of tables ([[axes]])")
        kw: dict[str, Any] = {
            k: data[k] for k in ("seed", "combine", "logs", "batch_size", "set") if k in data
        }
        for k in ("controllers", "modes"):
            if k in data:
                v = data[k]
                if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
                    raise _error(f"`{k}` must be a list of names, not {v!r}")
                kw[k] = tuple(v)
        return cls(
            scenario=scenario,
            axes=tuple(Axis.from_dict(a, i) for i, a in enumerate(axes)),
            **kw,
        )

    @classmethod
    def from_toml(cls, text_or_path: str | os.PathLike[str]) -> SweepSpec:
        """A spec from TOML text or a ``.toml`` file path (errors name the file)."""
        text = os.fspath(text_or_path)
        base: str | None = None
        if isinstance(text_or_path, os.PathLike) or ("\n" not in text and text.endswith(".toml")):
            if not os.path.isfile(text):
                raise _error(f"spec file not found: {text}")
            base = os.path.dirname(os.path.abspath(text))
            where = text
            with open(text, encoding="utf-8") as f:
                text = f.read()
        else:
            where = "spec"
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise _error(f"{where} is not valid TOML: {e}") from e
        try:
            return cls.from_dict(data, base)
        except _ttwr.TtwrError as e:
            raise _ttwr.TtwrError(f"{where}: {e}") from e

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-ready tables (a :class:`Scenario` base is embedded whole)."""
        base: Any = (
            self.scenario.to_dict() if isinstance(self.scenario, Scenario) else self.scenario
        )
        return {
            "scenario": base,
            "controllers": list(self.controllers),
            "modes": list(self.modes),
            "seed": self.seed,
            "set": dict(self.set),
            "axes": [dataclasses.asdict(a) for a in self.axes],
            "combine": self.combine,
            "logs": self.logs,
        }

    def base(self) -> dict[str, Any]:
        """The base scenario document with ``set`` applied."""
        try:
            data = Scenario.resolve(self.scenario).to_dict()
        except (_ttwr.TtwrError, TypeError, OSError) as e:
            raise _error(f"`scenario`: {_first_line(e)}") from e
        for path, value in self.set.items():
            try:
                if not isinstance(path, str):
                    raise _ttwr.TtwrError(f"a field path is a string, not {path!r}")
                _check_field(data, path, value)
                set_path(data, path, value)
            except (_ttwr.TtwrError, TypeError) as e:
                raise _error(f"`set`: {_first_line(e)}") from e
        try:
            _dumps(data)  # a non-finite `set` value is an error naming its field, once
        except (_ttwr.TtwrError, TypeError) as e:
            raise _error(f"`set`: {_first_line(e)}") from e
        if not self._sets_windows() and isinstance(data.get("windows"), list):
            data["windows"] = fitted_windows(data["windows"], self.shortest_duration_s(data))
        return data

    def _sets_windows(self) -> bool:
        """Whether ``set`` or an axis gives the runs' windows (then they are the user's, kept
        as written)."""
        paths = [*(p for p in self.set if isinstance(p, str)), *(a.path for a in self.axes)]
        return any(_root(p) == "windows" for p in paths)

    def shortest_duration_s(self, base: Mapping[str, Any]) -> float:
        """The shortest ``duration_s`` of the sweep's runs: the base's (``set`` applied), or the
        least value of an axis that sweeps it. Every run's windows are fitted to it
        (:func:`ttwr.sweep.windows.fitted_windows`), so that the runs of a sweep share their
        windows and every run reaches every window."""
        given: Any = base.get("duration_s")
        base_s = float(given) if _is_real(given) else math.inf
        shortest = base_s
        for i, axis in enumerate(self.axes):
            if axis.path != "duration_s":
                continue
            # A value that is not a number is left to the run's validation, which names it.
            values = [float(v) for v in axis.values(self.seed, i) if _is_real(v)]
            if axis.relative:
                values = [v * base_s for v in values]
            shortest = min([shortest, *values])
        return shortest

    def point_count(self) -> int:
        """How many points the axes give (product or zip), known without generating them; a
        zip of axes of different lengths is an error naming each length."""
        counts = [a.count for a in self.axes]
        if self.combine == "zip" and counts:
            if len(set(counts)) > 1:
                sizes = {a.column: a.count for a in self.axes}
                raise _error(f'`combine = "zip"` needs axes of one length, not {sizes}')
            return counts[0]
        return math.prod(counts)

    def count(self) -> int:
        """How many runs the sweep has (points × controllers × modes), known before any is
        generated: a spec of 10⁹ runs is counted, not expanded."""
        return self.point_count() * len(self.controllers) * len(self.modes)

    def points(self) -> list[dict[str, Any]]:
        """The swept values of every point, as {column: value} (product or zip of the axes)."""
        return list(self.iter_points())

    def iter_points(self) -> Iterator[dict[str, Any]]:
        """The points of :meth:`points`, generated as they are asked for: a zip streams every
        axis a chunk at a time, a product streams its first axis and holds the others (each
        shorter than the sweep, since every axis has at least one value)."""
        self.point_count()  # a zip of unequal axes fails here, before any value
        columns = [a.column for a in self.axes]
        streams = [a.chunks(self.seed, i) for i, a in enumerate(self.axes)]
        if not streams:
            yield {}
            return
        if self.combine == "zip":
            for chunk in zip(*streams, strict=True):
                for combo in zip(*chunk, strict=True):
                    yield dict(zip(columns, combo, strict=True))
            return
        inner = [[v for c in s for v in c] for s in streams[1:]]
        for chunk in streams[0]:
            for first in chunk:
                for rest in itertools.product(*inner):
                    yield dict(zip(columns, (first, *rest), strict=True))

    def runs(self) -> list[SweepRun]:
        """Every run, in order (:meth:`iter_runs` as a list)."""
        return sorted(self.iter_runs(), key=lambda r: r.index)

    def iter_runs(self, chunk: int = RESOLVE_CHUNK) -> Iterator[SweepRun]:
        """Every run, each scenario resolved and validated by the core as it is generated: an
        unknown path or a value outside a field's validation is an error naming the field (and
        the swept values that produced it). Points are resolved ``chunk`` at a time and each
        once for all its controllers and modes, so runs come chunk by chunk (within a chunk,
        by controller and mode): ``SweepRun.index`` is the run's position in :meth:`runs`."""
        base = self.base()
        self._check_base(base)
        names = [
            (controller_name(c).value, mode_name(m).value)
            for c, m in itertools.product(self.controllers, self.modes)
        ]
        per_name = self.point_count()
        points = self.iter_points()
        first = 0
        while True:
            block = list(itertools.islice(points, chunk))
            if not block:
                return
            cache: dict[str, dict[str, Any]] = {}
            resolved = [self._resolve(base, point, cache) for point in block]
            for j, (c_name, m_name) in enumerate(names):
                for i, (point, scenario) in enumerate(zip(block, resolved, strict=True)):
                    key = run_key(scenario, c_name, m_name)
                    index = j * per_name + first + i
                    yield SweepRun(index, key, point, c_name, m_name, scenario)
            first += len(block)

    def _resolve(
        self, base: dict[str, Any], point: dict[str, Any], cache: dict[str, dict[str, Any]]
    ) -> dict[str, Any]:
        """The resolved scenario of one point (the point's relative values become the field's
        value in place, as the table holds them)."""
        data = base
        for axis in self.axes:
            v = point[axis.column]
            if axis.relative:
                v = point[axis.column] = _scaled(get_path(base, axis.path), v, axis.path)
            bad = _nonfinite(v, axis.path)
            if bad is not None:
                raise _ttwr.TtwrError(
                    f"sweep point {_describe(point)}: invalid scenario field `{bad}`: "
                    "must be finite"
                )
            data = with_path(data, axis.path, v)
        text = _dumps_for(data, point)
        if text not in cache:
            cache[text] = _normalized(text, point)
        return cache[text]

    def _check_base(self, base: dict[str, Any]) -> None:
        """Every axis path exists in the base scenario (before any value is tried)."""
        for i, axis in enumerate(self.axes):
            try:
                first = next(axis.chunks(self.seed, i, size=1))[0]
                if axis.relative:  # the field must be there to scale it
                    first = _scaled(get_path(base, axis.path), first, axis.path)
                _check_field(base, axis.path, first)
            except (_ttwr.TtwrError, TypeError) as e:
                raise _error(f"axis `{axis.path}`: {_first_line(e)}") from e


RESULT_COLUMNS = ("key", "run", "controller", "mode", "survived", "failure", "t_end")
"""The leading columns of a sweep's table (before the swept values and the metrics)."""


def _check_field(base: dict[str, Any], path: str, value: Any) -> None:
    """An error naming ``path`` if the scenario format has no such field (an optional field
    absent from the document is tried with ``value`` on the core)."""
    if has_path(base, path):
        return
    trial = copy.deepcopy(base)
    set_path(trial, path, value)
    try:
        _ttwr.normalize_scenario(_dumps(trial))
    except (_ttwr.TtwrError, TypeError) as e:
        if "unknown field" in str(e):
            raise unknown_field(base, path) from e


def _scaled(base: Any, factor: Any, path: str) -> Any:
    """``base`` × ``factor`` for a relative axis (numbers or lists of numbers)."""
    if isinstance(base, (int, float)) and not isinstance(base, bool):
        return float(base) * float(factor)
    if isinstance(base, list):
        return [float(b) * float(factor) for b in base]
    raise _error(f"relative axis `{path}` needs a numeric field, not {base!r}")


def _dumps_for(data: dict[str, Any], point: Mapping[str, Any]) -> str:
    """A resolved point as JSON for the core (the base was checked whole by
    :meth:`SweepSpec.base`, the swept values by ``_resolve``: no full scan per point)."""
    try:
        return json.dumps(data, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise _ttwr.TtwrError(f"sweep point {_describe(point)}: {e}") from e


def _normalized(text: str, point: Mapping[str, Any]) -> dict[str, Any]:
    try:
        return dict(json.loads(_ttwr.normalize_scenario(text)))
    except _ttwr.TtwrError as e:
        raise _ttwr.TtwrError(f"sweep point {_describe(point)}: {e}") from e


def _is_real(v: Any) -> bool:
    """Whether ``v`` is a finite number (not a bool; an int too large for a float is not)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _root(path: str) -> str:
    """The top-level field of a dotted path (``windows[0][1]`` → ``windows``)."""
    return path.split(".")[0].split("[")[0]


def _first_line(e: BaseException) -> str:
    """An error's message as one line (its first), without a repeated ``sweep:`` prefix."""
    lines = str(e).strip().splitlines() or [type(e).__name__]
    return lines[0].removeprefix("sweep: ")


def _describe(point: Mapping[str, Any]) -> str:
    return "{" + ", ".join(f"{k} = {v!r}" for k, v in point.items()) + "}"


def as_spec(spec: SweepSpec | Mapping[str, Any] | str | os.PathLike[str]) -> SweepSpec:
    """A :class:`SweepSpec` from itself, its tables, TOML text or a TOML path."""
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        return SweepSpec.from_dict(spec)
    if isinstance(spec, (str, os.PathLike)):
        return SweepSpec.from_toml(spec)
    raise TypeError(
        f"a sweep spec is a SweepSpec, a dict or a TOML path, not {type(spec).__name__}"
    )


def axis_columns(spec: SweepSpec) -> Sequence[str]:
    """The table columns of the spec's axes, in order."""
    return [a.column for a in spec.axes]

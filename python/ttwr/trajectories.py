"""Flat outputs (x_r(t), y_r(t)) to track: the paper's path and friends, or your own function."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

from ttwr import _defaults
from ttwr.spline import Spline

_PAPER = _defaults.paper_trajectory()


@dataclass(frozen=True)
class PaperPath:
    """The paper's reference (Sec. VII.B): x = s(R + cos(36t/T))cos(6t/T), y likewise with sin.

    ``R`` is dimensionless (ERRATA 5); the path radius is ``scale_m * (R ± 1)``. Defaults: the
    Rust core's (``r``, ``period_s``, ``scale_m`` of the scenario format).
    """

    R: float = float(_PAPER["r"])
    T: float = float(_PAPER["period_s"])
    scale_m: float = float(_PAPER["scale_m"])

    def spec(self) -> dict[str, Any]:
        """The scenario format's ``[trajectory]`` table."""
        return {"kind": "paper", "r": self.R, "period_s": self.T, "scale_m": self.scale_m}


class _TableSpec:
    """A built-in flat output whose fields are those of its scenario ``[trajectory]`` table."""

    KIND: ClassVar[str]

    def spec(self) -> dict[str, Any]:
        """The scenario format's ``[trajectory]`` table: ``kind`` and every field."""
        return {"kind": self.KIND, **asdict(self)}  # type: ignore[call-overload]


@dataclass(frozen=True)
class Circle(_TableSpec):
    """A circle of ``radius_m`` about (``cx_m``, ``cy_m``) at ``rate_radps`` from ``phase_rad``."""

    KIND: ClassVar[str] = "circle"

    radius_m: float = 0.5
    rate_radps: float = 0.2
    cx_m: float = 0.0
    cy_m: float = 0.0
    phase_rad: float = 0.0


@dataclass(frozen=True)
class Line(_TableSpec):
    """A straight line at constant velocity from (``x0_m``, ``y0_m``)."""

    KIND: ClassVar[str] = "line"

    vx_mps: float = 0.05
    vy_mps: float = 0.0
    x0_m: float = 0.0
    y0_m: float = 0.0


@dataclass(frozen=True)
class Lemniscate(_TableSpec):
    """A figure-eight: x = cx + a sin(ωt), y = cy + (a/2) sin(2ωt); its speed never vanishes."""

    KIND: ClassVar[str] = "lemniscate"

    half_width_m: float = 0.6
    rate_radps: float = 0.15
    cx_m: float = 0.0
    cy_m: float = 0.0


Derivatives = Sequence[float]


class FlatFunction:
    """A flat output from Python callables.

    ``x(t)`` and ``y(t)`` each return the value and its first four time derivatives (five
    numbers): the flatness map needs up to the fourth (ERRATA 2). Usable with
    :func:`ttwr.evaluate`, :func:`ttwr.reference` and ``ttwr.simulate(..., trajectory=...)``;
    scenarios (TOML, ``simulate_many``) take the built-in trajectories.
    """

    def __init__(self, x: Callable[[float], Derivatives], y: Callable[[float], Derivatives]):
        self._x = x
        self._y = y

    def __call__(self, t: float) -> tuple[list[float], list[float]]:
        xs = [float(v) for v in self._x(t)]
        ys = [float(v) for v in self._y(t)]
        if len(xs) != 5 or len(ys) != 5:
            raise ValueError(
                "FlatFunction: x(t) and y(t) must each return 5 numbers (value and 4 derivatives)"
            )
        return xs, ys


Trajectory = PaperPath | Circle | Line | Lemniscate | Spline


def trajectory_from_spec(table: dict[str, Any]) -> Trajectory:
    """The built-in trajectory of a scenario's ``[trajectory]`` table (the inverse of
    ``spec()``); an unknown ``kind`` or key is a ``TtwrError`` naming it."""
    from ttwr._ttwr import TtwrError

    fields = dict(table)
    kind = fields.pop("kind", None)
    try:
        if kind == "paper":
            return PaperPath(R=fields.pop("r"), T=fields.pop("period_s"), **fields)
        if kind == "circle":
            return Circle(**fields)
        if kind == "line":
            return Line(**fields)
        if kind == "lemniscate":
            return Lemniscate(**fields)
        if kind == "spline":
            return Spline.from_spec(table)
    except (KeyError, TypeError) as e:
        raise TtwrError(f"trajectory table of kind {kind!r}: {e}") from e
    raise TtwrError(
        f"unknown trajectory kind {kind!r}: expected one of paper, circle, line, lemniscate, spline"
    )

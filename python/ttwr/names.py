"""The controller and mode names of a run, as types: one vocabulary with the Rust side.

The Rust side owns the list (``ttwr._ttwr.defaults()["controllers"]``/``["modes"]``); the
enums below restate it only so that type checkers see the names, and a test holds them equal.
"""

from __future__ import annotations

from enum import Enum
from typing import Literal, TypeVar

__all__ = [
    "Controller",
    "ControllerName",
    "Mode",
    "ModeName",
    "controller_name",
    "mode_name",
]

ControllerName = Literal["fldc", "rafldc", "rafldc-sat", "robust"]
"""A controller's name as a string literal (what ``ttwr-sim --controller`` takes)."""

ModeName = Literal["continuous", "sampled"]
"""A control mode's name as a string literal."""


class Controller(str, Enum):
    """The dynamic controller of a run (a ``str``: ``Controller.FLDC == "fldc"``)."""

    FLDC = "fldc"
    """FLDC (52): computed torque on the nominal model."""
    RAFLDC = "rafldc"
    """RAFLDC (57)–(58) as printed, with sgn(ε)."""
    RAFLDC_SAT = "rafldc-sat"
    """RAFLDC with the boundary layer sat(ε/φ)."""
    ROBUST = "robust"
    """The disturbance observer, yaw-priority allocation and recovery supervisor (not in the
    paper)."""

    def __str__(self) -> str:
        return str(self.value)


class Mode(str, Enum):
    """How the controller is connected to the plant (a ``str``)."""

    CONTINUOUS = "continuous"
    """Evaluated at every RK4 stage."""
    SAMPLED = "sampled"
    """Zero-order hold at the scenario's sample period."""

    def __str__(self) -> str:
        return str(self.value)


_E = TypeVar("_E", Controller, Mode)


def _accepted(kind: type[Enum]) -> str:
    """``a, b or c``: the wording of the Rust side's errors (``ttwr_sim::SimError``)."""
    names = [str(m.value) for m in kind]
    return f"{', '.join(names[:-1])} or {names[-1]}" if len(names) > 1 else names[0]


def controller_name(value: Controller | str, field: str = "controller") -> Controller:
    """``value`` as a :class:`Controller`; anything else is a ``TtwrError`` naming ``field``,
    the value and the accepted names."""
    return _member(Controller, value, field)


def mode_name(value: Mode | str, field: str = "mode") -> Mode:
    """``value`` as a :class:`Mode`; anything else is a ``TtwrError`` naming ``field``, the
    value and the accepted names."""
    return _member(Mode, value, field)


def _member(kind: type[_E], value: object, field: str) -> _E:
    from ttwr._ttwr import TtwrError

    if isinstance(value, kind):
        return value
    if isinstance(value, str):
        for m in kind:
            if m.value == value:
                return m
    shown = value if isinstance(value, str) else repr(value)
    raise TtwrError(f"unknown {field} `{shown}`: expected {_accepted(kind)}")

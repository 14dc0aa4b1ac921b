"""The built-in values of the Rust side (Table I, Table II, q(0) of (69), the paper's path),
read once from the extension so that Python restates none of them."""

from __future__ import annotations

import json
from functools import cache
from typing import Any

from ttwr import _ttwr


@cache
def rust_defaults() -> dict[str, Any]:
    """``_ttwr.defaults()`` parsed: ``vehicle_params``, ``scenario``, ``controllers``,
    ``modes``, ``window_metrics``, ``default_controller``. Callers must not mutate it (it is
    shared)."""
    parsed: dict[str, Any] = json.loads(_ttwr.defaults())
    return parsed


def vehicle_params() -> dict[str, float]:
    """``VehicleParams::paper()`` (Table I) by field name."""
    return {k: float(v) for k, v in rust_defaults()["vehicle_params"].items()}


def controller_settings() -> dict[str, Any]:
    """The ``[controller]`` table of the ``paper-ideal`` scenario (Table II and the limits)."""
    return dict(rust_defaults()["scenario"]["controller"])


def paper_trajectory() -> dict[str, Any]:
    """The ``[trajectory]`` table of the ``paper-ideal`` scenario (the paper's path)."""
    return dict(rust_defaults()["scenario"]["trajectory"])


def window_metrics() -> tuple[str, ...]:
    """The metrics of each window of ``summary.json`` (``WindowMetrics::FIELDS``), in order."""
    return tuple(str(m) for m in rust_defaults()["window_metrics"])


def default_controller() -> str:
    """The name of the controller of a run that names none (``ControllerChoice::DEFAULT``)."""
    return str(rust_defaults()["default_controller"])

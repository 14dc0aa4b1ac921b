"""The core's state estimator from Python (docs/estimator.md): camera poses fused at their
exposure time, the applied torque as its input, the estimate (q̂, ν̂, δ̂, d̂0) at any later time.
It is what the simulator's sensor models run, for loops closed in Python (the rendered camera
loop of :mod:`ttwr.vision`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ttwr import _ttwr
from ttwr.scenario import Scenario, ScenarioLike

__all__ = ["Estimate", "StateEstimator"]


@dataclass(frozen=True)
class Estimate:
    """The estimate at one instant: ``q`` = (x, y, θ1, θ0) (angles counting turns), ``u`` =
    J(ψ̂)·ν̂ for a controller that measures u, ``nu`` = (v0, ω0), ``disturbance_nm`` = δ̂ (right,
    left) [N·m], the hitch offset ``hitch_offset_m`` and the one a controller should use
    (``hitch_offset_in_use_m``: the model's until d̂0 is known to 1 mm), ``std`` the standard
    deviation of every state, ``status`` ``"tracking"`` or ``"blind"``."""

    t_s: float
    q: NDArray[np.float64]
    u: NDArray[np.float64]
    nu: NDArray[np.float64]
    disturbance_nm: NDArray[np.float64]
    hitch_offset_m: float
    hitch_offset_in_use_m: float
    std: NDArray[np.float64]
    status: str


class StateEstimator:
    """The state estimator of a scenario: its ``[sensors]`` table (the default camera without
    one) and the controller's nominal model."""

    def __init__(self, scenario: ScenarioLike = "paper-ideal"):
        self._inner = _ttwr.StateEstimator(Scenario.resolve(scenario).to_json())

    def fuse_camera(self, capture_s: float, q: Sequence[float] | NDArray[np.float64]) -> str:
        """Fuses a camera pose (x, y, θ1, θ0) exposed at ``capture_s``; returns
        ``"initialized"``, ``"fused"``, ``"gated"`` or ``"too_old"``."""
        return self._inner.fuse_camera(float(capture_s), [float(v) for v in q])

    def apply_torque(self, t_s: float, tau: Sequence[float] | NDArray[np.float64]) -> None:
        """Records the torque (right, left) [N·m] applied from ``t_s`` on."""
        self._inner.apply_torque(float(t_s), [float(v) for v in tau])

    def read_encoders(self, t_s: float, counts: Sequence[int]) -> None:
        """Records wheel-encoder counts (right, left) read at ``t_s``."""
        self._inner.read_encoders(float(t_s), [int(c) for c in counts])

    def estimate(self, t_s: float) -> Estimate | None:
        """The estimate at ``t_s`` (not before the last one asked for), None before the first
        pose."""
        d = self._inner.estimate(float(t_s))
        if d is None:
            return None
        arr = {
            k: np.asarray(d[k], dtype=np.float64) for k in ("q", "u", "nu", "disturbance_nm", "std")
        }
        return Estimate(
            t_s=float(d["t_s"]),
            hitch_offset_m=float(d["hitch_offset_m"]),
            hitch_offset_in_use_m=float(d["hitch_offset_in_use_m"]),
            status=str(d["status"]),
            **arr,
        )

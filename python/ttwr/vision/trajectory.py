"""Kinematically consistent test trajectories of the tractor–trailer (d0 = 0 kinematics).

Used to make synthetic videos with known ground truth: ``ẋ = u1·cos θ1``, ``ẏ = u1·sin θ1``,
``θ̇1 = u1·tan(θ0 − θ1)/d1`` (on-axle hitch, u1 = speed of P1 along e(θ1)) and ``θ̇0 = u2``.
"""

from __future__ import annotations

import json
import math

import numpy as np

from .errors import ConfigError

__all__ = ["slalom_trajectory"]


def slalom_trajectory(
    n: int,
    dt_s: float = 1.0 / 30.0,
    speed_mps: float = 0.15,
    turn_rate_radps: float = 0.8,
    turn_period_s: float = 6.0,
    d1_m: float = 0.17,
    q0: tuple[float, float, float, float] = (-0.45, -0.15, 0.3, 0.3),
    substeps: int = 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_s (n,), q (n, 4), u (n, 2))`` of a forward slalom: ``u2 = ω·sin(2πt/T)``.

    Integrated by the core's one RK4 at ``dt_s/substeps`` (``kinematic_rollout``); headings are
    wrapped to [-π, π).
    """
    if n < 1 or dt_s <= 0 or d1_m <= 0:
        raise ConfigError("need n >= 1, dt_s > 0, d1_m > 0")

    def u_of(t: float) -> tuple[float, float]:
        return speed_mps, turn_rate_radps * math.sin(2 * math.pi * t / turn_period_s)

    from ttwr import _ttwr
    from ttwr.params import VehicleParams

    h = dt_s / substeps
    params = json.dumps(VehicleParams(d0_m=0.0, d1_m=d1_m).to_dict())
    fine = _ttwr.kinematic_rollout(list(q0), u_of, h, (n - 1) * substeps, params)
    qs = fine[::substeps]
    ts = [k * dt_s for k in range(n)]
    us = [u_of(t) for t in ts]
    qa = np.array(qs, dtype=np.float64)
    qa[:, 2:] = (qa[:, 2:] + math.pi) % (2 * math.pi) - math.pi
    return np.array(ts), qa, np.array(us)

"""Kinematically consistent test trajectories of the tractor–trailer (d0 = 0 kinematics).

Used to make synthetic videos with known ground truth: ``ẋ = u1·cos θ1``, ``ẏ = u1·sin θ1``,
``θ̇1 = u1·tan(θ0 − θ1)/d1`` (on-axle hitch, u1 = speed of P1 along e(θ1)) and ``θ̇0 = u2``.
"""

from __future__ import annotations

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

    Integrated with RK4 at ``dt_s/substeps``; headings are wrapped to [-π, π).
    """
    if n < 1 or dt_s <= 0 or d1_m <= 0:
        raise ConfigError("need n >= 1, dt_s > 0, d1_m > 0")

    def u_of(t: float) -> tuple[float, float]:
        return speed_mps, turn_rate_radps * math.sin(2 * math.pi * t / turn_period_s)

    def f(t: float, q: np.ndarray) -> np.ndarray:
        u1, u2 = u_of(t)
        return np.array(
            [u1 * math.cos(q[2]), u1 * math.sin(q[2]), u1 * math.tan(q[3] - q[2]) / d1_m, u2]
        )

    h = dt_s / substeps
    q = np.array(q0, dtype=np.float64)
    ts, qs, us = [], [], []
    t = 0.0
    for k in range(n):
        ts.append(k * dt_s)
        qs.append(q.copy())
        us.append(u_of(k * dt_s))
        for _ in range(substeps):
            k1 = f(t, q)
            k2 = f(t + h / 2, q + h / 2 * k1)
            k3 = f(t + h / 2, q + h / 2 * k2)
            k4 = f(t + h, q + h * k3)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
    qa = np.array(qs)
    qa[:, 2:] = (qa[:, 2:] + math.pi) % (2 * math.pi) - math.pi
    return np.array(ts), qa, np.array(us)

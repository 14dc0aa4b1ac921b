"""The predictions through the core's one RK4, as the vision package uses them: the plant under a
held torque (``hold_rollout``, the latency predictor) and the kinematic model under a velocity
law (``kinematic_rollout``, the synthetic slalom)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import ttwr
from ttwr import _ttwr

PAPER = json.dumps(ttwr.VehicleParams().to_dict())


def test_a_zero_hold_returns_the_state_and_a_hold_moves_it_as_a_finer_hold_does() -> None:
    q, u, tau = [0.1, -0.2, 0.3, 0.5], [0.12, 0.2], [0.03, -0.01]
    q0, u0 = _ttwr.hold_rollout(q, u, tau, 0.0, PAPER)
    assert np.allclose(q0, q, atol=0, rtol=0) and np.allclose(u0, u, atol=1e-15)
    coarse = np.concatenate(_ttwr.hold_rollout(q, u, tau, 0.1, PAPER, 0.005))
    fine = np.concatenate(_ttwr.hold_rollout(q, u, tau, 0.1, PAPER, 0.0005))
    assert 0 < np.abs(coarse - fine).max() < 1e-9
    assert np.abs(coarse - np.concatenate([q, u])).max() > 1e-3


def test_a_hold_names_what_it_refuses() -> None:
    with pytest.raises(ttwr.TtwrError, match="duration_s"):
        _ttwr.hold_rollout([0, 0, 0, 0], [0.1, 0], [0, 0], -1.0, PAPER)
    with pytest.raises(ttwr.TtwrError, match="vehicle parameters field `d9_m`: unknown field"):
        _ttwr.hold_rollout([0, 0, 0, 0], [0.1, 0], [0, 0], 0.1, '{"d9_m": 1}')


def test_the_kinematic_rollout_keeps_the_steady_circle() -> None:
    u1, u2, d1 = 0.15, 0.4, ttwr.VehicleParams().d1_m
    psi = math.atan(u2 * d1 / u1)
    q = _ttwr.kinematic_rollout([0.0, 0.0, 0.2, 0.2 + psi], lambda t: (u1, u2), 0.01, 300, PAPER)
    assert q.shape == (301, 4)
    t = np.arange(301) * 0.01
    assert np.abs(q[:, 3] - q[:, 2] - psi).max() < 1e-9
    assert np.abs(q[:, 2] - 0.2 - u2 * t).max() < 1e-9


def test_the_kinematic_rollout_raises_the_velocity_laws_own_exception() -> None:
    def law(t: float) -> tuple[float, float]:
        if t > 0.05:
            raise ZeroDivisionError("from the law")
        return (0.1, 0.0)

    with pytest.raises(ZeroDivisionError, match="from the law"):
        _ttwr.kinematic_rollout([0, 0, 0, 0], law, 0.01, 20, PAPER)
    with pytest.raises(ttwr.TtwrError, match="h_s"):
        _ttwr.kinematic_rollout([0, 0, 0, 0], law, 0.0, 20, PAPER)

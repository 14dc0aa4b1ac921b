"""Velocity filter on a known trajectory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr.vision import ConfigError, VelocityFilter, slalom_trajectory


def test_tracks_slalom_velocities_from_noisy_poses():
    t, q, u = slalom_trajectory(240)
    rng = np.random.default_rng(0)
    f = VelocityFilter()
    err = []
    for k in range(len(t)):
        z = q[k] + rng.normal(0.0, [1e-4, 1e-4, 1e-3, 1e-3])  # 2-3x the estimator's noise
        est = f.update(t[k], z)
        if k > 30:
            err.append(est.u - u[k])
    rms = np.sqrt(np.mean(np.square(err), axis=0))
    assert rms[0] < 0.01  # m/s, speed 0.15 m/s
    assert rms[1] < 0.08  # rad/s, turn rate up to 0.8 rad/s


def test_angle_wrap_is_continuous():
    f = VelocityFilter()
    for k in range(40):
        th = (3.0 + 0.5 * k / 30 + math.pi) % (2 * math.pi) - math.pi
        est = f.update(k / 30, np.array([0.0, 0.0, th, th]))
    assert est.u2_radps == pytest.approx(0.5, abs=0.02)


def test_dropped_frames_and_restart():
    f = VelocityFilter()
    assert not f.update(0.0, None).valid
    assert not f.update(0.1, np.zeros(4)).valid
    est = f.update(0.2, np.array([0.01, 0.0, 0.0, 0.0]))
    assert est.valid and est.u1_mps > 0
    assert f.update(0.3, None).valid  # prediction only
    assert not f.update(5.0, np.zeros(4)).valid  # long gap: restart


def test_invalid_inputs():
    f = VelocityFilter()
    f.update(1.0, np.zeros(4))
    with pytest.raises(ConfigError, match="backwards"):
        f.update(0.5, np.zeros(4))
    with pytest.raises(ConfigError):
        f.update(2.0, np.array([np.nan, 0, 0, 0]))

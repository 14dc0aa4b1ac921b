"""Velocity estimates ``u = (u1, u2)`` from the camera pose sequence.

A causal constant-velocity Kalman filter per coordinate (x, y, unwrapped θ1, unwrapped θ0),
tolerant to irregular frame times and to dropped frames (predict only). Then
``u1 = ṗ1 · e(θ1)`` (speed of P1 along the trailer heading) and ``u2 = θ̇0``. A Kalman filter
rather than finite differences because differentiating millimetre-level position noise at
30 Hz gives centimetre-per-second velocity noise, which the controller would feed back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

__all__ = ["VelocityEstimate", "VelocityFilter", "VelocityFilterConfig"]


@dataclass(frozen=True)
class VelocityFilterConfig:
    """Noise model of the constant-velocity filter.

    ``accel_std_*`` is the white-acceleration process noise (how fast velocity may change);
    ``meas_std_*`` the pose measurement noise (defaults: about twice what the estimator shows
    on noisy synthetic frames, see docs/vision.md). ``max_gap_s``: after a longer gap without a
    valid pose the filter restarts rather than extrapolating.
    """

    accel_std_mps2: float = 1.0
    ang_accel_std_radps2: float = 4.0
    meas_std_m: float = 0.0001
    meas_std_rad: float = 0.0015
    max_gap_s: float = 0.5

    def __post_init__(self) -> None:
        vals = (
            self.accel_std_mps2,
            self.ang_accel_std_radps2,
            self.meas_std_m,
            self.meas_std_rad,
            self.max_gap_s,
        )
        if not all(math.isfinite(v) and v > 0 for v in vals):
            raise ConfigError("VelocityFilterConfig values must be positive and finite")


@dataclass(frozen=True)
class VelocityEstimate:
    """Filtered state and velocities at ``t_s``; ``valid`` is False until two poses were seen."""

    t_s: float
    q: np.ndarray
    q_dot: np.ndarray
    u1_mps: float
    u2_radps: float
    valid: bool

    @property
    def u(self) -> np.ndarray:
        """``np.array([u1, u2])``."""
        return np.array([self.u1_mps, self.u2_radps])


class VelocityFilter:
    """Constant-velocity Kalman filter on ``(x, y, θ1, θ0)``; call :meth:`update` per frame."""

    def __init__(self, config: VelocityFilterConfig | None = None) -> None:
        self.config = config or VelocityFilterConfig()
        c = self.config
        self._qa = np.array([c.accel_std_mps2] * 2 + [c.ang_accel_std_radps2] * 2) ** 2
        self._r = np.array([c.meas_std_m] * 2 + [c.meas_std_rad] * 2) ** 2
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self._t: float | None = None
        self._x = np.zeros((4, 2))  # per coordinate: [position, velocity]
        self._p = np.zeros((4, 2, 2))
        self._n = 0

    def _predict(self, dt: float) -> None:
        f = np.array([[1.0, dt], [0.0, 1.0]])
        g = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        self._x = self._x @ f.T
        self._p = f @ self._p @ f.T + self._qa[:, None, None] * g

    def update(self, t_s: float, q: np.ndarray | None) -> VelocityEstimate:
        """Fold in the pose measured at ``t_s`` (None when the frame gave no pose)."""
        if not math.isfinite(t_s):
            raise ConfigError("t_s must be finite")
        if self._t is not None and t_s < self._t:
            raise ConfigError(f"time went backwards: {t_s} < {self._t}")
        if q is not None:
            q = np.asarray(q, dtype=np.float64).ravel()
            if q.shape != (4,) or not np.isfinite(q).all():
                raise ConfigError(f"q must be 4 finite numbers, got {q!r}")
        if self._t is not None and t_s - self._t > self.config.max_gap_s and q is not None:
            self.reset()
        if self._t is None:
            if q is None:
                return VelocityEstimate(t_s, np.full(4, np.nan), np.zeros(4), 0.0, 0.0, False)
            self._t, self._n = t_s, 1
            self._x[:, 0] = q
            self._x[:, 1] = 0.0
            # Velocity unknown at start: a wide prior (1 m/s, ~3 rad/s) so that the second
            # frame sets it instead of a bias towards standing still.
            self._p = np.zeros((4, 2, 2))
            self._p[:, 0, 0] = self._r
            self._p[:, 1, 1] = [1.0, 1.0, 10.0, 10.0]
            return self._estimate(False)
        self._predict(t_s - self._t)
        self._t = t_s
        if q is not None:
            z = q.copy()
            # Unwrap the angles against the prediction so ±π crossings are continuous.
            z[2:] = self._x[2:, 0] + (z[2:] - self._x[2:, 0] + math.pi) % (2 * math.pi) - math.pi
            innov = z - self._x[:, 0]
            s = self._p[:, 0, 0] + self._r
            k = self._p[:, :, 0] / s[:, None]
            self._x += k * innov[:, None]
            self._p -= k[:, :, None] * self._p[:, 0, None, :]
            self._n += 1
        return self._estimate(self._n >= 2)

    def _estimate(self, valid: bool) -> VelocityEstimate:
        pos, vel = self._x[:, 0].copy(), self._x[:, 1].copy()
        th1 = pos[2]
        u1 = float(vel[0] * math.cos(th1) + vel[1] * math.sin(th1))
        t = math.nan if self._t is None else float(self._t)
        return VelocityEstimate(t, pos, vel, u1, float(vel[3]), valid)

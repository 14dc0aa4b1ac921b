"""Latency compensation of a vision loop: the measurement predicted forward through the
controller's nominal model (Smith-predictor style)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ttwr.trajectories import Trajectory, trajectory_from_spec

from ..geometry import wrap_angle
from .config import LoopConfig
from .plant import FloatArray, VisionPlant

__all__ = ["LatencyPredictor"]


class LatencyPredictor:
    """Smith-predictor-style latency compensation: the measurement ``(q̂, û)`` of the frame at
    ``t_k`` is integrated forward to the control instant ``t_k + L`` through the controller's
    nominal reduced model (27), ``q̇ = S(q)·u``, ``M̄1·u̇ + M̄2·u + C̄ = B̄·(τ − D̂)`` (RK4, steps of
    at most 5 ms), with the torques actually applied over that interval (recorded by
    :meth:`applied`).

    ``D̂`` is a torque-level disturbance estimate: each new measurement is compared with the
    prediction of it from the previous one (over the frame period, with the torques applied in
    between), and the velocity residual ``Δu`` is read as a torque,
    ``D̂ += g·(−B̄⁻¹M̄1·Δu/Δt)``, ``g = predict_disturbance_gain``, ``|D̂_i|`` ≤ 1 N·m. With the
    exact model, no disturbance and a true delayed state the prediction is exact. Needs
    ``ttwr.evaluate`` (the compiled bindings); where it refuses a state (outside the kinematic
    law's domain) the measurement is passed on unchanged.
    """

    MAX_STEP_S = 0.005
    MAX_DISTURBANCE_NM = 1.0

    def __init__(self, stepper: VisionPlant, cfg: LoopConfig):
        import ttwr

        self._ttwr = ttwr
        self.gain = float(cfg.predict_disturbance_gain)
        # The controller's nominal model and trajectory, when the plant has a scenario
        # (``ttwr.Stepper``); otherwise ``ttwr.evaluate``'s defaults.
        sc: ttwr.Scenario | None = getattr(stepper, "scenario", None)
        self._params: ttwr.VehicleParams | None = None
        self._trajectory: Trajectory | None = None
        if sc is not None:
            self._params = ttwr.VehicleParams.from_dict(sc["controller"]["params"])
            self._trajectory = trajectory_from_spec(sc["trajectory"])
        #: Applied torque segments (start time, τ), the first from t = −∞.
        self._segments: list[tuple[float, FloatArray]] = [(-math.inf, np.zeros(2))]
        self.d_hat = np.zeros(2)
        self._last: tuple[float, FloatArray, FloatArray] | None = None

    def applied(self, t_s: float, tau: Any) -> None:
        """Record that ``tau`` is applied from ``t_s`` on (the controller's latched torque)."""
        self._segments.append((float(t_s), np.asarray(tau, dtype=np.float64).ravel()[:2]))
        if len(self._segments) > 8:
            del self._segments[:-8]

    def _model(
        self, t: float, q: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        r = self._ttwr.evaluate(
            t,
            q.tolist(),
            u.tolist(),
            params=self._params,
            trajectory=self._trajectory,
        )
        return (r.s, r.m1bar, r.m2bar, r.cbar, r.bbar)

    def _rhs(
        self, t: float, q: FloatArray, u: FloatArray, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        s, m1, m2, c, b = self._model(t, q, u)
        u_dot = np.linalg.solve(m1, b @ (tau - self.d_hat) - m2 @ u - c)
        return s @ u, np.asarray(u_dot, dtype=np.float64)

    def _propagate(
        self, t0: float, t1: float, q: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Integrate from ``t0`` to ``t1`` with the recorded torques."""
        q, u = q.copy(), u.copy()
        starts = [ts for ts, _ in self._segments]
        cuts = sorted({t0, t1, *(ts for ts in starts if t0 < ts < t1)})
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            tau = next(tt for ts, tt in reversed(self._segments) if ts <= a + 1e-12)
            n = max(1, math.ceil((b - a) / self.MAX_STEP_S - 1e-9))
            h = (b - a) / n
            for _ in range(n):
                k1 = self._rhs(t0, q, u, tau)
                k2 = self._rhs(t0, q + h / 2 * k1[0], u + h / 2 * k1[1], tau)
                k3 = self._rhs(t0, q + h / 2 * k2[0], u + h / 2 * k2[1], tau)
                k4 = self._rhs(t0, q + h * k3[0], u + h * k3[1], tau)
                q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                u = u + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        return q, u

    def predict(
        self, t_s: float, q_meas: Any, u_meas: Any, latency_s: float
    ) -> tuple[FloatArray, FloatArray]:
        """The state at ``t_s + latency_s`` predicted from the measurement of ``t_s``."""
        q = np.asarray(q_meas, dtype=np.float64).ravel()[:4]
        u = np.asarray(u_meas, dtype=np.float64).ravel()[:2]
        try:
            if self.gain > 0 and self._last is not None:
                t_prev, q_prev, u_prev = self._last
                if t_s > t_prev:
                    _, u_pred = self._propagate(t_prev, t_s, q_prev, u_prev)
                    _, m1, _, _, b = self._model(t_s, q, u)
                    dd = -np.linalg.solve(b, m1 @ (u - u_pred)) / (t_s - t_prev)
                    lim = self.MAX_DISTURBANCE_NM
                    self.d_hat = np.clip(self.d_hat + self.gain * dd, -lim, lim)
            self._last = (t_s, q, u)
            if latency_s <= 0:
                return q, u
            qp, up = self._propagate(t_s, t_s + latency_s, q, u)
        except (self._ttwr.TtwrError, np.linalg.LinAlgError):
            self._last = (t_s, q, u)
            return q, u
        if not (np.isfinite(qp).all() and np.isfinite(up).all()):
            return q, u
        qp[2:] = wrap_angle(qp[2:])
        return qp, up

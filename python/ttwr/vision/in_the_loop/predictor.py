"""Latency compensation of a vision loop: the measurement predicted forward through the
controller's nominal model (Smith-predictor style)."""

from __future__ import annotations

import json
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
    nominal reduced model (27), ``q̇ = S(q)·u``, ``M̄1·u̇ + M̄2·u + C̄ = B̄·(τ − D̂)``, with the
    torques actually applied over that interval (recorded by :meth:`applied`): the core's one
    RK4 (``ttwr._ttwr.hold_rollout``, steps of at most 5 ms) over each interval of constant
    torque.

    ``D̂`` is a torque-level disturbance estimate: each new measurement is compared with the
    prediction of it from the previous one (over the frame period, with the torques applied in
    between), and the velocity residual ``Δu`` is read as a torque,
    ``D̂ += g·(−B̄⁻¹M̄1·Δu/Δt)``, ``g = predict_disturbance_gain``, ``|D̂_i|`` ≤ 1 N·m. With the
    exact model, no disturbance and a true delayed state the prediction is exact to the RK4's
    order. Where the core refuses a state (outside the kinematic
    law's domain) the measurement is passed on unchanged.
    """

    MAX_STEP_S = 0.005
    MAX_DISTURBANCE_NM = 1.0

    def __init__(self, stepper: VisionPlant, cfg: LoopConfig):
        import ttwr
        from ttwr import _ttwr

        self._ttwr = ttwr
        self._native = _ttwr
        self.gain = float(cfg.predict_disturbance_gain)
        # The controller's nominal model and trajectory, when the plant has a scenario
        # (``ttwr.Stepper``); otherwise ``ttwr.evaluate``'s defaults.
        sc: ttwr.Scenario | None = getattr(stepper, "scenario", None)
        self._params: ttwr.VehicleParams | None = None
        self._trajectory: Trajectory | None = None
        if sc is not None:
            self._params = ttwr.VehicleParams.from_dict(sc["controller"]["params"])
            self._trajectory = trajectory_from_spec(sc["trajectory"])
        self._params_json = json.dumps((self._params or ttwr.VehicleParams()).to_dict())
        #: Applied torque segments (start time, τ), the first from t = −∞.
        self._segments: list[tuple[float, FloatArray]] = [(-math.inf, np.zeros(2))]
        self.d_hat = np.zeros(2)
        self._last: tuple[float, FloatArray, FloatArray] | None = None

    def applied(self, t_s: float, tau: Any) -> None:
        """Record that ``tau`` is applied from ``t_s`` on (the controller's latched torque)."""
        self._segments.append((float(t_s), np.asarray(tau, dtype=np.float64).ravel()[:2]))
        if len(self._segments) > 8:
            del self._segments[:-8]

    def _inertia(self, t: float, q: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(M̄1, B̄) of the nominal model at (q, u): how a velocity residual reads as a torque."""
        r = self._ttwr.evaluate(
            t,
            q.tolist(),
            u.tolist(),
            params=self._params,
            trajectory=self._trajectory,
        )
        return r.m1bar, r.bbar

    def _propagate(
        self, t0: float, t1: float, q: FloatArray, u: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Integrate from ``t0`` to ``t1`` with the recorded torques."""
        q, u = q.copy(), u.copy()
        starts = [ts for ts, _ in self._segments]
        cuts = sorted({t0, t1, *(ts for ts in starts if t0 < ts < t1)})
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            tau = next(tt for ts, tt in reversed(self._segments) if ts <= a + 1e-12)
            q_end, u_end = self._native.hold_rollout(
                q.tolist(),
                u.tolist(),
                (tau - self.d_hat).tolist(),
                b - a,
                self._params_json,
                self.MAX_STEP_S,
            )
            q, u = np.asarray(q_end), np.asarray(u_end)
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
                    m1, b = self._inertia(t_s, q, u)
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

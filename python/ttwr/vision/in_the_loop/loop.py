"""Vision in the loop: the controller acts on camera estimates instead of the true state.

Per camera period ``T`` (default 33 ms) with latency ``L``:

1. render a frame from the plant's true state at time ``t_k``, estimate pose and velocity;
2. ``advance(L)`` with the previously latched torque (the image is being processed);
3. ``control(q̂(t_k), û(t_k))`` — the controller sees a state that is ``L`` old;
4. ``advance(T − L)``.

The same loop with ``control(st.q, st.u)`` at step 3 is the perfect-state-feedback baseline.
``L`` may be a whole period (``L = T``: the measurement of frame ``k`` is used at frame
``k + 1``). With ``LoopConfig(predict_latency=True)`` (off by default) the measurement is
predicted forward by ``L`` before step 3, Smith-predictor style (:class:`LatencyPredictor`).
A frame without an OK pose does not update the torque (zero-order hold continues), which is
what a real system without a measurement would do. Tracking errors use the *true* state.

The plant is a :class:`~.plant.VisionPlant` (``ttwr.Stepper`` is one). The reference of the
metrics is a ``reference_fn(t) -> q_ref`` if given, else the plant's ``reference(t)``.

The default controller is ``fldc``: with the paper's gains, ``rafldc``/``rafldc-sat`` *sampled*
at 33 ms diverge within ~0.1 s even with perfect state feedback (ERRATA), while FLDC sampled at
33 ms tracks the paper's path (docs/vision.md).
The package's default elsewhere, ``robust``, is not the default here: it needs the velocity of
the control instant, which poses differentiated from the camera do not give (it loses the path
within 2 s); choose it with ``encoders=True`` or ``state_estimator=True``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, cast

import numpy as np

from ..camera import Camera
from ..errors import ConfigError
from ..geometry import VehicleGeometry
from ..velocity import VelocityFilter
from .config import LoopConfig
from .pipeline import camera_pipeline
from .plant import ControlOutputLike, FloatArray, ReferenceFn, VisionPlant
from .predictor import LatencyPredictor
from .trace import LoopTrace, period_steps

if TYPE_CHECKING:
    from .live import LoopLive
    from .live_options import LiveOptions

__all__ = ["odometry_step", "run_loop"]


def run_loop(
    make_stepper: Callable[[], VisionPlant],
    cfg: LoopConfig,
    mode: str = "vision",
    camera: Camera | None = None,
    reference_fn: ReferenceFn | None = None,
    live: bool | str | LiveOptions | LoopLive | None = None,
) -> LoopTrace:
    """Run one closed loop; ``mode`` is ``"vision"``, ``"perfect"`` (state feedback at the
    control instant) or ``"delayed"`` (the true state of the frame instant, i.e. perfect
    measurements with the vision run's latency: separates the latency from the camera).

    ``LoopTrace.q_ref`` is ``reference_fn`` (default: the plant's ``reference``) at each control
    instant. Stops early on a controller failure (``failure`` of the ``control()`` output) or a
    plant failure (``plant.failure``); ``LoopTrace.failure`` says which. With
    ``cfg.state_estimator`` the loop is :func:`~.estimated.run_loop_estimated`'s.

    ``live`` serves the run to Foxglove while it runs (docs/vision.md, "The camera loop live";
    needs the ``live`` extra): ``True`` on 127.0.0.1:8765 in real time, an address
    ``"HOST:PORT"``, :class:`~.live_options.LiveOptions` (pacing, waiting for a viewer) or an
    open :class:`~.live.LoopLive` (left open). The trace is the same with or without it.
    """
    if mode not in ("vision", "perfect", "delayed"):
        raise ConfigError(f"mode must be 'vision', 'perfect' or 'delayed', got {mode!r}")
    if cfg.state_estimator:
        from .estimated import EstimatingPlant, run_loop_estimated

        factory = cast(Callable[[], EstimatingPlant], make_stepper)
        return run_loop_estimated(
            factory, cfg, mode, camera=camera, reference_fn=reference_fn, live=live
        )
    from .live import serving

    with serving(live) as server:
        return _run_loop(make_stepper, cfg, mode, camera, reference_fn, server)


def _run_loop(
    make_stepper: Callable[[], VisionPlant],
    cfg: LoopConfig,
    mode: str,
    camera: Camera | None,
    reference_fn: ReferenceFn | None,
    live: LoopLive | None,
) -> LoopTrace:
    st = make_stepper()
    dt = float(st.dt_s)
    ref_fn = st.reference if reference_fn is None else reference_fn
    period = period_steps(cfg.period_s, dt, "period_s")
    latency = period_steps(cfg.latency_s, dt, "latency_s")
    geom = VehicleGeometry.from_params(st.params)
    trace = LoopTrace(mode)
    if mode == "vision":
        renderer, estimator = camera_pipeline(cfg, camera, geom)
        vfilter = VelocityFilter(cfg.velocity)
    predictor = LatencyPredictor(st, cfg) if cfg.predict_latency and mode != "perfect" else None
    tau_latched = np.zeros(2)
    if live is not None:
        live.begin(geom)
    for k in range(cfg.frames):
        t_frame = float(st.t)
        q_true = np.array(st.q, dtype=np.float64)
        trace.record_frame(t_frame, q_true, np.array(st.u, dtype=np.float64))
        q_meas: FloatArray | None = None
        u_meas: FloatArray | None = None
        if mode == "delayed":
            q_meas, u_meas = q_true.copy(), trace.frame_u_true[-1].copy()
        image = None
        if mode == "vision":
            image = renderer.render(q_true)
            res = estimator.estimate(image, t_frame)
            q_meas = res.pose.as_array() if res.ok and res.pose is not None else None
            vel = vfilter.update(t_frame, q_meas)
            u_meas = vel.u if vel.valid else np.zeros(2)
            trace.frame_q_est.append(q_meas)
            trace.frame_u_est.append(u_meas if q_meas is not None else None)
        if live is not None:
            measured = (trace.frame_q_est[-1], trace.frame_u_est[-1]) if mode == "vision" else None
            live.frame(k, t_frame, q_true, trace.frame_u_true[-1], measured, image)
        if cfg.encoders and mode != "perfect":
            q_meas, u_meas = _odometry_over_latency(st, q_meas, latency, geom.d1_m)
            if st.failure:
                break
        else:
            if predictor is not None and q_meas is not None and u_meas is not None:
                q_meas, u_meas = predictor.predict(t_frame, q_meas, u_meas, latency)
            if latency > 0:
                st.advance(latency)
                if st.failure:
                    break
        t_c = float(st.t)
        out: ControlOutputLike | None = None
        if mode == "perfect":
            out = st.control(np.array(st.q, dtype=np.float64), np.array(st.u, dtype=np.float64))
        elif q_meas is not None and u_meas is not None:  # vision or delayed
            out = st.control(q_meas, u_meas)
        else:
            trace.dropped_frames += 1
        if out is not None:
            tau_latched = np.array(out.tau, dtype=np.float64)
        q_ref = np.asarray(ref_fn(t_c), dtype=np.float64).ravel()[:4]
        trace.record_control(t_c, np.array(st.q, dtype=np.float64), q_ref, tau_latched)
        if live is not None:
            live.control(t_c, trace.q_true[-1], trace.q_ref[-1], tau_latched, out is not None)
        if out is not None and out.failure:
            trace.failure = str(out.failure)
            break
        if predictor is not None and out is not None:
            predictor.applied(t_c, out.tau)
        if period - latency > 0:
            st.advance(period - latency)
        if st.failure:
            break
    trace.failure = trace.failure or (str(st.failure) if st.failure else None)
    return trace


def _odometry_over_latency(
    st: VisionPlant, q_meas: FloatArray | None, latency_s: float, d1_m: float
) -> tuple[FloatArray | None, FloatArray | None]:
    """Advances the plant over the camera's latency one plant step at a time, the measured pose
    carried forward by encoder odometry (:func:`odometry_step`), and returns it with the
    encoders' velocity (both ``None`` without a pose). Stops at a plant failure, which the
    caller reads from ``st.failure``."""
    dt = float(st.dt_s)
    for _ in range(int(round(latency_s / dt))):
        u_before = np.array(st.u, dtype=np.float64)
        st.advance(dt)
        if st.failure:
            return q_meas, None
        if q_meas is not None:
            u_after = np.array(st.u, dtype=np.float64)
            q_meas = odometry_step(q_meas, u_before, u_after, dt, d1_m)
    return q_meas, (np.array(st.u, dtype=np.float64) if q_meas is not None else None)


def odometry_step(
    q: FloatArray, u_start: FloatArray, u_end: FloatArray, dt_s: float, d1_m: float
) -> FloatArray:
    """One step of dead reckoning: q̇ = S(q)·u of the on-axle model (ẋ = u1·cos θ1,
    ẏ = u1·sin θ1, θ̇1 = u1·tan ψ/d1, θ̇0 = u2), by Heun's method with the encoder velocities
    at the start and at the end of the step."""

    def rate(q_: FloatArray, u: FloatArray) -> FloatArray:
        th1, th0 = float(q_[2]), float(q_[3])
        return np.array(
            [
                u[0] * math.cos(th1),
                u[0] * math.sin(th1),
                u[0] * math.tan(th0 - th1) / d1_m,
                u[1],
            ]
        )

    k1 = rate(q, u_start)
    k2 = rate(q + dt_s * k1, u_end)
    return np.asarray(q + 0.5 * dt_s * (k1 + k2), dtype=np.float64)

"""The rendered camera loop through the core's state estimator (docs/estimator.md): the way the
paper's robot was controlled, by the overhead camera alone.

Control instants are ``t_k = k·T`` (``T = cfg.period_s``). At each one:

1. a frame is rendered from the plant's true state and its pose estimated (the image of
   ``t_k``), to arrive at ``t_k + L`` (``L = cfg.latency_s``, any value: several periods too);
2. every pose that has arrived by ``t_k`` is fused at its exposure time
   (:class:`ttwr.StateEstimator`, the same estimator as the simulator's sensor models);
3. the estimate of ``t_k`` goes to the controller (``robust`` takes its ν̂, δ̂ and d̂0), whose
   torque is latched and recorded as the estimator's input; the plant then runs ``T``.

Before the first pose arrives nothing is measured and the latched torque (zero) holds. The
``perfect`` mode is the same loop with the controller on the true state of ``t_k``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..camera import Camera
from ..errors import ConfigError
from ..estimator import PoseEstimator
from ..geometry import VehicleGeometry
from ..render import SceneRenderer
from .config import LoopConfig
from .pipeline import camera_pipeline
from .plant import ControlOutputLike, FloatArray, ReferenceFn, VisionPlant
from .trace import LoopTrace, period_steps

if TYPE_CHECKING:
    from ttwr.scenario import Scenario
    from ttwr.state_estimator import Estimate, StateEstimator

    from .live import LoopLive
    from .live_options import LiveOptions

__all__ = ["EstimatingPlant", "run_loop_estimated"]


class EstimatingPlant(VisionPlant, Protocol):
    """A :class:`VisionPlant` whose controller takes a state estimate (``ttwr.Stepper`` is one)
    and that knows its scenario (the estimator's configuration)."""

    @property
    def scenario(self) -> Scenario: ...

    def control(
        self,
        q_meas: Sequence[float] | FloatArray,
        u_meas: Sequence[float] | FloatArray,
        *,
        estimate: Estimate | None = None,
    ) -> ControlOutputLike: ...


def run_loop_estimated(
    make_stepper: Callable[[], EstimatingPlant],
    cfg: LoopConfig,
    mode: str = "vision",
    camera: Camera | None = None,
    reference_fn: ReferenceFn | None = None,
    live: bool | str | LiveOptions | LoopLive | None = None,
) -> LoopTrace:
    """Run one closed loop (``mode`` ``"vision"`` or ``"perfect"``) as the module says; the trace
    as :func:`~.loop.run_loop`'s, ``live`` too. Stops early on a controller or plant failure,
    when the estimator goes blind (no pose fused for its limit) or refuses its input."""
    from .live import serving

    if mode not in ("vision", "perfect"):
        raise ConfigError(
            f"mode must be 'vision' or 'perfect' through the state estimator, got {mode!r}"
        )
    with serving(live) as server:
        return _run_loop_estimated(make_stepper, cfg, mode, camera, reference_fn, server)


def _run_loop_estimated(
    make_stepper: Callable[[], EstimatingPlant],
    cfg: LoopConfig,
    mode: str,
    camera: Camera | None,
    reference_fn: ReferenceFn | None,
    live: LoopLive | None,
) -> LoopTrace:
    from ttwr import TtwrError
    from ttwr.state_estimator import StateEstimator

    st = make_stepper()
    dt = float(st.dt_s)
    period = period_steps(cfg.period_s, dt, "period_s")
    ref_fn = st.reference if reference_fn is None else reference_fn
    trace = LoopTrace(mode)
    state_estimator = StateEstimator(st.scenario)
    geom = VehicleGeometry.from_params(st.params)
    if mode == "vision":
        renderer, pose_estimator = camera_pipeline(cfg, camera, geom)
    in_flight: list[tuple[float, float, FloatArray]] = []  # (arrival, exposure, pose)
    tau_latched = np.zeros(2)
    if live is not None:
        live.begin(geom)
    for k in range(cfg.frames):
        t = float(st.t)
        q_true = np.array(st.q, dtype=np.float64)
        trace.record_frame(t, q_true, np.array(st.u, dtype=np.float64))
        out: ControlOutputLike | None = None
        if mode == "perfect":
            if live is not None:
                live.frame(k, t, q_true, trace.frame_u_true[-1])
            out = st.control(q_true, np.array(st.u, dtype=np.float64))
        else:
            out, failure = _vision_step(
                st, (renderer, pose_estimator), state_estimator, in_flight, cfg, trace, live, k
            )
            if failure is not None:
                trace.failure = failure
                break
        if out is not None:
            tau_latched = np.array(out.tau, dtype=np.float64)
        trace.record_control(
            t, q_true, np.asarray(ref_fn(t), dtype=np.float64).ravel()[:4], tau_latched
        )
        if live is not None:
            live.control(t, q_true, trace.q_ref[-1], tau_latched, out is not None)
        if out is not None and out.failure:
            trace.failure = str(out.failure)
            break
        if out is not None:
            # What the controller commanded is the estimator's input (it knows no other).
            commanded = getattr(out, "tau_cmd", None)
            try:
                state_estimator.apply_torque(t, out.tau if commanded is None else commanded)
            except TtwrError as e:
                trace.failure = f"t = {t:.3f} s: estimator: {e}"
                break
        st.advance(period)
        if st.failure:
            break
    trace.failure = trace.failure or (str(st.failure) if st.failure else None)
    return trace


def _vision_step(
    st: EstimatingPlant,
    camera: tuple[SceneRenderer, PoseEstimator],
    state_estimator: StateEstimator,
    in_flight: list[tuple[float, float, FloatArray]],
    cfg: LoopConfig,
    trace: LoopTrace,
    live: LoopLive | None,
    k: int,
) -> tuple[ControlOutputLike | None, str | None]:
    """One control instant through the camera: frame ``k`` of the true state (the trace's last
    frame) rendered and its pose sent on its way (``in_flight``, updated), the poses that have
    arrived fused, the estimate recorded and, unless there is none, given to the controller.
    Returns the controller's output (``None`` without an estimate) and the run's failure
    (``None`` if it goes on): the estimator refusing its input, or going blind."""
    from ttwr import TtwrError

    t, q_true, u_true = trace.frame_t_s[-1], trace.frame_q_true[-1], trace.frame_u_true[-1]
    renderer, pose_estimator = camera
    image = renderer.render(q_true)
    res = pose_estimator.estimate(image, t)
    if res.ok and res.pose is not None:
        in_flight.append((t + cfg.latency_s, t, res.pose.as_array()))
    try:
        estimate = _fuse_arrived(state_estimator, in_flight, t)
    except TtwrError as e:
        # The estimator refused its input (a state the model cannot predict): the run ends as a
        # recorded failure, as in the simulator.
        trace.frame_q_est.append(None)
        trace.frame_u_est.append(None)
        if live is not None:
            live.frame(k, t, q_true, u_true, (None, None), image)
        return None, f"t = {t:.3f} s: estimator: {e}"
    trace.frame_q_est.append(None if estimate is None else estimate.q)
    trace.frame_u_est.append(None if estimate is None else estimate.u)
    if live is not None:
        live.frame(k, t, q_true, u_true, (trace.frame_q_est[-1], trace.frame_u_est[-1]), image)
    if estimate is not None and estimate.status == "blind":
        return None, f"t = {t:.3f} s: estimator blind: no camera pose fused for too long"
    if estimate is None:
        trace.dropped_frames += 1
        return None, None
    return st.control(estimate.q, estimate.u, estimate=estimate), None


def _fuse_arrived(
    state_estimator: StateEstimator, in_flight: list[tuple[float, float, FloatArray]], t_s: float
) -> Estimate | None:
    """Fuses every pose of ``in_flight`` (arrival, exposure, pose) that has arrived by ``t_s``, in
    the order of exposure, takes them out of ``in_flight``, and returns the estimate of ``t_s``.
    Raises the estimator's ``TtwrError`` if it refuses its input."""
    arrived = sorted((f for f in in_flight if f[0] <= t_s + 1e-9), key=lambda f: f[1])
    in_flight[:] = [f for f in in_flight if f[0] > t_s + 1e-9]
    for _, exposed, q in arrived:
        state_estimator.fuse_camera(exposed, q)
    return state_estimator.estimate(t_s)

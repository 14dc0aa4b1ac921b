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

The plant is any object with the ``ttwr.Stepper`` interface (``t``, ``q``, ``u``, ``params``,
``control(q, u) -> dict``, ``advance(duration_s)``, ``failure``; optionally ``scenario``). The
reference is, in order of preference: a ``reference_fn(t) -> q_ref``; the scenario's reference
(``ttwr.reference`` on ``stepper.scenario["trajectory"]``, see :func:`scenario_reference_fn`);
the controller's output (keys in :data:`REFERENCE_KEYS`). Without any, the vision run is
compared to the perfect-feedback run at the same instants (the baseline's error is n/a).

The default controller is ``fldc``: with the paper's gains, ``rafldc``/``rafldc-sat`` *sampled*
at 33 ms diverge within ~0.1 s even with perfect state feedback (ERRATA), while FLDC sampled at
33 ms tracks the paper's path (docs/vision.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .camera import Camera, CameraIntrinsics, look_at
from .errors import ConfigError
from .estimator import EstimatorConfig, PoseEstimator
from .geometry import VehicleGeometry, label_positions, wrap_angle
from .render import RenderConfig, SceneRenderer
from .velocity import VelocityFilter, VelocityFilterConfig

__all__ = [
    "DEFAULT_CONTROLLER",
    "REFERENCE_KEYS",
    "LoopComparison",
    "LatencyPredictor",
    "odometry_step",
    "LoopConfig",
    "LoopTrace",
    "StepperLike",
    "auto_camera",
    "compare_feedback",
    "comparison_figure",
    "default_stepper_factory",
    "run_loop",
    "scenario_reference_fn",
]

#: Keys of the controller output searched, in order, for the reference state (4,).
REFERENCE_KEYS: tuple[str, ...] = ("q_ref", "qr", "q_r", "q_d", "reference")

#: Controller of :func:`default_stepper_factory` and ``python -m ttwr.vision loop``.
DEFAULT_CONTROLLER = "fldc"

ReferenceFn = Callable[[float], np.ndarray]


class StepperLike(Protocol):
    """The subset of ``ttwr.Stepper`` the loop uses."""

    @property
    def t(self) -> float: ...

    @property
    def q(self) -> np.ndarray: ...

    @property
    def u(self) -> np.ndarray: ...

    @property
    def params(self) -> dict: ...

    @property
    def failure(self) -> str | None: ...

    def control(self, q_meas: Any, u_meas: Any) -> dict[str, Any]: ...

    def advance(self, duration_s: float) -> None: ...


@dataclass(frozen=True)
class LoopConfig:
    """Timing, scene and estimator settings of a vision-in-the-loop run.

    The plant step is the stepper's ``dt``, else its scenario's ``dt_s``, else ``dt_s``; period
    and latency must be multiples of it, ``0 <= latency_s <= period_s``. ``camera=None``
    places a straight-down camera over the run (see :func:`compare_feedback`).
    ``estimator=None`` uses the default estimator with the plant's geometry (``d1``, ``d0`` …
    from ``stepper.params``). Tracking errors are also given over ``t >= settle_s``
    (``None``: the second half of the run), after the initial transient.
    ``predict_latency`` (off by default) predicts each measurement forward by the latency
    (:class:`LatencyPredictor`, in the ``vision`` and ``delayed`` modes), with a torque-level
    disturbance estimate of gain ``predict_disturbance_gain`` per frame (0: none).
    ``encoders`` (off by default) adds the robot's wheel encoders, as a real robot has them: the
    velocity given to the controller is the one measured at the control instant, and the
    camera's pose (``latency_s`` old) is carried forward to the control instant by odometry
    (:func:`odometry_step`, dead reckoning from the encoder velocities at the plant rate) —
    the camera corrects the absolute pose, the encoders bridge its latency.
    """

    frames: int = 150
    period_s: float = 0.033
    latency_s: float = 0.010
    dt_s: float = 0.001
    settle_s: float | None = None
    camera: Camera | None = None
    hfov_deg: float = 60.0
    lens_dist: tuple[float, float, float, float, float] = (-0.12, 0.03, 0.0, 0.0, 0.0)
    margin_m: float = 0.3
    render: RenderConfig = field(
        default_factory=lambda: RenderConfig(noise_std_dn=2.0, blur_sigma_px=0.6)
    )
    estimator: EstimatorConfig | None = None
    velocity: VelocityFilterConfig = field(default_factory=VelocityFilterConfig)
    predict_latency: bool = False
    predict_disturbance_gain: float = 0.5
    encoders: bool = False

    def __post_init__(self) -> None:
        if self.frames < 1:
            raise ConfigError("frames must be >= 1")
        if not (0 <= self.latency_s <= self.period_s) or self.period_s <= 0 or self.dt_s <= 0:
            raise ConfigError("need 0 <= latency_s <= period_s, period_s > 0 and dt_s > 0")
        if not (0.0 <= self.predict_disturbance_gain <= 1.0):
            raise ConfigError("predict_disturbance_gain must lie in [0, 1]")
        if self.margin_m < 0:
            raise ConfigError("margin_m must be >= 0")

    @classmethod
    def for_duration(cls, duration_s: float, period_s: float = 0.033, **kw: Any) -> LoopConfig:
        """A config with as many frames as fit in ``duration_s`` (at least one)."""
        return cls(frames=max(1, int(round(duration_s / period_s))), period_s=period_s, **kw)

    @property
    def duration_s(self) -> float:
        """Simulated time of a full run."""
        return self.frames * self.period_s

    @property
    def settle_start_s(self) -> float:
        """Start of the steady-state window."""
        return 0.5 * self.duration_s if self.settle_s is None else float(self.settle_s)


@dataclass
class LoopTrace:
    """Samples of one run at the control instants (and the frame instants for estimates)."""

    mode: str
    t_s: list[float] = field(default_factory=list)
    q_true: list[np.ndarray] = field(default_factory=list)
    q_ref: list[np.ndarray | None] = field(default_factory=list)
    frame_t_s: list[float] = field(default_factory=list)
    frame_q_true: list[np.ndarray] = field(default_factory=list)
    frame_u_true: list[np.ndarray] = field(default_factory=list)
    frame_q_est: list[np.ndarray | None] = field(default_factory=list)
    frame_u_est: list[np.ndarray | None] = field(default_factory=list)
    dropped_frames: int = 0
    failure: str | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The samples as arrays (missing estimates/references as NaN rows)."""

        def stack(xs: list, n: int) -> np.ndarray:
            return np.array([x if x is not None else np.full(n, np.nan) for x in xs]).reshape(-1, n)

        return {
            "t_s": np.asarray(self.t_s),
            "q_true": stack(self.q_true, 4),
            "q_ref": stack(self.q_ref, 4),
            "frame_t_s": np.asarray(self.frame_t_s),
            "frame_q_true": stack(self.frame_q_true, 4),
            "frame_u_true": stack(self.frame_u_true, 2),
            "frame_q_est": stack(self.frame_q_est, 4),
            "frame_u_est": stack(self.frame_u_est, 2),
        }


def _steps(duration_s: float, dt_s: float, what: str) -> float:
    n = duration_s / dt_s
    if abs(n - round(n)) > 1e-6:
        raise ConfigError(f"{what} = {duration_s} s is not a multiple of the plant step {dt_s} s")
    return round(n) * dt_s


def _plant_dt(st: Any, cfg: LoopConfig) -> float:
    dt = getattr(st, "dt", None)
    if dt is None:
        try:
            dt = st.scenario["dt_s"]
        except (AttributeError, KeyError, TypeError):
            dt = cfg.dt_s
    return float(dt)


def _reference(out: Any, t_s: float, reference_fn: ReferenceFn | None) -> np.ndarray | None:
    if reference_fn is not None:
        return np.asarray(reference_fn(t_s), dtype=np.float64).ravel()[:4]
    if isinstance(out, dict):
        for k in REFERENCE_KEYS:
            v = out.get(k)
            if v is not None:
                return np.asarray(v, dtype=np.float64).ravel()[:4]
    return None


def scenario_reference_fn(stepper: Any) -> ReferenceFn | None:
    """``t -> (xr, yr, θ1r, θ0r)`` of the stepper's scenario, or None if it has none.

    Uses ``ttwr.reference`` with the scenario's ``trajectory`` table and the controller's model
    parameters (the reference is feasible for the controller's ``d1``), i.e. exactly the
    ``q_ref`` that ``Stepper.control`` reports, but available at any time (dropped frames, after
    a failure, for framing the camera).
    """
    sc = getattr(stepper, "scenario", None)
    if sc is None:
        return None
    try:
        traj = sc["trajectory"]
        cparams = sc["controller"]["params"]
    except (KeyError, TypeError):
        return None
    import ttwr

    if not hasattr(ttwr, "reference"):
        return None
    try:
        params = ttwr.VehicleParams(**cparams)
    except TypeError:
        params = ttwr.VehicleParams(d1_m=float(cparams["d1_m"]))

    class _Spec:
        def spec(self) -> dict:
            return traj

    spec = _Spec()

    def ref(t_s: float) -> np.ndarray:
        r = ttwr.reference(float(t_s), trajectory=spec, params=params)  # type: ignore[arg-type]
        return np.array([r["xr"], r["yr"], r["th1r"], r["th0r"]], dtype=np.float64)

    return ref


def auto_camera(
    points_xy_m: np.ndarray,
    hfov_deg: float = 60.0,
    margin_m: float = 0.3,
    intrinsics: CameraIntrinsics | None = None,
) -> Camera:
    """A straight-down camera (640×480) high enough to see all ``points_xy_m`` plus a margin."""
    pts = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) == 0:
        raise ConfigError("no finite trajectory points to frame")
    intr = intrinsics or CameraIntrinsics.from_fov(hfov_deg)
    lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
    centre = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    tan_h = 0.5 * intr.width_px / intr.fx_px
    tan_v = 0.5 * intr.height_px / intr.fy_px
    # 15 % extra height: barrel distortion shrinks the view towards the corners.
    height = max(half[0] / tan_h, half[1] / tan_v, 0.8) * 1.15
    return Camera(intr, look_at((centre[0], centre[1], height), (centre[0], centre[1], 0.0)))


def default_stepper_factory(
    scenario: Any = "paper-ideal", controller: str = DEFAULT_CONTROLLER
) -> Callable[[], StepperLike]:
    """Factory of ``ttwr.Stepper(scenario, controller=controller)`` (needs the bindings).

    ``scenario`` is a built-in name, a TOML path or a ``ttwr.Scenario``.
    """

    def make() -> StepperLike:
        import ttwr

        if not hasattr(ttwr, "Stepper"):
            raise ConfigError("ttwr.Stepper is not available (compiled bindings not built)")
        return ttwr.Stepper(scenario, controller=controller)

    return make


def run_loop(
    make_stepper: Callable[[], StepperLike],
    cfg: LoopConfig,
    mode: str = "vision",
    camera: Camera | None = None,
    reference_fn: ReferenceFn | None = None,
) -> LoopTrace:
    """Run one closed loop; ``mode`` is ``"vision"``, ``"perfect"`` (state feedback at the
    control instant) or ``"delayed"`` (the true state of the frame instant, i.e. perfect
    measurements with the vision run's latency: separates the latency from the camera).

    Stops early on a controller failure (``failure`` in the ``control()`` output) or a plant
    failure (``stepper.failure``); ``LoopTrace.failure`` says which.
    """
    if mode not in ("vision", "perfect", "delayed"):
        raise ConfigError(f"mode must be 'vision', 'perfect' or 'delayed', got {mode!r}")
    st = make_stepper()
    dt = _plant_dt(st, cfg)
    period = _steps(cfg.period_s, dt, "period_s")
    latency = _steps(cfg.latency_s, dt, "latency_s")
    geom = VehicleGeometry.from_params(dict(st.params))
    trace = LoopTrace(mode)
    if mode == "vision":
        cam = camera or cfg.camera
        if cam is None:
            raise ConfigError("vision mode needs a camera")
        est_cfg = cfg.estimator or EstimatorConfig(geometry=geom)
        renderer = SceneRenderer(cam, est_cfg.geometry, cfg.render)
        estimator = PoseEstimator(cam, est_cfg)
        vfilter = VelocityFilter(cfg.velocity)
    predictor = LatencyPredictor(st, cfg) if cfg.predict_latency and mode != "perfect" else None
    for _ in range(cfg.frames):
        t_frame = float(st.t)
        q_true = np.array(st.q, dtype=np.float64)
        trace.frame_t_s.append(t_frame)
        trace.frame_q_true.append(q_true)
        trace.frame_u_true.append(np.array(st.u, dtype=np.float64))
        q_meas = u_meas = None
        if mode == "delayed":
            q_meas, u_meas = q_true.copy(), trace.frame_u_true[-1].copy()
        elif mode == "vision":
            res = estimator.estimate(renderer.render(q_true), t_frame)
            q_meas = res.pose.as_array() if res.ok and res.pose is not None else None
            vel = vfilter.update(t_frame, q_meas)
            u_meas = vel.u if vel.valid else np.zeros(2)
            trace.frame_q_est.append(q_meas)
            trace.frame_u_est.append(u_meas if q_meas is not None else None)
        if cfg.encoders and mode != "perfect":
            # Odometry from the encoders bridges the camera's latency, one plant step at a time.
            for _ in range(int(round(latency / dt))):
                u_before = np.array(st.u, dtype=np.float64)
                st.advance(dt)
                if st.failure:
                    break
                if q_meas is not None:
                    u_after = np.array(st.u, dtype=np.float64)
                    q_meas = odometry_step(q_meas, u_before, u_after, dt, geom.d1_m)
            if st.failure:
                break
            u_meas = np.array(st.u, dtype=np.float64) if q_meas is not None else None
        else:
            if predictor is not None and q_meas is not None and u_meas is not None:
                q_meas, u_meas = predictor.predict(t_frame, q_meas, u_meas, latency)
            if latency > 0:
                st.advance(latency)
                if st.failure:
                    break
        t_c = float(st.t)
        out = None
        if mode == "perfect":
            out = st.control(np.array(st.q, dtype=np.float64), np.array(st.u, dtype=np.float64))
        elif q_meas is not None and u_meas is not None:  # vision or delayed
            out = st.control(q_meas, u_meas)
        else:
            trace.dropped_frames += 1
        trace.t_s.append(t_c)
        trace.q_true.append(np.array(st.q, dtype=np.float64))
        trace.q_ref.append(
            _reference(out, t_c, reference_fn)
            if out is not None or reference_fn is not None
            else None
        )
        if isinstance(out, dict) and out.get("failure"):
            trace.failure = str(out["failure"])
            break
        if predictor is not None and isinstance(out, dict) and out.get("tau") is not None:
            predictor.applied(t_c, out["tau"])
        if period - latency > 0:
            st.advance(period - latency)
        if st.failure:
            break
    trace.failure = trace.failure or (str(st.failure) if st.failure else None)
    return trace


def odometry_step(
    q: np.ndarray, u_start: np.ndarray, u_end: np.ndarray, dt_s: float, d1_m: float
) -> np.ndarray:
    """One step of dead reckoning: q̇ = S(q)·u of the on-axle model (ẋ = u1·cos θ1,
    ẏ = u1·sin θ1, θ̇1 = u1·tan ψ/d1, θ̇0 = u2), by Heun's method with the encoder velocities
    at the start and at the end of the step."""

    def rate(q_: np.ndarray, u: np.ndarray) -> np.ndarray:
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

    def __init__(self, stepper: Any, cfg: LoopConfig):
        import ttwr

        self._ttwr = ttwr
        self.gain = float(cfg.predict_disturbance_gain)
        sc: Any = getattr(stepper, "scenario", None)
        self._params = None
        self._trajectory = None
        try:
            self._params = ttwr.VehicleParams(**sc["controller"]["params"])
            traj = sc["trajectory"]

            class _Spec:
                def spec(self) -> dict:
                    return traj

            self._trajectory = _Spec()
        except (KeyError, TypeError):
            pass
        #: Applied torque segments (start time, τ), the first from t = −∞.
        self._segments: list[tuple[float, np.ndarray]] = [(-math.inf, np.zeros(2))]
        self.d_hat = np.zeros(2)
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None

    def applied(self, t_s: float, tau: Any) -> None:
        """Record that ``tau`` is applied from ``t_s`` on (the controller's latched torque)."""
        self._segments.append((float(t_s), np.asarray(tau, dtype=np.float64).ravel()[:2]))
        if len(self._segments) > 8:
            del self._segments[:-8]

    def _model(self, t: float, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, ...]:
        kw: dict[str, Any] = {"params": self._params}
        if self._trajectory is not None:
            kw["trajectory"] = self._trajectory
        r = self._ttwr.evaluate(t, q.tolist(), u.tolist(), **kw)
        return tuple(
            np.asarray(r[k], dtype=np.float64) for k in ("S", "M1bar", "M2bar", "Cbar", "Bbar")
        )

    def _rhs(self, t: float, q: np.ndarray, u: np.ndarray, tau: np.ndarray):
        s, m1, m2, c, b = self._model(t, q, u)
        return s @ u, np.linalg.solve(m1, b @ (tau - self.d_hat) - m2 @ u - c)

    def _propagate(
        self, t0: float, t1: float, q: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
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
    ) -> tuple[np.ndarray, np.ndarray]:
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


_STAT_KEYS = (
    "pos_rms_mm",
    "pos_max_mm",
    "th1_rms_deg",
    "th1_max_deg",
    "th0_rms_deg",
    "th0_max_deg",
)


def _err_stats(
    q: np.ndarray, q_ref: np.ndarray, mask: np.ndarray | None = None
) -> dict[str, float]:
    ok = np.isfinite(q_ref).all(axis=1) & np.isfinite(q).all(axis=1)
    if mask is not None:
        ok &= mask
    if not ok.any():
        return dict.fromkeys(_STAT_KEYS, math.nan)
    e_pos = np.linalg.norm(q[ok, :2] - q_ref[ok, :2], axis=1) * 1e3
    e_th = np.degrees(np.abs(wrap_angle(q[ok, 2:] - q_ref[ok, 2:])))
    return {
        "pos_rms_mm": float(np.sqrt(np.mean(e_pos**2))),
        "pos_max_mm": float(e_pos.max()),
        "th1_rms_deg": float(np.sqrt(np.mean(e_th[:, 0] ** 2))),
        "th1_max_deg": float(e_th[:, 0].max()),
        "th0_rms_deg": float(np.sqrt(np.mean(e_th[:, 1] ** 2))),
        "th0_max_deg": float(e_th[:, 1].max()),
    }


def _tracking_reference(
    trace: LoopTrace, baseline: LoopTrace | None, reference_fn: ReferenceFn | None
) -> np.ndarray:
    """Reference (n, 4) at the trace's control instants: the function, else the controller's
    output, with the baseline's reference where the controller was not called (dropped frame)."""
    t = np.asarray(trace.t_s)
    if reference_fn is not None:
        return np.array([reference_fn(float(tk)) for tk in t]).reshape(-1, 4)
    ref = trace.arrays()["q_ref"]
    if baseline is not None:
        bref = baseline.arrays()["q_ref"]
        n = min(len(ref), len(bref))
        bad = ~np.isfinite(ref[:n]).all(axis=1)
        ref[:n][bad] = bref[:n][bad]
    return ref


@dataclass
class LoopComparison:
    """Vision-in-the-loop vs perfect feedback: traces, the metrics table and the camera.

    Row keys: ``feedback, frames, dropped, failure``; tracking errors over the whole run
    (``pos_rms_mm, pos_max_mm, th1_rms_deg, th1_max_deg, th0_rms_deg, th0_max_deg``) and over
    ``t >= settle_s`` (the same with prefix ``ss_``); the vision run's deviation from the
    perfect-feedback run at the same instants (``dev_pos_rms_mm, dev_pos_max_mm,
    dev_th1_rms_deg, dev_th0_rms_deg``); and estimation errors of the vision run
    (``est_pos_rms_mm, est_heading_rms_deg, est_u1_rms_mps, est_u2_rms_radps``).
    """

    perfect: LoopTrace
    vision: LoopTrace
    camera: Camera
    config: LoopConfig
    rows: list[dict[str, Any]]
    reference: str
    reference_fn: ReferenceFn | None = None

    def markdown(self, columns: Sequence[str] | None = None) -> str:
        """The table as Markdown (all columns, or the given ones)."""
        cols = list(columns or self.rows[0].keys())
        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for r in self.rows]
        return (
            "\n".join(lines)
            + f"\n\nTracking error against: {self.reference}; ss_* over"
            + f" t >= {self.config.settle_start_s:g} s.\n"
        )

    def figure(self, path: str) -> bool:
        """Save trajectories and errors to ``path`` (PNG); False if matplotlib is missing."""
        return comparison_figure([self], path)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "n/a" if math.isnan(v) else f"{v:.3g}"
    return str(v)


def comparison_figure(
    comparisons: Sequence[LoopComparison],
    path: str,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> bool:
    """Trajectories, position and heading errors of one perfect-feedback run (the first
    comparison's) and every comparison's vision run, saved to ``path`` (PNG).

    Returns False if matplotlib is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    if not comparisons:
        raise ConfigError("no comparison to draw")
    base = comparisons[0]
    labels = list(labels) if labels is not None else [c.rows[1]["feedback"] for c in comparisons]
    runs = [("perfect state", base.perfect, base)] + [
        (lab, c.vision, c) for lab, c in zip(labels, comparisons, strict=True)
    ]
    fig, ax = plt.subplots(1, 3, figsize=(16, 5))
    pa = base.perfect.arrays()
    t_end = max(pa["t_s"][-1] if len(pa["t_s"]) else 0.0, base.config.duration_s)
    if base.reference_fn is not None:
        tt = np.linspace(0.0, t_end, max(200, int(t_end / 0.02)))
        ref = np.array([base.reference_fn(float(t)) for t in tt])
    else:
        ref = pa["q_ref"]
    if np.isfinite(ref).any():
        ax[0].plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
    for k, (lab, tr, c) in enumerate(runs):
        a = tr.arrays()
        style = {"lw": 1.6, "color": "k", "alpha": 0.5} if k == 0 else {"lw": 0.9}
        ax[0].plot(a["q_true"][:, 0], a["q_true"][:, 1], label=lab, **style)
        r = _tracking_reference(tr, c.perfect if k else None, c.reference_fn)
        n = min(len(r), len(a["q_true"]))
        if not np.isfinite(r[:n]).any():  # no reference at all: deviation from the baseline
            r = pa["q_true"]
            n = min(n, len(r))
        e = np.linalg.norm(a["q_true"][:n, :2] - r[:n, :2], axis=1) * 1e3
        ax[1].semilogy(a["t_s"][:n], np.maximum(e, 1e-3), label=lab, **style)
        e_th = np.degrees(np.abs(wrap_angle(a["q_true"][:n, 2:] - r[:n, 2:])))
        ax[2].semilogy(a["t_s"][:n], np.maximum(e_th[:, 0], 1e-4), label=f"{lab}: θ1", **style)
        if k == 0:
            ax[2].semilogy(
                a["t_s"][:n],
                np.maximum(e_th[:, 1], 1e-4),
                ":",
                color="k",
                lw=1.2,
                label=f"{lab}: θ0",
            )
    y0 = np.array(pa["q_true"][:1])
    if len(y0):
        ax[0].plot(y0[0, 0], y0[0, 1], "ko", ms=4, label="start")
    ax[0].set_xlabel("x [m]")
    ax[0].set_ylabel("y [m]")
    ax[0].axis("equal")
    ax[0].legend(fontsize=7)
    ax[0].set_title("trailer axle midpoint P1")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("|P1 − P1,ref| [mm]")
    ax[1].set_title("position tracking error")
    ax[1].legend(fontsize=7)
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("|θ − θref| [°]")
    ax[2].set_title("heading tracking error")
    ax[2].legend(fontsize=7)
    for a_ in ax[1:]:
        a_.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    from ..plot import save  # through a temporary name, renamed into place

    save(fig, path, dpi=110)
    plt.close(fig)
    return True


def _frame_camera(
    cfg: LoopConfig,
    st0: StepperLike,
    perfect: LoopTrace,
    reference_fn: ReferenceFn | None,
) -> Camera:
    """A straight-down camera over the initial state, the reference over the run and, when it
    did not fail, the perfect-feedback trajectory (a diverging run is not chased)."""
    geom = VehicleGeometry.from_params(dict(st0.params))
    qs: list[np.ndarray] = [np.asarray(st0.q, dtype=np.float64)]
    if reference_fn is not None:
        for t in np.arange(0.0, cfg.duration_s + 1e-9, 0.05):
            qs.append(np.asarray(reference_fn(float(t)), dtype=np.float64))
    else:
        qs += [q for q in perfect.q_ref if q is not None]
    if perfect.failure is None:
        qs += perfect.q_true + perfect.frame_q_true
    pts = [p[:2] for q in qs if np.isfinite(q).all() for p in label_positions(q, geom).values()]
    return auto_camera(
        np.array(pts),
        cfg.hfov_deg,
        margin_m=cfg.margin_m,
        intrinsics=CameraIntrinsics.from_fov(cfg.hfov_deg, dist=cfg.lens_dist),
    )


def compare_feedback(
    make_stepper: Callable[[], StepperLike],
    cfg: LoopConfig | None = None,
    reference_fn: ReferenceFn | None = None,
) -> LoopComparison:
    """Run perfect feedback, then vision feedback, and tabulate tracking and estimation errors.

    Without ``reference_fn`` the scenario's reference is used when the stepper has a scenario
    (:func:`scenario_reference_fn`). Without ``cfg.camera`` a straight-down camera is placed to
    see the initial state, the reference over the run and the perfect-feedback trajectory.
    """
    cfg = cfg or LoopConfig()
    st0 = make_stepper()
    if reference_fn is None:
        reference_fn = scenario_reference_fn(st0)
    perfect = run_loop(make_stepper, cfg, "perfect", reference_fn=reference_fn)
    cam = cfg.camera or _frame_camera(cfg, st0, perfect, reference_fn)
    vision = run_loop(make_stepper, cfg, "vision", camera=cam, reference_fn=reference_fn)
    pa, va = perfect.arrays(), vision.arrays()
    settle = cfg.settle_start_s
    have_ref = reference_fn is not None or np.isfinite(pa["q_ref"]).any()
    if have_ref:
        reference = (
            "the scenario's reference" if reference_fn is not None else "the controller's reference"
        )
        p_ref = _tracking_reference(perfect, None, reference_fn)
        v_ref = _tracking_reference(vision, perfect, reference_fn)
        p_stats = _err_stats(pa["q_true"], p_ref)
        v_stats = _err_stats(va["q_true"], v_ref)
        p_ss = _err_stats(pa["q_true"], p_ref, pa["t_s"] >= settle - 1e-9)
        v_ss = _err_stats(va["q_true"], v_ref, va["t_s"] >= settle - 1e-9)
    else:
        reference = "the perfect-feedback trajectory (no reference available)"
        n = min(len(pa["q_true"]), len(va["q_true"]))
        p_stats = p_ss = dict.fromkeys(_STAT_KEYS, math.nan)
        v_stats = _err_stats(va["q_true"][:n], pa["q_true"][:n])
        v_ss = _err_stats(va["q_true"][:n], pa["q_true"][:n], va["t_s"][:n] >= settle - 1e-9)
    n = min(len(pa["q_true"]), len(va["q_true"]))
    dev = _err_stats(va["q_true"][:n], pa["q_true"][:n])
    est = va["frame_q_est"]
    ok = np.isfinite(est).all(axis=1)
    e_est = np.linalg.norm(est[ok, :2] - va["frame_q_true"][ok, :2], axis=1) * 1e3
    e_h = np.degrees(np.abs(wrap_angle(est[ok, 2:] - va["frame_q_true"][ok, 2:])))
    ue = va["frame_u_est"][ok][1:] - va["frame_u_true"][ok][1:]
    nan = math.nan

    def rms(a: np.ndarray) -> float:
        return float(np.sqrt(np.mean(a**2))) if a.size else nan

    def ss(stats: dict[str, float]) -> dict[str, float]:
        return {f"ss_{k}": v for k, v in stats.items()}

    rows = [
        {
            "feedback": "perfect state",
            "frames": len(perfect.frame_t_s),
            "dropped": 0,
            "failure": perfect.failure or "-",
            **p_stats,
            **ss(p_ss),
            "dev_pos_rms_mm": nan,
            "dev_pos_max_mm": nan,
            "dev_th1_rms_deg": nan,
            "dev_th0_rms_deg": nan,
            "est_pos_rms_mm": nan,
            "est_heading_rms_deg": nan,
            "est_u1_rms_mps": nan,
            "est_u2_rms_radps": nan,
        },
        {
            "feedback": f"vision ({cfg.period_s * 1e3:.0f} ms, {cfg.latency_s * 1e3:.0f} ms late)",
            "frames": len(vision.frame_t_s),
            "dropped": vision.dropped_frames,
            "failure": vision.failure or "-",
            **v_stats,
            **ss(v_ss),
            "dev_pos_rms_mm": dev["pos_rms_mm"],
            "dev_pos_max_mm": dev["pos_max_mm"],
            "dev_th1_rms_deg": dev["th1_rms_deg"],
            "dev_th0_rms_deg": dev["th0_rms_deg"],
            "est_pos_rms_mm": rms(e_est),
            "est_heading_rms_deg": rms(e_h),
            "est_u1_rms_mps": rms(ue[:, 0]) if ue.size else nan,
            "est_u2_rms_radps": rms(ue[:, 1]) if ue.size else nan,
        },
    ]
    return LoopComparison(perfect, vision, cam, cfg, rows, reference, reference_fn)

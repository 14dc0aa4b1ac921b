"""Vision in the loop: the controller acts on camera estimates instead of the true state.

Per camera period ``T`` (default 33 ms) with latency ``L``:

1. render a frame from the plant's true state at time ``t_k``, estimate pose and velocity;
2. ``advance(L)`` with the previously latched torque (the image is being processed);
3. ``control(q̂(t_k), û(t_k))`` — the controller sees a state that is ``L`` old;
4. ``advance(T − L)``.

The same loop with ``control(st.q, st.u)`` at step 3 is the perfect-state-feedback baseline.
A frame without an OK pose does not update the torque (zero-order hold continues), which is
what a real system without a measurement would do. Tracking errors use the *true* state.

The plant is any object with the ``ttwr.Stepper`` interface (``t``, ``q``, ``u``, ``params``,
``control(q, u) -> dict``, ``advance(duration_s)``, ``failure``). The reference is taken from
the controller's output when it carries one (keys in :data:`REFERENCE_KEYS`), or from a
``reference_fn(t) -> q_ref``; without either, the vision run is compared to the perfect-
feedback run at the same instants (and the baseline's error is reported as n/a).
"""

from __future__ import annotations

import math
from collections.abc import Callable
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
    "REFERENCE_KEYS",
    "LoopComparison",
    "LoopConfig",
    "LoopTrace",
    "StepperLike",
    "auto_camera",
    "compare_feedback",
    "default_stepper_factory",
    "run_loop",
]

#: Keys of the controller output searched, in order, for the reference state (4,).
REFERENCE_KEYS: tuple[str, ...] = ("q_ref", "qr", "q_r", "q_d", "reference")


class StepperLike(Protocol):
    """The subset of ``ttwr.Stepper`` the loop uses."""

    t: float
    q: np.ndarray
    u: np.ndarray
    params: dict
    failure: str | None

    def control(self, q_meas: np.ndarray, u_meas: np.ndarray) -> dict: ...

    def advance(self, duration_s: float) -> None: ...


@dataclass(frozen=True)
class LoopConfig:
    """Timing, scene and estimator settings of a vision-in-the-loop run.

    ``dt_s`` is used only when the stepper has no ``dt`` attribute; period and latency must be
    multiples of the plant step. ``camera=None`` places a straight-down camera over the
    perfect-feedback trajectory (see :func:`auto_camera`). ``estimator=None`` uses the default
    estimator with the plant's geometry (``d1``, ``d0`` … from ``stepper.params``).
    """

    frames: int = 150
    period_s: float = 0.033
    latency_s: float = 0.010
    dt_s: float = 0.001
    camera: Camera | None = None
    hfov_deg: float = 60.0
    lens_dist: tuple[float, float, float, float, float] = (-0.12, 0.03, 0.0, 0.0, 0.0)
    render: RenderConfig = field(
        default_factory=lambda: RenderConfig(noise_std_dn=2.0, blur_sigma_px=0.6)
    )
    estimator: EstimatorConfig | None = None
    velocity: VelocityFilterConfig = field(default_factory=VelocityFilterConfig)

    def __post_init__(self) -> None:
        if self.frames < 1:
            raise ConfigError("frames must be >= 1")
        if not (0 <= self.latency_s < self.period_s) or self.dt_s <= 0:
            raise ConfigError("need 0 <= latency_s < period_s and dt_s > 0")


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


def _reference(out: Any, t_s: float, reference_fn) -> np.ndarray | None:
    if reference_fn is not None:
        return np.asarray(reference_fn(t_s), dtype=np.float64).ravel()[:4]
    if isinstance(out, dict):
        for k in REFERENCE_KEYS:
            v = out.get(k)
            if v is not None:
                return np.asarray(v, dtype=np.float64).ravel()[:4]
    return None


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


def default_stepper_factory(scenario: str, controller: str) -> Callable[[], StepperLike]:
    """Factory of ``ttwr.Stepper(scenario, controller=controller)`` (needs the bindings)."""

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
    reference_fn: Callable[[float], np.ndarray] | None = None,
) -> LoopTrace:
    """Run one closed loop; ``mode`` is ``"vision"`` or ``"perfect"`` (state feedback)."""
    if mode not in ("vision", "perfect"):
        raise ConfigError(f"mode must be 'vision' or 'perfect', got {mode!r}")
    st = make_stepper()
    dt = float(getattr(st, "dt", cfg.dt_s))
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
    for _ in range(cfg.frames):
        t_frame = float(st.t)
        q_true = np.array(st.q, dtype=np.float64)
        trace.frame_t_s.append(t_frame)
        trace.frame_q_true.append(q_true)
        trace.frame_u_true.append(np.array(st.u, dtype=np.float64))
        q_meas = u_meas = None
        if mode == "vision":
            res = estimator.estimate(renderer.render(q_true), t_frame)
            q_meas = res.pose.as_array() if res.ok else None
            vel = vfilter.update(t_frame, q_meas)
            u_meas = vel.u if vel.valid else np.zeros(2)
            trace.frame_q_est.append(q_meas)
            trace.frame_u_est.append(u_meas if q_meas is not None else None)
        if latency > 0:
            st.advance(latency)
            if st.failure:
                break
        t_c = float(st.t)
        out = None
        if mode == "perfect":
            out = st.control(np.array(st.q, dtype=np.float64), np.array(st.u, dtype=np.float64))
        elif q_meas is not None:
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
        st.advance(period - latency)
        if st.failure:
            break
    trace.failure = trace.failure or (str(st.failure) if st.failure else None)
    return trace


def _err_stats(q: np.ndarray, q_ref: np.ndarray) -> dict[str, float]:
    ok = np.isfinite(q_ref).all(axis=1) & np.isfinite(q).all(axis=1)
    if not ok.any():
        return dict.fromkeys(
            (
                "pos_rms_mm",
                "pos_max_mm",
                "th1_rms_deg",
                "th1_max_deg",
                "th0_rms_deg",
                "th0_max_deg",
            ),
            math.nan,
        )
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


@dataclass
class LoopComparison:
    """Vision-in-the-loop vs perfect feedback: traces, the metrics table and the camera."""

    perfect: LoopTrace
    vision: LoopTrace
    camera: Camera
    config: LoopConfig
    rows: list[dict[str, Any]]
    reference: str

    def markdown(self) -> str:
        """The table as Markdown."""
        cols = list(self.rows[0].keys())

        def fmt(v: Any) -> str:
            if isinstance(v, float):
                return "n/a" if math.isnan(v) else f"{v:.3g}"
            return str(v)

        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(fmt(r[c]) for c in cols) + " |" for r in self.rows]
        return "\n".join(lines) + f"\n\nTracking error against: {self.reference}.\n"

    def figure(self, path: str) -> bool:
        """Save trajectories and errors to ``path`` (PNG); False if matplotlib is missing."""
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            return False
        p, v = self.perfect.arrays(), self.vision.arrays()
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
        ref = p["q_ref"] if np.isfinite(p["q_ref"]).any() else v["q_ref"]
        if np.isfinite(ref).any():
            ax[0].plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="reference")
        ax[0].plot(p["q_true"][:, 0], p["q_true"][:, 1], label="perfect feedback")
        ax[0].plot(v["q_true"][:, 0], v["q_true"][:, 1], label="vision feedback")
        ax[0].set_xlabel("x [m]")
        ax[0].set_ylabel("y [m]")
        ax[0].axis("equal")
        ax[0].legend()
        for name, a in (("perfect", p), ("vision", v)):
            r = a["q_ref"] if np.isfinite(a["q_ref"]).any() else p["q_true"][: len(a["t_s"])]
            n = min(len(r), len(a["q_true"]))
            e = np.linalg.norm(a["q_true"][:n, :2] - r[:n, :2], axis=1) * 1e3
            ax[1].plot(a["t_s"][:n], e, label=f"{name}: position error")
        ax[1].set_xlabel("t [s]")
        ax[1].set_ylabel("|P1 − P1,ref| [mm]")
        ax[1].legend()
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return True


def compare_feedback(
    make_stepper: Callable[[], StepperLike],
    cfg: LoopConfig | None = None,
    reference_fn: Callable[[float], np.ndarray] | None = None,
) -> LoopComparison:
    """Run perfect feedback, then vision feedback, and tabulate tracking and estimation errors."""
    cfg = cfg or LoopConfig()
    perfect = run_loop(make_stepper, cfg, "perfect", reference_fn=reference_fn)
    cam = cfg.camera
    if cam is None:
        st = make_stepper()
        geom = VehicleGeometry.from_params(dict(st.params))
        pts = [
            p[:2]
            for q in perfect.q_true + perfect.frame_q_true
            for p in label_positions(q, geom).values()
        ]
        cam = auto_camera(
            np.array(pts),
            cfg.hfov_deg,
            intrinsics=CameraIntrinsics.from_fov(cfg.hfov_deg, dist=cfg.lens_dist),
        )
    vision = run_loop(make_stepper, cfg, "vision", camera=cam, reference_fn=reference_fn)
    pa, va = perfect.arrays(), vision.arrays()
    have_ref = np.isfinite(pa["q_ref"]).any()
    if have_ref:
        reference = "the controller's reference"
        p_stats = _err_stats(pa["q_true"], pa["q_ref"])
        v_stats = _err_stats(va["q_true"], va["q_ref"])
        if not np.isfinite(va["q_ref"]).all():
            # Dropped frames have no controller output; use the baseline's reference there.
            n = min(len(va["q_ref"]), len(pa["q_ref"]))
            ref = va["q_ref"][:n].copy()
            bad = ~np.isfinite(ref).all(axis=1)
            ref[bad] = pa["q_ref"][:n][bad]
            v_stats = _err_stats(va["q_true"][:n], ref)
    else:
        reference = "the perfect-feedback trajectory (no reference available)"
        n = min(len(pa["q_true"]), len(va["q_true"]))
        p_stats = _err_stats(pa["q_true"][:0], pa["q_true"][:0])
        v_stats = _err_stats(va["q_true"][:n], pa["q_true"][:n])
    est = va["frame_q_est"]
    ok = np.isfinite(est).all(axis=1)
    e_est = np.linalg.norm(est[ok, :2] - va["frame_q_true"][ok, :2], axis=1) * 1e3
    e_h = np.degrees(np.abs(wrap_angle(est[ok, 2:] - va["frame_q_true"][ok, 2:])))
    ue = va["frame_u_est"][ok][1:] - va["frame_u_true"][ok][1:]
    nan = math.nan

    def rms(a: np.ndarray) -> float:
        return float(np.sqrt(np.mean(a**2))) if a.size else nan

    base = {"frames": len(perfect.frame_t_s), "dropped": 0, "failure": perfect.failure or "-"}
    rows = [
        {
            "feedback": "perfect state",
            **base,
            **p_stats,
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
            "est_pos_rms_mm": rms(e_est),
            "est_heading_rms_deg": rms(e_h),
            "est_u1_rms_mps": rms(ue[:, 0]) if ue.size else nan,
            "est_u2_rms_radps": rms(ue[:, 1]) if ue.size else nan,
        },
    ]
    return LoopComparison(perfect, vision, cam, cfg, rows, reference)

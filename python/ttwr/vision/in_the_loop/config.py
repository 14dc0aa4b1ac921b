"""The settings of a vision-in-the-loop run: timing, scene, estimator and latency handling."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..camera import Camera
from ..errors import ConfigError
from ..estimator import EstimatorConfig
from ..render import RenderConfig
from ..velocity import VelocityFilterConfig

__all__ = ["LoopConfig"]


@dataclass(frozen=True)
class LoopConfig:
    """Timing, scene and estimator settings of a vision-in-the-loop run.

    The plant step is the plant's ``dt_s``; period and latency must be multiples of it,
    ``0 <= latency_s <= period_s``. ``camera=None``
    places a straight-down camera over the run (see :func:`compare_feedback`).
    ``estimator=None`` uses the default estimator with the plant's geometry (``d1``, ``d0`` …
    from ``plant.params``). Tracking errors are also given over ``t >= settle_s``
    (``None``: the second half of the run), after the initial transient.
    ``predict_latency`` (off by default) predicts each measurement forward by the latency
    (:class:`LatencyPredictor`, in the ``vision`` and ``delayed`` modes), with a torque-level
    disturbance estimate of gain ``predict_disturbance_gain`` per frame (0: none).
    ``encoders`` (off by default) adds the robot's wheel encoders, as a real robot has them: the
    velocity given to the controller is the one measured at the control instant, and the
    camera's pose (``latency_s`` old) is carried forward to the control instant by odometry
    (:func:`odometry_step`, dead reckoning from the encoder velocities at the plant rate) —
    the camera corrects the absolute pose, the encoders bridge its latency.
    ``state_estimator`` (off by default) closes the loop through the core's model-based state
    estimator instead (:func:`~.estimated.run_loop_estimated`, docs/estimator.md): the camera
    alone, any latency up to 10 s (several periods too), control at every frame instant; the
    velocity filter, the predictor and ``encoders`` are then not used.
    """

    frames: int = 150
    period_s: float = 0.033
    latency_s: float = 0.010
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
    state_estimator: bool = False

    def __post_init__(self) -> None:
        if self.frames < 1:
            raise ConfigError("frames must be >= 1")
        longest = 10.0 if self.state_estimator else self.period_s
        if not (0 <= self.latency_s <= longest) or not self.period_s > 0:
            raise ConfigError(
                "need period_s > 0 and 0 <= latency_s <= 10 s (through the state estimator)"
                if self.state_estimator
                else "need 0 <= latency_s <= period_s and period_s > 0"
            )
        if self.state_estimator and (self.encoders or self.predict_latency):
            raise ConfigError("state_estimator replaces encoders and predict_latency: set one")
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

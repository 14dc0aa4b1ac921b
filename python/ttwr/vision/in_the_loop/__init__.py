"""Vision in the loop: the controller acts on camera estimates instead of the true state.

The loop (:mod:`.loop`), its plant protocol (:mod:`.plant`), settings (:mod:`.config`),
latency compensation (:mod:`.predictor`), camera placement (:mod:`.camera_placement`), metrics
(:mod:`.loop_metrics`), the comparison with perfect feedback (:mod:`.compare`) and its figure
(:mod:`.loop_figures`), and its live view in Foxglove (:mod:`.live`, :mod:`.live_options`,
:mod:`.live_messages`). Every public name is importable from here.

The default controller is ``fldc``: with the paper's gains, ``rafldc``/``rafldc-sat`` *sampled*
at 33 ms diverge within ~0.1 s even with perfect state feedback (ERRATA), while FLDC sampled at
33 ms tracks the paper's path (docs/vision.md).
The package's default elsewhere, ``robust``, is not the default here: it needs the velocity of
the control instant, which poses differentiated from the camera do not give (it loses the path
within 2 s); choose it with ``encoders=True`` or ``state_estimator=True``.
"""

from __future__ import annotations

from .camera_placement import auto_camera, frame_camera
from .compare import LoopComparison, compare_feedback
from .config import LoopConfig
from .estimated import EstimatingPlant, run_loop_estimated
from .live import LoopLive
from .live_options import DEFAULT_LIVE_ADDRESS, LiveOptions
from .loop import odometry_step, run_loop
from .loop_figures import comparison_figure
from .loop_metrics import ErrorStats, LoopMetrics, error_stats
from .plant import (
    DEFAULT_CONTROLLER,
    ControlOutputLike,
    ReferenceFn,
    VisionPlant,
    default_stepper_factory,
    scenario_reference_fn,
)
from .predictor import LatencyPredictor
from .trace import LoopTrace

__all__ = [
    "DEFAULT_CONTROLLER",
    "DEFAULT_LIVE_ADDRESS",
    "ControlOutputLike",
    "ErrorStats",
    "EstimatingPlant",
    "LatencyPredictor",
    "LiveOptions",
    "LoopComparison",
    "LoopConfig",
    "LoopLive",
    "LoopMetrics",
    "LoopTrace",
    "ReferenceFn",
    "VisionPlant",
    "auto_camera",
    "compare_feedback",
    "comparison_figure",
    "default_stepper_factory",
    "error_stats",
    "frame_camera",
    "odometry_step",
    "run_loop",
    "run_loop_estimated",
    "scenario_reference_fn",
]

"""Vision feedback against perfect state feedback on the same plant: both runs, their
:class:`~.loop_metrics.LoopMetrics` and the camera that was used."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..camera import Camera
from ..geometry import wrap_angle
from .camera_placement import frame_camera
from .config import LoopConfig
from .loop import run_loop
from .loop_figures import comparison_figure
from .loop_metrics import LoopMetrics, error_stats, tracking_reference
from .plant import FloatArray, ReferenceFn, VisionPlant
from .trace import LoopTrace

if TYPE_CHECKING:
    from .live import LoopLive
    from .live_options import LiveOptions

__all__ = ["LoopComparison", "compare_feedback"]


@dataclass(frozen=True)
class LoopComparison:
    """Vision-in-the-loop vs perfect feedback: traces, the metrics of each run (perfect first)
    and the camera. ``reference`` says what the tracking errors were measured against."""

    perfect: LoopTrace
    vision: LoopTrace
    camera: Camera
    config: LoopConfig
    metrics: tuple[LoopMetrics, LoopMetrics]
    reference: str
    reference_fn: ReferenceFn

    @property
    def rows(self) -> list[dict[str, Any]]:
        """The metrics as dicts, one per run (the table's rows)."""
        return [m.as_row() for m in self.metrics]

    def markdown(self, columns: Sequence[str] | None = None) -> str:
        """The table as Markdown (all columns, or the given ones)."""
        rows = self.rows
        cols = list(columns or rows[0].keys())
        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for r in rows]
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


def _rms(a: FloatArray) -> float:
    return float(np.sqrt(np.mean(a**2))) if a.size else math.nan


def compare_feedback(
    make_stepper: Callable[[], VisionPlant],
    cfg: LoopConfig | None = None,
    reference_fn: ReferenceFn | None = None,
    live: bool | str | LiveOptions | LoopLive | None = None,
) -> LoopComparison:
    """Run perfect feedback, then vision feedback, and tabulate tracking and estimation errors.

    The tracking errors are against ``reference_fn``, by default the plant's ``reference``.
    Without ``cfg.camera`` a straight-down camera is placed to see the initial state, the
    reference over the run and the perfect-feedback trajectory.

    ``live`` (as :func:`~.loop.run_loop`'s) serves the vision run, the camera loop; the server
    is bound before the perfect-feedback run, so an address in use fails before any run.
    """
    from .live import serving

    cfg = cfg or LoopConfig()
    with serving(live) as server:
        return _compare(make_stepper, cfg, reference_fn, server)


def _compare(
    make_stepper: Callable[[], VisionPlant],
    cfg: LoopConfig,
    reference_fn: ReferenceFn | None,
    live: LoopLive | None,
) -> LoopComparison:
    st0 = make_stepper()
    reference = "the given reference" if reference_fn is not None else "the plant's reference"
    ref_fn = st0.reference if reference_fn is None else reference_fn
    perfect = run_loop(make_stepper, cfg, "perfect", reference_fn=ref_fn)
    cam = cfg.camera or frame_camera(cfg, st0, perfect, ref_fn)
    vision = run_loop(make_stepper, cfg, "vision", camera=cam, reference_fn=ref_fn, live=live)
    pa, va = perfect.arrays(), vision.arrays()
    settle = cfg.settle_start_s
    p_ref = tracking_reference(perfect, ref_fn)
    v_ref = tracking_reference(vision, ref_fn)
    n = min(len(pa["q_true"]), len(va["q_true"]))
    dev = error_stats(va["q_true"][:n], pa["q_true"][:n])
    est = va["frame_q_est"]
    ok = np.isfinite(est).all(axis=1)
    e_est = np.linalg.norm(est[ok, :2] - va["frame_q_true"][ok, :2], axis=1) * 1e3
    e_h = np.degrees(np.abs(wrap_angle(est[ok, 2:] - va["frame_q_true"][ok, 2:])))
    ue = va["frame_u_est"][ok][1:] - va["frame_u_true"][ok][1:]
    perfect_row = LoopMetrics.tracking(
        "perfect state",
        len(perfect.frame_t_s),
        0,
        perfect.failure,
        error_stats(pa["q_true"], p_ref),
        error_stats(pa["q_true"], p_ref, pa["t_s"] >= settle - 1e-9),
    )
    vision_row = LoopMetrics.tracking(
        f"vision ({cfg.period_s * 1e3:.0f} ms, {cfg.latency_s * 1e3:.0f} ms late)",
        len(vision.frame_t_s),
        vision.dropped_frames,
        vision.failure,
        error_stats(va["q_true"], v_ref),
        error_stats(va["q_true"], v_ref, va["t_s"] >= settle - 1e-9),
        dev_pos_rms_mm=dev.pos_rms_mm,
        dev_pos_max_mm=dev.pos_max_mm,
        dev_th1_rms_deg=dev.th1_rms_deg,
        dev_th0_rms_deg=dev.th0_rms_deg,
        est_pos_rms_mm=_rms(e_est),
        est_heading_rms_deg=_rms(e_h),
        est_u1_rms_mps=_rms(ue[:, 0]) if ue.size else math.nan,
        est_u2_rms_radps=_rms(ue[:, 1]) if ue.size else math.nan,
    )
    return LoopComparison(perfect, vision, cam, cfg, (perfect_row, vision_row), reference, ref_fn)

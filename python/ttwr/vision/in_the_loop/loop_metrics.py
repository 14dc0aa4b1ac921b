"""The metrics of a vision-in-the-loop comparison, as a frozen dataclass per run: tracking
errors against the reference, the vision run's deviation from perfect feedback and the
estimation errors of the camera."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..geometry import wrap_angle
from .plant import FloatArray, ReferenceFn
from .trace import LoopTrace

__all__ = ["ErrorStats", "LoopMetrics", "error_stats", "tracking_reference"]

_NAN = math.nan


@dataclass(frozen=True)
class ErrorStats:
    """Errors of a trajectory against a reference at the same instants: the trailer axle
    position [mm] and the two headings [°], RMS and maximum (NaN when nothing is comparable)."""

    pos_rms_mm: float = _NAN
    pos_max_mm: float = _NAN
    th1_rms_deg: float = _NAN
    th1_max_deg: float = _NAN
    th0_rms_deg: float = _NAN
    th0_max_deg: float = _NAN


def error_stats(
    q: FloatArray, q_ref: FloatArray, mask: NDArray[np.bool_] | None = None
) -> ErrorStats:
    """:class:`ErrorStats` of ``q`` (n, 4) against ``q_ref`` (n, 4) over the rows where both are
    finite (and ``mask`` holds)."""
    ok = np.isfinite(q_ref).all(axis=1) & np.isfinite(q).all(axis=1)
    if mask is not None:
        ok &= mask
    if not ok.any():
        return ErrorStats()
    e_pos = np.linalg.norm(q[ok, :2] - q_ref[ok, :2], axis=1) * 1e3
    e_th = np.degrees(np.abs(wrap_angle(q[ok, 2:] - q_ref[ok, 2:])))
    return ErrorStats(
        pos_rms_mm=float(np.sqrt(np.mean(e_pos**2))),
        pos_max_mm=float(e_pos.max()),
        th1_rms_deg=float(np.sqrt(np.mean(e_th[:, 0] ** 2))),
        th1_max_deg=float(e_th[:, 0].max()),
        th0_rms_deg=float(np.sqrt(np.mean(e_th[:, 1] ** 2))),
        th0_max_deg=float(e_th[:, 1].max()),
    )


def tracking_reference(trace: LoopTrace, reference_fn: ReferenceFn) -> FloatArray:
    """The reference (n, 4) at the trace's control instants."""
    t = np.asarray(trace.t_s)
    return np.array([reference_fn(float(tk)) for tk in t]).reshape(-1, 4)


@dataclass(frozen=True)
class LoopMetrics:
    """One row of a comparison: which ``feedback``, ``frames`` run, ``dropped`` frames (no OK
    pose), ``failure`` (``"-"`` for none); tracking errors over the whole run (``pos_rms_mm`` …
    ``th0_max_deg``) and over ``t >= settle_s`` (``ss_`` prefix); the deviation from the
    perfect-feedback run at the same instants (``dev_*``); the camera's estimation errors
    (``est_*``). NaN where a value does not apply (the perfect run has no deviation)."""

    feedback: str
    frames: int
    dropped: int
    failure: str
    pos_rms_mm: float
    pos_max_mm: float
    th1_rms_deg: float
    th1_max_deg: float
    th0_rms_deg: float
    th0_max_deg: float
    ss_pos_rms_mm: float
    ss_pos_max_mm: float
    ss_th1_rms_deg: float
    ss_th1_max_deg: float
    ss_th0_rms_deg: float
    ss_th0_max_deg: float
    dev_pos_rms_mm: float = _NAN
    dev_pos_max_mm: float = _NAN
    dev_th1_rms_deg: float = _NAN
    dev_th0_rms_deg: float = _NAN
    est_pos_rms_mm: float = _NAN
    est_heading_rms_deg: float = _NAN
    est_u1_rms_mps: float = _NAN
    est_u2_rms_radps: float = _NAN

    @classmethod
    def tracking(
        cls,
        feedback: str,
        frames: int,
        dropped: int,
        failure: str | None,
        whole: ErrorStats,
        settled: ErrorStats,
        **others: float,
    ) -> LoopMetrics:
        """A row from its tracking errors over the whole run and after settling."""
        ss = {f"ss_{k}": v for k, v in asdict(settled).items()}
        return cls(feedback, frames, dropped, failure or "-", **asdict(whole), **ss, **others)

    def as_row(self) -> dict[str, Any]:
        """The fields as a dict (the table's columns, in order)."""
        return asdict(self)

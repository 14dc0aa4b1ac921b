"""One run of the camera loop as it was sampled (:class:`LoopTrace`), and the check that a
duration is a whole number of plant steps: what the loops (:mod:`.loop`, :mod:`.estimated`) and
their metrics and figures share."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .plant import FloatArray

__all__ = ["LoopTrace", "period_steps"]


@dataclass
class LoopTrace:
    """Samples of one run at the control instants (and the frame instants for estimates).

    ``tau_nm`` is the torque latched at each control instant (the previous one, zero at first,
    where the controller did not run)."""

    mode: str
    t_s: list[float] = field(default_factory=list)
    q_true: list[FloatArray] = field(default_factory=list)
    q_ref: list[FloatArray | None] = field(default_factory=list)
    frame_t_s: list[float] = field(default_factory=list)
    frame_q_true: list[FloatArray] = field(default_factory=list)
    frame_u_true: list[FloatArray] = field(default_factory=list)
    frame_q_est: list[FloatArray | None] = field(default_factory=list)
    frame_u_est: list[FloatArray | None] = field(default_factory=list)
    tau_nm: list[FloatArray] = field(default_factory=list)
    dropped_frames: int = 0
    failure: str | None = None

    def record_frame(self, t_s: float, q_true: FloatArray, u_true: FloatArray) -> None:
        """Records a frame instant: its time and the true state the frame shows."""
        self.frame_t_s.append(t_s)
        self.frame_q_true.append(q_true)
        self.frame_u_true.append(u_true)

    def record_control(
        self, t_s: float, q_true: FloatArray, q_ref: FloatArray, tau_nm: FloatArray
    ) -> None:
        """Records a control instant: its time, the true and the reference configuration, and the
        torque latched there."""
        self.t_s.append(t_s)
        self.q_true.append(q_true)
        self.q_ref.append(q_ref)
        self.tau_nm.append(tau_nm)

    def arrays(self) -> dict[str, FloatArray]:
        """The samples as arrays (missing estimates/references as NaN rows)."""

        def stack(xs: Sequence[FloatArray | None], n: int) -> FloatArray:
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
            "tau_nm": stack(self.tau_nm, 2),
        }


def period_steps(duration_s: float, dt_s: float, what: str) -> float:
    """``duration_s`` as a whole number of plant steps ``dt_s`` (a :class:`ConfigError` if it is
    not one)."""
    n = duration_s / dt_s
    if abs(n - round(n)) > 1e-6:
        raise ConfigError(f"{what} = {duration_s} s is not a multiple of the plant step {dt_s} s")
    return round(n) * dt_s

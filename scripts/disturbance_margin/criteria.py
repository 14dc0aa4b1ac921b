"""Whether a run passes: the criteria the margin is searched with."""

from __future__ import annotations

from collections.abc import Callable

from .runs import Point


def survives(p: Point) -> bool:
    """The default criterion: the run reached its 50 s."""
    return p.survived


def tracks(max_rms_ey_m: float) -> Callable[[Point], bool]:
    """The criterion “survived and RMS e_y over 40–50 s below ``max_rms_ey_m``” (a run the
    supervisor keeps alive in recovery, metres off the path, survives but does not track)."""

    def ok(p: Point) -> bool:
        return bool(
            p.survived
            and p.window_complete
            and p.rms_ey_40_50 is not None
            and p.rms_ey_40_50 < max_rms_ey_m
        )

    return ok

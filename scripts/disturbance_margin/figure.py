"""The figure of a margin search: every run's outcome against the amplitude A, with the
margins, and the RMS e_y over 40–50 s of the surviving runs against A."""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from .criteria import tracks
from .runs import CASE1_AMPLITUDE, Pair
from .search import Margin

if TYPE_CHECKING:
    from matplotlib.axes import Axes

_COLORS = {"fldc": "tab:blue", "rafldc-sat": "tab:orange", "robust": "tab:green"}


def figure(
    res: dict[Pair, Margin],
    path: str | os.PathLike[str],
    a_max: float,
    tracking: dict[Pair, Margin] | None = None,
    track_mm: float | None = None,
) -> bool:
    """Survived/failed against A per controller and mode (with the survival margin and, if
    given, the tracking margin), and RMS e_y over 40–50 s against A (log axis), saved to
    ``path``; False if matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(11, 8.5), sharex=True)
    labels = []
    for row, (pair, mg) in enumerate(res.items()):
        labels.append(f"{pair[0]}, {pair[1]}")
        _draw_outcomes(ax0, row, mg, track_mm)
        _draw_margins(ax0, row, mg, tracking.get(pair) if tracking else None)
        _draw_rms(ax1, pair, mg)
    _finish_outcomes(ax0, labels, bool(tracking), track_mm)
    _finish_rms(ax1, a_max, track_mm)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _draw_outcomes(ax0: Axes, row: int, mg: Margin, track_mm: float | None) -> None:
    """Row ``row`` of the top axes: each run tracking (o), surviving off the path (^), or
    failed (x); without ``track_mm`` every surviving run counts as tracking."""
    a = np.array([p.amplitude for p in mg.points])
    sv = np.array([p.survived for p in mg.points])
    good = np.array([tracks((track_mm or math.inf) * 1e-3)(p) for p in mg.points])
    far = sv & ~good
    ax0.plot(a[good], np.full(good.sum(), row), "o", color="tab:green", ms=4)
    ax0.plot(a[far], np.full(far.sum(), row), "^", color="tab:orange", ms=4)
    ax0.plot(a[~sv], np.full((~sv).sum(), row), "x", color="tab:red", ms=5)


def _draw_margins(ax0: Axes, row: int, mg: Margin, tm: Margin | None) -> None:
    """The survival margin (black |) on row ``row`` and the tracking margin ``tm`` (purple |)
    where it differs, each with its value."""
    if mg.margin is not None:
        ax0.plot([mg.margin], [row], "|", color="k", ms=16, mew=2)
        ax0.annotate(
            f"{mg.margin:.3f}",
            (mg.margin, row),
            xytext=(3, 7),
            textcoords="offset points",
            fontsize=8,
        )
    if tm is not None and tm.margin is not None and tm.margin != mg.margin:
        ax0.plot([tm.margin], [row], "|", color="tab:purple", ms=16, mew=2)
        ax0.annotate(
            f"{tm.margin:.3f}",
            (tm.margin, row),
            xytext=(3, -12),
            textcoords="offset points",
            fontsize=8,
            color="tab:purple",
        )


def _draw_rms(ax1: Axes, pair: Pair, mg: Margin) -> None:
    """The RMS e_y over 40–50 s of the pair's surviving runs against A, in mm (log axis:
    floored at 1 µm so that a zero still shows)."""
    c, m = pair
    ok_pts = [p for p in mg.points if p.survived and p.rms_ey_40_50 is not None]
    if ok_pts:
        ax1.semilogy(
            [p.amplitude for p in ok_pts],
            [max(p.rms_ey_40_50 or 0.0, 1e-6) * 1e3 for p in ok_pts],
            ".-" if m == "continuous" else ".--",
            color=_COLORS.get(c),
            label=f"{c}, {m}",
            lw=1,
            ms=4,
        )


def _finish_outcomes(
    ax0: Axes, labels: list[str], with_tracking: bool, track_mm: float | None
) -> None:
    """The top axes' rows, case 1's A, legend (empty plots give its entries) and title."""
    ax0.set_yticks(range(len(labels)), labels)
    ax0.set_ylim(-0.7, len(labels) + 0.4)
    ax0.axvline(CASE1_AMPLITUDE, color="grey", ls=":", lw=1)
    if track_mm is not None:
        ax0.plot([], [], "o", color="tab:green", label=f"survived, RMS e_y 40–50 < {track_mm:g} mm")
        ax0.plot([], [], "^", color="tab:orange", label=f"survived, RMS e_y ≥ {track_mm:g} mm")
    else:
        ax0.plot([], [], "o", color="tab:green", label="survived 50 s")
    ax0.plot([], [], "x", color="tab:red", label="failed")
    ax0.plot([], [], "|", color="k", ms=10, mew=2, label="survival margin")
    if with_tracking:
        ax0.plot([], [], "|", color="tab:purple", ms=10, mew=2, label="tracking margin")
    ax0.legend(fontsize=7, loc="upper center", ncol=6, handletextpad=0.3, columnspacing=1.0)
    ax0.set_title("paper-case1 with D = A·[sin(t/5), sin(t/15)] N·m from 25 s")
    ax0.grid(True, axis="x", alpha=0.3)


def _finish_rms(ax1: Axes, a_max: float, track_mm: float | None) -> None:
    """The bottom axes' case 1 line, tracking threshold, labels, limits and legend."""
    ax1.axvline(CASE1_AMPLITUDE, color="grey", ls=":", lw=1, label="case 1 (A = 0.65)")
    if track_mm is not None:
        ax1.axhline(track_mm, color="tab:purple", ls=":", lw=1, label=f"{track_mm:g} mm")
    ax1.set_xlabel("disturbance amplitude A [N·m]")
    ax1.set_ylabel("RMS e_y over 40–50 s [mm]")
    ax1.set_title("lateral tracking error of the surviving runs")
    ax1.set_xlim(-0.03, a_max + 0.03)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)

"""Says on a figure where and why each run that stopped early stopped.

A run that stopped at t = 0 draws nothing at all; without a word on the figure its axes look
broken. So every figure lists each stopped run with its ``t_end`` and its ``failure`` text in a
box under the axes, every time axis gets a vertical line at each ``t_end``, and the path
figure a cross at the last pose.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ttwr.plot._run import Run
from ttwr.plot._style import style

#: ``gid`` of the figure text that lists the stopped runs (tests and tools find it by it).
NOTE_GID = "ttwr-stopped-note"
#: ``gid`` of each vertical line at a stopped run's ``t_end``.
T_END_GID = "ttwr-stopped-at"
#: ``gid`` of each last-pose marker in a path axes.
LAST_POSE_GID = "ttwr-last-pose"

_FONT_PT = 7.5


def stopped(runs: Iterable[Run]) -> list[Run]:
    """The runs that did not reach their end."""
    return [r for r in runs if not r.survived]


def note_text(runs: Sequence[Run], width_chars: int = 150) -> str:
    """One line per stopped run (wrapped at ``width_chars``): the controller, ``t_end`` and the
    recorded reason."""
    lines = []
    for r in stopped(runs):
        reason = r.stop_reason
        if r.samples == 0:
            line = f"{r.controller} stopped before its first sample: {reason}"
        elif reason.startswith("t = "):
            line = f"{r.controller} stopped at {reason}"  # the reason begins with the time
        else:
            line = f"{r.controller} stopped at t = {r.t_end_s:.3f} s: {reason}"
        lines.append(textwrap.fill(line, width_chars, subsequent_indent="    "))
    return "\n".join(lines)


def annotate_figure(fig: Figure, runs: Sequence[Run]) -> None:
    """Puts the :func:`note_text` box under the axes, making room for it (nothing when every
    run reached its end)."""
    # an average glyph of the sans-serif font is about 0.55 em wide
    width_chars = int(0.95 * fig.get_figwidth() * 72.0 / (0.55 * _FONT_PT))
    text = note_text(runs, width_chars)
    if not text:
        return
    n_lines = text.count("\n") + 1
    height_in = fig.get_figheight()
    bottom = min(0.45, (0.22 + 0.15 * n_lines) / height_in)
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.set(rect=(0.0, bottom, 1.0, 1.0 - bottom))  # type: ignore[call-arg]
    fig.text(
        0.01,
        bottom * 0.5,
        text,
        ha="left",
        va="center",
        fontsize=_FONT_PT,
        color="darkred",
        gid=NOTE_GID,
        bbox={"boxstyle": "round", "facecolor": "mistyrose", "edgecolor": "darkred"},
    )


def mark_t_end(ax: Axes, runs: Sequence[Run]) -> None:
    """A vertical line in each stopped run's colour at its ``t_end`` on time axes ``ax``."""
    for r in stopped(runs):
        ax.axvline(
            r.t_end_s, color=style(r.controller).color, lw=1.0, ls=(0, (2, 2)), alpha=0.9,
            zorder=3.0, gid=T_END_GID,
        )  # fmt: skip


def mark_last_pose(ax: Axes, runs: Sequence[Run]) -> None:
    """A cross in each stopped run's colour at its last (x, y) on path axes ``ax``; the wider a
    controller's line, the larger its cross and the lower it is drawn, so crosses at one pose
    (runs that all stopped at the start) nest instead of hiding each other."""
    for r in stopped(runs):
        if r.last_xy_m is None:
            continue
        x, y = r.last_xy_m
        s = style(r.controller)
        ax.plot(
            [x], [y], marker="X", ms=6.0 + 2.5 * s.width_pt, ls="none", color=s.color,
            markeredgecolor="k", zorder=4.0 + s.zorder, gid=LAST_POSE_GID,
            label=f"{r.controller}: last pose (t = {r.t_end_s:.2f} s)",
        )  # fmt: skip


#: ``gid`` of the text in an axes that has no sample of any run to draw.
EMPTY_GID = "ttwr-no-samples"


def note_if_empty(ax: Axes, runs: Sequence[Run], no_runs: str = "no runs to draw") -> None:
    """Says inside ``ax`` that there is nothing to draw when no run has a sample (``no_runs``
    when there is no run at all), so that empty axes never look like a broken plot."""
    if any(r.samples for r in runs):
        return
    text = "no samples: every run stopped before its first sample (see below)" if runs else no_runs
    ax.text(
        0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=9,
        color="darkred", wrap=True, gid=EMPTY_GID,
    )  # fmt: skip

"""The paper's figures (Figs. 4–9) and a one-page overview, from :class:`SimResult` objects.

Every function takes the runs to compare (FLDC against RAFLDC, as the paper does) and returns
the :class:`matplotlib.figure.Figure`. Each figure is built from the panel functions below, so
the overview draws exactly what the single figures draw. On every figure a run that stopped
early says where and why (:mod:`ttwr.plot._stopped`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ttwr.plot._run import Run, views
from ttwr.plot._scale import fit_y_scale
from ttwr.plot._stopped import annotate_figure, mark_last_pose, mark_t_end, note_if_empty
from ttwr.plot._style import REFERENCE, style
from ttwr.result import SimResult

_COORDS = (
    ("x", "x [m]"),
    ("y", "y [m]"),
    ("θ1", "θ1 [rad]"),
    ("θ0", "θ0 [rad]"),
)
_ERRORS = ("e_x [m]", "e_y [m]", "e_θ1 [rad]", "e_θ0 [rad]")
_WHEELS = ("right", "left")
#: Controllers whose γ̂ and ρ̂ stay zero: the estimates figure leaves them out.
_NOT_ADAPTIVE = frozenset({"fldc", "robust"})


def _figure(nrows: int, ncols: int, size: tuple[float, float]) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _label(r: Run) -> str:
    return r.controller if r.survived else f"{r.controller} (stopped at {r.t_end_s:.2f} s)"


def _unwrap(a: np.ndarray) -> np.ndarray:
    return np.unwrap(a) if a.size else a


def _series(ax: Axes, r: Run, t: np.ndarray, y: np.ndarray) -> None:
    """One run's time series in its controller's style."""
    ax.plot(t, y, label=_label(r), **style(r.controller).kwargs(len(t)))


def _longest(runs: Sequence[Run]) -> Run | None:
    """The run with the most samples: its reference covers every other run's time span."""
    best = max(runs, key=lambda r: r.samples, default=None)
    return best if best is not None and best.samples else None


def _time_axes(
    ax: Axes, runs: Sequence[Run], ylabel: str, title: str, no_runs: str = "no runs to draw"
) -> None:
    """Labels a time axes and marks where stopped runs stopped."""
    mark_t_end(ax, runs)
    note_if_empty(ax, runs, no_runs)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)


def draw_path(ax: Axes, runs: Sequence[Run]) -> None:
    """The reference path of P1 and each run's path, a cross where a stopped run ended."""
    ref = _longest(runs)
    if ref is not None:
        ax.plot(ref.q_ref[:, 0], ref.q_ref[:, 1], label="reference P1", **REFERENCE)
    for r in runs:
        ax.plot(r.q[:, 0], r.q[:, 1], label=_label(r), **style(r.controller).kwargs(r.samples))
    mark_last_pose(ax, runs)
    note_if_empty(ax, runs)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def draw_coordinate(ax: Axes, runs: Sequence[Run], i: int) -> None:
    """Coordinate ``i`` of (x, y, θ1, θ0) of each run against the reference (angles unwrapped)."""
    name, ylabel = _COORDS[i]

    def shown(a: np.ndarray) -> np.ndarray:
        return _unwrap(a) if i >= 2 else a

    ref = _longest(runs)
    if ref is not None:
        ax.plot(ref.t_s, shown(ref.q_ref[:, i]), label="reference", **REFERENCE)
    for r in runs:
        _series(ax, r, r.t_s, shown(r.q[:, i]))
    _time_axes(ax, runs, ylabel, f"({'abcd'[i]}) tracking of {name}")


def draw_error(ax: Axes, runs: Sequence[Run], i: int) -> None:
    """Tracking error ``i`` of (e_x, e_y, e_θ1, e_θ0), frame of (13), angles wrapped."""
    for r in runs:
        _series(ax, r, r.t_s, r.e[:, i])
    ax.axhline(0.0, color="k", lw=0.5)
    _time_axes(ax, runs, _ERRORS[i], f"({'abcd'[i]}) {_ERRORS[i].split(' ')[0]}")


def draw_torque(ax: Axes, runs: Sequence[Run], i: int) -> None:
    """The applied torque of wheel ``i`` (0 right, 1 left) of each run."""
    for r in runs:
        _series(ax, r, r.t_s, r.tau_nm[:, i])
    wheel = _WHEELS[i]
    _time_axes(ax, runs, f"τ_{wheel} [N·m]", f"({'ab'[i]}) {wheel} wheel actuator torque")


def draw_estimate(ax: Axes, runs: Sequence[Run], series: Sequence[np.ndarray], name: str) -> str:
    """``series[k]`` (an estimate of ``runs[k]``) against time, on a symlog axis where they span
    decades; returns the y scale chosen."""
    for r, values in zip(runs, series, strict=True):
        _series(ax, r, r.t_s, values)
    scale = fit_y_scale(ax, series)
    no_runs = "no adaptive run to draw (FLDC and robust adapt no bound)"
    _time_axes(ax, runs, f"{name} [-]", f"{name} ({scale} axis)", no_runs)
    return scale


def _legend(ax: Axes) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8)


def path(
    runs: Sequence[SimResult], title: str = "Fig. 4: reference path and robot paths"
) -> Figure:
    """Fig. 4: the desired path of P1 and the paths each controller drove."""
    rs = views(runs)
    fig, ax = _figure(1, 1, (6.5, 6.0))
    draw_path(ax[0, 0], rs)
    _legend(ax[0, 0])
    ax[0, 0].set_title(title)
    annotate_figure(fig, rs)
    return fig


def _four_panels(
    runs: Sequence[SimResult], title: str, draw: Callable[[Axes, Sequence[Run], int], None]
) -> Figure:
    """A 2×2 figure of the four coordinates (x, y, θ1, θ0 or their errors), one ``draw`` each."""
    rs = views(runs)
    fig, ax = _figure(2, 2, (11.0, 7.0))
    for i in range(4):
        draw(ax[i // 2, i % 2], rs, i)
    _legend(ax[0, 0])
    fig.suptitle(title)
    annotate_figure(fig, rs)
    return fig


def tracking(runs: Sequence[SimResult], title: str = "Tracking of x, y, θ1, θ0") -> Figure:
    """Figs. 6 and 8: the four coordinates of each run against the reference."""
    return _four_panels(runs, title, draw_coordinate)


def errors(runs: Sequence[SimResult], title: str = "Fig. 9: tracking errors") -> Figure:
    """Fig. 9: the tracking errors e_x, e_y, e_θ1, e_θ0 (frame of (13), angles wrapped)."""
    return _four_panels(runs, title, draw_error)


def torques(runs: Sequence[SimResult], title: str = "Fig. 7: wheel torques") -> Figure:
    """Fig. 7: the applied right and left wheel torques of each run."""
    rs = views(runs)
    fig, ax = _figure(2, 1, (10.0, 6.5))
    for i in range(2):
        draw_torque(ax[i, 0], rs, i)
    _legend(ax[0, 0])
    fig.suptitle(title)
    annotate_figure(fig, rs)
    return fig


def estimates(
    runs: Sequence[SimResult], title: str = "Fig. 5: estimated upper-bound parameters"
) -> Figure:
    """Fig. 5: the adaptive estimates γ̂0..γ̂3 of each adaptive run, and ρ̂ where the runs logged
    it (MCAP logs); each axis is symlog where its data span decades. FLDC and robust, whose
    γ̂ and ρ̂ are zero throughout (they adapt no bound), are left out."""
    rs = [r for r in views(runs) if r.controller not in _NOT_ADAPTIVE]
    with_rho = [r for r in rs if r.rho is not None]
    fig, ax = _figure(3 if with_rho else 2, 2, (11.0, 10.0 if with_rho else 7.0))
    for i in range(4):
        a = ax[i // 2, i % 2]
        draw_estimate(a, rs, [r.gamma_hat[:, i] for r in rs], f"γ̂{i}")
        _legend(a)
    if with_rho:
        draw_estimate(ax[2, 0], with_rho, [r.rho for r in with_rho if r.rho is not None], "ρ̂")
        _legend(ax[2, 0])
        ax[2, 1].set_axis_off()
    fig.suptitle(title)
    annotate_figure(fig, rs)
    return fig


#: The overview's axes: the path on the left, errors and torques in a grid beside it.
OVERVIEW_MOSAIC = (
    ("path", "e_x", "e_y"),
    ("path", "e_θ1", "e_θ0"),
    ("path", "τ_right", "τ_left"),
)


def overview(runs: Sequence[SimResult], title: str = "Overview") -> Figure:
    """One page per scenario, as the paper's Figs. 4–9 show it: the paths (Fig. 4), the
    tracking errors (Fig. 9) and the wheel torques (Fig. 7) of every controller. Axes are
    named by :data:`OVERVIEW_MOSAIC` (``fig.axes[k].get_label()``)."""
    rs = views(runs)
    fig = Figure(figsize=(16.0, 9.0), layout="constrained")
    named = fig.subplot_mosaic([list(row) for row in OVERVIEW_MOSAIC], width_ratios=(1.3, 1.0, 1.0))
    for name, ax in named.items():
        ax.set_label(name)
    draw_path(named["path"], rs)
    named["path"].set_title("reference and robot paths (Fig. 4)")
    _legend(named["path"])
    for i, key in enumerate(("e_x", "e_y", "e_θ1", "e_θ0")):
        draw_error(named[key], rs, i)
    for i, key in enumerate(("τ_right", "τ_left")):
        draw_torque(named[key], rs, i)
    fig.suptitle(title)
    annotate_figure(fig, rs)
    return fig

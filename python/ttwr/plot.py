"""The paper's figures (Figs. 4–9) from :class:`SimResult` objects or MCAP logs (matplotlib).

Every function takes the runs to compare (FLDC against RAFLDC, as the paper does) and returns
the :class:`matplotlib.figure.Figure`; :func:`paper_figures` renders all of them for a whole
``ttwr-sim paper`` output folder.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ttwr.result import SimResult

_STYLE = {
    "fldc": ("tab:orange", "--"),
    "rafldc": ("tab:red", ":"),
    "rafldc-sat": ("tab:blue", "-"),
    "robust": ("tab:green", "-."),
}
_COORDS = (
    ("x", "x [m]"),
    ("y", "y [m]"),
    ("θ1", "θ1 [rad]"),
    ("θ0", "θ0 [rad]"),
)


def _figure(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (8.0, 5.0)):  # type: ignore[no-untyped-def]
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, constrained_layout=True)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _label(r: SimResult) -> str:
    tail = "" if r.survived else f" (stopped at {float(r.metrics['t_end']):.2f} s)"
    return f"{r.controller}{tail}"


def _style(r: SimResult) -> tuple[str, str]:
    return _STYLE.get(r.controller, ("tab:gray", "-"))


def _unwrap(a: np.ndarray) -> np.ndarray:
    return np.unwrap(a) if a.size else a


def path(runs: Sequence[SimResult], title: str = "Fig. 4: reference path and robot paths"):  # type: ignore[no-untyped-def]
    """Fig. 4: the desired path of P1 and the paths each controller drove."""
    fig, ax = _figure(size=(6.5, 6.0))
    a = ax[0, 0]
    if runs:
        ref = runs[0].q_ref
        a.plot(ref[:, 0], ref[:, 1], color="tab:green", lw=2.0, label="reference P1")
    for r in runs:
        c, ls = _style(r)
        a.plot(r.q[:, 0], r.q[:, 1], color=c, ls=ls, lw=1.2, label=_label(r))
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(True, alpha=0.3)
    a.legend(loc="best", fontsize=8)
    a.set_title(title)
    return fig


def tracking(runs: Sequence[SimResult], title: str = "Tracking of x, y, θ1, θ0"):  # type: ignore[no-untyped-def]
    """Figs. 6 and 8: the four coordinates of each run against the reference."""
    fig, ax = _figure(2, 2, size=(11.0, 7.0))
    for i, (name, ylabel) in enumerate(_COORDS):
        a = ax[i // 2, i % 2]
        if runs:
            ref = runs[0].q_ref[:, i]
            a.plot(
                runs[0].t,
                _unwrap(ref) if i >= 2 else ref,
                color="tab:green",
                lw=2.0,
                label="reference",
            )
        for r in runs:
            c, ls = _style(r)
            v = r.q[:, i]
            a.plot(r.t, _unwrap(v) if i >= 2 else v, color=c, ls=ls, lw=1.1, label=_label(r))
        a.set_xlabel("t [s]")
        a.set_ylabel(ylabel)
        a.set_title(f"({'abcd'[i]}) tracking of {name}")
        a.grid(True, alpha=0.3)
    ax[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return fig


def errors(runs: Sequence[SimResult], title: str = "Fig. 9: tracking errors"):  # type: ignore[no-untyped-def]
    """Fig. 9: the tracking errors e_x, e_y, e_θ1, e_θ0 (frame of (13), angles wrapped)."""
    fig, ax = _figure(2, 2, size=(11.0, 7.0))
    labels = ("e_x [m]", "e_y [m]", "e_θ1 [rad]", "e_θ0 [rad]")
    for i, ylabel in enumerate(labels):
        a = ax[i // 2, i % 2]
        for r in runs:
            c, ls = _style(r)
            a.plot(r.t, r.e[:, i], color=c, ls=ls, lw=1.1, label=_label(r))
        a.axhline(0.0, color="k", lw=0.5)
        a.set_xlabel("t [s]")
        a.set_ylabel(ylabel)
        a.set_title(f"({'abcd'[i]}) {ylabel.split(' ')[0]}")
        a.grid(True, alpha=0.3)
    ax[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return fig


def torques(runs: Sequence[SimResult], title: str = "Fig. 7: wheel torques"):  # type: ignore[no-untyped-def]
    """Fig. 7: the applied right and left wheel torques of each run."""
    fig, ax = _figure(2, 1, size=(10.0, 6.5))
    for i, wheel in enumerate(("right", "left")):
        a = ax[i, 0]
        for r in runs:
            c, ls = _style(r)
            a.plot(r.t, r.tau[:, i], color=c, ls=ls, lw=1.0, label=_label(r))
        a.set_xlabel("t [s]")
        a.set_ylabel(f"τ_{wheel} [N·m]")
        a.set_title(f"({'ab'[i]}) {wheel} wheel actuator torque")
        a.grid(True, alpha=0.3)
    ax[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return fig


def estimates(runs: Sequence[SimResult], title: str = "Fig. 5: estimated upper-bound parameters"):  # type: ignore[no-untyped-def]
    """Fig. 5: the adaptive estimates γ̂0..γ̂3 of each RAFLDC run."""
    fig, ax = _figure(2, 2, size=(11.0, 7.0))
    for i in range(4):
        a = ax[i // 2, i % 2]
        for r in runs:
            if r.controller == "fldc":
                continue
            c, ls = _style(r)
            a.plot(r.t, r.gamma_hat[:, i], color=c, ls=ls, lw=1.1, label=_label(r))
        a.set_xlabel("t [s]")
        a.set_ylabel(f"γ̂{i} [-]")
        a.set_title(f"γ̂{i}")
        a.grid(True, alpha=0.3)
        if a.get_lines():
            a.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return fig


_NAME = re.compile(r"^(?P<scenario>.+)__(?P<controller>[a-z-]+)__(?P<mode>[a-z]+)\.mcap$")

#: Which figure of the paper each scenario's plots stand for.
_PAPER_FIGURES = {
    "paper-case1": (
        "Fig. 6: tracking, case 1",
        "Fig. 7: torques, case 1",
        "Fig. 5: estimates, case 1",
    ),
    "paper-case2": ("Fig. 8: tracking, case 2 (large initial mismatch)", None, None),
    "paper-case3": ("Tracking, case 3 (off-axle)", None, None),
}


def load_runs(
    folder: str | os.PathLike[str], unreadable: list[tuple[Path, str]] | None = None
) -> dict[str, list[SimResult]]:
    """Every ``SCENARIO__CONTROLLER__MODE.mcap`` in ``folder``, grouped by scenario and mode.

    A log that cannot be read raises :class:`ttwr.TtwrError`, unless ``unreadable`` is a list:
    then it is skipped and ``(path, reason)`` appended there. A truncated log (a killed run) is
    read as far as it goes."""
    from ttwr._ttwr import TtwrError
    from ttwr.api import read_mcap

    groups: dict[str, list[SimResult]] = {}
    for p in sorted(Path(folder).glob("*.mcap")):
        m = _NAME.match(p.name)
        if not m:
            continue
        key = m["scenario"] if m["mode"] == "continuous" else f"{m['scenario']}__{m['mode']}"
        try:
            run = read_mcap(p)
        except TtwrError as e:
            if unreadable is None:
                raise
            unreadable.append((p, str(e)))
            continue
        groups.setdefault(key, []).append(run)
    order = {"fldc": 0, "rafldc": 1, "rafldc-sat": 2, "robust": 3}
    for runs in groups.values():
        runs.sort(key=lambda r: order.get(r.controller, 9))
    return groups


def paper_figures(
    source: str | os.PathLike[str] | dict[str, list[SimResult]],
    out_dir: str | os.PathLike[str],
    dpi: int = 110,
    unreadable: list[tuple[Path, str]] | None = None,
) -> list[Path]:
    """Renders every figure of every scenario (path, tracking, errors, torques, estimates) to PNG
    files in ``out_dir``; returns their paths. ``source`` is a ``ttwr-sim paper`` folder or the
    dict of :func:`load_runs`; ``unreadable`` as for :func:`load_runs`."""
    groups = load_runs(source, unreadable) if not isinstance(source, dict) else source
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for scenario, runs in sorted(groups.items()):
        names = _PAPER_FIGURES.get(scenario, (None, None, None))
        figs = {
            "path": path(runs, f"{scenario}: reference and robot paths (Fig. 4)"),
            "tracking": tracking(runs, names[0] or f"{scenario}: tracking"),
            "errors": errors(runs, f"{scenario}: tracking errors (Fig. 9 style)"),
            "torques": torques(runs, names[1] or f"{scenario}: wheel torques (Fig. 7 style)"),
            "estimates": estimates(
                runs, names[2] or f"{scenario}: RAFLDC estimates (Fig. 5 style)"
            ),
        }
        for kind, fig in figs.items():
            p = out / f"{scenario}__{kind}.png"
            save(fig, p, dpi=dpi)
            written.append(p)
    return written


def save(fig, path: str | os.PathLike[str], dpi: int = 110) -> Path:  # type: ignore[no-untyped-def]
    """Writes ``fig`` to ``path`` through ``<path>.incomplete`` in the same folder, renamed into
    place once complete: an interrupted run never leaves a partial figure in place of a whole
    one. The format follows the extension (PNG when there is none)."""
    p = Path(path)
    tmp = p.with_name(p.name + ".incomplete")
    try:
        fig.savefig(tmp, dpi=dpi, format=p.suffix.lstrip(".") or "png")
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)
    return p

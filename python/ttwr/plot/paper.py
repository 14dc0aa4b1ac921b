"""Every figure of a whole ``ttwr-sim paper`` output folder: read the logs, render, save."""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from ttwr._atomic import incomplete_path
from ttwr._progress import Progress
from ttwr.plot import figures
from ttwr.plot._run import view
from ttwr.plot._style import rank
from ttwr.result import SimResult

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

#: The files written per scenario, in order: ``SCENARIO__KIND.png``.
KINDS = ("overview", "path", "tracking", "errors", "torques", "estimates")


def load_runs(
    folder: str | os.PathLike[str],
    unreadable: list[tuple[Path, str]] | None = None,
    progress: bool = False,
) -> dict[str, list[SimResult]]:
    """Every ``SCENARIO__CONTROLLER__MODE.mcap`` in ``folder``, grouped by scenario and mode.

    A log that cannot be read raises :class:`ttwr.TtwrError`, unless ``unreadable`` is a list:
    then it is skipped and ``(path, reason)`` appended there. A truncated log (a killed run) is
    read as far as it goes. ``progress=True`` reports each log read on stderr."""
    from ttwr._ttwr import TtwrError
    from ttwr.control_log import read_control_log

    logs = [(p, m) for p in sorted(Path(folder).glob("*.mcap")) if (m := _NAME.match(p.name))]
    groups: dict[str, list[SimResult]] = {}
    with Progress(len(logs), "reading", enabled=progress) as bar:
        for p, m in logs:
            key = m["scenario"] if m["mode"] == "continuous" else f"{m['scenario']}__{m['mode']}"
            try:
                run = read_control_log(p)
            except TtwrError as e:
                if unreadable is None:
                    raise
                unreadable.append((p, str(e)))
                bar.step(f"{p.name} (unreadable)")
                continue
            groups.setdefault(key, []).append(run)
            bar.step(p.name)
    for runs in groups.values():
        runs.sort(key=lambda r: rank(view(r).controller))
    return groups


def scenario_figures(scenario: str, runs: list[SimResult]) -> dict[str, Callable[[], Figure]]:
    """The figures of one scenario by kind (:data:`KINDS`), each made when called."""
    names = _PAPER_FIGURES.get(scenario, (None, None, None))
    return {
        "overview": lambda: figures.overview(
            runs, f"{scenario}: paths, tracking errors and wheel torques"
        ),
        "path": lambda: figures.path(runs, f"{scenario}: reference and robot paths (Fig. 4)"),
        "tracking": lambda: figures.tracking(runs, names[0] or f"{scenario}: tracking"),
        "errors": lambda: figures.errors(runs, f"{scenario}: tracking errors (Fig. 9 style)"),
        "torques": lambda: figures.torques(
            runs, names[1] or f"{scenario}: wheel torques (Fig. 7 style)"
        ),
        "estimates": lambda: figures.estimates(
            runs, names[2] or f"{scenario}: RAFLDC estimates (Fig. 5 style)"
        ),
    }


def paper_figures(
    source: str | os.PathLike[str] | dict[str, list[SimResult]],
    out_dir: str | os.PathLike[str],
    dpi: int = 110,
    unreadable: list[tuple[Path, str]] | None = None,
    progress: bool = False,
) -> list[Path]:
    """Renders every figure of every scenario (:data:`KINDS`: the overview, path, tracking,
    errors, torques, estimates) to PNG files in ``out_dir``; returns their paths. ``source`` is
    a ``ttwr-sim paper`` folder or the dict of :func:`load_runs`; ``unreadable`` as for
    :func:`load_runs`. ``progress=True`` reports each log read and each file written on
    stderr (a bar on a terminal, one line per file elsewhere)."""
    if isinstance(source, dict):
        groups = source
    else:
        groups = load_runs(source, unreadable, progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    with Progress(len(groups) * len(KINDS), "drawing", enabled=progress) as bar:
        for scenario, runs in sorted(groups.items()):
            for kind, make in scenario_figures(scenario, runs).items():
                p = save(make(), out / f"{scenario}__{kind}.png", dpi=dpi)
                written.append(p)
                bar.step(str(p))
    return written


def save(fig: Any, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    """Writes ``fig`` to ``path`` through ``<stem>.incomplete<suffix>`` in the same folder,
    renamed into place once complete: an interrupted run never leaves a partial figure in place
    of a whole one. The format follows the extension (PNG when there is none)."""
    p = Path(path)
    tmp = incomplete_path(p)
    try:
        fig.savefig(tmp, dpi=dpi, format=p.suffix.lstrip(".") or "png")
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)
    return p

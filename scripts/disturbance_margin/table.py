"""The Markdown table of a margin search and the plain facts about it."""

from __future__ import annotations

import re
from collections.abc import Callable

from .criteria import survives
from .runs import CASE1_AMPLITUDE, Pair, Point
from .search import Margin


def short_failure(failure: str | None) -> str:
    """``t = 25.056 s: jackknife``-style summary of a failure message."""
    if not failure:
        return "–"
    m = re.search(r"t = ([0-9.]+) s", failure)
    t = f"t = {float(m.group(1)):.2f} s: " if m else ""
    reasons = (
        ("jackknife", "jackknife (\\|ψ\\| → π/2)"),
        ("e_theta1", "\\|e_θ1\\| → π/2"),
        ("diverged", "diverged"),
        ("singular", "singular model matrix"),
    )
    for key, text in reasons:
        if key in failure:
            return t + text
    return t + failure.split(": ")[-1][:60]


def _rms_ey_mm(p: Point | None) -> str:
    """The run's RMS e_y over 40–50 s in mm, starred if the window is incomplete; – if none."""
    if p is None or p.rms_ey_40_50 is None:
        return "–"
    star = "" if p.window_complete else "*"
    return f"{p.rms_ey_40_50 * 1e3:.2f}{star}"


def _amplitude(a: float | None) -> str:
    """An amplitude with at most 4 decimals and no trailing zeros; – if none."""
    if a is None:
        return "–"
    return f"{a:.4f}".rstrip("0").rstrip(".") if a else "0"


def table(
    res: dict[Pair, Margin],
    a_max: float,
    ok: Callable[[Point], bool] = survives,
    case_amplitude: float = CASE1_AMPLITUDE,
) -> str:
    """The Markdown table of the margins found with criterion ``ok``."""
    head = [
        "controller",
        "mode",
        "margin A* [N·m]",
        "first failure [N·m]",
        "that run",
        f"survives A = {case_amplitude:g}",
        f"RMS e_y 40–50 at A = {case_amplitude:g} [mm]",
        "RMS e_y 40–50 at A* [mm]",
        "passing again above the first failure [N·m]",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for mg in res.values():
        p_case = mg.point(case_amplitude)
        fail = mg.point(mg.failed_above)
        if mg.margin is None:
            margin = f"none (fails at {_amplitude(mg.failed_above)})"
        elif mg.failed_above is None:
            margin = f"≥ {_amplitude(mg.margin)}"
        else:
            margin = _amplitude(mg.margin)
        if fail is None:
            that = "–"
        elif fail.survived:
            that = f"survived, RMS e_y 40–50 = {_rms_ey_mm(fail)} mm"
        else:
            that = short_failure(fail.failure)
        above = ", ".join(_amplitude(a) for a in mg.survived_above) or "–"
        cells = [
            mg.controller,
            mg.mode,
            margin,
            _amplitude(mg.failed_above) if mg.failed_above is not None else f"none ≤ {a_max:g}",
            that,
            "–" if p_case is None else ("yes" if p_case.survived else "**no**"),
            _rms_ey_mm(p_case),
            _rms_ey_mm(mg.point(mg.margin)),
            above,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def notes(res: dict[Pair, Margin], tol: float, what: str = "survives") -> list[str]:
    """Plain facts about the search results (failures at A = 0, non-monotone results)."""
    out = []
    for (c, m), mg in res.items():
        if mg.margin is None:
            p = mg.points[0]
            why = (
                short_failure(p.failure)
                if not p.survived
                else f"survived, RMS e_y 40–50 = {_rms_ey_mm(p)} mm"
            )
            out.append(
                f"{c} {m} already fails at A = {_amplitude(p.amplitude)} ({why}): no margin."
            )
        if mg.survived_above:
            out.append(
                f"{c} {m}: not monotone in A — after failing at {_amplitude(mg.failed_above)} it "
                f"{what} again at " + ", ".join(_amplitude(a) for a in mg.survived_above) + " N·m."
            )
        if mg.margin is not None and mg.failed_above is not None:
            width = mg.failed_above - mg.margin
            if width > tol + 1e-12:
                out.append(f"{c} {m}: bracket {width:.4f} N·m wider than tol")
    return out

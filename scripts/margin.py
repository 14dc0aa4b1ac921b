"""Disturbance margin of case 1: the largest torque-level amplitude each controller survives.

    python scripts/margin.py [--step 0.05] [--max 2.0] [--tol 0.01] [--workers N] \
        [--markdown docs/margin.md] [--figure docs/figures/margin.png]

``paper-case1`` as built in (D = A·[sin(t/5), sin(t/15)] N·m at torque level from 25 s, m0, m1
× 1.5 from 40 s, |τ| ≤ 1 N·m, 50 s) with only ``disturbance.amplitude`` = A changed, for
``fldc``, ``rafldc-sat`` and ``robust``, continuous and sampled (33 ms). First a grid over A
(0, step, …, max), every controller and mode in one :func:`ttwr.simulate_many` batch; then, per
controller and mode, bisection between the last survived grid point below the first failure
and that failure, every bisection round one batch, until the bracket is at most ``tol`` wide.
Survival need not be monotone in A: the margin is the largest survived A *below the first
failure*, and survived grid points above it are listed separately.

Prints a Markdown table (and writes it with the command, the machine and the wall time to
``--markdown``) and draws survived/failed and RMS e_y over 40–50 s against A (``--figure``).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import shlex
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import ttwr

CONTROLLERS: tuple[str, ...] = ("fldc", "rafldc-sat", "robust")
MODES: tuple[str, ...] = ("continuous", "sampled")
BASE_SCENARIO = "paper-case1"
#: Amplitude of the built-in case 1 [N·m].
CASE1_AMPLITUDE = 0.65
#: Runs per ``simulate_many`` call: each result holds ~10 MB of arrays (50,000 rows), so a
#: batch is submitted in chunks of this many runs and only the metrics are kept.
CHUNK = 48

Pair = tuple[str, str]


@dataclass(frozen=True)
class Point:
    """One run at amplitude ``amplitude`` [N·m]."""

    controller: str
    mode: str
    amplitude: float
    survived: bool
    t_end: float
    failure: str | None
    #: RMS e_y over 40–50 s [m] (over 40 s–t_end if the run stopped inside it), or None.
    rms_ey_40_50: float | None
    #: Whether the 40–50 s window is complete (the run reached 50 s).
    window_complete: bool


@dataclass
class Margin:
    """The search result of one controller and mode."""

    controller: str
    mode: str
    #: Largest survived A below the first failure [N·m]; None if the smallest grid A failed.
    margin: float | None
    #: Smallest failed A found above ``margin`` (``margin < failed_above <= margin + tol``
    #: after bisection); None if every grid point survived.
    failed_above: float | None
    #: Survived grid amplitudes above the first failed grid point (non-monotone survival).
    survived_above: list[float] = field(default_factory=list)
    #: Every run of this controller and mode, sorted by amplitude.
    points: list[Point] = field(default_factory=list)

    def point(self, amplitude: float | None) -> Point | None:
        """The run at ``amplitude``, if one was made."""
        if amplitude is None:
            return None
        for p in self.points:
            if abs(p.amplitude - amplitude) < 1e-9:
                return p
        return None


def scenario_at(amplitude: float, base: str | ttwr.Scenario = BASE_SCENARIO) -> ttwr.Scenario:
    """``base`` with ``disturbance.amplitude`` = ``amplitude`` (shape, onset, level kept)."""
    s = ttwr.Scenario.resolve(base)
    dist = dict(s["disturbance"])
    dist["amplitude"] = float(amplitude)
    return s.replace(name=f"{s.name}-A{amplitude:.5f}", disturbance=dist)


def run_points(
    runs: Sequence[tuple[str, str, float]],
    *,
    base: str | ttwr.Scenario = BASE_SCENARIO,
    workers: int | None = None,
    progress: bool = False,
) -> list[Point]:
    """Simulate every ``(controller, mode, amplitude)`` with :func:`ttwr.simulate_many`
    (in chunks of :data:`CHUNK` runs, keeping only the metrics); results in input order."""
    out: list[Point] = []
    for k in range(0, len(runs), CHUNK):
        chunk = runs[k : k + CHUNK]
        batch = [
            {"scenario": scenario_at(a, base), "controller": c, "mode": m} for c, m, a in chunk
        ]
        results = ttwr.simulate_many(batch, workers=workers, progress=progress)
        for (c, m, a), r in zip(chunk, results, strict=True):
            w = r.window("40-50")
            out.append(
                Point(
                    controller=c,
                    mode=m,
                    amplitude=float(a),
                    survived=r.survived,
                    t_end=float(r.metrics["t_end"]),
                    failure=r.failure,
                    rms_ey_40_50=None if w is None else float(w["rms_ey"]),
                    window_complete=bool(w is not None and w.get("complete", False)),
                )
            )
        del results
    return out


def grid(step: float = 0.05, a_max: float = 2.0) -> list[float]:
    """0, step, …, a_max (rounded to 1e-9 so that e.g. 0.65 is exactly on it)."""
    n = int(round(a_max / step))
    return [round(i * step, 9) for i in range(n + 1)]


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


PointCache = dict[tuple[str, str, float], Point]


def _run_cached(
    runs: Sequence[tuple[str, str, float]], cache: PointCache | None, **kw: Any
) -> list[Point]:
    if cache is None:
        return run_points(runs, **kw)
    key = [(c, m, round(a, 9)) for c, m, a in runs]
    missing = [k for k in dict.fromkeys(key) if k not in cache]
    for k, p in zip(missing, run_points(missing, **kw), strict=True):
        cache[k] = p
    return [cache[k] for k in key]


def search(
    pairs: Iterable[Pair] | None = None,
    amplitudes: Sequence[float] | None = None,
    *,
    tol: float = 0.01,
    extra: Sequence[float] = (CASE1_AMPLITUDE,),
    ok: Callable[[Point], bool] = survives,
    base: str | ttwr.Scenario = BASE_SCENARIO,
    workers: int | None = None,
    progress: bool = False,
    cache: PointCache | None = None,
) -> dict[Pair, Margin]:
    """The margin of every ``(controller, mode)`` (default: :data:`CONTROLLERS` ×
    :data:`MODES`) over ``amplitudes`` (default :func:`grid`), refined by batched bisection to
    ``tol`` [N·m]. ``ok`` says whether a run passes (default: :func:`survives`; see
    :func:`tracks`). ``extra`` amplitudes are run too (for the table, not the search). Runs
    already in ``cache`` (keyed ``(controller, mode, amplitude)``) are not repeated."""
    pairs = list(pairs) if pairs is not None else [(c, m) for c in CONTROLLERS for m in MODES]
    amps = sorted(set(grid() if amplitudes is None else [round(float(a), 9) for a in amplitudes]))
    if not amps:
        raise ValueError("no amplitude to try")
    if tol <= 0:
        raise ValueError("tol must be > 0")
    kw: dict[str, Any] = {"base": base, "workers": workers, "progress": progress}
    allamps = sorted(set(amps) | {round(float(a), 9) for a in extra})
    runs = [(c, m, a) for c, m in pairs for a in allamps]
    pts = _run_cached(runs, cache, **kw)
    by_pair: dict[Pair, list[Point]] = {p: [] for p in pairs}
    for p in pts:
        by_pair[(p.controller, p.mode)].append(p)
    res: dict[Pair, Margin] = {}
    for pair, ps in by_pair.items():
        on_grid = [p for p in ps if any(abs(p.amplitude - a) < 1e-12 for a in amps)]
        first_fail = next((i for i, p in enumerate(on_grid) if not ok(p)), None)
        if first_fail is None:
            res[pair] = Margin(*pair, margin=on_grid[-1].amplitude, failed_above=None)
        else:
            res[pair] = Margin(
                *pair,
                margin=on_grid[first_fail - 1].amplitude if first_fail > 0 else None,
                failed_above=on_grid[first_fail].amplitude,
                survived_above=[p.amplitude for p in on_grid[first_fail + 1 :] if ok(p)],
            )
        res[pair].points = list(ps)
    # Bisection, all pairs at once: one batch per round.
    while True:
        todo = [
            (pair, round(0.5 * (m.margin + m.failed_above), 9))
            for pair, m in res.items()
            if m.margin is not None
            and m.failed_above is not None
            and m.failed_above - m.margin > tol + 1e-12
        ]
        if not todo:
            break
        new = _run_cached([(c, m, a) for (c, m), a in todo], cache, **kw)
        for (pair, a), p in zip(todo, new, strict=True):
            mg = res[pair]
            mg.points.append(p)
            if ok(p):
                mg.margin = a
            else:
                mg.failed_above = a
    for mg in res.values():
        mg.points.sort(key=lambda p: p.amplitude)
    return res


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


def _mm(p: Point | None) -> str:
    if p is None or p.rms_ey_40_50 is None:
        return "–"
    star = "" if p.window_complete else "*"
    return f"{p.rms_ey_40_50 * 1e3:.2f}{star}"


def _amp(a: float | None) -> str:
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
            margin = f"none (fails at {_amp(mg.failed_above)})"
        elif mg.failed_above is None:
            margin = f"≥ {_amp(mg.margin)}"
        else:
            margin = _amp(mg.margin)
        if fail is None:
            that = "–"
        elif fail.survived:
            that = f"survived, RMS e_y 40–50 = {_mm(fail)} mm"
        else:
            that = short_failure(fail.failure)
        above = ", ".join(_amp(a) for a in mg.survived_above) or "–"
        cells = [
            mg.controller,
            mg.mode,
            margin,
            _amp(mg.failed_above) if mg.failed_above is not None else f"none ≤ {a_max:g}",
            that,
            "–" if p_case is None else ("yes" if p_case.survived else "**no**"),
            _mm(p_case),
            _mm(mg.point(mg.margin)),
            above,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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
    colors = {"fldc": "tab:blue", "rafldc-sat": "tab:orange", "robust": "tab:green"}
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(11, 8.5), sharex=True)
    labels = []
    for row, (pair, mg) in enumerate(res.items()):
        c, m = pair
        labels.append(f"{c}, {m}")
        a = np.array([p.amplitude for p in mg.points])
        sv = np.array([p.survived for p in mg.points])
        good = np.array([tracks((track_mm or math.inf) * 1e-3)(p) for p in mg.points])
        far = sv & ~good
        ax0.plot(a[good], np.full(good.sum(), row), "o", color="tab:green", ms=4)
        ax0.plot(a[far], np.full(far.sum(), row), "^", color="tab:orange", ms=4)
        ax0.plot(a[~sv], np.full((~sv).sum(), row), "x", color="tab:red", ms=5)
        if mg.margin is not None:
            ax0.plot([mg.margin], [row], "|", color="k", ms=16, mew=2)
            ax0.annotate(
                f"{mg.margin:.3f}",
                (mg.margin, row),
                xytext=(3, 7),
                textcoords="offset points",
                fontsize=8,
            )
        tm = tracking.get(pair) if tracking else None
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
        ok_pts = [p for p in mg.points if p.survived and p.rms_ey_40_50 is not None]
        if ok_pts:
            ax1.semilogy(
                [p.amplitude for p in ok_pts],
                [max(p.rms_ey_40_50 or 0.0, 1e-6) * 1e3 for p in ok_pts],
                ".-" if m == "continuous" else ".--",
                color=colors.get(c),
                label=f"{c}, {m}",
                lw=1,
                ms=4,
            )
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
    if tracking:
        ax0.plot([], [], "|", color="tab:purple", ms=10, mew=2, label="tracking margin")
    ax0.legend(fontsize=7, loc="upper center", ncol=6, handletextpad=0.3, columnspacing=1.0)
    ax0.set_title("paper-case1 with D = A·[sin(t/5), sin(t/15)] N·m from 25 s")
    ax0.grid(True, axis="x", alpha=0.3)
    ax1.axvline(CASE1_AMPLITUDE, color="grey", ls=":", lw=1, label="case 1 (A = 0.65)")
    if track_mm is not None:
        ax1.axhline(track_mm, color="tab:purple", ls=":", lw=1, label=f"{track_mm:g} mm")
    ax1.set_xlabel("disturbance amplitude A [N·m]")
    ax1.set_ylabel("RMS e_y over 40–50 s [mm]")
    ax1.set_title("lateral tracking error of the surviving runs")
    ax1.set_xlim(-0.03, a_max + 0.03)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def machine() -> str:
    """``nproc`` and the CPU model of this machine."""
    model = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    n = os.cpu_count()
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:
        pass
    return f"nproc = {n}, {model}"


def _bindings() -> str:
    """Which compiled bindings made the runs (path and build time)."""
    from ttwr import _ttwr

    path = Path(str(_ttwr.__file__))
    built = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(path.stat().st_mtime))
    return f"`{path.name}` built {built}"


def notes(res: dict[Pair, Margin], tol: float, what: str = "survives") -> list[str]:
    """Plain facts about the search results (failures at A = 0, non-monotone results)."""
    out = []
    for (c, m), mg in res.items():
        if mg.margin is None:
            p = mg.points[0]
            why = (
                short_failure(p.failure)
                if not p.survived
                else f"survived, RMS e_y 40–50 = {_mm(p)} mm"
            )
            out.append(f"{c} {m} already fails at A = {_amp(p.amplitude)} ({why}): no margin.")
        if mg.survived_above:
            out.append(
                f"{c} {m}: not monotone in A — after failing at {_amp(mg.failed_above)} it "
                f"{what} again at " + ", ".join(_amp(a) for a in mg.survived_above) + " N·m."
            )
        if mg.margin is not None and mg.failed_above is not None:
            width = mg.failed_above - mg.margin
            if width > tol + 1e-12:
                out.append(f"{c} {m}: bracket {width:.4f} N·m wider than tol")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--step", type=float, default=0.05, help="grid step [N·m]")
    ap.add_argument("--max", type=float, default=2.0, dest="a_max", help="largest A [N·m]")
    ap.add_argument("--tol", type=float, default=0.01, help="bisection resolution [N·m]")
    ap.add_argument(
        "--track-mm",
        type=float,
        default=10.0,
        help="second criterion: survived and RMS e_y 40–50 s below this [mm] (0: off)",
    )
    ap.add_argument("--workers", type=int, default=None, help="simulate_many workers")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS))
    ap.add_argument("--modes", nargs="+", default=list(MODES))
    ap.add_argument("--markdown", help="write the report (Markdown) here")
    ap.add_argument("--figure", help="write the figure (PNG) here")
    ap.add_argument("--progress", action="store_true")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    pairs = [(c, m) for c in args.controllers for m in args.modes]
    amps = grid(args.step, args.a_max)
    cache: PointCache = {}
    kw: dict[str, Any] = {"tol": args.tol, "workers": args.workers, "progress": args.progress}
    res = search(pairs, amps, cache=cache, **kw)
    t1 = time.perf_counter()
    tracking = None
    if args.track_mm > 0:
        tracking = search(pairs, amps, ok=tracks(args.track_mm * 1e-3), cache=cache, **kw)
    wall = time.perf_counter() - t0
    sections = [
        ("Survival: the run reaches 50 s", table(res, args.a_max), notes(res, args.tol)),
    ]
    if tracking is not None:
        crit = tracks(args.track_mm * 1e-3)
        sections.append(
            (
                f"Tracking: survives *and* RMS e_y over 40–50 s < {args.track_mm:g} mm",
                table(tracking, args.a_max, ok=crit),
                notes(tracking, args.tol, what="tracks"),
            )
        )
    for title, tab, facts in sections:
        print(f"## {title}\n\n{tab}")
        for f in facts:
            print(f"- {f}")
        print()
    timing = (
        f"{len(cache)} runs of 50 s in {wall:.1f} s wall time (survival search "
        f"{t1 - t0:.1f} s, tracking search {wall - (t1 - t0):.1f} s more); {machine()}"
    )
    print(timing)
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        figure(res, args.figure, args.a_max, tracking, args.track_mm if tracking else None)
        print(f"figure: {args.figure}")
    if args.markdown:
        cmd = "python scripts/margin.py " + " ".join(
            shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv)
        )
        fig_rel = os.path.relpath(args.figure, Path(args.markdown).parent) if args.figure else None
        doc = _document(sections, args, cmd.strip(), timing, fig_rel)
        if Path(args.markdown).exists():
            doc += kept_sections(Path(args.markdown).read_text(encoding="utf-8"), doc)
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(doc, encoding="utf-8")
        print(f"markdown: {args.markdown}")
    return 0


def kept_sections(existing: str, generated: str) -> str:
    """The `## ` sections of an existing report that this script does not write (written by
    other scripts or by hand: the camera margins, the Monte Carlo over plants), in their order,
    so that regenerating the disturbance margin does not delete them."""
    own = {line for line in generated.splitlines() if line.startswith("## ")}
    kept: list[str] = []
    keep = False
    for line in existing.splitlines():
        if line.startswith("## "):
            keep = line not in own
        if keep:
            kept.append(line)
    return ("\n" + "\n".join(kept) + "\n") if kept else ""


def _document(
    sections: list[tuple[str, str, list[str]]],
    args: argparse.Namespace,
    cmd: str,
    timing: str,
    fig_rel: str | None,
) -> str:
    n_grid = len(grid(args.step, args.a_max))
    lines = [
        "# Disturbance margin of case 1",
        "",
        "The largest amplitude A of the case-1 torque-level disturbance",
        "D = A·[sin(t/5), sin(t/15)] N·m (from 25 s; the built-in `paper-case1` has A = 0.65)",
        "that each controller survives for the 50 s of `paper-case1`, everything else of the",
        "scenario unchanged (m0, m1 × 1.5 from 40 s, |τ| ≤ 1 N·m, RK4 at 1 ms), continuous and",
        "sampled (33 ms) control. Generated by `scripts/margin.py` (issue #15); the text below",
        "the command is the script's output.",
        "",
        "```",
        cmd,
        "```",
        "",
        f"Machine and time: {timing} (`ttwr.simulate_many`, workers = "
        f"{args.workers or 'all cores'}).",
        "",
        f"Method: a grid A = 0, {args.step:g}, …, {args.a_max:g} N·m ({n_grid} amplitudes, "
        "plus A = 0.65) for every controller and mode in one `simulate_many` batch (submitted "
        f"in chunks of {CHUNK} runs to bound memory: each result carries ~10 MB of arrays); "
        "then, per controller and mode, bisection between the last passing grid point before "
        "the first failing one and that one, all pairs together, one batch per round, until the "
        f"bracket is ≤ {args.tol:g} N·m. The margin A* is the passing end of the final "
        "bracket, the first failure its failing end (at most "
        f"{args.tol:g} N·m above). Nothing assumes monotonicity: passing grid points above the "
        "first failure are listed in the last column. “Survives” means the run reached 50 s "
        "without a controller or plant failure; the robust controller's recovery supervisor "
        "keeps runs alive that are metres off the path, hence the second, tracking criterion "
        "(searched the same way, reusing the runs already made). RMS e_y is the lateral error "
        'in the reference frame (`windows["40-50"].rms_ey` of the summary); * marks a run '
        "that stopped inside the window (value over 40 s to its end).",
        "",
        "Above the tracking margin the runs that survive do so in the supervisor's recovery",
        "manoeuvre, metres off the path; there survival is chaotic in A (non-monotone, see the",
        "last column) and, like the near-jackknife failures in the README, sensitive to",
        "round-off-level changes of the code, so the survival margins of `robust` are not a",
        "stable property of the controller; the tracking margins and the A = 0.65 values are.",
        "",
        f"Bindings: {_bindings()}.",
        "",
    ]
    for title, tab, facts in sections:
        lines += [f"## {title}", "", tab.rstrip("\n"), ""]
        if facts:
            lines += [*(f"- {f}" for f in facts), ""]
    if fig_rel:
        lines += [
            "## Figure",
            "",
            f"![margin]({fig_rel})",
            "",
            f"`{fig_rel}`: top, every run (grid and bisection): survived and tracking (o), "
            "survived off the path (^), failed (x), the survival margin (black |) and the "
            "tracking margin (purple |, where different); case 1's A = 0.65 dotted. Bottom: "
            "RMS e_y over 40–50 s of the surviving runs against A (log axis).",
            "",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())

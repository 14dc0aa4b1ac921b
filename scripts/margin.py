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
import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

# scripts/ is not a package: the modules of this script live in disturbance_margin/ next to
# it, found also when the script is loaded from its path (the tests) rather than run.
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

from disturbance_margin.criteria import survives, tracks  # noqa: E402
from disturbance_margin.figure import figure  # noqa: E402
from disturbance_margin.report import Section, document, kept_sections, machine  # noqa: E402
from disturbance_margin.runs import (  # noqa: E402
    BASE_SCENARIO,
    CASE1_AMPLITUDE,
    CHUNK,
    CONTROLLERS,
    MODES,
    Pair,
    Point,
    PointCache,
    run_points,
    scenario_at,
)
from disturbance_margin.search import Margin, grid, search  # noqa: E402
from disturbance_margin.table import notes, short_failure, table  # noqa: E402

# The names this script had before it was split, for the tests and for `import`ers.
__all__ = [
    "BASE_SCENARIO",
    "CASE1_AMPLITUDE",
    "CHUNK",
    "CONTROLLERS",
    "MODES",
    "Margin",
    "Pair",
    "Point",
    "PointCache",
    "figure",
    "grid",
    "kept_sections",
    "machine",
    "main",
    "notes",
    "run_points",
    "scenario_at",
    "search",
    "short_failure",
    "survives",
    "table",
    "tracks",
]


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (its help is the module docstring)."""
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
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Search the survival margin (and, with ``--track-mm``, the tracking margin), print the
    tables and write the figure and the report asked for; the exit status."""
    args = build_parser().parse_args(argv)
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
    sections = _sections(res, tracking, args)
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
        cmd_args = sys.argv[1:] if argv is None else argv
        _write_markdown(args, sections, timing, cmd_args)
        print(f"markdown: {args.markdown}")
    return 0


def _sections(
    res: dict[Pair, Margin], tracking: dict[Pair, Margin] | None, args: argparse.Namespace
) -> list[Section]:
    """The survival section and, if searched, the tracking section."""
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
    return sections


def _write_markdown(
    args: argparse.Namespace, sections: list[Section], timing: str, cmd_args: Sequence[str]
) -> None:
    """Write the report to ``--markdown``, with the command line ``cmd_args`` in it and the
    sections of the report already there that this script does not write."""
    cmd = "python scripts/margin.py " + " ".join(shlex.quote(a) for a in cmd_args)
    fig_rel = os.path.relpath(args.figure, Path(args.markdown).parent) if args.figure else None
    doc = document(sections, args, cmd.strip(), timing, fig_rel)
    if Path(args.markdown).exists():
        doc += kept_sections(Path(args.markdown).read_text(encoding="utf-8"), doc)
    Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
    Path(args.markdown).write_text(doc, encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())

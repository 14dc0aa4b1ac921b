"""The report of the parametric Monte Carlo (`examples/sweeps/plants.toml`, docs/margin.md):
per mode how many plants survive and track, and where the others lie.

    python -m ttwr sweep examples/sweeps/plants.toml --out out/plants
    python scripts/plants_report.py out/plants

"Tracks" is the issue's criterion: the run survives the 50 s and its RMS e_x and e_y over
40-50 s are both below 10 mm. The map bins the plants by hitch offset d0 (cm) against the
disturbance amplitude A, and by the tractor's mass against its yaw inertia (ratios to
nominal), and gives the fraction that tracks in each bin.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

TRACK_LIMIT_M = 0.01
NOMINAL = {"plant.m0_kg": 0.9, "plant.i0_kgm2": 0.0035}


def tracks(table: Any) -> Any:
    """Per row: survived and RMS e_x, e_y over 40-50 s both below 10 mm."""
    return (
        table["survived"].astype(bool)
        & (table["40-50/rms_ex"] < TRACK_LIMIT_M)
        & (table["40-50/rms_ey"] < TRACK_LIMIT_M)
    )


def summary_rows(table: Any) -> list[dict[str, Any]]:
    """One row per (controller, mode): runs, survival and tracking [%], RMS e_y percentiles [mm]."""
    rows = []
    table = table.assign(tracks=tracks(table))
    for (controller, mode), g in table.groupby(["controller", "mode"], sort=True):
        ey_mm = g["40-50/rms_ey"].to_numpy(dtype=float) * 1e3
        ey_mm = ey_mm[np.isfinite(ey_mm)]

        def pct(q: float, ey: Any = ey_mm) -> float:
            return float(np.percentile(ey, q)) if len(ey) else float("nan")

        rows.append(
            {
                "controller": controller,
                "mode": mode,
                "runs": len(g),
                "survive_pct": 100.0 * float(g["survived"].astype(bool).mean()),
                "track_pct": 100.0 * float(g["tracks"].mean()),
                "median_ey_mm": pct(50),
                "p90_ey_mm": pct(90),
                "p99_ey_mm": pct(99),
            }
        )
    return rows


def _bins(values: Any, edges: Sequence[float]) -> Any:
    return np.digitize(np.asarray(values, dtype=float), edges[1:-1])


def _labels(edges: Sequence[float], fmt: str) -> list[str]:
    return [f"{fmt.format(a)}–{fmt.format(b)}" for a, b in zip(edges[:-1], edges[1:], strict=True)]


def track_map(
    g: Any, row: str, row_edges: Sequence[float], col: str, col_edges: Sequence[float]
) -> Any:
    """The fraction of runs that track (and the count) per bin of `row` × `col`."""
    pd: Any = importlib.import_module("pandas")  # the ``test`` extra has it

    frame = pd.DataFrame(
        {
            "r": _bins(g[row], row_edges),
            "c": _bins(g[col], col_edges),
            "t": tracks(g).to_numpy(),
        }
    )
    fraction = frame.pivot_table(index="r", columns="c", values="t", aggfunc="mean")
    count = frame.pivot_table(index="r", columns="c", values="t", aggfunc="size")
    return fraction, count


def _markdown_map(title: str, fraction: Any, count: Any, rows: list[str], cols: list[str]) -> str:
    out = [f"{title}", "", "| | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for i, name in enumerate(rows):
        cells = []
        for j in range(len(cols)):
            if i in fraction.index and j in fraction.columns and not np.isnan(fraction.loc[i, j]):
                cells.append(f"{100 * fraction.loc[i, j]:.0f} % ({int(count.loc[i, j])})")
            else:
                cells.append("–")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def report(table: Any) -> str:
    """The markdown report: the summary table, then per mode the two maps."""
    lines = [
        "| controller | mode | runs | survive | track | median RMS e_y [mm] | 90th | 99th |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in summary_rows(table):
        lines.append(
            f"| {r['controller']} | {r['mode']} | {r['runs']} | {r['survive_pct']:.1f} % | "
            f"**{r['track_pct']:.1f} %** | {r['median_ey_mm']:.2f} | "
            f"{r['p90_ey_mm']:.1f} | {r['p99_ey_mm']:.1f} |"
        )
    d0_edges = [0.0, 0.01, 0.02, 0.03, 0.04 + 1e-9]
    a_edges = [0.0, 0.15, 0.3, 0.45, 0.65 + 1e-9]
    ratio_edges = [0.5, 0.75, 1.0, 1.25, 1.5 + 1e-9]
    for (controller, mode), g in table.groupby(["controller", "mode"], sort=True):
        g = g.assign(
            m0_ratio=g["plant.m0_kg"] / NOMINAL["plant.m0_kg"],
            i0_ratio=g["plant.i0_kgm2"] / NOMINAL["plant.i0_kgm2"],
        )
        f, c = track_map(g, "plant.d0_m", d0_edges, "disturbance.amplitude", a_edges)
        lines += [
            "",
            _markdown_map(
                f"{controller}, {mode}: tracking by d0 [cm] (rows) and A [N·m] (columns), (runs)",
                f,
                c,
                _labels([100 * e for e in d0_edges], "{:.0f}"),
                _labels(a_edges, "{:.2f}"),
            ),
        ]
        f, c = track_map(g, "m0_ratio", ratio_edges, "i0_ratio", ratio_edges)
        lines += [
            "",
            _markdown_map(
                f"{controller}, {mode}: tracking by m0 / nominal (rows) "
                "and I0 / nominal (columns), (runs)",
                f,
                c,
                _labels(ratio_edges, "{:.2f}"),
                _labels(ratio_edges, "{:.2f}"),
            ),
        ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("sweep_dir", help="the folder `python -m ttwr sweep … --out` wrote")
    args = ap.parse_args(argv)
    from ttwr.sweep import read_table

    try:
        table = read_table(args.sweep_dir)
    except (OSError, ValueError) as e:
        print(f"plants_report: {args.sweep_dir}: {e}", file=sys.stderr)
        return 1
    missing = [
        k
        for k in ("survived", "40-50/rms_ex", "40-50/rms_ey", "plant.d0_m")
        if k not in table.columns
    ]
    if missing:
        print(
            f"plants_report: {args.sweep_dir}: no column {missing[0]!r} (not a plants sweep?)",
            file=sys.stderr,
        )
        return 1
    sys.stdout.write(report(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

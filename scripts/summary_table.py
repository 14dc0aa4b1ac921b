#!/usr/bin/env python3
"""Prints a `ttwr-sim paper` summary.json as the Markdown table of the README.

Usage: python3 scripts/summary_table.py out/paper/summary.json

A value marked * covers only the part of its window the run reached before it stopped.
`scripts/readme_numbers.py` calls `markdown_table` to regenerate the README's tables.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

#: One run of summary.json: scenario, controller, mode, survived, t_end, failure, windows.
Run = dict[str, Any]

HEADER = (
    "| scenario | controller | mode | survived | t_end [s] | RMS e_y 0–50 [mm] "
    "| RMS e_y 40–50 [mm] | RMS e_θ0 40–50 [°] | max τ_cmd [N·m] | saturated [%] | failure |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def fmt(v: float | None, scale: float = 1.0, digits: int = 2) -> str:
    """`v·scale` with `digits` decimals, in exponent form from 10⁴ on; `–` if missing or NaN."""
    if v is None or not math.isfinite(v):
        return "–"
    x = v * scale
    if abs(x) >= 1e4:
        return f"{x:.1e}"
    return f"{x:.{digits}f}"


def window_value(w: dict[str, Any] | None, key: str, scale: float, digits: int = 2) -> str:
    """A window metric, starred when the run stopped inside the window (partial window)."""
    if w is None:
        return "–"
    text = fmt(w[key], scale, digits)
    return text if w.get("complete", True) else f"{text}*"


def table_row(r: Run) -> str:
    """One run as a row of the README's table."""
    w_all = r["windows"].get("0-50")
    w_end = r["windows"].get("40-50")
    tau = max(w_all["max_abs_tau_cmd"]) if w_all else None
    fail = (r["failure"] or "").replace("|", "\\|")
    return (
        f"| {r['scenario']} | {r['controller']} | {r['mode']} | "
        f"{'yes' if r['survived'] else '**no**'} | {r['t_end']:.2f} | "
        f"{window_value(w_all, 'rms_ey', 1e3)} | {window_value(w_end, 'rms_ey', 1e3)} | "
        f"{window_value(w_end, 'rms_eth0', 180 / math.pi)} | {fmt(tau)} | "
        f"{window_value(w_all, 'frac_saturated', 100, 1)} | {fail} |"
    )


def markdown_table(runs: list[Run]) -> str:
    """The README's table of `runs` (header and one row per run), without a final newline."""
    return "\n".join([HEADER, *(table_row(r) for r in runs)])


def main(path: str) -> None:
    """Prints the table of the summary.json at `path`."""
    with open(path, encoding="utf-8") as f:
        runs = json.load(f)
    print(markdown_table(runs))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/paper/summary.json")

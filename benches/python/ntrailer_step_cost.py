"""The N-trailer step-cost figure from the criterion benchmark's results.

Run ``cargo bench -p ttwr-sim --bench ntrailer`` first; this reads each N's median from
``target/criterion/ntrailer_lemniscate_10s/<N>/new/estimates.json``, prints the table (µs per
RK4 step, ratio to N = 1) and writes ``docs/figures/ntrailer_step_cost.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ttwr.plot.ntrailer import step_cost_figure

ROOT = Path(__file__).resolve().parents[2]
STEPS = 10_000  # a 10 s run at 1 ms


def main() -> int:
    """Reads the estimates, prints the table, writes the figure."""
    costs: dict[int, float] = {}
    for n in range(1, 6):
        path = ROOT / "target/criterion/ntrailer_lemniscate_10s" / str(n) / "new/estimates.json"
        if not path.exists():
            print(f"error: {path}: missing (run cargo bench -p ttwr-sim --bench ntrailer)")
            return 1
        costs[n] = json.loads(path.read_text())["median"]["point_estimate"] / 1e3 / STEPS
    print("| N | µs per step | × N = 1 |\n|---|---|---|")
    for n, c in costs.items():
        print(f"| {n} | {c:.2f} | {c / costs[1]:.2f} |")
    out = ROOT / "docs/figures/ntrailer_step_cost.png"
    step_cost_figure(costs).savefig(out, dpi=120)
    print(f"figure: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

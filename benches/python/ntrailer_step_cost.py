"""The N-trailer step-cost figure from the benchmark's results.

Run ``cargo bench -p ttwr-sim --bench ntrailer`` first: it writes each N's median step cost over
interleaved rounds to ``target/criterion/ntrailer_step_cost_us.json``. This prints the table (µs
per RK4 step, ratio to N = 1) and writes ``docs/figures/ntrailer_step_cost.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ttwr.plot.ntrailer import step_cost_figure

ROOT = Path(__file__).resolve().parents[2]
COSTS = ROOT / "target/criterion/ntrailer_step_cost_us.json"


def main() -> int:
    """Reads the estimates, prints the table, writes the figure."""
    if not COSTS.exists():
        print(f"error: {COSTS}: missing (run cargo bench -p ttwr-sim --bench ntrailer)")
        return 1
    costs = {int(n): float(c) for n, c in json.loads(COSTS.read_text()).items()}
    print("| N | µs per step | × N = 1 |\n|---|---|---|")
    for n, c in costs.items():
        print(f"| {n} | {c:.2f} | {c / costs[1]:.2f} |")
    out = ROOT / "docs/figures/ntrailer_step_cost.png"
    step_cost_figure(costs).savefig(out, dpi=120)
    print(f"figure: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

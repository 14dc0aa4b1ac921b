"""Runs a sweep spec of this folder to a Parquet folder and renders its figures.

    python examples/sweeps/run_sweep.py examples/sweeps/robustness_map.toml --out out/map
    python examples/sweeps/run_sweep.py examples/sweeps/monte_carlo.toml --out out/mc \\
        --scheduler tcp://scheduler:8786

``--duration-s`` and ``--samples`` shorten a spec for a quick look (and for the tests): every
run lasts that long, every random axis draws that many values.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from ttwr.plot.sweep import sweep_figures
from ttwr.sweep import SweepSpec, sweep


def shortened(path: Path, duration_s: float | None, samples: int | None) -> SweepSpec:
    """The spec at ``path``, with every run ``duration_s`` long and every random axis
    drawing ``samples`` values, where given."""
    spec = SweepSpec.from_toml(path)
    if duration_s is not None:
        spec = dataclasses.replace(spec, set={**spec.set, "duration_s": duration_s})
    if samples is not None:
        axes = [dataclasses.replace(a, samples=samples) if a.is_random else a for a in spec.axes]
        spec = dataclasses.replace(spec, axes=tuple(axes))
    return spec


def main(argv: list[str] | None = None) -> int:
    """Runs the sweep, writes the figures, prints the survival fraction per controller."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("spec", type=Path)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address")
    p.add_argument("--duration-s", type=float, default=None)
    p.add_argument("--samples", type=int, default=None)
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    spec = shortened(args.spec, args.duration_s, args.samples)
    client: Any = None
    if args.scheduler:
        import distributed

        make_client: Any = distributed.Client  # untyped
        client = make_client(args.scheduler)
    start = time.perf_counter()
    df = sweep(spec, client=client, out=args.out, progress=not args.quiet)
    elapsed = time.perf_counter() - start
    figures = sweep_figures(args.out)
    print(f"{len(df)} runs ({df.attrs['ran']} ran) in {elapsed:.1f} s -> {args.out}")
    for controller, fraction in df.groupby("controller")["survived"].mean().items():
        print(f"  {controller}: {100 * fraction:.1f} % survived")
    for f in figures:
        print(f"  {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

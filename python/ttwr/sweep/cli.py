"""The ``sweep`` subcommand of ``python -m ttwr`` and the sweep branch of its ``plot``
command (pandas, pyarrow and dask are imported only when they run)."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any, TextIO

from ttwr.sweep.folder import is_sweep_folder

__all__ = ["is_sweep_folder", "plot_sweep", "run_sweep", "sweep_parser"]


def positive_int(text: str) -> int:
    """An option value that is a whole number of at least 1 (``--dpi``, ``--workers``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, not {value}")
    return value


def sweep_parser(sub: Any) -> None:
    """Adds ``sweep SPEC.toml --out DIR [--scheduler ADDRESS] [--workers N] [--max-runs N]
    [--dry-run] [--quiet]``."""
    p = sub.add_parser("sweep", help="run a sweep spec (TOML) to a Parquet folder")
    p.add_argument("spec", type=Path, help="the sweep spec (TOML, docs/sweeps.md)")
    p.add_argument("--out", type=Path, required=True, help="output folder (resumed if it exists)")
    p.add_argument(
        "--scheduler", default=None, help="a Dask scheduler address (default: run in-process)"
    )
    p.add_argument("--workers", type=positive_int, default=None, help="threads in-process (all)")
    p.add_argument(
        "--max-runs",
        type=positive_int,
        default=None,
        help="refuse a sweep of more runs than this (default 1,000,000)",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="say the plan (runs, stored, estimated time, table size) and run nothing",
    )
    p.add_argument("--quiet", action="store_true", help="no plan line, no progress bar")


def run_sweep(args: argparse.Namespace) -> int:
    """Runs ``python -m ttwr sweep``; prints the plan, then the table's size and where it is.
    What the sweep finds and deals with on the way (a damaged part moved aside, a worker
    lost) is one ``warning:`` line each on stderr."""
    from ttwr import TtwrError
    from ttwr.sweep.runner import plan, sweep
    from ttwr.sweep.sizing import MAX_RUNS

    client: Any = None
    max_runs = MAX_RUNS if args.max_runs is None else args.max_runs
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = _one_line
        try:
            if args.scheduler is not None:
                import distributed

                make_client: Any = distributed.Client  # untyped
                client = make_client(args.scheduler)
            if args.dry_run:
                print(
                    plan(
                        args.spec,
                        client=client,
                        out=args.out,
                        workers=args.workers,
                        max_runs=max_runs,
                    ).describe()
                )
                return 0
            df = sweep(
                args.spec,
                client=client,
                out=args.out,
                progress=not args.quiet,
                workers=args.workers,
                max_runs=max_runs,
                columns=["survived"],  # all the line below needs: the folder has the rest
            )
        except (TtwrError, ValueError, OSError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(
                f"interrupted: finished batches are in {args.out}; rerun to resume",
                file=sys.stderr,
            )
            return 130
        finally:
            if client is not None:
                client.close()
    survived = int(df["survived"].sum()) if len(df) else 0
    print(
        f"{len(df)} runs ({df.attrs['ran']} ran, {df.attrs['reused']} already stored), "
        f"{survived} survived: {args.out}"
    )
    return 0


def _one_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Prints a warning as ``warning: <message>`` (no source line): what a user reads."""
    print(f"warning: {message}", file=sys.stderr, flush=True)


def plot_sweep(args: argparse.Namespace) -> int:
    """Renders a sweep folder's figures (``python -m ttwr plot OUT``)."""
    from ttwr import TtwrError
    from ttwr.plot.sweep import sweep_figures

    try:
        written = sweep_figures(args.folder, args.out, dpi=args.dpi)
    except (TtwrError, ValueError, KeyError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for w in written:
        print(w)
    return 0

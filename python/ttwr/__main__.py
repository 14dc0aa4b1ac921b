"""``python -m ttwr plot DIR``: renders every figure of a ``ttwr-sim paper`` run to PNG files
(or of a sweep folder); ``python -m ttwr sweep SPEC.toml --out DIR`` runs a sweep.

Per scenario: a one-page overview and the path, tracking, errors, torques and estimates figures.
Progress goes to stderr (a bar on a terminal, one line per file read or written elsewhere); the
written files are listed on stdout. Every readable log is rendered; the unreadable ones are
listed on stderr and make the exit code 1 (2 when nothing could be rendered)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ttwr.sweep.cli import is_sweep_folder, plot_sweep, positive_int, run_sweep, sweep_parser


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="python -m ttwr", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plot", help="render the figures of a ttwr-sim paper output folder")
    p.add_argument("folder", type=Path, help="folder with the *.mcap logs (e.g. out/paper)")
    p.add_argument("--out", type=Path, default=None, help="where the PNGs go (FOLDER/figures)")
    p.add_argument("--dpi", type=positive_int, default=110, help="resolution of the PNGs (110)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sweep_parser(sub)
    args = parser.parse_args(argv)
    if args.command == "sweep":
        return run_sweep(args)
    if is_sweep_folder(args.folder):
        return plot_sweep(args)
    from ttwr import TtwrError
    from ttwr.plot import paper_figures

    if not args.folder.is_dir():
        print(f"error: {args.folder} is not a folder", file=sys.stderr)
        return 2
    unreadable: list[tuple[Path, str]] = []
    try:
        written = paper_figures(
            args.folder,
            args.out or args.folder / "figures",
            dpi=args.dpi,
            unreadable=unreadable,
            progress=not args.quiet,
        )
    except TtwrError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for w in written:
        print(w)
    for _, reason in unreadable:
        print(f"skipped: {reason}", file=sys.stderr)
    if not written:
        what = "readable " if unreadable else ""
        print(f"error: no {what}ttwr-sim logs (*.mcap) in {args.folder}", file=sys.stderr)
        return 2
    if unreadable:
        print(
            f"error: {len(unreadable)} unreadable log(s) skipped, {len(written)} figures written",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

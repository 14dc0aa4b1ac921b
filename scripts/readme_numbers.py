#!/usr/bin/env python3
"""Regenerates the numbers the README quotes from fresh `ttwr-sim` runs.

Usage:
    python3 scripts/readme_numbers.py                 # prints every block
    python3 scripts/readme_numbers.py --check README.md   # exit 1 if a block differs
    python3 scripts/readme_numbers.py --write README.md   # rewrites the blocks in place

Each regenerated block sits in the README between ``<!-- readme_numbers: NAME -->`` and
``<!-- /readme_numbers -->``. The blocks (about 10 s of one core, ~0.5 GB of scratch disk):

- ``paper-continuous``, ``paper-sampled``: the tables of `ttwr-sim paper` in each mode
  (`scripts/summary_table.py`), run with ``--compression none`` (the logs do not change the
  numbers, only the time it takes) in a scratch folder;
- ``robust-40-50``: `robust`'s RMS e_x / e_y over 40–50 s in both modes, from the same runs;
- ``log-size``: the size of the paper-ideal FLDC continuous log with zstd, LZ4 and none.

The binary is ``--sim``, else ``target/release/ttwr-sim`` (``cargo build --release -p
ttwr-sim``) if it exists, else ``ttwr-sim`` on PATH (``cargo install --locked --path
crates/ttwr-sim``). Numbers that take minutes (benchmarks, the margin sweep, the camera) are not
here: the README names the command that regenerates each.
"""

from __future__ import annotations

import argparse
import difflib
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from summary_table import Run, fmt, markdown_table  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
BUILT_SIM = REPO / "target" / "release" / "ttwr-sim"
BLOCK = re.compile(r"<!-- readme_numbers: ([\w-]+) -->\n?(.*?)\n?<!-- /readme_numbers -->", re.S)

#: The rows of the `robust` table: scenario, its label, the goal (continuous / sampled) [mm].
ROBUST_ROWS = (
    ("paper-ideal", "paper-ideal", "≤ 2 / ≤ 3"),
    ("paper-case1", "paper-case1 (literal)", "≤ 10 / ≤ 20"),
    ("paper-case2", "paper-case2 (literal (70), via the supervisor)", "≤ 10 / ≤ 20"),
    ("paper-case3", "paper-case3 (literal)", "≤ 10 / ≤ 20"),
    ("paper-case3-offaxle-only", "paper-case3-offaxle-only", "≤ 10 / ≤ 20"),
    ("paper-case1-accel", "paper-case1-accel", "≤ 2 / ≤ 5"),
)


def default_sim() -> Path:
    """The freshly built binary of this checkout, else the installed one (the README's)."""
    if BUILT_SIM.is_file():
        return BUILT_SIM
    installed = shutil.which("ttwr-sim")
    return Path(installed) if installed else BUILT_SIM


def run_sim(sim: Path, args: list[str], cwd: Path) -> None:
    """Runs `sim args` in `cwd`; raises with the command's own error line if it fails."""
    done = subprocess.run([str(sim), *args], cwd=cwd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"ttwr-sim {' '.join(args)} failed: {done.stderr.strip()}")


def paper_runs(sim: Path, scratch: Path, mode: str) -> list[Run]:
    """The summary.json of `ttwr-sim paper --mode MODE`, its logs deleted afterwards."""
    out = scratch / f"paper-{mode}"
    run_sim(sim, ["paper", "--mode", mode, "--out", str(out), "--compression", "none"], scratch)
    with open(out / "summary.json", encoding="utf-8") as f:
        runs: list[Run] = json.load(f)
    for log in out.glob("*.mcap"):
        log.unlink()
    return runs


def rms_xy_mm(runs: list[Run], scenario: str) -> str:
    """`robust`'s RMS e_x / e_y over 40–50 s on `scenario` [mm], two decimals."""
    run = next(r for r in runs if r["scenario"] == scenario and r["controller"] == "robust")
    w = run["windows"]["40-50"]
    return f"{fmt(w['rms_ex'], 1e3)} / {fmt(w['rms_ey'], 1e3)}"


def robust_table(continuous: list[Run], sampled: list[Run]) -> str:
    """The README's `robust` table: RMS e_x / e_y over 40–50 s per scenario and mode."""
    lines = [
        "| scenario | continuous e_x / e_y [mm] | sampled 33 ms e_x / e_y [mm] "
        "| goal (cont. / sampled) |",
        "|---|---|---|---|",
    ]
    for scenario, label, goal in ROBUST_ROWS:
        cont, samp = rms_xy_mm(continuous, scenario), rms_xy_mm(sampled, scenario)
        lines.append(f"| {label} | {cont} | {samp} | {goal} |")
    return "\n".join(lines)


def log_size(sim: Path, scratch: Path) -> str:
    """The paper-ideal FLDC continuous log's size with each chunk compression."""
    sizes_mb = {}
    for compression in ("zstd", "lz4", "none"):
        log = scratch / f"size-{compression}.mcap"
        args = ["run", "paper-ideal", "--controller", "fldc", "--out", str(log)]
        run_sim(sim, [*args, "--compression", compression], scratch)
        sizes_mb[compression] = log.stat().st_size / 1e6
        log.unlink()
    return (
        f"{sizes_mb['zstd']:.1f} MB with zstd (the default), {sizes_mb['lz4']:.1f} MB with LZ4, "
        f"{sizes_mb['none']:.1f} MB uncompressed for the 50 s paper-ideal FLDC log"
    )


def regenerate(sim: Path) -> dict[str, str]:
    """Every README block, by name, from fresh runs of `sim` in a scratch folder."""
    if not sim.is_file():
        raise FileNotFoundError(
            f"{sim}: no ttwr-sim binary "
            "(cargo install --locked --path crates/ttwr-sim, or --sim PATH)"
        )
    with tempfile.TemporaryDirectory(prefix="readme-numbers-") as tmp:
        scratch = Path(tmp)
        continuous = paper_runs(sim, scratch, "continuous")
        sampled = paper_runs(sim, scratch, "sampled")
        return {
            "paper-continuous": markdown_table(continuous),
            "paper-sampled": markdown_table(sampled),
            "robust-40-50": robust_table(continuous, sampled),
            "log-size": log_size(sim, scratch),
        }


def readme_blocks(text: str) -> dict[str, str]:
    """The regenerated blocks of a README text, by name."""
    return {m.group(1): m.group(2) for m in BLOCK.finditer(text)}


def differences(text: str, fresh: dict[str, str]) -> list[str]:
    """One message per block whose README text differs from `fresh` (with a unified diff), or
    that is missing from either side."""
    quoted = readme_blocks(text)
    problems = []
    for name in sorted(set(quoted) | set(fresh)):
        if name not in fresh:
            problems.append(f"README block {name!r}: the script does not generate it")
        elif name not in quoted:
            problems.append(f"README block {name!r}: missing from the README")
        elif quoted[name] != fresh[name]:
            diff = difflib.unified_diff(
                quoted[name].splitlines(), fresh[name].splitlines(), "README", "fresh", lineterm=""
            )
            problems.append(f"README block {name!r} differs:\n" + "\n".join(diff))
    return problems


def rewrite(text: str, fresh: dict[str, str]) -> str:
    """`text` with every regenerated block replaced by its fresh version (a block on its own
    lines stays on its own lines, an inline one inline)."""

    def replace(m: re.Match[str]) -> str:
        name = m.group(1)
        sep = "\n" if "\n" in m.group(0) else ""
        return f"<!-- readme_numbers: {name} -->{sep}{fresh[name]}{sep}<!-- /readme_numbers -->"

    return BLOCK.sub(replace, text)


def main(argv: list[str] | None = None) -> int:
    """Command line: print, check or rewrite the README's blocks."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", type=Path, default=None, help="the ttwr-sim binary")
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--check", type=Path, metavar="README", help="exit 1 if a block differs")
    action.add_argument("--write", type=Path, metavar="README", help="rewrite the blocks")
    args = parser.parse_args(argv)
    try:
        fresh = regenerate(args.sim or default_sim())
    except (OSError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.check is not None:
        problems = differences(args.check.read_text(encoding="utf-8"), fresh)
        for p in problems:
            print(p, file=sys.stderr)
        return 1 if problems else 0
    if args.write is not None:
        args.write.write_text(rewrite(args.write.read_text(encoding="utf-8"), fresh), "utf-8")
        return 0
    for name, block in fresh.items():
        print(f"<!-- readme_numbers: {name} -->\n{block}\n<!-- /readme_numbers -->\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

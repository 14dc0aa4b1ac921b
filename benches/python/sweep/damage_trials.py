"""Damage a finished sweep folder at random, resume it, and count what went wrong (issue 30:
"100 trials of damaging a random part of a finished 10,000-run sweep: every resume ends with
all 10,000 keys exactly once, the damage reported by name; 0 crashes, 0 silent losses").

    python benches/python/sweep/damage_trials.py [--runs 10000] [--trials 100] [--seed 1]
        [--work DIR]

A sweep of ``--runs`` runs (paper-case1, ``robust``, 2 s each, two zipped random axes, batches
of 100) is run once into a pristine folder. Each trial copies it, damages one random part
in one of five ways (truncated to a random length, a random span overwritten with random
bytes, replaced by another part of the sweep, replaced by a part of another sweep, replaced by
a text file), and resumes it with ``python -m ttwr sweep`` in a child process. A trial counts:

- a crash: the child died of a signal or exited other than 0;
- unreported damage: the child's stderr does not name the damaged file (a damage that left
  the file byte-identical is not counted);
- a silent loss: the table read back (``pandas.read_parquet`` of the folder, which trusts
  nothing of ttwr's) is not every key exactly once, with rows equal to the pristine table's.

Prints one JSON object with the counts, per kind of damage, and the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pandas as pd  # type: ignore[import-untyped,unused-ignore]


def spec_toml(runs: int, seed: int) -> str:
    """The sweep of the trials."""
    return f"""
scenario = "paper-case1"
controllers = ["robust"]
seed = {seed}
combine = "zip"
batch_size = 100
[set]
duration_s = 2.0
[[axes]]
path = "plant.m0_kg"
uniform = [0.7, 1.3]
relative = true
samples = {runs}
[[axes]]
path = "disturbance.amplitude"
uniform = [0.0, 1.0]
samples = {runs}
"""


def run_sweep(spec: Path, out: Path) -> subprocess.CompletedProcess[str]:
    """Resumes (or runs) ``spec`` into ``out`` in a child process."""
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "ttwr",
            "sweep",
            os.fspath(spec),
            "--out",
            os.fspath(out),
            "--quiet",
        ],
        capture_output=True,
        text=True,
    )


def table(out: Path) -> pd.DataFrame:
    """The folder's table as any Parquet reader sees it, by key."""
    df = pd.read_parquet(out / "table")
    return df.sort_values("key").reset_index(drop=True)


def damage(rng: random.Random, victim: Path, parts: list[Path], foreign: list[Path]) -> str:
    """Damages ``victim`` in a random way; returns the kind."""
    kind = rng.choice(["truncate", "overwrite", "other-part", "foreign-part", "text"])
    data = victim.read_bytes()
    if kind == "truncate":
        victim.write_bytes(data[: rng.randrange(len(data))])
    elif kind == "overwrite":
        start = rng.randrange(len(data))
        span = rng.randint(1, 256)
        noise = bytes(rng.randrange(256) for _ in range(span))
        victim.write_bytes(data[:start] + noise + data[start + span :])
    elif kind == "other-part":
        shutil.copyfile(rng.choice([p for p in parts if p.name != victim.name]), victim)
    elif kind == "foreign-part":
        shutil.copyfile(rng.choice(foreign), victim)
    else:
        victim.write_text("results copied by hand\n")
    return kind


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", type=Path, default=Path("out/damage_trials"))
    args = ap.parse_args()
    work = args.work
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    spec = work / "spec.toml"
    spec.write_text(spec_toml(args.runs, args.seed))
    other_spec = work / "other.toml"
    other_spec.write_text(spec_toml(200, args.seed + 1))
    start = time.perf_counter()
    for s, o in ((spec, work / "pristine"), (other_spec, work / "other")):
        done = run_sweep(s, o)
        if done.returncode != 0:
            print(done.stderr, file=sys.stderr)
            return 1
    pristine_s = time.perf_counter() - start
    pristine = table(work / "pristine")
    assert len(pristine) == args.runs and pristine["key"].is_unique
    foreign = sorted((work / "other" / "table").glob("part-*.parquet"))
    rng = random.Random(args.seed)
    counts: dict[str, Any] = {"crashes": 0, "unreported": 0, "silent_losses": 0, "no_op": 0}
    by_kind: dict[str, int] = {}
    rerun_s: list[float] = []
    for trial in range(args.trials):
        folder = work / "trial"
        shutil.rmtree(folder, ignore_errors=True)
        shutil.copytree(work / "pristine", folder)
        parts = sorted((folder / "table").glob("part-*.parquet"))
        victim = rng.choice(parts)
        before = victim.read_bytes()
        kind = damage(rng, victim, parts, foreign)
        by_kind[kind] = by_kind.get(kind, 0) + 1
        changed = victim.read_bytes() != before
        t0 = time.perf_counter()
        done = run_sweep(spec, folder)
        rerun_s.append(time.perf_counter() - t0)
        if done.returncode != 0:
            counts["crashes"] += 1
            print(f"trial {trial} ({kind}): exit {done.returncode}: {done.stderr}", file=sys.stderr)
            continue
        if not changed:
            counts["no_op"] += 1
        elif victim.name not in done.stderr:
            counts["unreported"] += 1
            print(f"trial {trial} ({kind}): not reported: {done.stderr!r}", file=sys.stderr)
        got = table(folder)
        if len(got) != len(pristine) or not got["key"].is_unique or not got.equals(pristine):
            counts["silent_losses"] += 1
            print(f"trial {trial} ({kind}): table differs", file=sys.stderr)
    shutil.rmtree(work / "trial", ignore_errors=True)
    print(
        json.dumps(
            {
                "runs": args.runs,
                "trials": args.trials,
                **counts,
                "damage_kinds": by_kind,
                "pristine_sweep_s": round(pristine_s, 1),
                "resume_s_median": round(sorted(rerun_s)[len(rerun_s) // 2], 2),
                "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.platform()}",
            },
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

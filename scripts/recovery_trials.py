"""Recovery trials: SIGINT, SIGTERM and SIGKILL at random times during `ttwr-sim paper`,
`ttwr-sim run` and `ttwr.simulate_many`, each over a folder holding a complete earlier output.

For every kind and signal it reports the trials, the exit codes seen, the logs found finished
(complete or marked interrupted), the rows they hold, the `.incomplete` logs left by SIGKILL and
the rows recovered from them, the unreadable files, and whether any earlier complete log changed
(goal: none). Usage: .venv/bin/python scripts/recovery_trials.py [TRIALS [KINDS [SIGNALS]]]
(default 20, paper,run,simulate_many, INT,TERM,KILL); needs
target/release/ttwr-sim and the ttwr package.
"""

from __future__ import annotations

import hashlib
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import ttwr

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / "target" / "release" / "ttwr-sim"
SIGNALS = {"INT": signal.SIGINT, "TERM": signal.SIGTERM, "KILL": signal.SIGKILL}
MANY = """
import sys, ttwr
s = ttwr.Scenario.builtin("paper-ideal").replace(name="long", duration_s=%s)
runs = [{"scenario": s, "controller": c, "mcap": f"{sys.argv[1]}/long__{c}.mcap"}
        for c in ("fldc", "rafldc-sat", "rafldc")]
ttwr.simulate_many(runs, workers=2, record_every=1000)
"""


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def command(kind: str, out: Path, duration: float) -> list[str]:
    if kind == "paper":
        return [str(BIN), "paper", "--out", str(out), "--workers", "1"]
    if kind == "run":
        toml = out / "long.toml"
        toml.write_text(f'name = "long"\nduration_s = {duration}\n')
        return [str(BIN), "run", str(toml), "--out", str(out / "long.mcap")]
    return [sys.executable, "-c", MANY % duration, str(out)]


def earlier_output(kind: str, out: Path) -> dict[str, str]:
    """A complete output of the same command, run to its end (short runs for run/many)."""
    subprocess.run(command(kind, out, 2.0), check=False, capture_output=True)
    return {p.name: digest(p) for p in out.glob("*.mcap")}


def trial(kind: str, sig: str, rng: random.Random) -> Counter[str]:
    c: Counter[str] = Counter()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        before = earlier_output(kind, out)
        p = subprocess.Popen(
            command(kind, out, 600.0),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            # A background shell starts jobs with SIGINT ignored, which Python then keeps.
            preexec_fn=_default_sigint,
        )
        time.sleep(rng.uniform(0.05, 2.0 if kind == "paper" else 1.5))
        p.send_signal(SIGNALS[sig])
        try:
            code = p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            code = p.wait()
            c["hung"] += 1
        c[f"exit {code}"] += 1
        for f in sorted(out.iterdir()):
            if f.suffix == ".toml" or f.name.startswith("."):
                continue
            if f.name in before and digest(f) != before[f.name]:
                # A finished run replaces an earlier log with a complete one of its own.
                try:
                    r = ttwr.read_control_log(f)
                    bad = r.metrics["truncated"] or r.metrics.get("interrupted")
                except ttwr.TtwrError:
                    bad = True
                c["earlier log damaged" if bad else "earlier log replaced by a complete one"] += 1
            if f.suffix != ".mcap":
                continue
            left_by_kill = f.name.endswith(".incomplete.mcap")
            try:
                r = ttwr.read_control_log(f)
            except ttwr.TtwrError:
                c["unreadable .incomplete" if left_by_kill else "unreadable"] += 1
                continue
            if left_by_kill:
                c[".incomplete logs"] += 1
                c["rows recovered from .incomplete"] += len(r)
            elif r.metrics.get("interrupted"):
                c["interrupted logs (finished)"] += 1
                c["rows in interrupted logs"] += len(r)
    return c


def main() -> int:
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    kinds = sys.argv[2].split(",") if len(sys.argv) > 2 else ["paper", "run", "simulate_many"]
    sigs = sys.argv[3].split(",") if len(sys.argv) > 3 else list(SIGNALS)
    rng = random.Random(10)
    for kind in kinds:
        for sig in sigs:
            total: Counter[str] = Counter()
            for _ in range(trials):
                total += trial(kind, sig, rng)
            parts = ", ".join(f"{k}: {v}" for k, v in sorted(total.items()))
            print(f"{kind:13} SIG{sig:4} x{trials}: {parts}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

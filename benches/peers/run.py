"""The peer benchmark's runner: ttwr against the CasADi code-generation peer (README.md here).

For each workload (W3: paper-ideal FLDC, W2: paper-case1-accel RAFLDC-sat, both continuous,
50 s at 1 ms) it builds ttwr's timing binary (ttwr-peer-bench) and the peer, checks that the
peer's final state (q, nu, gamma_hat) agrees with ttwr's to --rtol (1e-9) and refuses to time a
peer that disagrees (exit status 1), then times both alternately, one process after the other,
and prints each side's median and min and the ratio ttwr/peer.

    python benches/peers/run.py                 # check, then 7 interleaved rounds
    python benches/peers/run.py --check-only    # only the equivalence check
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

try:
    from peer_codegen import DEFAULT_CFLAGS, PeerError, build_peer, workload_from_scenario
except ModuleNotFoundError as missing:  # casadi is an optional extra
    sys.exit(
        f"run.py: {missing.name} is required: pip install 'ttwr[peers]' (or pip install casadi)"
    )

# (label, scenario, controller) of issue #14's workloads.
WORKLOADS = (("W3", "paper-ideal", "fldc"), ("W2", "paper-case1-accel", "rafldc-sat"))


@dataclass(frozen=True)
class Pair:
    """One workload's two executables, ready to be timed."""

    label: str
    scenario: str
    controller: str
    peer: Path
    final: list[float]


def _run_json(cmd: Sequence[str]) -> Any:
    result = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise PeerError(
            f"{' '.join(map(str, cmd))} failed ({result.returncode}): {result.stderr.strip()}"
        )
    try:
        return json.loads(result.stdout)
    except json.JSONDecodeError as e:
        raise PeerError(
            f"{' '.join(map(str, cmd))}: expected one JSON object on stdout ({e})"
        ) from e


def build_ttwr(cargo: str) -> Path:
    """Builds ttwr-peer-bench in release mode (CARGO_TARGET_DIR respected); returns its path."""
    manifest = HERE / "Cargo.toml"
    cmd = [cargo, "build", "--release", "--quiet", "--manifest-path", str(manifest)]
    if subprocess.run(cmd, check=False).returncode != 0:
        raise PeerError(f"{' '.join(cmd)} failed")
    target = Path(os.environ.get("CARGO_TARGET_DIR", HERE / "target"))
    return target / "release" / "ttwr-peer-bench"


def ttwr_final(ttwr: Path, scenario: str, controller: str) -> list[float]:
    """ttwr's state at the run's last sample: q, nu, gamma_hat (10 values)."""
    out = _run_json([str(ttwr), "final", scenario, controller])
    if not out["survived"]:
        raise PeerError(f"ttwr: {scenario} {controller} did not survive: {out['failure']}")
    return [float(v) for v in out["q"] + out["nu"] + out["gamma_hat"]]


def disagreement(ttwr: Sequence[float], peer: Sequence[float], rtol: float) -> list[str]:
    """One line per state component where |peer - ttwr| > rtol * max(|ttwr|, |peer|)."""
    names = ["x", "y", "theta1", "theta0", "v0", "omega0", "gamma0", "gamma1", "gamma2", "gamma3"]
    lines = []
    for name, a, b in zip(names, ttwr, peer, strict=True):
        if not abs(b - a) <= rtol * max(abs(a), abs(b)):
            lines.append(
                f"  {name}: ttwr {a!r}, peer {b!r}, "
                f"relative difference {abs(b - a) / max(abs(a), abs(b)):.3e}"
            )
    return lines


def max_relative(ttwr: Sequence[float], peer: Sequence[float]) -> float:
    """The largest componentwise relative difference (0 where both are zero)."""
    return max(
        (abs(b - a) / max(abs(a), abs(b)) if a != b else 0.0)
        for a, b in zip(ttwr, peer, strict=True)
    )


def prepare(
    ttwr: Path, label: str, scenario: str, controller: str, args: argparse.Namespace
) -> Pair:
    """Generates and compiles the peer of one workload and checks it against ttwr."""
    spec = _run_json([str(ttwr), "scenario", scenario])
    workload = workload_from_scenario(spec, controller)
    peer = build_peer(
        workload,
        args.build_dir,
        args.cc,
        tuple(args.cflags.split()),
        args.params_as_inputs,
        args.domain_checks,
    )
    expected = ttwr_final(ttwr, scenario, controller)
    got = [float(v) for v in _run_json([str(peer), "0"])["final"]]
    bad = disagreement(expected, got, args.rtol)
    if bad:
        raise PeerError(
            f"{label} ({scenario} {controller}): the peer disagrees with ttwr beyond "
            f"{args.rtol:g} relative; "
            "refusing to time it:\n" + "\n".join(bad)
        )
    print(
        f"{label} ({scenario} {controller}): peer agrees with ttwr, max relative difference "
        f"{max_relative(expected, got):.2e} (tolerance {args.rtol:g})"
    )
    return Pair(label, scenario, controller, peer, got)


@dataclass
class Timings:
    """One side's wall times of single runs, and its CPU time per run (the child processes'
    user + system time over all their runs, warm-up included: robust to a loaded machine)."""

    wall_s: list[float]
    cpu_per_run_s: list[float]


def _timed_json(cmd: Sequence[str], runs: int, into: Timings) -> Any:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = _run_json(cmd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    into.wall_s += [float(t) for t in out["times_s"]]
    into.cpu_per_run_s.append(cpu_s / (runs + 1))  # each program runs once untimed first
    return out


def time_pair(ttwr: Path, pair: Pair, rounds: int, runs: int) -> tuple[Timings, Timings]:
    """`rounds` interleaved rounds of `runs` timed runs each, the side going first alternating."""
    ttwr_t, peer_t = Timings([], []), Timings([], [])
    for r in range(rounds):
        for side in ("ttwr", "peer") if r % 2 == 0 else ("peer", "ttwr"):
            if side == "ttwr":
                _timed_json(
                    [str(ttwr), "time", pair.scenario, pair.controller, str(runs)], runs, ttwr_t
                )
            elif _timed_json([str(pair.peer), str(runs)], runs, peer_t)["final"] != pair.final:
                raise PeerError(f"{pair.label}: the peer's final state changed between runs")
    return ttwr_t, peer_t


def report(pair: Pair, ttwr: Timings, peer: Timings) -> str:
    """Each side's median and min wall time [ms] and the ratios ttwr/peer, then the same of
    the CPU time per run."""
    lines = [f"{pair.label} {pair.scenario} {pair.controller} ({len(ttwr.wall_s)} runs each):"]
    for what, a, b in (
        ("wall", ttwr.wall_s, peer.wall_s),
        ("cpu", ttwr.cpu_per_run_s, peer.cpu_per_run_s),
    ):
        am, bm, an, bn = statistics.median(a), statistics.median(b), min(a), min(b)
        lines.append(
            f"  {what}: ttwr median {am * 1e3:.1f} ms min {an * 1e3:.1f} ms | "
            f"peer median {bm * 1e3:.1f} ms min {bn * 1e3:.1f} ms | "
            f"ttwr/peer median {am / bm:.2f}x min {an / bn:.2f}x"
        )
    return "\n".join(lines)


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--check-only", action="store_true", help="check the peers against ttwr, time nothing"
    )
    p.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    p.add_argument(
        "--runs", type=int, default=1, help="timed runs per program per round (default 1)"
    )
    p.add_argument(
        "--rtol", type=float, default=1e-9, help="relative tolerance of the check (default 1e-9)"
    )
    p.add_argument(
        "--workload",
        choices=[w[0] for w in WORKLOADS],
        action="append",
        help="W3 and/or W2 (default both)",
    )
    p.add_argument("--cc", default="gcc", help="C compiler (default gcc)")
    p.add_argument(
        "--cflags",
        default=" ".join(DEFAULT_CFLAGS),
        help=f"C flags (default {' '.join(DEFAULT_CFLAGS)!r}: strict IEEE, no contraction)",
    )
    p.add_argument(
        "--domain-checks",
        action="store_true",
        help="the peer checks what ttwr checks every step (the kinematic law's domain, the "
        "divergence limits, a finite state) and stops where ttwr would",
    )
    p.add_argument(
        "--params-as-inputs",
        action="store_true",
        help="the peer takes the plant's and the controller's parameters as inputs "
        "(default: constants folded into the generated code)",
    )
    p.add_argument(
        "--build-dir", type=Path, default=HERE / "build", help="where the peers are generated"
    )
    p.add_argument(
        "--ttwr-bin", type=Path, help="a built ttwr-peer-bench (default: cargo build it)"
    )
    p.add_argument("--cargo", default="cargo", help="cargo executable")
    args = p.parse_args(argv)
    if args.rounds < 1 or args.runs < 1:
        p.error("--rounds and --runs: expected positive integers")
    if not (args.rtol > 0.0):
        p.error("--rtol: expected a positive number")
    return args


def main(argv: Sequence[str]) -> int:
    """Checks, then times; 1 on any disagreement or failure, with its reason on stderr."""
    args = parse_args(argv)
    chosen = [w for w in WORKLOADS if args.workload is None or w[0] in args.workload]
    try:
        ttwr = args.ttwr_bin if args.ttwr_bin is not None else build_ttwr(args.cargo)
        pairs = [prepare(ttwr, *w, args) for w in chosen]
        if args.check_only:
            return 0
        for pair in pairs:
            print(report(pair, *time_pair(ttwr, pair, args.rounds, args.runs)))
    except (PeerError, OSError) as e:
        print(f"run.py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The floating-point work of a generated peer step and its loop-carried dependency chain.

Reads the C that `peer_codegen.py` generated for one workload (`BUILD_DIR/<workload>/peer_step.c`,
CasADi's straight-line `casadi_f0`) and prints:

- how many operations of each kind one RK4 step executes (multiplications, additions,
  divisions, square roots, sine/cosine calls, comparisons);
- the longest chain of dependent operations from the state the step reads (its first input) to
  the state it returns: the part of the step that the next step must wait for, which no
  compiler or processor can overlap with anything else. The reference (a function of time only)
  and the constants are off that chain.

Each operation on the chain costs its latency. The defaults are nanoseconds measured with
dependent chains of each instruction (and of glibc's `sincos`) on the 2-core development machine
(AMD EPYC, 4.36 GHz, 2026-12-24: addsd 2 cycles, mulsd 3, divsd 13, sqrtsd about 21, sincos
about 62); pass `--latency-ns kind=value` to use another machine's. A sine and a cosine of the
same value count as one `sincos` call, as gcc emits them.

    python benches/peers/critical_path.py [--build-dir DIR] [--workload NAME] [--step-ns NS]

`--step-ns` (a measured time per RK4 step, e.g. from `run.py`: the 50 s run's time / 50 000)
adds the chain's share of it. Exit status 1, with the reason on stderr, when the file is missing
or is not CasADi's generated step.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Latency per operation kind in ns, measured on the development machine (module docstring).
DEFAULT_LATENCY_NS: dict[str, float] = {
    "add": 0.46,
    "mul": 0.70,
    "div": 2.99,
    "sqrt": 4.9,
    "sincos": 14.2,
    "cmp": 0.23,
}

_ASSIGN = re.compile(r"^(a\d+)=(.*);$")
_OUTPUT = re.compile(r"^if \(res\[0\]!=0\) res\[0\]\[(\d+)\]=(a\d+);$")
_VAR = re.compile(r"\ba\d+\b")


class CriticalPathError(Exception):
    """The input is not a generated step this tool understands."""


@dataclass
class StepAnalysis:
    """What one generated step executes and how long its state-to-state chain is."""

    counts: dict[str, int] = field(default_factory=dict)
    #: Per state output index: the latency (ns) of its longest chain back to the state input,
    #: or None where the output does not depend on the state.
    chain_ns: dict[int, float | None] = field(default_factory=dict)

    @property
    def longest_chain_ns(self) -> float:
        """The loop-carried chain: the longest over the state outputs."""
        chains = [c for c in self.chain_ns.values() if c is not None]
        return max(chains, default=0.0)


#: The functions of generated code and the kind of operation each is timed as (a rounding or a
#: min/max costs about what an addition or a comparison does).
_FUNCTIONS: dict[str, str] = {
    "sin": "sincos",
    "cos": "sincos",
    "sqrt": "sqrt",
    "casadi_sq": "mul",
    "casadi_fmax": "cmp",
    "casadi_fmin": "cmp",
    "casadi_fabs": "cmp",
    "fabs": "cmp",
    "ceil": "add",
    "floor": "add",
}
_CALL = re.compile(r"^([A-Za-z_]\w*)\(")


def _kind(expr: str) -> str | None:
    """The operation an assignment performs, or None for a load, a constant or a copy.

    Raises CriticalPathError for a function call it does not know, rather than mistime it.
    """
    if expr.startswith("arg[") or not _VAR.search(expr):
        return None
    call = _CALL.match(expr)
    if call:
        kind = _FUNCTIONS.get(call.group(1))
        if kind is None:
            raise CriticalPathError(f"unknown function {call.group(1)!r} in {expr!r}")
        return kind
    if "?" in expr or "<" in expr or "!" in expr or "=" in expr or ">" in expr:
        return "cmp"
    if "/" in expr:
        return "div"
    if "*" in expr:
        return "mul"
    if "+" in expr or "-" in expr:
        return "add"
    return None


def analyse(source: str, latency_ns: dict[str, float]) -> StepAnalysis:
    """Counts the operations of `casadi_f0` in `source` and times its state-to-state chain."""
    start = source.find("static int casadi_f0(")
    if start < 0:
        raise CriticalPathError("no casadi_f0 function: not a CasADi-generated step")
    end = source.find("\n}\n", start)
    body = source[start : end if end >= 0 else len(source)]
    # Per variable: when its current value is ready, counted from the state input (None: it
    # does not depend on the state). Variables are reused, so the map follows assignments.
    ready: dict[str, float | None] = {}
    # sin and cos of the same value (same variable, same assignment) are one call.
    sincos_of: dict[tuple[str, int], float | None] = {}
    generation: dict[str, int] = {}
    result = StepAnalysis()
    for raw in body.splitlines():
        line = raw.strip()
        out = _OUTPUT.match(line)
        if out:
            result.chain_ns[int(out.group(1))] = ready.get(out.group(2))
            continue
        m = _ASSIGN.match(line)
        if not m:
            continue
        dst, expr = m.groups()
        kind = _kind(expr)
        operands = _VAR.findall(expr)
        if expr.startswith("arg[0]"):
            value: float | None = 0.0
        elif kind is None:
            # A load of another input, a constant or a copy of one variable.
            value = ready.get(operands[0]) if operands and not expr.startswith("arg[") else None
        else:
            times = [ready.get(v) for v in operands]
            known = [t for t in times if t is not None]
            before = max(known) if known else None
            if kind == "sincos":
                key = (operands[0], generation.get(operands[0], 0))
                if key in sincos_of:
                    value = sincos_of[key]
                else:
                    result.counts["sincos"] = result.counts.get("sincos", 0) + 1
                    value = None if before is None else before + latency_ns["sincos"]
                    sincos_of[key] = value
                ready[dst] = value
                generation[dst] = generation.get(dst, 0) + 1
                continue
            result.counts[kind] = result.counts.get(kind, 0) + 1
            value = None if before is None else before + latency_ns[kind]
        ready[dst] = value
        generation[dst] = generation.get(dst, 0) + 1
    if not result.chain_ns:
        raise CriticalPathError("casadi_f0 writes no state output res[0][k]")
    return result


def _latencies(pairs: list[str]) -> dict[str, float]:
    latency = dict(DEFAULT_LATENCY_NS)
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or name not in latency:
            raise CriticalPathError(
                f"--latency-ns: expected KIND=NS with KIND one of {', '.join(latency)}, "
                f"got {pair!r}"
            )
        try:
            latency[name] = float(value)
        except ValueError:
            raise CriticalPathError(
                f"--latency-ns {name}: expected a number, got {value!r}"
            ) from None
    return latency


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build-dir", type=Path, default=HERE / "build")
    p.add_argument(
        "--workload",
        action="append",
        help="a folder of the build dir (default: every one with a peer_step.c)",
    )
    p.add_argument("--latency-ns", action="append", default=[], metavar="KIND=NS")
    p.add_argument("--step-ns", type=float, help="a measured time per RK4 step, ns")
    args = p.parse_args(argv)
    try:
        latency = _latencies(args.latency_ns)
        names = args.workload or sorted(
            d.name for d in args.build_dir.glob("*") if (d / "peer_step.c").is_file()
        )
        if not names:
            raise CriticalPathError(
                f"{args.build_dir}: no generated peer (run benches/peers/run.py --check-only first)"
            )
        for name in names:
            path = args.build_dir / name / "peer_step.c"
            try:
                source = path.read_text()
            except OSError as e:
                raise CriticalPathError(f"{path}: {e.strerror}") from None
            try:
                a = analyse(source, latency)
            except CriticalPathError as e:
                raise CriticalPathError(f"{path}: {e}") from None
            ops = ", ".join(f"{k} {v}" for k, v in sorted(a.counts.items()))
            line = f"{name}: {ops}; state-to-state chain {a.longest_chain_ns:.0f} ns"
            if args.step_ns:
                share = a.longest_chain_ns / args.step_ns
                line += f" ({share:.0%} of a {args.step_ns:.0f} ns step)"
            print(line)
    except CriticalPathError as e:
        print(f"critical_path: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

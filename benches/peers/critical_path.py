"""The floating-point work of a generated peer step and its loop-carried dependency chain.

Reads the C that `peer_codegen.py` generated for a workload (`BUILD_DIR/<workload>/peer_step.c`:
CasADi's straight-line functions, one per step variant, e.g. W2's `peer_step_off` before its
disturbance and `peer_step_on` after) and prints, for each function:

- how many operations of each kind the generated C writes for one RK4 step (multiplications,
  additions, divisions, square roots, sine/cosine calls, ...). CasADi's C repeats some work; the
  compiler removes part of it, so the compiled step executes somewhat fewer;
- the longest chain of dependent operations from the state the step reads (its first input)
  to the state it returns, timed with a latency per operation: an estimate, from a latency
  model, of the part of the step that the next step must wait for. The reference (a function
  of time only) and the constants are off that chain.

The default latencies (`DEFAULT_LATENCY_NS`) were measured with dependent chains of each
instruction or call on the 2-core development machine (AMD EPYC, 4.36 GHz, 2026-12-24), except
where their comment says otherwise; pass `--latency-ns KIND=NS` for another machine's. A sine and
a cosine of the same value count as one `sincos` call, as gcc emits them.

    python benches/peers/critical_path.py [--build-dir DIR] [--workload NAME] [--step-ns NAME=NS]

`--step-ns NAME=NS` (a measured time per RK4 step of workload NAME, e.g. from `run.py`: the 50 s
run's time / 50 000) adds the chain's share of it. Exit status 1, with the reason on stderr, for
a missing file or anything in it that is not a form of CasADi's generated code this tool knows.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Latency per operation kind in ns (module docstring).
DEFAULT_LATENCY_NS: dict[str, float] = {
    "add": 0.46,  # addsd/subsd, 2 cycles
    "mul": 0.70,  # mulsd, 3 cycles
    "div": 2.99,  # divsd, 13 cycles
    "sqrt": 4.4,  # sqrtsd, about 19 cycles
    "sincos": 14.2,  # glibc sincos, about 62 cycles
    "minmax": 0.86,  # a call of glibc fmax/fmin
    "round": 0.64,  # ceil/floor (roundsd)
    "logic": 0.23,  # not measured: one cycle assumed for a compare, blend, negation or |x|
}

#: The functions of generated code and the kind each is timed as.
_FUNCTIONS: dict[str, str] = {
    "sin": "sincos",
    "cos": "sincos",
    "sqrt": "sqrt",
    "casadi_sq": "mul",
    "casadi_fmax": "minmax",
    "casadi_fmin": "minmax",
    "fmax": "minmax",
    "fmin": "minmax",
    "casadi_fabs": "logic",
    "fabs": "logic",
    "ceil": "round",
    "floor": "round",
}

_NUM = r"-?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"
_V = r"a\d+"
_BINARY_KIND = {
    "*": "mul",
    "/": "div",
    "+": "add",
    "-": "add",
    "<": "logic",
    "<=": "logic",
    ">": "logic",
    ">=": "logic",
    "==": "logic",
    "!=": "logic",
    "&&": "logic",
    "||": "logic",
}
# Each form of an assignment's right-hand side, in CasADi's printing.
_LOAD = re.compile(r"^arg\[(\d+)\]\? arg\[\1\]\[\d+\] : 0$")
_CONSTANT = re.compile(rf"^{_NUM}$")
_COPY = re.compile(rf"^({_V})$")
_BINARY = re.compile(rf"^\(({_V}|{_NUM})(\*|/|\+|-|<=|>=|<|>|==|!=|&&|\|\|)({_V}|{_NUM})\)$")
_UNARY = re.compile(rf"^\((-|!)({_V})\)$")
_TERNARY = re.compile(rf"^\(({_V})\?({_V}):0\)$")
_CALL = re.compile(rf"^([A-Za-z_]\w*)\(({_V})(?:,({_V}))?\)$")

_FUNCTION = re.compile(r"^static int (casadi_f\d+)\(", re.M)
_EXPORT = re.compile(r"CASADI_SYMBOL_EXPORT int (\w+)\([^)]*\)\s*\{\s*return (casadi_f\d+)\(")
_ASSIGN = re.compile(rf"^({_V})=(.*);$")
_OUTPUT = re.compile(rf"^if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]=({_V});$")
_SKIPPED = re.compile(r"^(casadi_real |casadi_int |return 0;$|/\*|\}$|$)")


class CriticalPathError(Exception):
    """The input is not a generated step this tool understands."""


@dataclass
class StepAnalysis:
    """What one generated step function writes and how long its state-to-state chain is."""

    counts: dict[str, int] = field(default_factory=dict)
    #: Per state output index: the latency (ns) of its longest chain back to the state input,
    #: or None where the output does not depend on the state.
    chain_ns: dict[int, float | None] = field(default_factory=dict)

    @property
    def longest_chain_ns(self) -> float:
        """The loop-carried chain: the longest over the state outputs."""
        chains = [c for c in self.chain_ns.values() if c is not None]
        return max(chains, default=0.0)


def _operation(expr: str) -> tuple[str | None, list[str]]:
    """The kind of operation an assignment's right-hand side performs (None for a load, a
    constant or a copy) and the variables it reads. An unknown form is an error: a
    misread form would be timed wrong without a word."""
    if _LOAD.match(expr) or _CONSTANT.match(expr):
        return None, []
    if m := _COPY.match(expr):
        return None, [m.group(1)]
    if m := _BINARY.match(expr):
        left, op, right = m.groups()
        operands = [x for x in (left, right) if x.startswith("a")]
        kind = _BINARY_KIND[op]
        # x·2 is exact as x + x, which compilers emit for it.
        if op == "*" and {left, right} & {"2.", "2"}:
            kind = "add"
        return kind, operands
    if m := _UNARY.match(expr):
        return "logic", [m.group(2)]
    if m := _TERNARY.match(expr):
        return "logic", [m.group(1), m.group(2)]
    if m := _CALL.match(expr):
        call_kind = _FUNCTIONS.get(m.group(1))
        if call_kind is None:
            raise CriticalPathError(f"unknown function {m.group(1)!r} in {expr!r}")
        return call_kind, [v for v in m.groups()[1:] if v]
    raise CriticalPathError(f"unknown expression form {expr!r}")


def _analyse_body(body: str, latency_ns: dict[str, float]) -> StepAnalysis:
    # Per variable: when its current value is ready, counted from the state input (None: it
    # does not depend on the state). Variables are reused, so the map follows assignments.
    ready_ns: dict[str, float | None] = {}
    # sin and cos of the same value (same variable, same assignment of it) are one call.
    sincos_ready_ns: dict[tuple[str, int], float | None] = {}
    generation: dict[str, int] = {}
    result = StepAnalysis()
    for raw in body.splitlines()[1:]:
        line = raw.strip()
        if out := _OUTPUT.match(line):
            if out.group(1) == "0":
                result.chain_ns[int(out.group(2))] = ready_ns.get(out.group(3))
            continue
        m = _ASSIGN.match(line)
        if not m:
            if _SKIPPED.match(line):
                continue
            raise CriticalPathError(f"unknown statement {line!r}")
        dst, expr = m.groups()
        kind, operands = _operation(expr)
        value_ns: float | None
        if expr.startswith("arg[0]"):
            value_ns = 0.0
        elif kind is None:
            value_ns = ready_ns.get(operands[0]) if operands else None
        else:
            known = [t for t in (ready_ns.get(v) for v in operands) if t is not None]
            start_ns = max(known) if known else None
            if kind == "sincos":
                # Keyed before `dst` is reassigned: `a014=sin(a014)` reads the old value.
                key = (operands[0], generation.get(operands[0], 0))
                if key not in sincos_ready_ns:
                    result.counts["sincos"] = result.counts.get("sincos", 0) + 1
                    sincos_ready_ns[key] = (
                        None if start_ns is None else start_ns + latency_ns["sincos"]
                    )
                value_ns = sincos_ready_ns[key]
            else:
                result.counts[kind] = result.counts.get(kind, 0) + 1
                value_ns = None if start_ns is None else start_ns + latency_ns[kind]
        ready_ns[dst] = value_ns
        generation[dst] = generation.get(dst, 0) + 1
    return result


def analyse_functions(source: str, latency_ns: dict[str, float]) -> dict[str, StepAnalysis]:
    """Each generated step function of `source`, by its exported name (CasADi's internal name
    where it has none), with what it writes for one step and its state-to-state chain."""
    exported: dict[str, str] = {internal: name for name, internal in _EXPORT.findall(source)}
    starts = [(m.start(), m.group(1)) for m in _FUNCTION.finditer(source)]
    if not starts:
        raise CriticalPathError("no casadi_f function: not a CasADi-generated step")
    result: dict[str, StepAnalysis] = {}
    for start, internal in starts:
        end = source.find("\n}\n", start)
        body = source[start : end if end >= 0 else len(source)]
        name = exported.get(internal, internal)
        try:
            analysis = _analyse_body(body, latency_ns)
        except CriticalPathError as e:
            raise CriticalPathError(f"{name}: {e}") from None
        if not analysis.chain_ns:
            raise CriticalPathError(f"{name} writes no state output res[0][k]")
        result[name] = analysis
    return result


def _key_numbers(pairs: list[str], flag: str, keys: dict[str, float] | None) -> dict[str, float]:
    """`KEY=NUMBER` arguments of `flag` as a map; with `keys`, only those keys, over their
    values."""
    out = dict(keys or {})
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or (keys is not None and name not in keys):
            expected = f"KEY one of {', '.join(keys)}" if keys is not None else "a workload"
            raise CriticalPathError(f"{flag}: expected KEY=NUMBER with {expected}, got {pair!r}")
        try:
            out[name] = float(value)
        except ValueError:
            raise CriticalPathError(f"{flag} {name}: expected a number, got {value!r}") from None
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build-dir", type=Path, default=HERE / "build")
    p.add_argument(
        "--workload",
        action="append",
        help="a folder of the build dir (default: every one with a peer_step.c)",
    )
    p.add_argument("--latency-ns", action="append", default=[], metavar="KIND=NS")
    p.add_argument(
        "--step-ns",
        action="append",
        default=[],
        metavar="WORKLOAD=NS",
        help="a measured time per RK4 step of a workload, ns",
    )
    args = p.parse_args(argv)
    try:
        latency_ns = _key_numbers(args.latency_ns, "--latency-ns", DEFAULT_LATENCY_NS)
        step_ns = _key_numbers(args.step_ns, "--step-ns", None)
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
                functions = analyse_functions(source, latency_ns)
            except CriticalPathError as e:
                raise CriticalPathError(f"{path}: {e}") from None
            for function, a in functions.items():
                ops = ", ".join(f"{k} {v}" for k, v in sorted(a.counts.items()))
                line = f"{name} {function}: {ops}; state-to-state chain {a.longest_chain_ns:.0f} ns"
                if name in step_ns:
                    share = a.longest_chain_ns / step_ns[name]
                    line += f" ({share:.0%} of a {step_ns[name]:.0f} ns step)"
                print(line)
    except CriticalPathError as e:
        print(f"critical_path: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

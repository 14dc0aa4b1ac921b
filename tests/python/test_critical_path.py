"""benches/peers/critical_path.py: operation counts and the state-to-state chain of a generated
step, on small hand-written steps in CasADi's form whose answers are known."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import pytest

_PATH = Path(__file__).resolve().parents[2] / "benches" / "peers" / "critical_path.py"
_SPEC = importlib.util.spec_from_file_location("critical_path", _PATH)
assert _SPEC is not None and _SPEC.loader is not None
cp = importlib.util.module_from_spec(_SPEC)
sys.modules["critical_path"] = cp
_SPEC.loader.exec_module(cp)

# Powers of ten per kind, so that a sum of latencies tells which operations it holds.
LATENCY_NS = {
    "add": 1.0,
    "mul": 10.0,
    "div": 100.0,
    "sqrt": 1000.0,
    "sincos": 10000.0,
    "minmax": 100000.0,
    "round": 1e6,
    "logic": 1e7,
}


def function(internal: str, *lines: str, exported: str | None = None) -> str:
    body = "\n".join(f"  {line}" for line in lines)
    text = (
        f"static int {internal}(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
        "casadi_real* w, int mem) {\n"
        f"  casadi_real a000, a001, a002;\n{body}\n  return 0;\n}}\n\n"
    )
    if exported:
        text += (
            f"CASADI_SYMBOL_EXPORT int {exported}(const casadi_real** arg, casadi_real** res, "
            f"casadi_int* iw, casadi_real* w, int mem){{\n"
            f"  return {internal}(arg, res, iw, w, mem);\n}}\n\n"
        )
    return text


def step(*lines: str) -> Any:
    [(name, analysis)] = cp.analyse_functions(function("casadi_f0", *lines), LATENCY_NS).items()
    assert name == "casadi_f0"
    return analysis


def test_the_chain_adds_the_latencies_along_the_state_path_only() -> None:
    a = step(
        "a000=arg[0]? arg[0][0] : 0;",
        "a001=(a000*a000);",
        "a002=(a001-a000);",
        # The time input and a constant: a division off the chain.
        "a003=arg[1]? arg[1][0] : 0;",
        "a004=-2.5000000000000000e+00;",
        "a004=(a003/a004);",
        "a005=(a002*a004);",
        "if (res[0]!=0) res[0][0]=a005;",
        "if (res[0]!=0) res[0][1]=a004;",
        # Another output (not the state) is not a chain.
        "if (res[1]!=0) res[1][0]=a005;",
    )
    assert a.counts == {"mul": 2, "add": 1, "div": 1}
    assert a.chain_ns[0] == 10.0 + 1.0 + 10.0
    assert a.chain_ns[1] is None  # a function of time only
    assert a.longest_chain_ns == 21.0


def test_sine_and_cosine_of_one_value_are_one_call_and_a_reassigned_name_is_a_new_value() -> None:
    a = step(
        "a000=arg[0]? arg[0][0] : 0;",
        "a001=cos(a000);",
        # The result into its operand, as CasADi writes it: the same value as the cos above.
        "a000=sin(a000);",
        "a001=(a001+a000);",
        "a000=(a001*a001);",
        "a002=cos(a000);",
        "a002=(a002+a001);",
        "if (res[0]!=0) res[0][0]=a002;",
    )
    assert a.counts["sincos"] == 2
    # sincos, add, mul, sincos, add.
    assert a.chain_ns[0] == 10000.0 + 1.0 + 10.0 + 10000.0 + 1.0


def test_every_form_of_the_generated_code_is_timed_as_its_kind() -> None:
    a = step(
        "a000=arg[0]? arg[0][0] : 0;",
        "a001=(2.*a000);",  # x + x
        "a001=(1./a001);",
        "a001=(-a001);",
        "a002=(a001<a000);",
        "a002=(!a002);",
        "a002=(a002?a001:0);",
        "a002=casadi_fmax(a002,a001);",
        "a002=ceil(a002);",
        "a002=sqrt(a002);",
        "a002=casadi_sq(a002);",
        "a001=a002;",  # a copy: no time
        "if (res[0]!=0) res[0][0]=a001;",
    )
    assert a.counts == {
        "add": 1,
        "div": 1,
        "logic": 4,
        "minmax": 1,
        "round": 1,
        "sqrt": 1,
        "mul": 1,
    }
    assert a.chain_ns[0] == 1.0 + 100.0 + 4 * 1e7 + 100000.0 + 1e6 + 1000.0 + 10.0


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("a001=atan2(a000,a000);", "unknown function 'atan2'"),
        ("a001=(a000%a000);", "unknown expression form"),
        ("a001=(a000*a000*a000);", "unknown expression form"),
        ("for (i=0; i<3; ++i) a001=a000;", "unknown statement"),
    ],
)
def test_an_unknown_form_is_an_error_not_a_guess(line: str, message: str) -> None:
    with pytest.raises(cp.CriticalPathError, match=message):
        step("a000=arg[0]? arg[0][0] : 0;", line, "if (res[0]!=0) res[0][0]=a001;")


def test_not_a_generated_step_is_an_error() -> None:
    with pytest.raises(cp.CriticalPathError, match="no casadi_f function"):
        cp.analyse_functions("int main(void) { return 0; }\n", LATENCY_NS)
    with pytest.raises(cp.CriticalPathError, match="casadi_f0 writes no state output"):
        step("a000=arg[0]? arg[0][0] : 0;")


def test_each_function_of_a_file_is_analysed_under_its_exported_name() -> None:
    source = function(
        "casadi_f0",
        "a000=arg[0]? arg[0][0] : 0;",
        "a001=(a000+a000);",
        "if (res[0]!=0) res[0][0]=a001;",
        exported="peer_step_off",
    ) + function(
        "casadi_f1",
        "a000=arg[0]? arg[0][0] : 0;",
        "a001=(a000/a000);",
        "if (res[0]!=0) res[0][0]=a001;",
        exported="peer_step_on",
    )
    got = cp.analyse_functions(source, LATENCY_NS)
    assert {k: v.longest_chain_ns for k, v in got.items()} == {
        "peer_step_off": 1.0,
        "peer_step_on": 100.0,
    }


def test_the_command_reads_a_build_folder_and_refuses_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "w").mkdir()
    (tmp_path / "w" / "peer_step.c").write_text(
        function(
            "casadi_f0",
            "a000=arg[0]? arg[0][0] : 0;",
            "a001=(a000/a000);",
            "if (res[0]!=0) res[0][0]=a001;",
            exported="peer_step_off",
        )
    )
    assert cp.main(["--build-dir", str(tmp_path), "--step-ns", "w=29.9"]) == 0
    out = capsys.readouterr().out
    assert out == "w peer_step_off: div 1; state-to-state chain 3 ns (10% of a 30 ns step)\n"
    assert cp.main(["--build-dir", str(tmp_path), "--latency-ns", "div=x"]) == 1
    assert "--latency-ns div: expected a number" in capsys.readouterr().err
    assert cp.main(["--build-dir", str(tmp_path), "--step-ns", "450"]) == 1
    assert "--step-ns: expected KEY=NUMBER with a workload" in capsys.readouterr().err
    assert cp.main(["--build-dir", str(tmp_path), "--latency-ns", "tan=1"]) == 1
    assert "--latency-ns: expected KEY=NUMBER with KEY one of add, mul" in capsys.readouterr().err
    assert cp.main(["--build-dir", str(tmp_path / "none")]) == 1
    assert "no generated peer" in capsys.readouterr().err

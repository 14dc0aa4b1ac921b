"""benches/peers/critical_path.py: operation counts and the state-to-state chain of a generated
step, on small hand-written steps in CasADi's form whose answers are known."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[2] / "benches" / "peers" / "critical_path.py"
_SPEC = importlib.util.spec_from_file_location("critical_path", _PATH)
assert _SPEC is not None and _SPEC.loader is not None
cp = importlib.util.module_from_spec(_SPEC)
sys.modules["critical_path"] = cp
_SPEC.loader.exec_module(cp)

LAT = {"add": 1.0, "mul": 10.0, "div": 100.0, "sqrt": 1000.0, "sincos": 10000.0, "cmp": 0.5}


def step(*lines: str) -> str:
    body = "\n".join(f"  {line}" for line in lines)
    return (
        "/* generated */\n"
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
        "casadi_real* w, int mem) {\n"
        f"  casadi_real a000, a001, a002;\n{body}\n  return 0;\n}}\n"
    )


def test_the_chain_adds_the_latencies_along_the_state_path_only() -> None:
    a = cp.analyse(
        step(
            "a000=arg[0]? arg[0][0] : 0;",
            "a001=(a000*a000);",
            "a002=(a001+a000);",
            # The time input and a constant: a division off the chain.
            "a003=arg[1]? arg[1][0] : 0;",
            "a004=2.5000000000000000e+00;",
            "a004=(a003/a004);",
            "a005=(a002*a004);",
            "if (res[0]!=0) res[0][0]=a005;",
            "if (res[0]!=0) res[0][1]=a004;",
        ),
        LAT,
    )
    assert a.counts == {"mul": 2, "add": 1, "div": 1}
    assert a.chain_ns[0] == 10.0 + 1.0 + 10.0
    assert a.chain_ns[1] is None  # a function of time only
    assert a.longest_chain_ns == 21.0


def test_sine_and_cosine_of_one_value_are_one_call_and_a_reassigned_name_is_a_new_value() -> None:
    a = cp.analyse(
        step(
            "a000=arg[0]? arg[0][0] : 0;",
            "a001=sin(a000);",
            "a002=cos(a000);",
            "a001=(a001+a002);",
            "a000=(a000*a000);",
            "a002=cos(a000);",
            "a002=(a002+a001);",
            "if (res[0]!=0) res[0][0]=a002;",
        ),
        LAT,
    )
    assert a.counts["sincos"] == 2
    # mul, sincos, then the last add; the first sincos and its add run beside them.
    assert a.chain_ns[0] == 10.0 + 10000.0 + 1.0


def test_min_max_and_rounding_are_timed_and_an_unknown_call_is_an_error() -> None:
    a = cp.analyse(
        step(
            "a000=arg[0]? arg[0][0] : 0;",
            "a001=casadi_fmax(a000,a000);",
            "a001=ceil(a001);",
            "if (res[0]!=0) res[0][0]=a001;",
        ),
        LAT,
    )
    assert a.chain_ns[0] == 0.5 + 1.0
    with pytest.raises(cp.CriticalPathError, match="unknown function 'atan2'"):
        cp.analyse(
            step("a000=arg[0]? arg[0][0] : 0;", "a001=atan2(a000,a000);", "res[0][0]=a001;"),
            LAT,
        )


def test_not_a_generated_step_is_an_error() -> None:
    with pytest.raises(cp.CriticalPathError, match="no casadi_f0"):
        cp.analyse("int main(void) { return 0; }\n", LAT)
    with pytest.raises(cp.CriticalPathError, match="no state output"):
        cp.analyse(step("a000=arg[0]? arg[0][0] : 0;"), LAT)


def test_the_command_reads_a_build_folder_and_refuses_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "w").mkdir()
    (tmp_path / "w" / "peer_step.c").write_text(
        step("a000=arg[0]? arg[0][0] : 0;", "a001=(a000/a000);", "if (res[0]!=0) res[0][0]=a001;")
    )
    assert cp.main(["--build-dir", str(tmp_path), "--step-ns", "29.9"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("w: div 1; state-to-state chain 3 ns (10% of a 30 ns step)")
    assert cp.main(["--build-dir", str(tmp_path), "--latency-ns", "div=x"]) == 1
    assert "--latency-ns div: expected a number" in capsys.readouterr().err
    assert cp.main(["--build-dir", str(tmp_path / "none")]) == 1
    assert "no generated peer" in capsys.readouterr().err

"""Hostile input to the Python API (hypothesis): random scenario dicts, arrays of any shape and
value, arbitrary strings and bytes. Every failure is a TtwrError, TypeError or ValueError with a
message, never a crash of the interpreter or another exception type."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ttwr

ALLOWED = (ttwr.TtwrError, TypeError, ValueError)

FIELDS = [
    "name",
    "description",
    "duration_s",
    "dt_s",
    "initial",
    "trajectory",
    "plant",
    "controller",
    "disturbance",
    "parameter_jumps",
    "tau_max_nm",
    "windows",
    "viz_period_s",
    "allow_implausible",
]

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.001, 50.0]),
)
leaves = st.one_of(numbers, st.text(max_size=20), st.booleans(), st.none())
values = st.recursive(
    leaves,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6),
        st.dictionaries(st.sampled_from(["q", "u", "kind", "m0_kg", "d1_m", "r", "x"]), inner),
    ),
    max_leaves=12,
)
scenario_dicts = st.dictionaries(
    st.one_of(st.sampled_from(FIELDS), st.text(max_size=8)), values, max_size=6
)


def _ok_or_allowed(f: Any, *args: Any, **kwargs: Any) -> Any:
    try:
        return f(*args, **kwargs)
    except ALLOWED as e:
        assert str(e), f"{type(e).__name__} without a message"
        return None


@settings(max_examples=300, deadline=None)
@given(scenario_dicts)
def test_random_scenario_dicts(d: dict[str, Any]) -> None:
    s = _ok_or_allowed(lambda: ttwr.Scenario(**d))
    if s is None:
        return
    short = _ok_or_allowed(s.replace, duration_s=0.01, dt_s=0.001, windows=[[0.0, 0.01]])
    if short is not None:
        r = _ok_or_allowed(ttwr.simulate, short, controller="fldc")
        assert r is None or isinstance(r.survived, bool)


arrays = st.one_of(
    st.lists(numbers, max_size=6),
    st.text(max_size=6),
    st.none(),
    numbers,
    st.lists(st.lists(numbers, max_size=3), max_size=3),
)


@settings(max_examples=300, deadline=None)
@given(numbers, arrays, arrays, arrays)
def test_evaluate_on_random_shapes_and_values(t: Any, q: Any, u: Any, g: Any) -> None:
    _ok_or_allowed(ttwr.evaluate, t, q, u, g)


@settings(max_examples=100, deadline=None)
@given(st.one_of(st.text(max_size=30), numbers, st.none(), st.lists(st.text(max_size=5))))
def test_simulate_and_simulate_many_on_random_arguments(x: Any) -> None:
    if x not in ttwr.builtin_names():
        _ok_or_allowed(ttwr.simulate, x, controller="fldc")
    if not isinstance(x, list):
        _ok_or_allowed(ttwr.simulate_many, x, raise_on_error=True)
    short = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=0.01, windows=[[0.0, 0.01]])
    _ok_or_allowed(ttwr.simulate, short, controller=x)
    _ok_or_allowed(ttwr.simulate, short, mode=x)
    _ok_or_allowed(ttwr.simulate, short, record_every=x)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.binary(max_size=3000))
def test_read_control_log_on_random_bytes(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "random.mcap"
    for prefix in (b"", b"\x89MCAP0\r\n"):
        p.write_bytes(prefix + data)
        r = _ok_or_allowed(ttwr.read_control_log, p)
        assert r is None or isinstance(r.t, np.ndarray)

"""Hostile sweep specs (issue 30, item 7): any value of any type in any key of a spec, as a
Python dict or as TOML text, is a spec that counts and resolves, or one error line naming the
key; never another exception."""

from __future__ import annotations

import copy
import itertools
import math
from typing import Any

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import ttwr
from ttwr.sweep import SweepSpec
from ttwr.sweep.schema import table_schema

VALID: dict[str, Any] = {
    "scenario": "paper-case1",
    "controllers": ["robust"],
    "modes": ["continuous"],
    "seed": 1,
    "combine": "product",
    "logs": "none",
    "batch_size": 4,
    "set": {"duration_s": 5.0},
    "axes": [
        {"path": "plant.m0_kg", "uniform": [0.9, 1.1], "samples": 2},
        {"path": "disturbance.amplitude", "values": [0.0, 0.5]},
    ],
}

TOP_KEYS = sorted(VALID)
AXIS_KEYS = [
    "path",
    "values",
    "linspace",
    "logspace",
    "uniform",
    "normal",
    "loguniform",
    "samples",
    "seed",
    "relative",
    "name",
]

scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.text(max_size=12),
    st.booleans(),
    st.none(),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


def _check(spec_data: dict[str, Any], key: str) -> None:
    """Builds, counts and resolves the spec; an error is one line naming ``key``."""
    try:
        spec = SweepSpec.from_dict(spec_data)
        count = spec.count()
        if count <= 64:
            for run in itertools.islice(spec.iter_runs(), 8):
                assert run.key
            table_schema(spec)
    except ttwr.TtwrError as e:
        text = str(e)
        assert "\n" not in text, text
        assert key in text, (key, text)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(TOP_KEYS), value=values)
def test_any_value_for_a_top_level_key_is_accepted_or_named(key: str, value: Any) -> None:
    data = copy.deepcopy(VALID)
    data[key] = value
    _check(data, _named(key))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(AXIS_KEYS), value=values, which=st.integers(0, 1))
def test_any_value_for_an_axis_key_is_accepted_or_named(key: str, value: Any, which: int) -> None:
    data = copy.deepcopy(VALID)
    data["axes"][which][key] = value
    # An axis error names the axis (its path, or its position when the path is the problem)
    # and the key, except where a value makes another key the one that does not fit.
    _check_axis(data, key, which)


def _check_axis(data: dict[str, Any], key: str, which: int) -> None:
    try:
        spec = SweepSpec.from_dict(data)
        if spec.count() <= 64:
            list(itertools.islice(spec.iter_runs(), 8))
            table_schema(spec)
    except ttwr.TtwrError as e:
        text = str(e)
        assert "\n" not in text, text
        axis = data["axes"][which]
        names = {key, f"axes[{which}]", "axis", "combine"}
        path = axis.get("path")
        if isinstance(path, str):
            names.add(path)
        assert any(n in text for n in names), (key, text)


@settings(max_examples=200, deadline=None)
@given(path=st.text(max_size=30), value=values)
def test_any_set_path_and_value_is_accepted_or_named(path: str, value: Any) -> None:
    data = copy.deepcopy(VALID)
    data["set"] = {path: value}
    try:
        spec = SweepSpec.from_dict(data)
        list(itertools.islice(spec.iter_runs(), 2))
    except ttwr.TtwrError as e:
        text = str(e)
        assert "\n" not in text, text
        last = path.split(".")[-1].split("[")[0]
        assert last in text or "scenario field" in text, (path, text)


@settings(max_examples=300, deadline=None)
@given(text=st.text(max_size=200))
def test_any_toml_text_is_a_spec_or_one_line(text: str) -> None:
    try:
        spec = SweepSpec.from_toml(text + "\n")
        if spec.count() <= 64:
            list(itertools.islice(spec.iter_runs(), 2))
    except ttwr.TtwrError as e:
        assert "\n" not in str(e), str(e)


@settings(max_examples=200, deadline=None)
@given(
    key=st.sampled_from(["seed", "batch_size", "samples", "logs", "combine"]),
    value=st.one_of(st.floats(), st.integers(), st.text(max_size=5)),
)
@example(key="seed", value="\x7f")  # DEL, which a TOML string may not hold raw
@example(key="logs", value='a"\\b')
def test_toml_values_of_the_wrong_type_are_named(key: str, value: Any) -> None:
    def lit(v: Any) -> str:
        if isinstance(v, str):  # a TOML basic string: control characters and DEL escaped
            body = "".join(
                f"\\u{ord(c):04x}"
                if ord(c) < 0x20 or ord(c) == 0x7F
                else {'"': '\\"', "\\": "\\\\"}.get(c, c)
                for c in v
            )
            return f'"{body}"'
        if isinstance(v, float) and math.isnan(v):
            return "nan"
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)

    top = f"{key} = {lit(value)}\n" if key != "samples" else ""
    axis = f"samples = {lit(value)}\n" if key == "samples" else "samples = 2\n"
    axes = f'[[axes]]\npath = "plant.m0_kg"\nuniform = [0.9, 1.1]\n{axis}'
    text = f'scenario = "paper-case1"\n{top}{axes}'
    try:
        SweepSpec.from_toml(text).count()
    except ttwr.TtwrError as e:
        assert "\n" not in str(e) and key in str(e), str(e)


def _named(key: str) -> str:
    """The word an error about top-level ``key`` contains."""
    return {"scenario": "scenario"}.get(key, key)

"""The typed run summary (``ttwr.RunSummary``): read field by field from what the simulator
writes, equal to it, and every malformed field an error that names it."""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ttwr
from ttwr._defaults import window_metrics

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "crates/ttwr-sim/tests/golden/paper-sampled.summary.json"


def test_a_runs_summary_is_its_metrics_typed() -> None:
    res = ttwr.simulate("paper-ideal", controller="fldc")
    s = res.summary
    assert s is not None and s.survived and s.scenario == "paper-ideal" and s.estimator is None
    assert s.to_dict() == {k: v for k, v in res.metrics.items() if k in s.to_dict()}
    w = s.window("40-50")
    assert w is not None and w.rms_ey == res.metrics["windows"]["40-50"]["rms_ey"]
    assert isinstance(w.samples, int) and w.complete is True
    with pytest.raises(ttwr.TtwrError, match="no window `1-2`"):
        s.window("1-2")


def test_the_window_fields_are_the_simulators_list() -> None:
    names = [f for f in ttwr.WindowMetrics.__dataclass_fields__]
    assert tuple(names) == window_metrics()


def test_a_run_through_sensors_has_its_estimator_summary_typed() -> None:
    scenario = ttwr.Scenario.builtin("paper-ideal").replace(sensors={"camera": {}}, duration_s=5.0)
    res = ttwr.simulate(scenario, controller="robust", mode="sampled")
    assert res.summary is not None and res.estimator is not None
    e = res.summary.estimator
    assert e is not None and e.to_dict() == res.estimator
    assert isinstance(e.frames_exposed, int) and e.frames_exposed > 100


def test_summary_json_reads_back_to_the_same_numbers() -> None:
    data = json.loads(GOLDEN.read_text(encoding="utf-8"))
    runs = ttwr.RunSummary.read(GOLDEN)
    assert len(runs) == len(data) > 10
    assert [r.to_dict() for r in runs] == data
    frame = runs[0].to_pandas()
    reached = [k for k, w in data[0]["windows"].items() if w is not None]
    assert list(frame.index) == reached
    assert (
        frame.loc[reached[0], "max_abs_tau_cmd_l"]
        == data[0]["windows"][reached[0]]["max_abs_tau_cmd"][1]
    )


def _broken(edit: Any) -> dict[str, Any]:
    run: dict[str, Any] = copy.deepcopy(json.loads(GOLDEN.read_text(encoding="utf-8"))[0])
    edit(run)
    return run


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (lambda r: r["windows"]["25-50"].update(rms_ey="x"), "windows.25-50.rms_ey"),
        (lambda r: r["windows"]["25-50"].pop("samples"), "windows.25-50.samples"),
        (lambda r: r["windows"]["25-50"].update(complete=1), "windows.25-50.complete"),
        (lambda r: r["windows"]["0-50"].update(max_abs_tau_cmd=[1.0]), "max_abs_tau_cmd"),
        (lambda r: r.update(survived="yes"), "survived"),
        (lambda r: r.update(gamma_hat=[0.0, 1.0]), "gamma_hat"),
        (lambda r: r.update(gamma_hat=[0.0, 1.0, "x", 0.0]), "gamma_hat[2]"),
        (lambda r: r["windows"]["0-50"].update(max_abs_tau_cmd=[1.0, True]), "max_abs_tau_cmd[1]"),
        (lambda r: r.update(t_end=10**400), "t_end"),
        (lambda r: r.pop("windows"), "windows` is missing"),
        (lambda r: r.update(failure=3), "failure"),
        (lambda r: r.update(windows=[]), "windows"),
        (lambda r: r.update(rms_e=1.0), "rms_e"),
        (lambda r: r.pop("scenario"), "scenario"),
    ],
)
def test_a_malformed_field_is_an_error_naming_it(edit: Any, named: str) -> None:
    with pytest.raises(ttwr.TtwrError, match=re.escape(named)):
        ttwr.RunSummary.from_dict(_broken(edit))


def test_a_file_that_is_no_summary_is_an_error_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "summary.json"
    bad.write_bytes(b"\xff\x00{")
    with pytest.raises(ttwr.TtwrError, match="summary.json: not a readable"):
        ttwr.RunSummary.read(bad)
    bad.write_text(json.dumps([{"scenario": "x"}]), encoding="utf-8")
    with pytest.raises(ttwr.TtwrError, match=r"\[0\]"):
        ttwr.RunSummary.read(bad)


def test_a_metric_the_simulator_wrote_as_null_reads_as_nan_and_writes_back_as_null() -> None:
    # serde_json writes a NaN as null; only a window's metrics may be NaN.
    run = _broken(lambda r: r["windows"]["40-50"].update(rms_ey=None))
    summary = ttwr.RunSummary.from_dict(run)
    w = summary.window("40-50")
    assert w is not None and math.isnan(w.rms_ey)
    assert summary.to_dict() == run
    with pytest.raises(ttwr.TtwrError, match="t_end"):
        ttwr.RunSummary.from_dict(_broken(lambda r: r.update(t_end=None)))


_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=4),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=5)
    ),
    max_leaves=20,
)


def _paths(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path into a JSON value, the root included."""
    out = [path]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _paths(v, (*path, i))
    return out


GOLDEN_RUN: dict[str, Any] = json.loads(GOLDEN.read_text(encoding="utf-8"))[0]
GOLDEN_PATHS = _paths(GOLDEN_RUN)[1:]


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(GOLDEN_PATHS), _json)
def test_a_summary_with_any_one_field_replaced_reads_or_is_a_ttwr_error(
    path: tuple[Any, ...], value: Any
) -> None:
    run = copy.deepcopy(GOLDEN_RUN)
    parent = run
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    try:
        summary = ttwr.RunSummary.from_dict(run)
    except ttwr.TtwrError:
        return
    # Read, it writes back what it read, up to the number types JSON does not tell apart.
    assert json.loads(json.dumps(summary.to_dict())) == json.loads(json.dumps(run))


@settings(max_examples=200, deadline=None)
@given(_json)
def test_any_json_value_is_a_summary_or_a_ttwr_error(value: Any) -> None:
    try:
        ttwr.RunSummary.from_dict(value)
    except ttwr.TtwrError:
        pass

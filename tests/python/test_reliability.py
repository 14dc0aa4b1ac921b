"""Hostile input at the Python boundary: unsafe scenario names, failures of single runs, size
limits; every failure is a TtwrError (a ValueError) with a message."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import ttwr


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("../../escaped/x", "'/' at position 3"),
        ("/abs/x", "'/' at position 1"),
        ("", "must not be empty"),
        ("..", "contains `..`"),
        ("tab\there", "position 4"),
    ],
)
def test_unsafe_scenario_names_are_refused(name: str, expected: str) -> None:
    with pytest.raises(ttwr.TtwrError, match="name") as e:
        ttwr.Scenario(name=name)
    assert expected in str(e.value)


def test_simulate_many_returns_a_result_per_run_and_keeps_the_good_ones(tmp_path) -> None:  # type: ignore[no-untyped-def]
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=0.5)
    blocked = tmp_path / "blocked.incomplete.mcap"
    blocked.mkdir()
    runs: list[Any] = [
        (s, "fldc"),
        "no-such-scenario",
        (s, "pid"),
        {"scenario": s, "mcap": tmp_path / "blocked.mcap"},
        (s, "rafldc-sat"),
    ]
    results = ttwr.simulate_many(runs, workers=2)
    assert len(results) == 5
    assert [r.error is None for r in results] == [True, False, False, False, True]
    assert "unknown scenario" in (results[1].error or "")
    assert "unknown controller `pid`" in (results[2].error or "")
    assert "blocked.incomplete.mcap: Is a directory" in (results[3].error or "")
    assert results[0].survived and len(results[0]) == 501 and len(results[3]) == 0
    assert not results[2].survived and results[2].failure is not None
    with pytest.raises(ttwr.TtwrError, match="run 1: .*unknown scenario"):
        ttwr.simulate_many(runs, raise_on_error=True)
    with pytest.raises(ttwr.TtwrError, match="run 0: .*blocked.incomplete.mcap"):
        ttwr.simulate_many(
            [{"scenario": s, "mcap": tmp_path / "blocked.mcap"}], raise_on_error=True
        )
    with pytest.raises(TypeError, match="iterable of runs"):
        ttwr.simulate_many("paper-ideal")  # type: ignore[arg-type]


def test_size_limits_refuse_a_run_before_it_starts(tmp_path) -> None:  # type: ignore[no-untyped-def]
    huge = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=1e6)
    with pytest.raises(ttwr.TtwrError, match=r"GiB of memory .*record_every.*max_memory_bytes"):
        ttwr.simulate(huge)
    log = tmp_path / "huge.mcap"
    with pytest.raises(ttwr.TtwrError, match=r"684\.5 GiB.*max_log_bytes"):
        ttwr.simulate(huge, mcap=log, record_every=10_000)
    assert list(tmp_path.iterdir()) == []
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=1.0)
    with pytest.raises(ttwr.TtwrError, match="over the limit"):
        ttwr.simulate(s, max_memory_bytes=1000)
    with pytest.raises(ttwr.TtwrError, match="over the limit"):
        ttwr.simulate(s, mcap=log, max_log_bytes=1_000_000)
    (bad,) = ttwr.simulate_many([s], max_memory_bytes=1000)
    assert "over the limit" in (bad.error or "")
    with pytest.raises(ValueError, match="record_every must be at least 1"):
        ttwr.simulate(s, record_every=0)
    with pytest.raises(TypeError, match="record_every must be a whole number"):
        ttwr.simulate(s, record_every=2.5)  # type: ignore[arg-type]


def test_record_every_keeps_every_kth_sample_of_the_same_run() -> None:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=1.0)
    full = ttwr.simulate(s, controller="fldc")
    thin = ttwr.simulate(s, controller="fldc", record_every=10)
    assert len(full) == 1001 and len(thin) == 101
    np.testing.assert_array_equal(thin.t, full.t[::10])
    np.testing.assert_array_equal(thin.q, full.q[::10])
    assert thin.metrics == full.metrics


def test_implausible_parameters_are_refused_unless_allowed() -> None:
    with pytest.raises(ttwr.TtwrError, match=r"`plant\.d0_m`.*allow_implausible"):
        ttwr.Scenario(plant=ttwr.VehicleParams(d0_m=1e6))
    with pytest.raises(ttwr.TtwrError, match="`tau_max_nm`"):
        ttwr.Scenario(tau_max_nm=1e-12)
    s = ttwr.Scenario(name="odd", duration_s=0.1, tau_max_nm=1e-12, allow_implausible=True)
    assert ttwr.simulate(s).metrics["scenario"] == "odd"


def test_bad_values_from_python_name_the_field_or_type() -> None:
    with pytest.raises(ttwr.TtwrError, match=r"`initial\.q\[2\]`: must be finite"):
        ttwr.Scenario(initial={"q": [0.0, 0.0, float("nan"), 0.0]})
    with pytest.raises(ttwr.TtwrError, match="`duration_s`: must be finite"):
        ttwr.Scenario.builtin("paper-ideal").replace(duration_s=float("inf"))
    with pytest.raises(TypeError, match="not int"):
        ttwr.simulate(42)  # type: ignore[arg-type]

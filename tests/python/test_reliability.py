"""Hostile input at the Python boundary: unsafe scenario names, failures of single runs, size
limits; every failure is a TtwrError (a ValueError) with a message."""

from __future__ import annotations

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
    blocked = tmp_path / "blocked.mcap.incomplete"
    blocked.mkdir()
    runs = [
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
    assert "blocked.mcap" in (results[3].error or "")
    assert results[0].survived and len(results[0]) == 501 and len(results[3]) == 0
    assert not results[2].survived and results[2].failure is not None
    with pytest.raises(ttwr.TtwrError, match="run 1: .*unknown scenario"):
        ttwr.simulate_many(runs, raise_on_error=True)
    with pytest.raises(ttwr.TtwrError, match="run 0: .*blocked.mcap"):
        ttwr.simulate_many(
            [{"scenario": s, "mcap": tmp_path / "blocked.mcap"}], raise_on_error=True
        )
    with pytest.raises(TypeError, match="iterable of runs"):
        ttwr.simulate_many("paper-ideal")  # type: ignore[arg-type]

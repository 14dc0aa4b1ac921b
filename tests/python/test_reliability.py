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

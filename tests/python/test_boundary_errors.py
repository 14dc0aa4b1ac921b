"""What crosses into the Rust core and does not fit is an error naming the field as the user
wrote it (its path in the scenario), never a position in the JSON text the package sends."""

from __future__ import annotations

from typing import Any

import pytest

import ttwr


@pytest.mark.parametrize(
    ("change", "path", "why"),
    [
        ({"duration_s": "x"}, "duration_s", "expected f64"),
        ({"plant": {"m0_kg": "heavy"}}, "plant.m0_kg", "expected f64"),
        ({"controller": {"k_kinematic": [1.0, 2.0]}}, "controller.k_kinematic", "length 3"),
        ({"windows": [[0.0, 50.0], "late"]}, "windows[1]", "expected"),
        ({"plant": {"m9_kg": 1.0}}, "plant.m9_kg", "unknown field `m9_kg`"),
        # A table chosen by its `kind` is read whole first (serde's tagged enums), so the path
        # stops at the table: it names the trajectory, not the field inside it.
        ({"trajectory": {"kind": "circle", "radius_m": "big"}}, "trajectory", "expected f64"),
    ],
)
def test_a_field_that_does_not_fit_is_named_by_its_path(
    change: dict[str, Any], path: str, why: str
) -> None:
    base = ttwr.Scenario.builtin("paper-ideal").to_dict()
    for key, value in change.items():
        merge = isinstance(value, dict) and "kind" not in value
        base[key] = {**base[key], **value} if merge else value
    with pytest.raises(ttwr.TtwrError) as raised:
        ttwr.Scenario.from_dict(base)
    message = str(raised.value)
    assert f"`{path}`" in message and why in message, message
    assert "line 1" not in message and "column" not in message, message


def test_a_controller_setting_and_a_trajectory_that_do_not_fit_are_named() -> None:
    from ttwr import _ttwr

    with pytest.raises(ttwr.TtwrError, match=r"controller setting field `k_dynamic`") as raised:
        _ttwr.evaluate(0.0, [0, 0, 0, 0], [0, 0], [0, 0, 0, 0], '{"k_dynamic": "x"}')
    assert "column" not in str(raised.value)
    with pytest.raises(ttwr.TtwrError, match=r"invalid trajectory: .*expected f64") as raised:
        _ttwr.sample_trajectory('{"kind": "circle", "radius_m": "big"}', [0.0])
    assert "column" not in str(raised.value)


def test_text_after_the_value_is_refused_as_before() -> None:
    from ttwr import _ttwr

    text = ttwr.Scenario.builtin("paper-ideal").to_json()
    assert ttwr.Scenario._from_json(text + " \n") == ttwr.Scenario.builtin("paper-ideal")
    with pytest.raises(ttwr.TtwrError, match="invalid scenario: trailing characters"):
        _ttwr.normalize_scenario(text + " junk")

"""The reverse-motion built-ins reachable from Python by name (docs/reverse.md)."""

from __future__ import annotations

import numpy as np
import pytest

import ttwr

REVERSE = ["reverse-circle", "reverse-park", "forward-reverse"]


def test_reverse_builtins_are_listed_after_the_paper_ones() -> None:
    names = ttwr.builtin_names()
    assert names[:6] == [n for n in names if n.startswith("paper-")]
    assert names[-3:] == REVERSE


@pytest.mark.parametrize("name", REVERSE)
def test_reverse_builtin_runs_by_name_and_tracks(name: str) -> None:
    res = ttwr.simulate(name, controller="fldc", mode="sampled", record_every=100)
    assert res.survived, res.failure
    # The lateral error of the last recorded samples stays within 5 mm.
    assert np.abs(res.e[-20:, 1]).max() < 5e-3
    # The hitch angle never reaches the jackknife guard's limit (0.9 rad).
    psi = np.angle(np.exp(1j * (res.q[:, 3] - res.q[:, 2])))
    assert np.abs(psi).max() < 0.9


def test_reverse_circle_really_reverses() -> None:
    res = ttwr.simulate("reverse-circle", controller="fldc", record_every=100)
    assert (res.u[len(res.u) // 2 :, 0] < 0.0).all()
    scenario = ttwr.Scenario.builtin("reverse-circle")
    assert "reverse" in scenario.to_toml()


def test_a_keyword_scenario_can_reverse_along_any_trajectory() -> None:
    q0 = [1.0, 0.0, -np.pi / 2, -np.pi / 2 - 0.17]
    scenario = ttwr.Scenario(
        name="back-around",
        duration_s=10,
        direction="reverse",
        trajectory=ttwr.Circle(radius_m=1.0, rate_radps=0.1),
        initial={"q": q0, "u": [0.0, 0.0]},
        windows=[[0.0, 10.0]],
    )
    res = ttwr.simulate(scenario, controller="fldc", record_every=100)
    assert res.survived, res.failure
    assert (res.u[5:, 0] < 0.0).all()
    assert np.abs(res.e[:, 1]).max() < 5e-3


def test_a_bad_direction_is_one_error_naming_the_field() -> None:
    with pytest.raises(ttwr.TtwrError, match="direction must be `forward` or `reverse`"):
        ttwr.Scenario(direction="sideways")
    with pytest.raises(ttwr.TtwrError, match="hold_speed_mps"):
        ttwr.Scenario.builtin("forward-reverse").replace(
            trajectory={
                **ttwr.Scenario.builtin("forward-reverse")["trajectory"],
                "hold_speed_mps": 1.0,
            }
        )


def test_the_stepper_reference_follows_the_scenario_direction() -> None:
    stepper = ttwr.Stepper("reverse-circle", controller="fldc")
    q_ref = stepper.reference(0.0)
    # Backing counter-clockwise from (1, 0): the trailer faces −y, the tractor turned outwards.
    assert np.allclose(q_ref[:2], [1.0, 0.0])
    assert np.isclose(q_ref[2], -np.pi / 2)
    assert np.isclose(q_ref[3], -np.pi / 2 - np.arctan(0.17))
    # Any trajectory kind of a scenario is readable, the S-curve of reverse-park too.
    park = ttwr.Stepper("reverse-park", controller="fldc").reference(0.0)
    assert np.allclose(park, [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ttwr.TtwrError, match="direction must be"):
        ttwr._ttwr.reference(0.0, 0.17, trajectory_json='{"kind": "paper"}', direction="up")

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

"""The `robust` controller from Python: it runs where the paper's controllers fail, and the
Stepper (the building block of camera loops) runs it too."""

import numpy as np
import pytest

import ttwr


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_robust_survives_the_literal_case_1(mode: str) -> None:
    res = ttwr.simulate("paper-case1", controller="robust", mode=mode)
    assert res.survived, res.failure
    w = res.window("40-50")
    assert w is not None
    assert w["rms_ey"] < 0.02 and w["rms_ex"] < 0.02
    assert np.abs(res.tau).max() <= 1.0 + 1e-12


def test_printed_controllers_still_fail_case_1() -> None:
    assert not ttwr.simulate("paper-case1", controller="rafldc-sat").survived


def test_stepper_runs_robust_through_case_2() -> None:
    st = ttwr.Stepper("paper-case2", controller="robust")
    for _ in range(int(10.0 / 0.033)):
        out = st.control(st.q, st.u)
        assert out.failure is None, out
        st.advance(0.033)
    assert st.failure is None
    # After the supervisor's manoeuvre the trailer heads along the reference.
    e = out.e
    assert e is not None
    assert abs(e[2]) < 0.35, e

"""Property tests over random states (hypothesis) through the Python API."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import ttwr


@st.composite
def states(draw):  # type: ignore[no-untyped-def]
    t = draw(st.floats(0.0, 50.0))
    de1 = draw(st.floats(-0.8, 0.8))
    psi = draw(st.floats(-0.9, 0.9))
    dx, dy = draw(st.floats(-0.2, 0.2)), draw(st.floats(-0.2, 0.2))
    u = [draw(st.floats(-0.2, 0.3)), draw(st.floats(-1.5, 1.5))]
    return t, dx, dy, de1, psi, u


def _state(t: float, dx: float, dy: float, de1: float, psi: float) -> np.ndarray:
    r = ttwr.reference(t)
    th1 = r.th1r + de1
    return np.array([r.xr + dx, r.yr + dy, th1, th1 + psi])


@settings(max_examples=60, deadline=None)
@given(states())
def test_natural_orthogonal_complement_and_reduced_inertia(s) -> None:  # type: ignore[no-untyped-def]
    t, dx, dy, de1, psi, u = s
    q = _state(t, dx, dy, de1, psi)
    d = ttwr.evaluate(t, q, u)
    th1, th0 = q[2], q[3]
    a = np.array(
        [[np.sin(th0), -np.cos(th0), -0.17 * np.cos(th0 - th1), 0.0],
         [np.sin(th1), -np.cos(th1), 0.0, 0.0]]
    )  # fmt: skip
    assert np.abs(d.s.T @ a.T).max() < 1e-12
    m1 = d.m1bar
    assert abs(m1[0, 1]) < 1e-12 and abs(m1[1, 0]) < 1e-12
    assert np.all(np.linalg.eigvalsh(m1) > 0)


@settings(max_examples=40, deadline=None)
@given(states())
def test_du_c_matches_a_finite_difference_along_the_motion(s) -> None:  # type: ignore[no-untyped-def]
    t, dx, dy, de1, psi, u = s
    q = _state(t, dx, dy, de1, psi)
    d = ttwr.evaluate(t, q, u)
    qdot = d.s @ np.asarray(u)
    h = 1e-5 / (1.0 + np.abs(qdot).max())
    up = ttwr.evaluate(t + h, q + h * qdot, u).u_c
    um = ttwr.evaluate(t - h, q - h * qdot, u).u_c
    fd = (up - um) / (2 * h)
    scale = 1.0 + np.abs(fd).max()
    assert np.abs(d.du_c - fd).max() < 1e-4 * scale


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 49.5))
def test_reference_rates_match_finite_differences(t: float) -> None:
    h = 1e-5
    r, rp, rm = ttwr.reference(t), ttwr.reference(t + h), ttwr.reference(t - h)
    wrap = lambda a: (a + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    assert abs(wrap(rp.th0r - rm.th0r) / (2 * h) - r.u2r) < 1e-6
    assert abs(wrap(rp.th1r - rm.th1r) / (2 * h) - r.omega1r) < 1e-6
    assert abs((rp.u2r - rm.u2r) / (2 * h) - r.du2r) < 1e-5

"""``robust`` in the vision loop (issue #15): latency up to a full frame, the optional latency
predictor, and the camera loop's known failure (benches/python/vision/bench_loop_robust.py)."""

from __future__ import annotations

import numpy as np
import pytest

import ttwr
from ttwr.vision.errors import ConfigError
from ttwr.vision.in_the_loop import (
    LatencyPredictor,
    LoopConfig,
    compare_feedback,
    default_stepper_factory,
    run_loop,
    scenario_reference_fn,
)


def _robust(scenario: str = "paper-ideal"):
    return default_stepper_factory(scenario, "robust")


def test_latency_may_be_a_whole_period():
    assert LoopConfig(latency_s=0.033, period_s=0.033).latency_s == 0.033
    with pytest.raises(ConfigError):
        LoopConfig(latency_s=0.034, period_s=0.033)
    with pytest.raises(ConfigError):
        LoopConfig(predict_disturbance_gain=1.5)
    # L = T: each control uses the previous frame; control instants are the frame instants.
    tr = run_loop(_robust(), LoopConfig(frames=5, latency_s=0.033), "delayed")
    assert tr.failure is None and len(tr.t_s) == 5
    np.testing.assert_allclose(np.diff(tr.t_s), 0.033, atol=1e-9)
    np.testing.assert_allclose(np.array(tr.t_s) - np.array(tr.frame_t_s), 0.033, atol=1e-9)


def test_predictor_is_exact_on_the_nominal_plant():
    """The state predicted over one frame with the latched torque is the plant's."""
    st = ttwr.Stepper("paper-ideal", controller="robust")
    pred = LatencyPredictor(st, LoopConfig(predict_latency=True, predict_disturbance_gain=0.0))
    for _ in range(30):  # into the motion, with torques that change every frame
        t0, q0, u0 = st.t, st.q.copy(), st.u.copy()
        out = st.control(q0, u0)
        pred.applied(t0, out.tau)
        st.advance(0.033)
    qp, up = pred.predict(t0, q0, u0, 0.033)
    np.testing.assert_allclose(qp, st.q, atol=1e-6)
    np.testing.assert_allclose(up, st.u, atol=1e-5)
    assert np.all(pred.d_hat == 0.0)


def test_predictor_recovers_perfect_feedback_under_latency():
    """33 ms of latency (true state, no camera) makes robust leave the tracking law's region
    within a second; predicted forward by the latency it tracks as with perfect feedback."""
    make = _robust()
    ref = scenario_reference_fn(make())
    cfg = LoopConfig.for_duration(3.0, latency_s=0.033)
    perfect = run_loop(make, cfg, "perfect", reference_fn=ref)
    late = run_loop(make, cfg, "delayed", reference_fn=ref)
    comp = run_loop(
        make, LoopConfig.for_duration(3.0, latency_s=0.033, predict_latency=True), "delayed"
    )

    def psi(tr):
        q = np.array(tr.q_true)
        return np.abs(np.remainder(q[:, 3] - q[:, 2] + np.pi, 2 * np.pi) - np.pi)

    assert psi(late).max() > 1.2  # the supervisor's recovery threshold
    dev = np.linalg.norm(np.array(comp.q_true)[:, :2] - np.array(perfect.q_true)[:, :2], axis=1)
    assert comp.failure is None and dev.max() < 1e-3, dev.max()
    assert psi(comp).max() < 1.0


@pytest.mark.xfail(
    strict=True,
    reason="robust through the camera loses the path within ~2.5 s even at 0 ms latency: the "
    "velocities differentiated from the pose (VelocityFilter) lag, and robust's disturbance "
    "observer and 33 ms velocity loop do not tolerate lagging velocities (bench_loop_robust.py)",
)
def test_robust_through_the_camera_tracks_like_perfect_feedback():
    cmp = compare_feedback(_robust(), LoopConfig.for_duration(5.0, latency_s=0.0))
    perfect, vision = cmp.rows
    assert perfect["failure"] == "-" and vision["failure"] == "-"
    assert vision["dropped"] == 0
    assert vision["dev_pos_max_mm"] < 20.0


def test_odometry_step_integrates_the_on_axle_kinematics():
    from ttwr.vision.in_the_loop import odometry_step

    st = ttwr.Stepper("paper-ideal", controller="robust")
    for _ in range(40):  # into the motion
        st.control(st.q, st.u)
        st.advance(0.033)
    q = st.q.copy()
    for _ in range(33):
        u0 = st.u.copy()
        st.advance(0.001)
        q = odometry_step(q, u0, st.u.copy(), 0.001, 0.17)
    # Dead reckoning over one camera period on the exact velocities: micrometres.
    np.testing.assert_allclose(q, st.q, atol=1e-6)


@pytest.mark.parametrize("latency_s", [0.0, 0.033])
def test_robust_through_the_camera_with_encoders_tracks_like_perfect_feedback(latency_s):
    """With the wheel encoders (velocity at the control instant, odometry over the camera's
    latency) robust through the rendered camera stays with perfect feedback."""
    cfg = LoopConfig.for_duration(6.0, latency_s=latency_s, encoders=True)
    cmp = compare_feedback(_robust(), cfg)
    perfect, vision = cmp.rows
    assert perfect["failure"] == "-" and vision["failure"] == "-", cmp.rows
    assert vision["dropped"] <= 2, cmp.rows  # a frame without an OK pose holds the torque
    assert vision["dev_pos_max_mm"] < 5.0, cmp.rows

"""Runs through the sensor models from Python (docs/estimator.md): the scenario's ``sensors``
table, the estimator's summary, the log's estimate channel read back with the mcap package, a
seed's determinism, the errors for bad sensor fields, the state estimator on a stepped plant
and the rendered camera loop through it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

import ttwr
from ttwr.vision.errors import ConfigError
from ttwr.vision.in_the_loop import LoopConfig, compare_feedback, default_stepper_factory


def _camera(name: str, **camera: object) -> ttwr.Scenario:
    return ttwr.Scenario.builtin(name).replace(sensors={"camera": dict(camera)})


def test_a_camera_only_run_reports_its_estimator_and_tracks() -> None:
    perfect = ttwr.simulate("paper-ideal", controller="robust", mode="sampled")
    res = ttwr.simulate(
        _camera("paper-ideal", latency_s=0.033), controller="robust", mode="sampled"
    )
    assert res.survived and perfect.estimator is None
    e = res.estimator
    assert e is not None and e["frames_exposed"] == 1501 and e["poses_gated"] == 0
    assert e["rms_position_error_m"] < 1e-3
    w, w0 = res.window("40-50"), perfect.window("40-50")
    assert w is not None and w0 is not None
    assert w["rms_ey"] < w0["rms_ey"] + 0.005


def test_the_log_holds_the_estimate_and_the_truth(tmp_path: Path) -> None:
    log = tmp_path / "cam.mcap"
    res = ttwr.simulate(
        _camera("paper-ideal", latency_s=0.066), controller="robust", mode="sampled", mcap=log
    )
    rows: dict[str, list[dict[str, float]]] = {"/ttwr/estimate": [], "/ttwr/camera": []}
    with log.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=list(rows)):
            assert channel.message_encoding == "json"
            rows[channel.topic].append(json.loads(message.data))
    estimates, poses = rows["/ttwr/estimate"], rows["/ttwr/camera"]
    assert res.estimator is not None and len(estimates) == res.estimator["samples"]
    last = estimates[-1]
    assert abs(last["x_hat"] - last["x"]) < 5e-3 and last["status"] == 1.0
    # Frames arrive two periods after exposure: the pose delivered at t was captured at t - 66 ms.
    assert len(poses) == res.estimator["poses_fused"]
    assert all(p["t"] - p["capture_t"] >= 0.066 - 1e-9 for p in poses)


def test_the_same_seed_repeats_and_another_differs() -> None:
    a, b, c = (
        ttwr.simulate(_camera("paper-ideal", seed=s), controller="robust", mode="sampled")
        for s in (5, 5, 6)
    )
    assert a.metrics == b.metrics
    assert a.metrics != c.metrics


@pytest.mark.parametrize(
    ("camera", "field"),
    [
        ({"latency_s": -0.1}, "sensors.camera.latency_s"),
        ({"latency_s": 12.0}, "sensors.camera.latency_s"),
        ({"drop_probability": 1.2}, "sensors.camera.drop_probability"),
        ({"rate_hz": 0.0}, "sensors.camera.rate_hz"),
        ({"position_noise_m": float("nan")}, "sensors.camera.position_noise_m"),
    ],
)
def test_a_bad_sensor_field_is_named(camera: dict[str, object], field: str) -> None:
    with pytest.raises(ttwr.TtwrError, match=field.replace(".", r"\.")):
        ttwr.simulate(_camera("paper-ideal", **camera), controller="robust", mode="sampled")


def test_fldc_behind_sensors_runs_sampled_only() -> None:
    with pytest.raises(ttwr.TtwrError, match="sensors"):
        ttwr.simulate(_camera("paper-ideal"), controller="fldc", mode="continuous")
    res = ttwr.simulate(_camera("paper-ideal", latency_s=0.0), controller="fldc", mode="sampled")
    assert res.estimator is not None


def test_the_state_estimator_from_python_follows_a_stepped_plant() -> None:
    st = ttwr.Stepper("paper-ideal", controller="robust")
    est = ttwr.StateEstimator("paper-ideal")
    assert est.estimate(0.0) is None
    for _ in range(60):
        t = st.t
        assert est.fuse_camera(t, st.q) in ("initialized", "fused")
        e = est.estimate(t)
        assert e is not None and e.status == "tracking"
        out = st.control(e.q, e.u, estimate=e)
        assert out.failure is None and out.tau_cmd is not None
        est.apply_torque(t, out.tau_cmd)
        st.advance(0.033)
    e = est.estimate(st.t)
    assert e is not None
    assert np.abs(e.q[:2] - st.q[:2]).max() < 2e-3
    assert e.std.shape == (13,) and abs(e.hitch_offset_in_use_m) < 1e-3
    with pytest.raises(ttwr.TtwrError, match="out of order"):
        est.estimate(0.5)


@pytest.mark.parametrize("latency_s", [0.0, 0.066])
def test_the_rendered_loop_runs_through_the_state_estimator(latency_s: float) -> None:
    cfg = LoopConfig.for_duration(3.0, latency_s=latency_s, state_estimator=True)
    cmp = compare_feedback(default_stepper_factory("paper-ideal", "robust"), cfg)
    assert cmp.vision.failure is None and cmp.perfect.failure is None
    a = cmp.vision.arrays()
    # Frames of the first latency have not arrived: nothing is measured then.
    assert cmp.vision.dropped_frames == round(latency_s / 0.033)
    ok = np.isfinite(a["frame_q_est"]).all(axis=1)
    err = np.linalg.norm(a["frame_q_est"][ok, :2] - a["frame_q_true"][ok, :2], axis=1)
    assert err.max() < 5e-3, err.max()


def test_the_state_estimator_replaces_the_other_latency_options() -> None:
    with pytest.raises(ConfigError, match="state_estimator"):
        LoopConfig(state_estimator=True, encoders=True)
    with pytest.raises(ConfigError, match="10 s"):
        LoopConfig(state_estimator=True, latency_s=11.0)
    assert LoopConfig(state_estimator=True, latency_s=0.1).latency_s == 0.1
    with pytest.raises(ConfigError):
        LoopConfig(latency_s=0.1)  # without it, at most one period

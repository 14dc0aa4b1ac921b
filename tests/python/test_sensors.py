"""Runs through the sensor models from Python (docs/estimator.md): the scenario's ``sensors``
table, the estimator's summary, the log's estimate channel read back with the mcap package, a
seed sweep's determinism and the errors for bad sensor fields."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

import ttwr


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
    rows = []
    with log.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=["/ttwr/estimate"]):
            assert channel.message_encoding == "json"
            rows.append(json.loads(message.data))
    assert res.estimator is not None and len(rows) == res.estimator["samples"]
    last = rows[-1]
    assert abs(last["x_hat"] - last["x"]) < 5e-3 and last["status"] == 1.0
    # Frames arrive two periods after exposure: the pose delivered at t was captured at t - 66 ms.
    delivered = [r for r in rows if r["camera_capture_t"] is not None]
    assert delivered and all(r["t"] - r["camera_capture_t"] >= 0.066 - 1e-9 for r in delivered)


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

"""The camera loop served live (``run_loop(..., live=)``), read by a real WebSocket client.

The client (tests/python/foxglove_ws_client.py) speaks the Foxglove protocol itself: it
subscribes to every channel of a short run of the rendered camera loop on the real
``ttwr.Stepper``, and what it decodes must equal the run's trace value for value, and the frames
the renderer drew pixel for pixel (PNG). A port in use, a client that leaves mid-run and a
client that never reads must not change or stop the run; the trace is the same as without
``live``. The layout foxglove/ttwr-camera.layout.json may only name what the client received.
"""

from __future__ import annotations

import json
import math
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from foxglove_ws_client import FoxgloveClient
from ttwr.vision import CameraIntrinsics, ConfigError, SceneRenderer, VehicleGeometry
from ttwr.vision.cli import main
from ttwr.vision.in_the_loop import (
    LiveOptions,
    LoopConfig,
    LoopLive,
    LoopTrace,
    auto_camera,
    default_stepper_factory,
    run_loop,
)
from ttwr.vision.in_the_loop.live_messages import (
    CONTROL_TOPIC,
    IMAGE_TOPIC,
    MEASURED_TOPIC,
    TF_TOPIC,
    TOPICS,
    TRUE_TOPIC,
)

LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "ttwr-camera.layout.json"
FRAMES = 12
CFG = LoopConfig(frames=FRAMES)
# A small frame over the start of paper-ideal (0.35, -0.58): fast to render, labels still found.
CAM = auto_camera(
    np.array([[0.0, -0.9], [0.7, -0.3]]), intrinsics=CameraIntrinsics.from_fov(60.0, 320, 240)
)
MAKE = default_stepper_factory("paper-ideal", "fldc")
FAST = dict(address="127.0.0.1:0", speed=math.inf, announce=False)


def _arrays_equal(a: LoopTrace, b: LoopTrace) -> None:
    assert (a.failure, a.dropped_frames, a.mode) == (b.failure, b.dropped_frames, b.mode)
    xa, xb = a.arrays(), b.arrays()
    assert xa.keys() == xb.keys()
    for k in xa:
        np.testing.assert_array_equal(xa[k], xb[k], err_msg=k)


def _wait(cond: Any, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return bool(cond())


@pytest.fixture(scope="module")
def plain() -> LoopTrace:
    """The run without live."""
    trace = run_loop(MAKE, CFG, "vision", camera=CAM)
    assert trace.failure is None and trace.dropped_frames == 0
    return trace


@pytest.fixture(scope="module")
def served() -> tuple[LoopTrace, FoxgloveClient]:
    """The same run served (PNG frames, unpaced) to a client subscribed to every channel."""
    opts = LiveOptions(**FAST, wait_for_client_s=10.0, image_format="png")
    with LoopLive(opts) as live:
        client = FoxgloveClient(live.url, TOPICS).start()
        trace = run_loop(MAKE, CFG, "vision", camera=CAM, live=live)
        expected = 4 * FRAMES + len(trace.t_s)  # image, true, measured, tf a frame; control
        # The server forwards in the background: wait for its queue to drain before stopping it.
        assert _wait(lambda: client.count() >= expected), client.count()
        client.stop()
    assert client.error is None, client.error
    return trace, client


def test_the_served_run_is_the_run_without_live(
    plain: LoopTrace, served: tuple[LoopTrace, FoxgloveClient]
) -> None:
    _arrays_equal(served[0], plain)


def test_the_client_gets_every_channel_with_its_schema(
    served: tuple[LoopTrace, FoxgloveClient],
) -> None:
    trace, client = served
    assert client.server_info["op"] == "serverInfo"
    schemas = {t: (c["encoding"], c["schemaName"]) for t, c in client.channels.items()}
    assert schemas == {
        IMAGE_TOPIC: ("protobuf", "foxglove.CompressedImage"),
        TF_TOPIC: ("protobuf", "foxglove.FrameTransforms"),
        TRUE_TOPIC: ("json", "ttwr.loop.State"),
        MEASURED_TOPIC: ("json", "ttwr.loop.Measured"),
        CONTROL_TOPIC: ("json", "ttwr.loop.Control"),
    }
    counts = {t: len(m) for t, m in client.messages.items()}
    assert counts == {
        IMAGE_TOPIC: FRAMES,
        TF_TOPIC: FRAMES,
        TRUE_TOPIC: FRAMES,
        MEASURED_TOPIC: FRAMES,
        CONTROL_TOPIC: len(trace.t_s),
    }
    # Log times are one clock: start + t, in ns, on every channel.
    first = {t: trace.t_s[0] if t == CONTROL_TOPIC else trace.frame_t_s[0] for t in TOPICS}
    (t0,) = {client.messages[t][0][0] - round(first[t] * 1e9) for t in TOPICS}
    for topic, times in ((TRUE_TOPIC, trace.frame_t_s), (CONTROL_TOPIC, trace.t_s)):
        assert [ns for ns, _ in client.messages[topic]] == [t0 + round(t * 1e9) for t in times]


def _state(msg: dict[str, Any]) -> list[Any]:
    return [msg[k] for k in ("x_m", "y_m", "theta1_rad", "theta0_rad")]


def test_pose_and_control_messages_equal_the_trace(
    served: tuple[LoopTrace, FoxgloveClient],
) -> None:
    trace, client = served
    for k, (_, m) in enumerate(client.decoded(TRUE_TOPIC)):
        assert (m["frame"], m["t_s"]) == (k, trace.frame_t_s[k])
        assert _state(m) == trace.frame_q_true[k].tolist()
        assert [m["u1_mps"], m["u2_radps"]] == trace.frame_u_true[k].tolist()
    for k, (_, m) in enumerate(client.decoded(MEASURED_TOPIC)):
        q, u, q_true = trace.frame_q_est[k], trace.frame_u_est[k], trace.frame_q_true[k]
        assert q is not None and u is not None and m["ok"] is True
        assert _state(m) == q.tolist() and [m["u1_mps"], m["u2_radps"]] == u.tolist()
        assert m["err_pos_m"] == pytest.approx(math.hypot(*(q[:2] - q_true[:2])), abs=1e-15)
        assert m["err_theta1_rad"] == pytest.approx(q[2] - q_true[2], abs=1e-15)
        assert 0 < m["err_pos_m"] < 2e-3  # the camera measures, to a few mm
    for k, (_, m) in enumerate(client.decoded(CONTROL_TOPIC)):
        assert m["t_s"] == trace.t_s[k] and _state(m) == trace.q_true[k].tolist()
        ref = [m[k_] for k_ in ("x_ref_m", "y_ref_m", "theta1_ref_rad", "theta0_ref_rad")]
        q_ref = trace.q_ref[k]
        assert q_ref is not None and ref == q_ref.tolist()
        assert [m["tau_r_nm"], m["tau_l_nm"]] == trace.tau_nm[k].tolist()
        assert m["new_torque"] is True
    assert any(abs(t).max() > 0 for t in trace.tau_nm)  # the controller did act


def test_frames_decode_to_the_rendered_images(
    served: tuple[LoopTrace, FoxgloveClient],
) -> None:
    trace, client = served
    # The renderer is seeded: drawing the same states again gives the same frames.
    renderer = SceneRenderer(CAM, VehicleGeometry.from_params(MAKE().params), CFG.render)
    images = client.decoded(IMAGE_TOPIC)
    for k, (ns, img) in enumerate(images):
        assert img.format == "png" and img.frame_id == "camera"
        assert img.timestamp.seconds * 10**9 + img.timestamp.nanos == ns
        decoded = cv2.imdecode(np.frombuffer(img.data, np.uint8), cv2.IMREAD_UNCHANGED)
        rendered = renderer.render(trace.frame_q_true[k])
        assert decoded.shape == rendered.shape == (240, 320, 3)
        assert np.array_equal(decoded, rendered), k


def test_transforms_place_the_bodies_where_the_trace_has_them(
    served: tuple[LoopTrace, FoxgloveClient],
) -> None:
    trace, client = served
    geom = VehicleGeometry.from_params(MAKE().params)
    for k, (_, tfs) in enumerate(client.decoded(TF_TOPIC)):
        by = {tf.child_frame_id: tf for tf in tfs.transforms}
        assert set(by) == {"trailer", "tractor", "trailer_measured", "tractor_measured"}
        assert {tf.parent_frame_id for tf in tfs.transforms} == {"world"}
        for suffix, q in (("", trace.frame_q_true[k]), ("_measured", trace.frame_q_est[k])):
            assert q is not None
            x, y, th1, th0 = q
            tr, tc = by["trailer" + suffix], by["tractor" + suffix]
            assert (tr.translation.x, tr.translation.y) == (x, y)
            assert 2 * math.atan2(tr.rotation.z, tr.rotation.w) == pytest.approx(th1, abs=1e-12)
            assert 2 * math.atan2(tc.rotation.z, tc.rotation.w) == pytest.approx(th0, abs=1e-12)
            hitch = np.array([x, y]) + geom.d1_m * np.array([math.cos(th1), math.sin(th1)])
            p0 = hitch + geom.d0_m * np.array([math.cos(th0), math.sin(th0)])
            assert [tc.translation.x, tc.translation.y] == pytest.approx(p0, abs=1e-12)


def test_a_client_that_leaves_mid_run_changes_nothing(plain: LoopTrace) -> None:
    with LoopLive(LiveOptions(**FAST, wait_for_client_s=10.0)) as live:
        client = FoxgloveClient(live.url, TOPICS, disconnect_after=7).start()
        trace = run_loop(MAKE, CFG, "vision", camera=CAM, live=live)
        client.stop()
    assert client.error is None and client.count() == 7
    _arrays_equal(trace, plain)


def test_a_client_that_never_reads_does_not_hold_the_run(plain: LoopTrace) -> None:
    # 60 PNG frames of 320x240 noise are ~7 MB, more than the socket buffers hold (the client's
    # receive window is 4 kB): the rest waits in the server's queue for this client (which drops
    # its oldest past 1024 messages); the run must not wait for it.
    opts = LiveOptions(**FAST, wait_for_client_s=10.0, image_format="png")
    cfg = LoopConfig(frames=60)
    reference = run_loop(MAKE, cfg, "vision", camera=CAM)
    result: list[LoopTrace] = []
    with LoopLive(opts) as live:
        client = FoxgloveClient(live.url, TOPICS, stall=True).start()
        runner = threading.Thread(
            target=lambda: result.append(run_loop(MAKE, cfg, "vision", camera=CAM, live=live))
        )
        runner.start()
        runner.join(60.0)
        assert not runner.is_alive(), "the run waited for a client that never reads"
        assert client.subscribed.is_set()
        client.stop()
    _arrays_equal(result[0], reference)


def test_paced_runs_take_their_simulated_time() -> None:
    cfg = LoopConfig(frames=10)  # 0.33 s simulated
    with LoopLive(LiveOptions(address="127.0.0.1:0", speed=2.0, announce=False)) as live:
        t0 = time.monotonic()
        run_loop(MAKE, cfg, "perfect", live=live)
        wall_s = time.monotonic() - t0
    # Frame k is served at k·T/speed: the last at 9·0.033/2 s; the run ends shortly after.
    assert 9 * 0.033 / 2 <= wall_s < 9 * 0.033 / 2 + 1.0


def test_the_state_estimator_loop_is_served_too() -> None:
    cfg = LoopConfig(frames=6, state_estimator=True, latency_s=0.033)
    plain = run_loop(MAKE, cfg, "vision", camera=CAM)
    with LoopLive(LiveOptions(**FAST, wait_for_client_s=10.0)) as live:
        client = FoxgloveClient(live.url, (MEASURED_TOPIC, CONTROL_TOPIC)).start()
        trace = run_loop(MAKE, cfg, "vision", camera=CAM, live=live)
        assert _wait(lambda: client.count() >= 6 + len(trace.t_s))
        client.stop()
    _arrays_equal(trace, plain)
    measured = [m for _, m in client.decoded(MEASURED_TOPIC)]
    for m, q in zip(measured, trace.frame_q_est, strict=True):
        assert m["ok"] is (q is not None)
        assert _state(m) == (q.tolist() if q is not None else [None] * 4)
    control = [m for _, m in client.decoded(CONTROL_TOPIC)]
    assert [m["new_torque"] for m in control] == [q is not None for q in trace.frame_q_est]
    assert [[m["tau_r_nm"], m["tau_l_nm"]] for m in control] == [t.tolist() for t in trace.tau_nm]


def _busy_port() -> socket.socket:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


def test_an_address_in_use_is_one_line_before_anything_runs() -> None:
    made: list[int] = []

    def make() -> Any:
        made.append(1)
        return MAKE()

    with _busy_port() as s:
        addr = f"127.0.0.1:{s.getsockname()[1]}"
        with pytest.raises(ConfigError, match=f"live: cannot serve on {addr}: .*in use") as e:
            run_loop(make, CFG, "vision", camera=CAM, live=addr)
        assert "\n" not in str(e.value) and made == []


def test_the_cli_says_a_busy_address_or_a_bad_option_in_one_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with _busy_port() as s:
        addr = f"127.0.0.1:{s.getsockname()[1]}"
        assert main(["loop", "--frames", "1", "--live", addr]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: live: cannot serve on {addr}") and err.count("\n") == 1
    for argv, says in (
        (["--live", "localhost"], "live address must be HOST:PORT"),
        (["--live", "127.0.0.1:99999"], "live address must be HOST:PORT"),
        (["--live", "--live-speed", "0"], "live speed must be > 0"),
        (["--live", "--live-speed", "nan"], "live speed must be > 0"),
        (["--live", "--live-wait", "-1"], "live wait_for_client_s must be"),
    ):
        assert main(["loop", "--frames", "1", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith(f"error: {says}") and err.count("\n") == 1, (argv, err)


def test_bad_live_values_name_the_option() -> None:
    for kw, says in (
        ({"address": "8765"}, "live address"),
        ({"address": ":8765"}, "live address"),
        ({"speed": -1.0}, "live speed"),
        ({"speed": True}, "live speed"),
        ({"image_format": "bmp"}, "live image_format"),
        ({"jpeg_quality": 0}, "live jpeg_quality"),
        ({"subscribe_grace_s": math.inf}, "live subscribe_grace_s"),
    ):
        with pytest.raises(ConfigError, match=says):
            LiveOptions(**kw)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="live must be True, an address"):
        run_loop(MAKE, CFG, "perfect", live=8765)  # type: ignore[arg-type]


def test_without_foxglove_live_says_how_to_install(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "foxglove", None)  # import foxglove raises ImportError
    with pytest.raises(ConfigError, match=r"pip install '\.\[live\]'"):
        run_loop(MAKE, CFG, "perfect", live=True)
    assert main(["loop", "--frames", "1", "--live"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install '.[live]'" in err
    run_loop(MAKE, LoopConfig(frames=2), "perfect")  # and without live= nothing needs it


# --- the layout -------------------------------------------------------------------------------


def _leaves(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert node["direction"] in ("row", "column") and 0 < node.get("splitPercentage", 50) < 100
    return _leaves(node["first"]) + _leaves(node["second"])


def test_the_layout_names_only_what_the_loop_serves(
    served: tuple[LoopTrace, FoxgloveClient],
) -> None:
    _, client = served
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    shown = _leaves(layout["layout"])
    assert sorted(shown) == sorted(layout["configById"]) and len(set(shown)) == len(shown)
    kinds = {pid.split("!")[0] for pid in shown}
    assert {"Image", "3D", "Plot"} <= kinds
    json_msgs = {t: client.decoded(t)[-1][1] for t in (TRUE_TOPIC, MEASURED_TOPIC, CONTROL_TOPIC)}
    plotted: list[str] = []
    for pid, cfg in layout["configById"].items():
        kind = pid.split("!")[0]
        if kind == "Image":
            topic = cfg["imageMode"]["imageTopic"]
            assert client.channels[topic]["schemaName"] == "foxglove.CompressedImage"
        elif kind == "3D":
            frames = {tf.child_frame_id for tf in client.decoded(TF_TOPIC)[-1][1].transforms}
            assert cfg["followTf"] == "world" and set(cfg["topics"]) <= set(client.channels)
            for layer in cfg.get("layers", {}).values():
                assert layer.get("frameId", "world") in frames | {"world"}
        elif kind == "Plot":
            for path in cfg["paths"]:
                assert path["enabled"] is True and path["timestampMethod"] == "receiveTime"
                topic, field = path["value"].rsplit(".", 1)
                assert topic in json_msgs, path["value"]
                assert isinstance(json_msgs[topic][field], float), path["value"]
                plotted.append(path["value"])
        else:
            pytest.fail(f"unexpected panel {pid}")
    errors = {p for p in plotted if p.startswith(MEASURED_TOPIC + ".err_")}
    assert {f"{MEASURED_TOPIC}.err_pos_m", f"{MEASURED_TOPIC}.err_theta1_rad"} <= errors

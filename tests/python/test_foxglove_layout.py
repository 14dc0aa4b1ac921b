"""The Foxglove layout (foxglove/ttwr.layout.json) only names what a real ttwr log has.

A real log is written, read back with the independent `mcap` reader (protobuf through
mcap-protobuf-support, JSON as JSON), and every topic, message path and frame the layout uses
is looked up in it: renaming a field or topic in the simulator fails here, not in a newcomer's
first Foxglove session.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import ttwr

LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "ttwr.layout.json"
PANEL_TYPES = {"3D", "Plot", "RawMessages"}


@pytest.fixture(scope="module")
def layout() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(LAYOUT.read_text(encoding="utf-8"))
    return data


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, list[Any]]]:
    """topic -> (schema name, a few decoded messages) of a real, adaptive run's log."""
    path = tmp_path_factory.mktemp("foxglove") / "run.mcap"
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=0.2)
    ttwr.simulate(s, controller="rafldc-sat", mcap=path)
    found: dict[str, tuple[str, list[Any]]] = {}
    protobuf = DecoderFactory()
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            name = schema.name if schema is not None else ""
            entry = found.setdefault(channel.topic, (name, []))
            if len(entry[1]) >= 3:
                continue
            if channel.message_encoding == "json":
                entry[1].append(json.loads(message.data))
            else:
                decoder = protobuf.decoder_for(channel.message_encoding, schema)
                assert decoder is not None, f"cannot decode {channel.topic}"
                entry[1].append(decoder(message.data))
    return found


def _leaves(node: Any) -> Iterator[str]:
    """The panel ids of a layout tree (a mosaic of splits)."""
    if isinstance(node, str):
        yield node
        return
    assert set(node) >= {"first", "second", "direction"}, node
    assert node["direction"] in ("row", "column")
    assert 0 < node.get("splitPercentage", 50) < 100
    yield from _leaves(node["first"])
    yield from _leaves(node["second"])


def _panels(layout: dict[str, Any], kind: str) -> list[dict[str, Any]]:
    return [c for pid, c in layout["configById"].items() if pid.split("!")[0] == kind]


def _split_path(value: str, topics: set[str]) -> tuple[str, list[str]]:
    """``/topic/name.field.sub`` as (topic, [field, sub]); the topic is the longest one known."""
    known = [t for t in topics if value.startswith(t + ".")]
    assert known, f"message path {value!r}: no topic of the log is its prefix ({sorted(topics)})"
    topic = max(known, key=len)
    return topic, value[len(topic) + 1 :].split(".")


def _field(message: Any, name: str) -> Any:
    if isinstance(message, dict):
        assert name in message, f"no field {name!r} in {sorted(message)}"
        return message[name]
    fields = type(message).DESCRIPTOR.fields_by_name
    assert name in fields, f"no field {name!r} in {type(message).DESCRIPTOR.full_name}"
    return getattr(message, name)


def test_every_panel_of_the_tree_is_configured_and_every_config_is_shown(
    layout: dict[str, Any],
) -> None:
    shown = list(_leaves(layout["layout"]))
    assert len(shown) == len(set(shown)) == len(layout["configById"])
    assert set(shown) == set(layout["configById"])
    assert {pid.split("!")[0] for pid in shown} == PANEL_TYPES


def test_every_plotted_message_path_exists_in_a_real_log(
    layout: dict[str, Any], log: dict[str, tuple[str, list[Any]]]
) -> None:
    plotted = [p for panel in _panels(layout, "Plot") for p in panel["paths"]]
    assert len(plotted) >= 12
    for entry in plotted:
        assert entry["enabled"] is True and entry["timestampMethod"] == "receiveTime"
        topic, fields = _split_path(entry["value"], set(log))
        schema, messages = log[topic]
        assert messages, f"no message on {topic}"
        for message in messages:
            value = message
            for name in fields:
                value = _field(value, name)
            assert isinstance(value, float), (entry["value"], value)
    fields_plotted = {p["value"].rsplit(".", 1)[1] for p in plotted}
    # the ones the brief promises: tracking errors, torques, estimates
    assert {
        "ex",
        "ey",
        "eth1",
        "eth0",
        "tau_r",
        "tau_l",
        "gamma0",
        "gamma3",
        "rho",
    } <= fields_plotted
    assert fields_plotted <= set(ttwr.FIELDS)


def test_the_3d_panel_shows_the_scene_in_a_frame_the_log_has(
    layout: dict[str, Any], log: dict[str, tuple[str, list[Any]]]
) -> None:
    (scene,) = _panels(layout, "3D")
    for topic, settings in scene["topics"].items():
        assert topic in log and settings["visible"] is True
        assert log[topic][0] == "foxglove.SceneUpdate"
    assert log["/tf"][0] == "foxglove.FrameTransforms"
    frames = {
        frame
        for message in log["/tf"][1]
        for tf in message["transforms"]
        for frame in (tf["parent_frame_id"], tf["child_frame_id"])
    }
    assert scene["followTf"] in frames
    assert {"trailer", "tractor", "reference"} <= frames
    for layer in scene["layers"].values():
        assert layer.get("frameId", scene["followTf"]) in frames


def test_the_raw_messages_panel_reads_the_control_topic(
    layout: dict[str, Any], log: dict[str, tuple[str, list[Any]]]
) -> None:
    (raw,) = _panels(layout, "RawMessages")
    assert log[raw["topicPath"]][0] == "ttwr.ControlLoop"

"""Figures of N-trailer runs (``ttwr-sim run ntrailer-*``): every body's path, the last trailer's
lateral error and the hitch angles from the run's MCAP log, and the step cost against N.

The log's ``/tf`` channel holds one transform per body (``tractor``, ``trailer1`` … ``trailerN``)
and the last trailer's ``reference`` (JSON, read here with the ``mcap`` package);
``/ttwr/chain`` holds the chain's state (protobuf ``ttwr.ChainLoop``: the lateral error, the
tractor's error, ν, ν_c, the torque and the hitch angles ``psi1`` …), read by the Rust log reader
through ``ttwr._ttwr.read_control_log(..., message="chain")``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from mcap.reader import make_reader
from numpy.typing import NDArray

from ttwr import _ttwr

__all__ = ["ChainLog", "chain_figure", "read_chain_log", "step_cost_figure"]

#: The topic of the chain's state in an N-trailer log.
CHAIN_TOPIC = "/ttwr/chain"


@dataclass(frozen=True)
class ChainLog:
    """An N-trailer run read back from its MCAP log."""

    #: The scenario's name.
    scenario: str
    #: Sample times [s], shape (n,).
    t_s: np.ndarray
    #: The frames of the bodies, tractor first, then ``reference``.
    frames: tuple[str, ...]
    #: Axle midpoint (x, y) [m] of each frame, shape (n, 2).
    xy_m: Mapping[str, np.ndarray]
    #: The last trailer's lateral error [m], shape (n,).
    lateral_error_m: np.ndarray
    #: Hitch angles ψ_i [rad], trailer 1 first, shape (n, N).
    hitch_rad: np.ndarray
    #: Every field of ``/ttwr/chain`` by its name (``ttwr._ttwr.CHAIN_FIELDS``: ``t``,
    #: ``trailers``, ``lateral_error``, ``ex``, ``ey``, ``eth0``, ``v0``, ``omega0``, ``v_c``,
    #: ``omega_c``, ``tau_r``, ``tau_l``, ``psi1`` … ``psi5``), shape (n,) each.
    columns: Mapping[str, NDArray[np.float64]]


def read_chain_log(path: str | Path) -> ChainLog:
    """Reads an N-trailer log written by ``ttwr-sim run ntrailer-*``.

    Raises :class:`ValueError` naming the file when it holds no N-trailer run.
    """
    path = Path(path)
    xy: dict[str, list[tuple[float, float]]] = {}
    scenario = ""
    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            for _, _, message in reader.iter_messages(topics=["/tf"]):
                for tf in json.loads(message.data)["transforms"]:
                    p = tf["translation"]
                    xy.setdefault(tf["child_frame_id"], []).append((p["x"], p["y"]))
            for record in reader.iter_metadata():
                if record.name == "ttwr":
                    scenario = record.metadata.get("scenario", "")
    except Exception as e:  # the mcap reader raises its own types; one message for all
        raise ValueError(f"{path}: not a readable MCAP file ({e})") from e
    try:
        _, columns, _ = _ttwr.read_control_log(str(path), None, 1, "chain")
    except _ttwr.TtwrError as e:
        raise ValueError(f"{path}: not an N-trailer log ({e})") from e
    times = columns["t"]
    if times.size == 0 or "trailer1" not in xy:
        raise ValueError(f"{path}: not an N-trailer log (expected {CHAIN_TOPIC}, a trailer1 frame)")
    trailers = sorted((k for k in xy if k.startswith("trailer")), key=lambda k: int(k[7:]))
    bodies = ["tractor", *trailers]
    frames = (*bodies, "reference")
    hitch = np.column_stack([columns[f"psi{i}"] for i in range(1, len(trailers) + 1)])
    return ChainLog(
        scenario=scenario,
        t_s=times,
        frames=frames,
        xy_m={k: np.asarray(xy[k]) for k in frames},
        lateral_error_m=columns["lateral_error"],
        hitch_rad=hitch,
        columns=columns,
    )


def chain_figure(log: ChainLog) -> Figure:
    """Every body's path with the reference, the last trailer's lateral error and the hitch
    angles over time."""
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax_path, ax_err, ax_hitch = fig.subplots(1, 3)
    ref = log.xy_m["reference"]
    ax_path.plot(ref[:, 0], ref[:, 1], color="0.6", lw=3, label="reference (last trailer)")
    for name in log.frames[:-1]:
        p = log.xy_m[name]
        ax_path.plot(p[:, 0], p[:, 1], lw=1, label=name)
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title=f"{log.scenario}: axle paths")
    ax_path.set_aspect("equal")
    ax_path.legend(fontsize=7)
    ax_err.plot(log.t_s, 1e3 * log.lateral_error_m)
    ax_err.set(xlabel="t [s]", ylabel="lateral error [mm]", title="last trailer")
    ax_err.set_yscale("symlog", linthresh=1e-3)
    for i in range(log.hitch_rad.shape[1]):
        ax_hitch.plot(log.t_s, log.hitch_rad[:, i], lw=1, label=f"ψ{i + 1}")
    ax_hitch.set(xlabel="t [s]", ylabel="hitch angle [rad]", title="hitch angles")
    ax_hitch.legend(fontsize=7)
    return fig


def step_cost_figure(costs_us: Mapping[int, float]) -> Figure:
    """The closed loop's cost per RK4 step [µs] against the number of trailers N."""
    if not costs_us:
        raise ValueError("step_cost_figure: expected at least one (N, cost) pair")
    ns = sorted(costs_us)
    fig = Figure(figsize=(4.5, 3.2), layout="constrained")
    ax = fig.subplots()
    ax.plot(ns, [costs_us[n] for n in ns], "o-")
    ax.set(xlabel="trailers N", ylabel="cost per RK4 step [µs]", xticks=ns, ylim=(0, None))
    ax.set_title("N-trailer closed loop (continuous)", fontsize=10)
    return fig

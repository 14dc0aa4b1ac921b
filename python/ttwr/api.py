"""The scripting API's runs: one scenario simulated (:func:`simulate`) and many in parallel
(:func:`simulate_many`). Evaluating one step is :mod:`ttwr.evaluation`, reading logs
:mod:`ttwr.control_log`, stepping by hand :mod:`ttwr.stepper`."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ttwr import _ttwr
from ttwr._checks import positive_count
from ttwr._defaults import default_controller
from ttwr.names import Controller, ControllerName, Mode, ModeName, controller_name, mode_name
from ttwr.result import SimResult
from ttwr.scenario import Scenario, ScenarioLike
from ttwr.trajectories import FlatFunction, Trajectory

ControllerLike = Controller | ControllerName
"""A controller: a :class:`Controller` or its name."""

ModeLike = Mode | ModeName
"""A control mode: a :class:`Mode` or its name."""

DEFAULT_CONTROLLER = Controller(default_controller())
"""The controller of a run that names none (``robust``: the Rust side's
``ControllerChoice::DEFAULT``, read through ``ttwr._ttwr.defaults()``)."""

DEFAULT_MODE = Mode.CONTINUOUS
"""The mode of a run that names none."""


def _result(summary_json: str, cols: dict[str, NDArray[np.float64]]) -> SimResult:
    c = cols
    return SimResult(
        t=c["t"],
        q=c["q"],
        q_ref=c["q_ref"],
        u=c["u"],
        u_c=c["u_c"],
        tau_cmd=c["tau_cmd"],
        tau=c["tau"],
        gamma_hat=c["gamma_hat"],
        e=c["e"],
        metrics=json.loads(summary_json),
    )


def simulate(
    scenario: ScenarioLike,
    *,
    controller: ControllerLike = DEFAULT_CONTROLLER,
    mode: ModeLike = DEFAULT_MODE,
    mcap: str | os.PathLike[str] | None = None,
    trajectory: Trajectory | FlatFunction | None = None,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
    live: str | bool | None = None,
    speed: float | str = 1.0,
    live_wait_s: float = 0.0,
) -> SimResult:
    """Runs one simulation (GIL released) and returns its :class:`SimResult`.

    ``scenario``: a built-in name, a TOML path or a :class:`Scenario`; ``controller``: a
    :class:`Controller` or its name, ``fldc``, ``rafldc`` (sgn, as printed), ``rafldc-sat``
    (boundary layer) or ``robust`` (disturbance observer, yaw-priority allocation and recovery
    supervisor, docs/robust.md); ``mode``: a :class:`Mode`, ``continuous`` or ``sampled`` (an
    unknown name is a :class:`TtwrError` listing the accepted ones); ``mcap``: where to write the
    log, if anywhere; ``trajectory``: a flat output to track instead of the scenario's — a
    built-in one or any :class:`FlatFunction` (Python is then called for every reference
    evaluation, about 100,000 times per simulated 50 s, so such runs are slower; an exception it
    raises is re-raised here); ``record_every``: keep every k-th plant sample in the result (the
    log, if any, has every loop). A run whose log or in-memory result would exceed
    ``max_log_bytes`` (default 2 GiB) or ``max_memory_bytes`` (default 1 GiB) is refused before it
    starts, with the estimate.

    ``live``: also serve the run live to Foxglove while it goes (docs/foxglove.md, "Watch a run
    live"), on ``"IP:PORT"`` (``True``: ``127.0.0.1:8765``; port 0: any free port, said on
    stderr), through the same Rust code as ``ttwr-sim run --live``: the log's channels, schemas
    and bytes. ``speed``: times real time (default 1), or ``"max"`` unpaced; ``live_wait_s``:
    wait up to that long for a client to subscribe to ``/ttwr/control`` before the run starts.
    The result and the log are the same as without ``live``.
    """
    c, m = controller_name(controller).value, mode_name(mode).value
    s = Scenario.resolve(scenario)
    path = None if mcap is None else os.fspath(mcap)
    kw: dict[str, Any] = {
        "record_every": positive_count(record_every, "record_every"),
        "max_log_bytes": None
        if max_log_bytes is None
        else positive_count(max_log_bytes, "max_log_bytes"),
        "max_memory_bytes": (
            None
            if max_memory_bytes is None
            else positive_count(max_memory_bytes, "max_memory_bytes")
        ),
    }
    kw.update(_live_kw(live, speed, live_wait_s))
    if isinstance(trajectory, FlatFunction):
        return _result(*_ttwr.simulate(s.to_json(), c, m, path, flat=trajectory, **kw))
    if trajectory is not None:
        s = s.replace(trajectory=trajectory.spec())
    return _result(*_ttwr.simulate(s.to_json(), c, m, path, **kw))


def _live_kw(live: str | bool | None, speed: float | str, live_wait_s: float) -> dict[str, Any]:
    """The live view's keywords of ``_ttwr.simulate`` (none without ``live``); the values are
    checked in Rust, which names the keyword of a bad one."""
    if live is None or live is False:
        return {}
    if live is True:
        addr = str(_ttwr.LIVE_DEFAULT_ADDR)
    elif isinstance(live, str):
        addr = live
    else:
        raise TypeError(f"live must be an address 'IP:PORT' or True, not {type(live).__name__}")
    if isinstance(speed, bool) or not isinstance(speed, (int, float, str)):
        raise TypeError(f"speed must be a number or 'max', not {type(speed).__name__}")
    if isinstance(live_wait_s, bool) or not isinstance(live_wait_s, (int, float)):
        kind = type(live_wait_s).__name__
        raise TypeError(f"live_wait_s must be a number of seconds, not {kind}")
    return {"live": addr, "speed": str(speed), "live_wait_s": float(live_wait_s)}


def simulate_many(
    runs: Iterable[ScenarioLike | tuple[Any, ...] | dict[str, Any]],
    *,
    workers: int | None = None,
    progress: bool | Callable[[], None] = False,
    raise_on_error: bool = False,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
) -> list[SimResult]:
    """Runs many simulations in parallel on every core (or ``workers``), GIL released.

    Each run is a scenario, a tuple ``(scenario, controller[, mode[, mcap]])`` or a dict with
    the keywords of :func:`simulate`. ``progress=True`` shows a tqdm bar (runs/s, ETA) on
    stderr; a callable is called after each run. Results come back in input order, one per
    run: a run that cannot run (a bad scenario, controller or log path) gives a result whose
    ``error`` says why, with empty arrays and ``survived`` False, and the others are not lost. With
    ``raise_on_error=True`` the first such run raises :class:`TtwrError` instead.
    ``record_every``, ``max_log_bytes``, ``max_memory_bytes``: as for :func:`simulate`, for
    every run.
    """
    if isinstance(runs, (str, bytes, os.PathLike, Scenario, dict)):
        raise TypeError(
            "simulate_many takes an iterable of runs (e.g. a list); for one run use simulate()"
        )
    items: list[tuple[str, str, str, str | None]] = []
    slots: list[SimResult | int] = []
    for i, run in enumerate(runs):
        try:
            items.append(_run_item(run))
            slots.append(len(items) - 1)
        except (_ttwr.TtwrError, TypeError, ValueError, OSError) as e:
            if raise_on_error:
                raise _ttwr.TtwrError(f"run {i}: {e}") from e
            slots.append(_failed(run, str(e)))
    callback: Callable[[], None] | None
    if progress is True:
        callback = _ProgressBar(len(items))
    elif callable(progress):
        callback = progress
    else:
        callback = None
    out = _ttwr.simulate_many(
        items,
        workers,
        callback,
        record_every=positive_count(record_every, "record_every"),
        max_log_bytes=None
        if max_log_bytes is None
        else positive_count(max_log_bytes, "max_log_bytes"),
        max_memory_bytes=(
            None
            if max_memory_bytes is None
            else positive_count(max_memory_bytes, "max_memory_bytes")
        ),
    )
    if isinstance(callback, _ProgressBar):
        callback.close()
    results: list[SimResult] = []
    for i, slot in enumerate(slots):
        if isinstance(slot, SimResult):
            results.append(slot)
            continue
        r = out[slot]
        if isinstance(r, str):
            if raise_on_error:
                raise _ttwr.TtwrError(f"run {i}: {r}")
            s, c, m, _ = items[slot]
            results.append(_failed_result(json.loads(s).get("name"), c, m, r))
        else:
            results.append(_result(*r))
    return results


def _run_item(run: Any) -> tuple[str, str, str, str | None]:
    """One run of :func:`simulate_many` as the native module takes it."""
    if isinstance(run, dict):
        kw = dict(run)
        s = Scenario.resolve(kw.pop("scenario"))
        c, m = kw.pop("controller", DEFAULT_CONTROLLER), kw.pop("mode", DEFAULT_MODE)
        p = kw.pop("mcap", None)
        if kw:
            raise _ttwr.TtwrError(f"simulate_many: unknown run keys {sorted(kw)}")
    elif isinstance(run, tuple):
        s = Scenario.resolve(run[0])
        c = run[1] if len(run) > 1 else DEFAULT_CONTROLLER
        m = run[2] if len(run) > 2 else DEFAULT_MODE
        p = run[3] if len(run) > 3 else None
    else:
        s, c, m, p = Scenario.resolve(run), DEFAULT_CONTROLLER, DEFAULT_MODE, None
    c_name, m_name = controller_name(c).value, mode_name(m).value
    return (s.to_json(), c_name, m_name, None if p is None else os.fspath(p))


def _failed(run: Any, error: str) -> SimResult:
    """The result of a run that could not be set up."""
    if isinstance(run, dict):
        name, c, m = run.get("scenario"), run.get("controller"), run.get("mode")
    elif isinstance(run, tuple):
        name = run[0] if run else None
        c = run[1] if len(run) > 1 else None
        m = run[2] if len(run) > 2 else None
    else:
        name, c, m = run, None, None
    if isinstance(name, Scenario):
        name = name.name
    return _failed_result(
        None if name is None else str(name),
        str(c or DEFAULT_CONTROLLER.value),
        str(m or DEFAULT_MODE.value),
        error,
    )


def _failed_result(scenario: str | None, controller: str, mode: str, error: str) -> SimResult:
    def empty(width: int) -> NDArray[np.float64]:
        return np.zeros((0, width))

    metrics: dict[str, Any] = {
        "scenario": scenario,
        "controller": controller,
        "mode": mode,
        "survived": False,
        "t_end": 0.0,
        "failure": f"error: {error}",
        "error": error,
        "gamma_hat": [0.0, 0.0, 0.0, 0.0],
        "windows": {},
    }
    return SimResult(
        t=np.zeros(0),
        q=empty(4),
        q_ref=empty(4),
        u=empty(2),
        u_c=empty(2),
        tau_cmd=empty(2),
        tau=empty(2),
        gamma_hat=empty(4),
        e=empty(4),
        metrics=metrics,
    )


class _ProgressBar:
    """The progress of :func:`simulate_many` over its runs (:class:`ttwr._progress.Progress`),
    as the callback the bindings call after each run."""

    def __init__(self, total: int):
        from ttwr._progress import Progress

        self._progress = Progress(total, "runs", unit="run")

    def __call__(self) -> None:
        self._progress.step()

    def close(self) -> None:
        self._progress.close()

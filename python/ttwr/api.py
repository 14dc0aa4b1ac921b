"""The scripting API: evaluate one control step, simulate, run many in parallel, read logs."""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ttwr import _ttwr
from ttwr._defaults import default_controller
from ttwr.control_step import ControlEvaluation, ReferenceState, StepperControl
from ttwr.names import Controller, ControllerName, Mode, ModeName, controller_name, mode_name
from ttwr.params import ControllerSettings, VehicleParams
from ttwr.result import FIELD_GROUPS, SimResult
from ttwr.scenario import Scenario, ScenarioLike
from ttwr.state_estimator import Estimate
from ttwr.trajectories import FlatFunction, PaperPath, Trajectory

"""A built-in scenario's name, a TOML path or a :class:`Scenario`."""

ControllerLike = Controller | ControllerName
"""A controller: a :class:`Controller` or its name."""

ModeLike = Mode | ModeName
"""A control mode: a :class:`Mode` or its name."""

DEFAULT_CONTROLLER = Controller(default_controller())
"""The controller of a run that names none (``robust``: the Rust side's
``ControllerChoice::DEFAULT``, read through ``ttwr._ttwr.defaults()``)."""

DEFAULT_MODE = Mode.CONTINUOUS
"""The mode of a run that names none."""


def evaluate(
    t: float,
    q: Sequence[float],
    u: Sequence[float],
    gamma_hat: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    *,
    params: VehicleParams | None = None,
    gains: ControllerSettings | None = None,
    trajectory: Trajectory | FlatFunction | None = None,
    phi: float | None = None,
) -> ControlEvaluation:
    """Every intermediate quantity of one control step at time ``t`` for state ``q``, ``u``, as
    a frozen :class:`ControlEvaluation`: ``ref`` (a :class:`ReferenceState`), ``s``, ``s_dot``,
    ``s_dot_norm``, ``m1bar``, ``m2bar``, ``cbar``, ``bbar``, ``m1dag``, ``m2dag``, ``cdag``,
    ``e``, ``z``, ``w``, ``u_c``, ``du_c`` (along q̇ = S(q)·u), ``eps``, ``tau_fldc``,
    ``tau_rafldc`` (sgn), ``tau_rafldc_sat``, ``gamma_dot``, ``rho``, ``V1``. Defaults: nominal
    parameters (d0 = 0), the paper's path, the Rust core's controller settings (Table II);
    ``phi`` overrides ``gains.phi``. A state the controller refuses raises :class:`TtwrError`.
    """
    g = gains or ControllerSettings()
    if phi is not None:
        g = dataclasses.replace(g, phi=phi)
    controller = json.dumps(g.controller_dict(params))
    traj = PaperPath() if trajectory is None else trajectory
    qv, uv, gv = (np.asarray(v, dtype=float).tolist() for v in (q, u, gamma_hat))
    if isinstance(traj, FlatFunction):
        out = _ttwr.evaluate(t, qv, uv, gv, controller, flat=traj)
    else:
        out = _ttwr.evaluate(t, qv, uv, gv, controller, trajectory_json=json.dumps(traj.spec()))
    return ControlEvaluation.from_native(out)


def reference(
    t: float,
    *,
    trajectory: Trajectory | FlatFunction | None = None,
    params: VehicleParams | None = None,
) -> ReferenceState:
    """The reference of the flatness map (7)–(10) at time ``t``, a frozen
    :class:`ReferenceState`: ``xr, yr, th1r, th0r, u1r, omega1r, u2r, du1r, domega1r, du2r``
    (ERRATA 2, 3). ``params.d1_m`` is the trailer length it is feasible for.
    """
    d = (params or VehicleParams()).d1_m
    traj = PaperPath() if trajectory is None else trajectory
    if isinstance(traj, FlatFunction):
        return ReferenceState.from_native(_ttwr.reference(t, d, flat=traj))
    return ReferenceState.from_native(
        _ttwr.reference(t, d, trajectory_json=json.dumps(traj.spec()))
    )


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
        "record_every": _count(record_every, "record_every"),
        "max_log_bytes": None if max_log_bytes is None else _count(max_log_bytes, "max_log_bytes"),
        "max_memory_bytes": (
            None if max_memory_bytes is None else _count(max_memory_bytes, "max_memory_bytes")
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


def _count(v: Any, name: str) -> int:
    """A positive whole number argument, or a clear error."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name} must be a whole number, not {type(v).__name__}")
    if v < 1:
        raise ValueError(f"{name} must be at least 1, not {v}")
    if v >= 2**63:
        raise ValueError(f"{name} must be below 2**63, not {v}")
    return int(v)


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
        record_every=_count(record_every, "record_every"),
        max_log_bytes=None if max_log_bytes is None else _count(max_log_bytes, "max_log_bytes"),
        max_memory_bytes=(
            None if max_memory_bytes is None else _count(max_memory_bytes, "max_memory_bytes")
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


def read_control_log(
    path: str | os.PathLike[str],
    *,
    columns: Iterable[str] | None = None,
    record_every: int = 1,
) -> SimResult:
    """Reads a control log written by ``ttwr-sim`` or :func:`simulate` back into a
    :class:`SimResult` (the reader is the Rust ``ttwr_sim::log::read_control_log_with``).

    Rows are the logged control loops (every plant step in continuous mode, every sample in
    sampled mode). Every logged field is also in ``SimResult.extra`` by its name
    (``ttwr.FIELDS``); the MCAP metadata is in ``metrics["metadata"]``.

    The file is read chunk by chunk, never whole: the memory is one chunk (512 KiB in a
    ``ttwr-sim`` log) plus the arrays returned, each value held once. The result's grouped
    arrays (``q``, ``q_ref``, ``e``, ``u``, ``u_c``, ``tau_cmd``, ``tau``, ``gamma_hat``) are
    built from the columns read, each column moved into its group and freed at once, and
    ``extra[name]`` of a grouped field is that column of its group (a view: writing one writes
    the other); a grouped array is (n, k) in Fortran order, each column contiguous (its values
    are those of a row-major stack; ``np.ascontiguousarray`` for row-major memory). So a read
    takes 8 bytes per row for ``t``, for each field read outside the groups, and for each column
    of a grouped array at least one of whose fields was read: 552 bytes per row with every
    field. For a long log, ask for less:

    - ``columns``: the field names (of ``ttwr.FIELDS``) to read; ``t`` is always read (it
      indexes the rows). ``extra`` then holds only those fields. An array of the result whose
      fields were none of them read is NaN: a read-only view of one NaN (``np.broadcast_to``)
      that takes no memory, of the usual shape; one partly read has NaN in its other columns,
      which take memory like the columns read (``x`` and ``y`` alone cost the four columns of
      ``q``). An unknown name raises :class:`TtwrError` naming it and listing the fields.
    - ``record_every``: keep one logged control loop in N (rows 0, N, 2N, ... of a read that
      keeps every row), a whole number ≥ 1.

    The defaults read every field of every row, as before. ``metrics["read_status"]["rows"]`` is
    the rows kept, ``["rows_logged"]`` the control loops the file held.

    A log without footer (a killed run) is read chunk by chunk: every complete chunk comes
    back, ``metrics["truncated"]`` is then True and ``metrics["read_status"]`` says what was
    found (``complete``, ``problem``, ``rows``, ``messages``, ``chunks``, ``damaged_chunks``).
    Any other unreadable file raises :class:`TtwrError`.
    """
    names = None if columns is None else ["t", *_field_names(columns)]
    every = _count(record_every, "record_every")
    md, cols, status = _ttwr.read_control_log(os.fspath(path), names, every)
    rows = int(status["rows"])
    groups, extra = _grouped(cols, rows)
    result = md.get("result", {})
    metrics: dict[str, Any] = {k: json.loads(v) for k, v in result.items()}
    if not metrics:
        ttwr_md = md.get("ttwr", {})
        metrics = {
            "scenario": ttwr_md.get("scenario"),
            "controller": ttwr_md.get("controller"),
            "mode": ttwr_md.get("mode"),
            "survived": False,
            "failure": (
                f"log is truncated: {status['problem']}"
                if status["truncated"]
                else "log has no result metadata"
            ),
            "windows": {},
        }
    metrics["metadata"] = md
    metrics["truncated"] = bool(status["truncated"])
    metrics["read_status"] = dict(status)
    return SimResult(
        t=extra["t"],
        q=groups["q"],
        q_ref=groups["q_ref"],
        u=groups["u"],
        u_c=groups["u_c"],
        tau_cmd=groups["tau_cmd"],
        tau=groups["tau"],
        gamma_hat=groups["gamma_hat"],
        e=groups["e"],
        metrics=metrics,
        extra=extra,
    )


def _grouped(
    cols: dict[str, NDArray[np.float64]], rows: int
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
    """The grouped arrays of a read's :class:`SimResult` (``FIELD_GROUPS``) and its ``extra``,
    from the columns ``cols`` read (emptied of the grouped ones), every value held once.

    A group of which some field was read is one (k, n) block, returned transposed (an (n, k)
    array in Fortran order): each column read is copied into its row of the block and freed at
    once (``cols.pop``: the native columns are Rust's buffers handed to numpy without a copy, and
    this is their last reference), so that the memory never exceeds the result's by more than
    the one column being copied; its fields not read are NaN. ``extra[name]`` of a grouped field
    is its row of the block. A group none of whose fields was read is a read-only NaN broadcast
    (no memory). The other fields stay the arrays read.
    """
    order = list(cols)
    views: dict[str, NDArray[np.float64]] = {}
    groups: dict[str, NDArray[np.float64]] = {}
    for attr, fields in FIELD_GROUPS.items():
        if not any(f in cols for f in fields):
            groups[attr] = np.broadcast_to(np.float64(np.nan), (rows, len(fields)))
            continue
        block = np.empty((len(fields), rows))
        for i, f in enumerate(fields):
            if f in cols:
                block[i] = cols.pop(f)  # the column's last reference: freed here
                views[f] = block[i]
            else:
                block[i] = np.nan
        groups[attr] = block.T
    return groups, {n: views[n] if n in views else cols[n] for n in order}


def _field_names(columns: Iterable[str]) -> list[str]:
    """The field names of ``columns``, refusing a lone string (its letters would be read as
    names) and anything but strings."""
    if isinstance(columns, (str, bytes)):
        raise TypeError(f"columns must be a list of field names, not {type(columns).__name__}")
    names = list(columns)
    for n in names:
        if not isinstance(n, str):
            raise TypeError(f"columns must be field names (str), not {type(n).__name__}")
    return names


def recover_mcap(path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> int:
    """Rewrites a log that a killed run left without footer as a finished, valid MCAP file at
    ``out`` (default: ``<name>.recovered.mcap`` beside it), keeping every complete chunk, and
    returns the number of messages kept (as ``ttwr-sim recover``)."""
    src = os.fspath(path)
    dst = os.fspath(out) if out is not None else _recovered_name(src)
    return int(_ttwr.recover_mcap(src, dst))


def _recovered_name(src: str) -> str:
    root, ext = os.path.splitext(src)
    return f"{root}.recovered{ext or '.mcap'}"


class Stepper:
    """A scenario's plant stepped by hand, with a sampled controller fed your measurements.

    ``control(q_meas, u_meas)`` evaluates the controller at the current time and latches the
    torque (zero-order hold); ``advance(duration_s)`` integrates the plant with it. Used to close
    the loop through something else, e.g. :mod:`ttwr.vision`'s synthetic camera.
    """

    def __init__(
        self,
        scenario: ScenarioLike = "paper-ideal",
        *,
        controller: ControllerLike = DEFAULT_CONTROLLER,
    ):
        c = controller_name(controller).value
        self._controller = c
        self._scenario = Scenario.resolve(scenario)
        self._inner = _ttwr.Stepper(self._scenario.to_json(), c)

    @property
    def controller(self) -> str:
        """The name of the controller that steps the plant (``robust`` unless one was named)."""
        return self._controller

    @property
    def t(self) -> float:
        """Plant time [s]."""
        return float(self._inner.t)

    @property
    def dt_s(self) -> float:
        """The plant's integration step [s] (the scenario's ``dt_s``)."""
        return float(self._scenario["dt_s"])

    def reference(self, t_s: float) -> NDArray[np.float64]:
        """The reference configuration (xr, yr, θ1r, θ0r) of the scenario's trajectory at
        ``t_s``, for the controller's nominal trailer length."""
        params = VehicleParams.from_dict(self._scenario["controller"]["params"])
        data = self._scenario.to_dict()
        # The scenario's table as it is (any kind) and its direction (reverse scenarios).
        native = _ttwr.reference(
            float(t_s),
            params.d1_m,
            trajectory_json=json.dumps(data["trajectory"]),
            direction=data.get("direction", "forward"),
        )
        return ReferenceState.from_native(native).q

    @property
    def q(self) -> NDArray[np.float64]:
        """True configuration (x, y, θ1, θ0)."""
        return np.asarray(self._inner.q)

    @property
    def u(self) -> NDArray[np.float64]:
        """True velocities (u1, u2)."""
        return np.asarray(self._inner.u)

    @property
    def gamma_hat(self) -> NDArray[np.float64]:
        """Current adaptive estimates."""
        return np.asarray(self._inner.gamma_hat)

    @property
    def params(self) -> VehicleParams:
        """The plant's true parameters at t = 0 (before any parameter jump of the scenario)."""
        return VehicleParams.from_dict(json.loads(self._inner.params_json))

    @property
    def scenario(self) -> Scenario:
        """The scenario."""
        return self._scenario

    @property
    def failure(self) -> str | None:
        """Why the run stopped, or None."""
        f = self._inner.failure
        return None if f is None else str(f)

    def control(
        self,
        q_meas: Sequence[float] | NDArray[np.float64],
        u_meas: Sequence[float] | NDArray[np.float64],
        *,
        estimate: Estimate | None = None,
    ) -> StepperControl:
        """Evaluates the controller on a measured state at the current time and latches its
        torque. Returns a frozen :class:`StepperControl`: ``tau`` (applied, after saturation),
        ``tau_cmd``, ``u_c``, ``eps``, ``e``, ``q_ref``, ``rho``, ``gamma_hat`` (the estimates
        this update used) and ``failure`` (None). When the controller refuses the state,
        ``failure`` is the reason, ``tau`` the torque still latched, every other field None, and
        the stepper stops. The adaptive estimates advance by the time elapsed since the previous
        call (forward Euler). With ``estimate`` (a :class:`ttwr.StateEstimator`'s), ``robust``
        takes its ν̂, δ̂ and d̂0 instead of running its own observers (docs/estimator.md, §7)."""
        q = [float(v) for v in q_meas]
        u = [float(v) for v in u_meas]
        if estimate is None:
            return StepperControl.from_native(self._inner.control(q, u))
        native = self._inner.control(
            q,
            u,
            nu=[float(v) for v in estimate.nu],
            disturbance_nm=[float(v) for v in estimate.disturbance_nm],
            hitch_offset_m=float(estimate.hitch_offset_in_use_m),
        )
        return StepperControl.from_native(native)

    def advance(self, duration_s: float) -> None:
        """Integrates the plant for ``duration_s`` (whole plant steps) with the latched torque."""
        self._inner.advance(float(duration_s))

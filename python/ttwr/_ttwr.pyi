"""The native module of ttwr (Rust, pyo3): thin adapters over ttwr-core and ttwr-sim.

Use the curated API in :mod:`ttwr` instead; these signatures take and return JSON strings,
lists and numpy arrays.
"""

from collections.abc import Callable, Sequence
from typing import Any, Literal, TypedDict, final

import numpy as np
from numpy.typing import NDArray

_Array = NDArray[np.float64]

class _ReferenceDict(TypedDict):
    """The reference of the flatness map at one instant (``ttwr.ReferenceState``)."""

    xr: float
    yr: float
    th1r: float
    th0r: float
    u1r: float
    omega1r: float
    u2r: float
    du1r: float
    domega1r: float
    du2r: float

class _EvaluateDict(TypedDict):
    """Every intermediate quantity of one control step (``ttwr.ControlEvaluation``)."""

    ref: _ReferenceDict
    s: _Array
    s_dot: _Array
    s_dot_norm: float
    m1bar: _Array
    m2bar: _Array
    cbar: _Array
    bbar: _Array
    m1dag: _Array
    m2dag: _Array
    cdag: _Array
    e: _Array
    z: _Array
    w: _Array
    u_c: _Array
    du_c: _Array
    eps: _Array
    tau_fldc: _Array
    tau_rafldc: _Array
    tau_rafldc_sat: _Array
    gamma_dot: _Array
    rho: float
    V1: float

class _StepperControlDict(TypedDict):
    """One control step of a Stepper (``ttwr.StepperControl``): every key always there."""

    tau: _Array
    tau_cmd: _Array | None
    u_c: _Array | None
    eps: _Array | None
    e: _Array | None
    q_ref: _Array | None
    rho: float | None
    gamma_hat: _Array | None
    failure: str | None

class _ReadStatusDict(TypedDict):
    """How complete a control log read back was."""

    complete: bool
    truncated: bool
    problem: str | None
    rows: int
    rows_logged: int
    messages: int
    chunks: int
    damaged_chunks: int

__all__ = [
    "CHAIN_FIELDS",
    "FIELDS",
    "LIVE_DEFAULT_ADDR",
    "__version__",
    "StateEstimator",
    "Stepper",
    "TtwrError",
    "builtin_names",
    "builtin_scenario",
    "defaults",
    "evaluate",
    "hold_rollout",
    "kinematic_rollout",
    "normalize_scenario",
    "ntrailer_builtin_names",
    "plan_builtin_names",
    "plan_spec",
    "read_control_log",
    "recover_mcap",
    "reference",
    "run_ntrailer",
    "run_plan",
    "run_summaries",
    "sample_trajectory",
    "scenario_from_toml",
    "scenario_to_toml",
    "simulate",
    "simulate_many",
]

FIELDS: list[str]
"""Field names of the ``/ttwr/control`` log message ``ttwr.ControlLoop``, in field-number order."""
CHAIN_FIELDS: list[str]
"""Field names of the N-trailer log's ``/ttwr/chain`` message ``ttwr.ChainLoop``, in field-number
order."""
LIVE_DEFAULT_ADDR: str
"""Where the live view serves with ``live=True``: ``127.0.0.1:8765``."""

__version__: str

class TtwrError(ValueError):
    """An error reported by the ttwr Rust core (a ValueError)."""

def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""

def builtin_scenario(name: str) -> str:
    """A built-in scenario as JSON."""

def ntrailer_builtin_names() -> list[str]:
    """Names of the built-in N-trailer scenarios (see `ttwr.ntrailer`)."""

def run_ntrailer(
    name: str, mode: str = "continuous", mcap: str | None = None, controller: str | None = None
) -> str:
    """Runs a built-in N-trailer scenario (`mode`: continuous or sampled), writing its MCAP log to
    `mcap` when given; returns the summary as JSON."""

def scenario_from_toml(text: str) -> str:
    """Parses and validates a TOML scenario; returns its JSON with every default filled in."""

def normalize_scenario(json: str) -> str:
    """Validates a JSON scenario (partial documents take defaults); returns the complete JSON."""

def scenario_to_toml(json: str) -> str:
    """A JSON scenario as TOML."""

def defaults() -> str:
    """The built-in values of the Rust side as JSON: `vehicle_params` (`VehicleParams::paper()`,
    Table I), `scenario` (the `paper-ideal` scenario with every field: q(0) of (69), the
    paper's path, Table II gains and limits), `controllers` and `modes` (the accepted names)."""

def simulate(
    scenario_json: str,
    controller: str,
    mode: str,
    mcap: str | None = None,
    flat: Callable[[float], Any] | None = None,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
    live: str | None = None,
    speed: str | None = None,
    live_wait_s: float = 0.0,
) -> tuple[str, dict[str, _Array]]:
    """Runs one simulation with the GIL released; returns (summary JSON, columns). With `flat`, a
    Python callable `f(t) -> (x[5], y[5])`, the run tracks it instead of the scenario's
    trajectory (the GIL is taken back for each of its calls). Every `record_every`-th plant
    sample is kept; a run whose log or record would exceed `max_log_bytes` (default 2 GiB) or
    `max_memory_bytes` (default 1 GiB) is refused before it starts. With `live` (`IP:PORT`) the
    run is also served live to Foxglove (docs/foxglove.md) at `speed` times real time (a number
    as text, default 1; `max`: unpaced), after waiting up to `live_wait_s` for a client to
    subscribe to `/ttwr/control`."""

def simulate_many(
    runs: Sequence[tuple[str, str, str, str | None]],
    workers: int | None = None,
    progress: Callable[[], Any] | None = None,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
) -> list[tuple[str, dict[str, _Array]] | str]:
    """Runs many simulations on `workers` threads with the GIL released, calling `progress()` (if
    given) after each. Returns, in input order, (summary JSON, columns) for each run that ran and
    the error message (a str) for each that could not. `record_every` and the limits as for
    `simulate`, for every run."""

def run_summaries(
    jobs_json: str, workers: int | None = None, progress: Callable[[], None] | None = None
) -> str:
    """Runs a JSON list of jobs ``{"scenario", "controller", "mode", "mcap"}`` (GIL released);
    returns a JSON list with one ``summary.json`` entry per job, a failing job's ``failure``
    saying why."""

def evaluate(
    t: float,
    q: Sequence[float],
    u: Sequence[float],
    gamma_hat: Sequence[float],
    controller_json: str,
    trajectory_json: str | None = None,
    flat: Callable[[float], Any] | None = None,
) -> _EvaluateDict:
    """Every intermediate quantity of one control step (see the Python `ttwr.evaluate`)."""

def read_control_log(
    path: str,
    columns: list[str] | None = None,
    record_every: int = 1,
    message: Literal["control", "chain"] = "control",
) -> tuple[dict[str, dict[str, str]], dict[str, _Array], _ReadStatusDict]:
    """Reads a ttwr log chunk by chunk (`ttwr_sim::log::control_log`): (metadata {name: {key:
    value}}, columns {field: array}, status) of one flat message, one row per logged message
    kept: `message` `"control"` (default) reads the `/ttwr/control` loop (`FIELDS`), `"chain"` an
    N-trailer log's `/ttwr/chain` (`CHAIN_FIELDS`). `columns` (field names of the message;
    default all) are the columns read, in field order; `record_every` = N keeps one logged
    message in N (rows 0, N, 2N, ...). A log without footer (a killed run) gives every complete
    chunk; `status` says so (`complete`, `truncated`, `problem`, `rows`, `rows_logged`,
    `messages`, `chunks`, `damaged_chunks`)."""

def recover_mcap(source: str, out: str) -> int:
    """Rewrites the log at `source` as a finished, valid MCAP file at `out`; returns the number of
    messages kept."""

def reference(
    t: float,
    d_m: float,
    trajectory_json: str | None = None,
    flat: Callable[[float], Any] | None = None,
    min_speed_mps: float = 1e-3,
    direction: str = "forward",
) -> _ReferenceDict:
    """The flatness map (7)–(10) at `t` for a trailer length `d_m`: the reference dict of
    `evaluate`; `direction` is `"forward"` or `"reverse"` (docs/reverse.md)."""

def sample_trajectory(
    trajectory_json: str,
    t_s: Sequence[float],
    controller_json: str | None = None,
) -> tuple[list[list[float]], list[list[float]], list[float]]:
    """(x, y, knot times) of the `[trajectory]` table `trajectory_json` at the times `t_s`: `x[i]`
    and `y[i]` hold the value and the first four derivatives at `t_s[i]`; the knot times are a
    spline's waypoint times (empty for an analytic trajectory). A spline's unset limits come
    from `controller_json` (the defaults if absent)."""

def hold_rollout(
    q: Sequence[float],
    u: Sequence[float],
    tau_nm: Sequence[float],
    duration_s: float,
    params_json: str,
    max_step_s: float = 0.005,
) -> tuple[list[float], list[float]]:
    """(q, u) after ``duration_s`` of the nominal plant under the held torque ``tau_nm``, in equal
    RK4 steps of at most ``max_step_s`` (the core's ``closed_loop::hold_over``)."""

def kinematic_rollout(
    q0: Sequence[float],
    velocity: Callable[[float], tuple[float, float]],
    h_s: float,
    steps: int,
    params_json: str,
) -> NDArray[np.float64]:
    """q at t_k = k·h_s, k = 0..=steps (shape (steps + 1, 4)), of q̇ = S(q)·u(t) with
    u(t) = ``velocity(t)`` (the core's ``kinematics::roll_out_kinematics``)."""

@final
class Stepper:
    """A plant stepped by hand with a sampled controller fed by your own measurements."""

    def __new__(cls, scenario_json: str, controller: str | None = None) -> Stepper: ...
    @property
    def t(self) -> float:
        """Plant time [s]."""
    @property
    def q(self) -> _Array:
        """True configuration q."""
    @property
    def u(self) -> _Array:
        """True velocities u."""
    @property
    def gamma_hat(self) -> _Array:
        """Current γ̂."""
    @property
    def params_json(self) -> str:
        """The plant's true parameters (initial set) as JSON."""
    @property
    def failure(self) -> str | None:
        """The failure reason, or None."""
    def control(
        self,
        q: Sequence[float],
        u: Sequence[float],
        nu: Sequence[float] | None = None,
        disturbance_nm: Sequence[float] | None = None,
        hitch_offset_m: float | None = None,
    ) -> _StepperControlDict:
        """Evaluates the controller on a measured state and latches its torque. Every key is always
        there: on a refusal, `failure` is the reason and the controller's outputs are None. With
        `nu`, `disturbance_nm` and `hitch_offset_m` (a state estimator's), `robust` uses them
        instead of its own observers."""
    def advance(self, duration_s: float) -> None:
        """Integrates the plant with the latched torque for `duration_s`."""

@final
class StateEstimator:
    """The core's state estimator (docs/estimator.md) for a loop closed in Python: configured by a
    scenario's `[sensors]` table (the default camera without one) on the controller's nominal
    model."""

    def __new__(cls, scenario_json: str) -> StateEstimator: ...
    def fuse_camera(self, capture_s: float, q: Sequence[float]) -> str:
        """Fuses a camera pose (x, y, θ1, θ0) exposed at `capture_s`; returns what became of it
        (`initialized`, `fused`, `gated`, `too_old`)."""
    def apply_torque(self, t_s: float, tau: Sequence[float]) -> None:
        """Records the torque applied from `t_s` on."""
    def read_encoders(self, t_s: float, counts: Sequence[int]) -> None:
        """Records encoder counts (right, left) read at `t_s` (ignored without encoders)."""
    def estimate(self, t_s: float) -> dict[str, Any] | None:
        """The estimate at `t_s` as a dict (`q`, `u` = J(ψ̂)·ν̂, `nu`, `disturbance_nm`,
        `hitch_offset_m`, `hitch_offset_in_use_m`, `std`, `status`), or None before the first
        pose."""

def plan_builtin_names() -> list[str]:
    """Names of the built-in plans."""

def plan_spec(name_or_path: str) -> str:
    """A built-in plan (or a plan TOML file) as JSON."""

def run_plan(spec: str, out: str, mode: str = "sampled") -> str:
    """Plans and drives `spec` (a built-in name, a TOML file's path, or the plan as JSON text),
    writing `out`/plan.mcap, run.mcap and summary.json; returns the summary as JSON."""

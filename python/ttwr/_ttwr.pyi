"""The native module of ttwr (Rust, pyo3): thin adapters over ttwr-core and ttwr-sim.

Use the curated API in :mod:`ttwr` instead; these signatures take and return JSON strings,
lists and numpy arrays.
"""

from collections.abc import Callable, Sequence
from typing import Any, final

import numpy as np

__all__ = [
    "FIELDS",
    "__version__",
    "Stepper",
    "TtwrError",
    "builtin_names",
    "builtin_scenario",
    "evaluate",
    "normalize_scenario",
    "read_mcap",
    "recover_mcap",
    "reference",
    "scenario_from_toml",
    "scenario_to_toml",
    "simulate",
    "simulate_many",
]

FIELDS: list[str]
"""Field names of the ``/ttwr/control`` log message ``ttwr.ControlLoop``, in field-number order."""

__version__: str

class TtwrError(ValueError):
    """An error reported by the ttwr Rust core (a ValueError)."""

def builtin_names() -> list[str]:
    """Names of the built-in scenarios."""

def builtin_scenario(name: str) -> str:
    """A built-in scenario as JSON."""

def scenario_from_toml(text: str) -> str:
    """Parses and validates a TOML scenario; returns its JSON with every default filled in."""

def normalize_scenario(json: str) -> str:
    """Validates a JSON scenario (partial documents take defaults); returns the complete JSON."""

def scenario_to_toml(json: str) -> str:
    """A JSON scenario as TOML."""

def simulate(
    scenario_json: str,
    controller: str,
    mode: str,
    mcap: str | None = None,
    flat: Callable[[float], Any] | None = None,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
) -> tuple[str, dict[str, np.ndarray]]:
    """Runs one simulation with the GIL released; returns (summary JSON, columns). With `flat`, a
    Python callable `f(t) -> (x[5], y[5])`, the run tracks it instead of the scenario's
    trajectory (the GIL is taken back for each of its calls). Every `record_every`-th plant
    sample is kept; a run whose log or record would exceed `max_log_bytes` (default 2 GiB) or
    `max_memory_bytes` (default 1 GiB) is refused before it starts."""

def simulate_many(
    runs: Sequence[tuple[str, str, str, str | None]],
    workers: int | None = None,
    progress: Callable[[], Any] | None = None,
    record_every: int = 1,
    max_log_bytes: int | None = None,
    max_memory_bytes: int | None = None,
) -> list[tuple[str, dict[str, np.ndarray]] | str]:
    """Runs many simulations on `workers` threads with the GIL released, calling `progress()` (if
    given) after each. Returns, in input order, (summary JSON, columns) for each run that ran and
    the error message (a str) for each that could not. `record_every` and the limits as for
    `simulate`, for every run."""

def evaluate(
    t: float,
    q: Sequence[float],
    u: Sequence[float],
    gamma_hat: Sequence[float],
    controller_json: str,
    trajectory_json: str | None = None,
    flat: Callable[[float], Any] | None = None,
) -> dict[str, Any]:
    """Every intermediate quantity of one control step (see the Python `ttwr.evaluate`)."""

def read_mcap(
    path: str,
) -> tuple[dict[str, dict[str, str]], dict[str, np.ndarray], dict[str, Any]]:
    """Reads a `ttwr-sim` MCAP log: (metadata {name: {key: value}}, columns {field: array}, status)
    of the `/ttwr/control` channel, one row per logged control loop. A log without footer (a
    killed run) gives every complete chunk; `status` says so (`complete`, `truncated`,
    `problem`, `rows`, `messages`, `chunks`, `damaged_chunks`)."""

def recover_mcap(source: str, out: str) -> int:
    """Rewrites the log at `source` as a finished, valid MCAP file at `out`; returns the number of
    messages kept."""

def reference(
    t: float,
    d_m: float,
    trajectory_json: str | None = None,
    flat: Callable[[float], Any] | None = None,
    min_speed_mps: float = 1e-3,
) -> dict[str, float]:
    """The flatness map (7)–(10) at `t` for a trailer length `d_m`: the reference dict of
    `evaluate`."""

@final
class Stepper:
    """A plant stepped by hand with a sampled controller fed by your own measurements."""

    def __new__(cls, scenario_json: str, controller: str = "rafldc-sat") -> Stepper: ...
    @property
    def t(self) -> float:
        """Plant time [s]."""
    @property
    def q(self) -> np.ndarray:
        """True configuration q."""
    @property
    def u(self) -> np.ndarray:
        """True velocities u."""
    @property
    def gamma_hat(self) -> np.ndarray:
        """Current γ̂."""
    @property
    def params_json(self) -> str:
        """The plant's true parameters (initial set) as JSON."""
    @property
    def failure(self) -> str | None:
        """The failure reason, or None."""
    def control(self, q: Sequence[float], u: Sequence[float]) -> dict[str, Any]:
        """Evaluates the controller on a measured state and latches its torque."""
    def advance(self, duration_s: float) -> None:
        """Integrates the plant with the latched torque for `duration_s`."""

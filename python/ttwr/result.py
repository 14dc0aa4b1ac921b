"""The result of a simulation: numpy arrays per sample, the summary metrics, and pandas."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ttwr.summary import RunSummary

FIELD_GROUPS: dict[str, tuple[str, ...]] = {
    "q": ("x", "y", "th1", "th0"),
    "q_ref": ("xr", "yr", "th1r", "th0r"),
    "e": ("ex", "ey", "eth1", "eth0"),
    "u": ("u1", "u2"),
    "u_c": ("u1c", "u2c"),
    "tau_cmd": ("tau_cmd_r", "tau_cmd_l"),
    "tau": ("tau_r", "tau_l"),
    "gamma_hat": ("gamma0", "gamma1", "gamma2", "gamma3"),
}
"""The arrays of a :class:`SimResult` that group logged fields (``ttwr.FIELDS``): each array's
name and the fields of its columns, in order."""


@dataclass
class SimResult:
    """One run. Arrays have one row per plant sample (1 ms) for :func:`ttwr.simulate`, and one
    per logged control loop for :func:`ttwr.read_control_log` (the same in continuous mode).

    ``q``, ``q_ref``, ``e``: (n, 4) as (x, y, θ1, θ0) [m, m, rad, rad], e angles wrapped;
    ``u``, ``u_c``: (n, 2) [m/s, rad/s]; ``tau_cmd``, ``tau``: (n, 2) commanded and applied wheel
    torques (right, left) [N·m]; ``gamma_hat``: (n, 4). ``metrics`` holds the fields of
    ``summary.json`` (``scenario``, ``controller``, ``mode``, ``survived``, ``t_end``,
    ``failure``, ``gamma_hat``, ``windows``). ``extra``: of a log read back, each field read by
    its name; a field of a grouped array above is that array's column (a view, one memory).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    q_ref: NDArray[np.float64]
    u: NDArray[np.float64]
    u_c: NDArray[np.float64]
    tau_cmd: NDArray[np.float64]
    tau: NDArray[np.float64]
    gamma_hat: NDArray[np.float64]
    e: NDArray[np.float64]
    metrics: dict[str, Any]
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict, repr=False)

    @property
    def survived(self) -> bool:
        """Whether the run reached its end."""
        return bool(self.metrics["survived"])

    @property
    def summary(self) -> RunSummary | None:
        """The run's ``summary.json`` entry, typed (:class:`ttwr.RunSummary`); None where there
        is none: a run that could not run at all, a log read back without its summary."""
        if "error" in self.metrics or "windows" not in self.metrics:
            return None
        known = {f.name for f in fields(RunSummary)}
        return RunSummary.from_dict({k: v for k, v in self.metrics.items() if k in known})

    @property
    def error(self) -> str | None:
        """Why the run could not run at all (a result of :func:`ttwr.simulate_many` without
        ``raise_on_error``: its arrays are empty), or None."""
        e = self.metrics.get("error")
        return None if e is None else str(e)

    @property
    def failure(self) -> str | None:
        """Why the run stopped early, or None."""
        f = self.metrics.get("failure")
        return None if f is None else str(f)

    @property
    def scenario(self) -> str:
        """The scenario's name."""
        return str(self.metrics["scenario"])

    @property
    def controller(self) -> str:
        """The controller's name."""
        return str(self.metrics["controller"])

    @property
    def estimator(self) -> dict[str, Any] | None:
        """For a run through sensors (a scenario with ``sensors``, docs/estimator.md): the state
        estimator's RMS errors against the truth, its NEES and its counts; None on perfect
        feedback."""
        e = self.metrics.get("estimator")
        return None if e is None else dict(e)

    def window(self, key: str = "0-50") -> dict[str, Any] | None:
        """The metrics of one window (``"0-50"``, ``"25-50"``, ``"40-50"``), or None."""
        w = self.metrics["windows"].get(key)
        return None if w is None else dict(w)

    def to_pandas(self) -> Any:
        """A pandas DataFrame indexed by time, one column per scalar signal."""
        import importlib

        pd: Any = importlib.import_module("pandas")  # optional: the ``test`` extra has it

        cols: dict[str, NDArray[np.float64]] = {}
        for attr, labels in FIELD_GROUPS.items():
            arr = getattr(self, attr)
            for i, label in enumerate(labels):
                cols[label] = arr[:, i]
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t_s"))

    def __len__(self) -> int:
        return int(self.t.shape[0])

"""What the figures need of one run, read from a :class:`ttwr.SimResult` in this one place.

Every attribute and ``metrics`` key the plots use is read here and nowhere else, so that a
change of the result type (e.g. a frozen dataclass with the same field names) touches one file.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ttwr.result import SimResult


@dataclass(frozen=True)
class Run:
    """One run as the figures draw it.

    ``q``, ``q_ref``, ``e``: (n, 4) as (x, y, θ1, θ0) [m, m, rad, rad]; ``tau_nm``: (n, 2)
    applied torques (right, left); ``gamma_hat``: (n, 4); ``rho``: (n,) the adaptive bound ρ̂
    when the source logged it (MCAP logs do, :func:`ttwr.simulate` results do not), else None.
    ``last_xy_m``: where the tractor–trailer's P1 was when the run ended (its initial pose
    when it stopped before the first logged sample), or None when that is unknown.
    """

    controller: str
    scenario: str
    t_s: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    e: np.ndarray
    tau_nm: np.ndarray
    gamma_hat: np.ndarray
    rho: np.ndarray | None
    survived: bool
    t_end_s: float
    failure: str | None
    last_xy_m: tuple[float, float] | None

    @property
    def samples(self) -> int:
        """How many samples the run has (0 when it stopped before the first one)."""
        return int(self.t_s.shape[0])

    @property
    def stop_reason(self) -> str:
        """Why the run stopped, as recorded (a generic sentence when nothing was recorded)."""
        return self.failure or "stopped early; the run recorded no reason"


def view(result: SimResult) -> Run:
    """The :class:`Run` of ``result``: the only place that reads a result's fields."""
    metrics: dict[str, Any] = dict(result.metrics)
    t = np.asarray(result.t, dtype=float)
    q = np.asarray(result.q, dtype=float).reshape(-1, 4)
    rho = result.extra.get("rho") if result.extra else None
    survived = bool(metrics.get("survived", False))
    t_end = metrics.get("t_end")
    if t_end is None:
        t_end = float(t[-1]) if t.size else 0.0
    failure = metrics.get("failure")
    return Run(
        controller=str(metrics.get("controller") or "?"),
        scenario=str(metrics.get("scenario") or "?"),
        t_s=t,
        q=q,
        q_ref=np.asarray(result.q_ref, dtype=float).reshape(-1, 4),
        e=np.asarray(result.e, dtype=float).reshape(-1, 4),
        tau_nm=np.asarray(result.tau, dtype=float).reshape(-1, 2),
        gamma_hat=np.asarray(result.gamma_hat, dtype=float).reshape(-1, 4),
        rho=None if rho is None else np.asarray(rho, dtype=float),
        survived=survived,
        t_end_s=float(t_end),
        failure=None if failure is None else str(failure),
        last_xy_m=_last_xy(q, metrics),
    )


def views(results: Sequence[SimResult]) -> list[Run]:
    """:func:`view` of each result, in order."""
    return [view(r) for r in results]


def _last_xy(q: np.ndarray, metrics: dict[str, Any]) -> tuple[float, float] | None:
    """The last logged (x, y), or else the initial one of the run's scenario: from the log's
    own scenario TOML, or from the built-in scenario of that name."""
    if q.shape[0]:
        return float(q[-1, 0]), float(q[-1, 1])
    from ttwr._ttwr import TtwrError
    from ttwr.scenario import Scenario, builtin_names

    toml = metrics.get("metadata", {}).get("scenario_toml", {}).get("toml")
    try:
        if toml:
            scenario = Scenario.from_toml(str(toml))
        elif metrics.get("scenario") in builtin_names():
            scenario = Scenario.builtin(str(metrics["scenario"]))
        else:
            return None
        x, y = scenario["initial"]["q"][:2]
    except (TtwrError, KeyError, TypeError, ValueError):
        return None
    return float(x), float(y)

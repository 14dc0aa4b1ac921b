"""A flat output through waypoints: ``ttwr.Spline`` (the ``kind = "spline"`` trajectory table).

The curve is built in the Rust core (``crates/ttwr-core/src/spline``, docs/spline.md): nonic
Hermite pieces, C⁴ at every waypoint, timed by the given knot times or by the speed profile.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import KW_ONLY, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ttwr import _ttwr
from ttwr.params import ControllerSettings, VehicleParams


def _floats(row: Iterable[Any], what: str) -> tuple[float, ...]:
    """``row`` as floats, or a ``TtwrError`` naming ``what``."""
    try:
        return tuple(float(v) for v in row)
    except (TypeError, ValueError) as e:
        raise _ttwr.TtwrError(f"Spline: {what} must be numbers: {e}") from e


@dataclass(frozen=True)
class Spline:
    """A C⁴ spline of the trailer point P1 through ``waypoints``.

    Each waypoint is ``(x_m, y_m)``, ``(x_m, y_m, heading_rad)`` or
    ``(x_m, y_m, heading_rad, speed_mps)``. ``times_s``: one time per waypoint (a timed path),
    or ``None`` to time it from the speed profile (cruise at ``max_speed_mps``, accelerate at most
    ``max_accel_mps2``); ``stops``: indices of waypoints where the reference stops;
    ``max_curvature_1pm``: ``None`` for what the controller's hitch-angle limit allows,
    tan(ψmax)/d; ``min_speed_mps``: ``None`` for the controller's minimum reference speed.
    Infeasible requests are a ``TtwrError`` naming the waypoint or segment when the spline is
    built (by :meth:`sample`, a scenario or a run).
    """

    waypoints: Sequence[Sequence[float]]
    _: KW_ONLY
    times_s: Sequence[float] | None = None
    stops: Sequence[int] = ()
    max_speed_mps: float = 0.05
    max_accel_mps2: float = 0.05
    max_curvature_1pm: float | None = None
    min_speed_mps: float | None = None

    def __post_init__(self) -> None:
        rows = tuple(_floats(w, f"waypoints[{i}]") for i, w in enumerate(self.waypoints))
        for i, row in enumerate(rows):
            if not 2 <= len(row) <= 4:
                raise _ttwr.TtwrError(
                    f"Spline: waypoints[{i}] has {len(row)} numbers, expected (x_m, y_m), "
                    "(x_m, y_m, heading_rad) or (x_m, y_m, heading_rad, speed_mps)"
                )
        object.__setattr__(self, "waypoints", rows)
        if self.times_s is not None:
            object.__setattr__(self, "times_s", _floats(self.times_s, "times_s"))
        if any(isinstance(s, bool) or not isinstance(s, (int, np.integer)) for s in self.stops):
            raise _ttwr.TtwrError("Spline: stops must be waypoint indices (whole numbers)")
        object.__setattr__(self, "stops", tuple(int(s) for s in self.stops))

    def spec(self) -> dict[str, Any]:
        """The scenario format's ``[trajectory]`` table (``kind = "spline"``)."""
        table: dict[str, Any] = {
            "kind": "spline",
            "waypoints": [list(w) for w in self.waypoints],
            "max_speed_mps": self.max_speed_mps,
            "max_accel_mps2": self.max_accel_mps2,
        }
        if self.times_s is not None:
            table["times_s"] = list(self.times_s)
        if self.stops:
            table["stops"] = list(self.stops)
        if self.max_curvature_1pm is not None:
            table["max_curvature_1pm"] = self.max_curvature_1pm
        if self.min_speed_mps is not None:
            table["min_speed_mps"] = self.min_speed_mps
        return table

    @classmethod
    def from_spec(cls, table: dict[str, Any]) -> Spline:
        """The spline of a ``[trajectory]`` table of kind ``spline`` (inverse of :meth:`spec`)."""
        fields = {k: v for k, v in table.items() if k != "kind"}
        waypoints = fields.pop("waypoints", ())
        for key in ("times_s", "stops"):
            if fields.get(key) is not None:
                fields[key] = tuple(fields[key])
        return cls(tuple(tuple(w) for w in waypoints), **fields)

    def sample(
        self,
        t_s: float | Sequence[float] | npt.NDArray[np.float64],
        *,
        params: VehicleParams | None = None,
        settings: ControllerSettings | None = None,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(x, y) at the times ``t_s``, each of shape (len(t_s), 5): the value and the first four
        time derivatives [m/sᵏ]. ``params`` (the controller's model, its ``d1_m``) and
        ``settings`` (its ``max_abs_psi_rad``, ``min_ref_speed_mps``) give the unset limits
        (Table I and the defaults if ``None``)."""
        times = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
        x, y, _ = self._sample(times, params, settings)
        return x, y

    def knot_times_s(
        self, *, params: VehicleParams | None = None, settings: ControllerSettings | None = None
    ) -> npt.NDArray[np.float64]:
        """The time of every waypoint [s] (the given ``times_s`` or the speed profile's)."""
        return self._sample(np.zeros(0), params, settings)[2]

    def _sample(
        self,
        times: npt.NDArray[np.float64],
        params: VehicleParams | None,
        settings: ControllerSettings | None,
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        if not all(math.isfinite(t) for t in times):
            raise _ttwr.TtwrError("Spline.sample: every time must be finite")
        cj = json.dumps((settings or ControllerSettings()).controller_dict(params))
        x, y, knots = _ttwr.sample_trajectory(json.dumps(self.spec()), times.tolist(), cj)
        return (
            np.asarray(x, dtype=np.float64).reshape(-1, 5),
            np.asarray(y, dtype=np.float64).reshape(-1, 5),
            np.asarray(knots, dtype=np.float64),
        )

"""A scenario's plant stepped by hand with a sampled controller fed your own measurements
(:class:`Stepper`): the way to close the loop through something else."""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ttwr import _ttwr
from ttwr.api import DEFAULT_CONTROLLER, ControllerLike
from ttwr.control_step import ReferenceState, StepperControl
from ttwr.names import controller_name
from ttwr.params import VehicleParams
from ttwr.scenario import Scenario, ScenarioLike
from ttwr.state_estimator import Estimate

__all__ = ["Stepper"]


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

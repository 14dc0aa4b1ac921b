"""The plant a vision loop closes: a typed protocol (what ``ttwr.Stepper`` offers), and the
factory of the real one."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ttwr.names import Controller, controller_name

from ..errors import ConfigError

if TYPE_CHECKING:
    from ttwr.params import VehicleParams

__all__ = [
    "DEFAULT_CONTROLLER",
    "ControlOutputLike",
    "ReferenceFn",
    "VisionPlant",
    "default_stepper_factory",
    "scenario_reference_fn",
]

#: Controller of :func:`default_stepper_factory` and ``python -m ttwr.vision loop``.
DEFAULT_CONTROLLER = Controller.FLDC

FloatArray = NDArray[np.float64]

ReferenceFn = Callable[[float], FloatArray]
"""``t_s -> (xr, yr, θ1r, θ0r)``."""


class ControlOutputLike(Protocol):
    """What the loop reads of a control step (``ttwr.StepperControl`` has it): the torque
    latched and why the controller refused the state (None when it did not)."""

    @property
    def tau(self) -> FloatArray: ...

    @property
    def failure(self) -> str | None: ...


class VisionPlant(Protocol):
    """The plant of a vision loop (``ttwr.Stepper`` is one): its integration step ``dt_s``, the
    reference it tracks (``reference(t_s)``, for the metrics and for framing the camera), its
    true state, parameters (the field names of ``ttwr.VehicleParams``), the controller it runs
    (``control``, which latches a torque) and ``advance`` (integrates with it)."""

    @property
    def dt_s(self) -> float: ...

    def reference(self, t_s: float) -> FloatArray: ...

    @property
    def t(self) -> float: ...

    @property
    def q(self) -> FloatArray: ...

    @property
    def u(self) -> FloatArray: ...

    @property
    def params(self) -> VehicleParams: ...

    @property
    def failure(self) -> str | None: ...

    def control(
        self, q_meas: Sequence[float] | FloatArray, u_meas: Sequence[float] | FloatArray
    ) -> ControlOutputLike: ...

    def advance(self, duration_s: float) -> None: ...


def scenario_reference_fn(stepper: VisionPlant) -> ReferenceFn:
    """``t -> (xr, yr, θ1r, θ0r)`` of the plant: its ``reference`` (for ``ttwr.Stepper`` the
    scenario's trajectory through the flatness map with the controller's model parameters,
    i.e. exactly the ``q_ref`` that ``Stepper.control`` reports, but at any time: dropped
    frames, after a failure, for framing the camera)."""
    return stepper.reference


def default_stepper_factory(
    scenario: Any = "paper-ideal", controller: Controller | str = DEFAULT_CONTROLLER
) -> Callable[[], VisionPlant]:
    """Factory of ``ttwr.Stepper(scenario, controller=controller)`` (needs the bindings).

    ``scenario`` is a built-in name, a TOML path or a ``ttwr.Scenario``.
    """

    def make() -> VisionPlant:
        import ttwr

        if not hasattr(ttwr, "Stepper"):
            raise ConfigError("ttwr.Stepper is not available (compiled bindings not built)")
        return ttwr.Stepper(scenario, controller=controller_name(controller))

    return make

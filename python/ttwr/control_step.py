"""What one control step gives back, as frozen dataclasses with the field names of the Rust
core: the flatness reference, every intermediate quantity of :func:`ttwr.evaluate`, and the
output of :meth:`ttwr.Stepper.control`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["ControlEvaluation", "ReferenceState", "StepperControl"]

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")


def _build(cls: type[_T], values: Mapping[str, Any]) -> _T:
    """``cls`` from the native module's mapping, which must have exactly its fields (a
    mismatch is a bug of the bindings, named here rather than as a bare KeyError)."""
    names = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    if set(values) != names:
        from ttwr._ttwr import TtwrError

        got, want = sorted(values), sorted(names)
        raise TtwrError(f"{cls.__name__}: the native module gave keys {got}, expected {want}")
    return cls(**values)


@dataclass(frozen=True)
class ReferenceState:
    """The reference of the flatness map (7)–(10) at one instant (ERRATA 2, 3): pose
    ``xr, yr`` [m], ``th1r, th0r`` [rad], velocities ``u1r`` [m/s], ``omega1r``, ``u2r`` [rad/s]
    and their time derivatives ``du1r``, ``domega1r``, ``du2r``."""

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

    @classmethod
    def from_native(cls, values: Mapping[str, Any]) -> ReferenceState:
        """From the mapping of ``_ttwr.reference``."""
        return _build(cls, {k: float(v) for k, v in values.items()})

    @property
    def q(self) -> FloatArray:
        """The reference configuration (xr, yr, θ1r, θ0r)."""
        return np.array([self.xr, self.yr, self.th1r, self.th0r])


@dataclass(frozen=True)
class ControlEvaluation:
    """Every intermediate quantity of one control step (see :func:`ttwr.evaluate`): the
    reference ``ref``; the reduced dynamics ``s``, ``s_dot``, ``s_dot_norm``, ``m1bar``,
    ``m2bar``, ``cbar``, ``bbar`` and their torque form ``m1dag``, ``m2dag``, ``cdag``; the
    kinematic law's ``e``, ``z``, ``w``, ``u_c``, ``du_c`` (along q̇ = S(q)·u) and ``V1``; the
    velocity error ``eps``; the torques ``tau_fldc``, ``tau_rafldc`` (sgn), ``tau_rafldc_sat``;
    the adaptation ``gamma_dot`` and bound ``rho``."""

    ref: ReferenceState
    s: FloatArray
    s_dot: FloatArray
    s_dot_norm: float
    m1bar: FloatArray
    m2bar: FloatArray
    cbar: FloatArray
    bbar: FloatArray
    m1dag: FloatArray
    m2dag: FloatArray
    cdag: FloatArray
    e: FloatArray
    z: FloatArray
    w: FloatArray
    u_c: FloatArray
    du_c: FloatArray
    eps: FloatArray
    tau_fldc: FloatArray
    tau_rafldc: FloatArray
    tau_rafldc_sat: FloatArray
    gamma_dot: FloatArray
    rho: float
    V1: float

    @classmethod
    def from_native(cls, values: Mapping[str, Any]) -> ControlEvaluation:
        """From the mapping of ``_ttwr.evaluate``."""
        d = dict(values)
        d["ref"] = ReferenceState.from_native(d["ref"]) if "ref" in d else None
        for k in ("s_dot_norm", "rho", "V1"):
            if k in d:
                d[k] = float(d[k])
        return _build(cls, d)


@dataclass(frozen=True)
class StepperControl:
    """The output of :meth:`ttwr.Stepper.control`. ``tau`` is the torque applied (after
    saturation) and ``failure`` is always there: None, or why the controller refused the state
    (then every other field is None and the stepper has stopped). Otherwise ``tau_cmd`` is the
    commanded torque, ``u_c`` the kinematic law's velocity, ``eps`` the velocity error, ``e``
    the tracking error, ``q_ref`` the reference configuration, ``rho`` the adaptive bound and
    ``gamma_hat`` the estimates this update used."""

    tau: FloatArray
    tau_cmd: FloatArray | None
    u_c: FloatArray | None
    eps: FloatArray | None
    e: FloatArray | None
    q_ref: FloatArray | None
    rho: float | None
    gamma_hat: FloatArray | None
    failure: str | None

    @classmethod
    def from_native(cls, values: Mapping[str, Any]) -> StepperControl:
        """From the mapping of ``_ttwr.Stepper.control``."""
        d = dict(values)
        if d.get("rho") is not None:
            d["rho"] = float(d["rho"])
        if d.get("failure") is not None:
            d["failure"] = str(d["failure"])
        return _build(cls, d)

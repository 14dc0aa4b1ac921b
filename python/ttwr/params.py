"""Vehicle parameters (Table I) and controller settings (Table II and the rest), as plain
frozen dataclasses whose defaults come from the Rust core (``_ttwr.defaults()``).

Configuration only: they carry no state. A field that is not a finite number is refused at
construction (a NaN would otherwise travel until a run fails far from its cause); whether a
value is physical is judged once, in Rust, when it is used: an invalid value raises
:class:`ttwr.TtwrError` naming the field. The field names are the
Rust core's (``VehicleParams``, ``ControllerSpec``) everywhere in ttwr.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from ttwr import _defaults

_PARAMS = _defaults.vehicle_params()
_CONTROLLER = _defaults.controller_settings()


def _pair(name: str) -> tuple[float, float]:
    a, b = (float(v) for v in _CONTROLLER[name])
    return (a, b)


def _triple(name: str) -> tuple[float, float, float]:
    a, b, c = (float(v) for v in _CONTROLLER[name])
    return (a, b, c)


def _quad(name: str) -> tuple[float, float, float, float]:
    a, b, c, d = (float(v) for v in _CONTROLLER[name])
    return (a, b, c, d)


@dataclass(frozen=True, kw_only=True)
class VehicleParams:
    """Physical parameters of a TTWR, SI units (Table I defaults; ``d0_m``: off-axle hitch)."""

    m0_kg: float = _PARAMS["m0_kg"]
    """Tractor mass [kg]."""
    m1_kg: float = _PARAMS["m1_kg"]
    """Trailer mass [kg]."""
    i0_kgm2: float = _PARAMS["i0_kgm2"]
    """Tractor yaw inertia [kg·m²]."""
    i1_kgm2: float = _PARAMS["i1_kgm2"]
    """Trailer yaw inertia [kg·m²]."""
    d1_m: float = _PARAMS["d1_m"]
    """Trailer length, hitch to trailer axle [m]."""
    d0_m: float = _PARAMS["d0_m"]
    """Off-axle hitch offset behind the tractor axle [m] (0: on-axle)."""
    r_m: float = _PARAMS["r_m"]
    """Wheel radius [m]."""
    b_m: float = _PARAMS["b_m"]
    """Half track width [m]."""
    a0_m: float = _PARAMS["a0_m"]
    """Tractor centre of mass ahead of its axle [m]."""
    a1_m: float = _PARAMS["a1_m"]
    """Trailer centre of mass ahead of its axle [m]."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not ok or not math.isfinite(value):
                from ttwr._ttwr import TtwrError

                raise TtwrError(
                    f"invalid vehicle parameter `{f.name}`: must be a finite number, not {value!r}"
                )

    def to_dict(self) -> dict[str, float]:
        """The fields as a dict (the scenario format's ``[plant]`` table)."""
        return {k: float(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, table: Mapping[str, Any]) -> VehicleParams:
        """From a ``[plant]`` table; an unknown key is a ``TtwrError`` naming it."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            from ttwr._ttwr import TtwrError

            raise TtwrError(f"unknown vehicle parameter(s) {unknown}: expected {sorted(known)}")
        return cls(**{k: float(v) for k, v in table.items()})


@dataclass(frozen=True, kw_only=True)
class ControllerSettings:
    """Everything the scenario format's ``[controller]`` table holds besides the nominal model:
    the gains of Table II, the initial estimates, the sample period and the kinematic law's
    domain limits (defaults from the Rust core).

    ``k_kinematic`` = (k1, k2, k3) of (18); ``k_dynamic`` the diagonal of K in (52); ``beta`` the
    adaptation gains of (58); ``phi`` the boundary-layer width of ``rafldc-sat``; ``gamma_hat0``
    γ̂(0); ``sample_period_s`` the period of the ``sampled`` mode; ``max_abs_e_theta1_rad``,
    ``max_abs_psi_rad``, ``min_ref_speed_mps`` where the kinematic law refuses the state.
    ``extra`` holds further ``[controller]`` keys verbatim (e.g. ``robust``).
    """

    k_kinematic: tuple[float, float, float] = _triple("k_kinematic")
    k_dynamic: tuple[float, float] = _pair("k_dynamic")
    beta: tuple[float, float, float, float] = _quad("beta")
    phi: float = float(_CONTROLLER["phi"])
    gamma_hat0: tuple[float, float, float, float] = _quad("gamma_hat0")
    sample_period_s: float = float(_CONTROLLER["sample_period_s"])
    max_abs_e_theta1_rad: float = float(_CONTROLLER["max_abs_e_theta1_rad"])
    max_abs_psi_rad: float = float(_CONTROLLER["max_abs_psi_rad"])
    min_ref_speed_mps: float = float(_CONTROLLER["min_ref_speed_mps"])
    extra: dict[str, Any] = field(default_factory=dict, repr=False)

    def controller_dict(self, params: VehicleParams | None = None) -> dict[str, Any]:
        """The scenario format's ``[controller]`` table for these settings and nominal
        ``params``."""
        d: dict[str, Any] = {k: v for k, v in asdict(self).items() if k != "extra"}
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = [float(x) for x in v]
        d["params"] = (params or VehicleParams()).to_dict()
        d.update(self.extra)
        return d

"""Vehicle parameters (Table I) and controller gains (Table II), as plain dataclasses.

Configuration only: they carry no state. Validation happens once, in Rust, when they are used;
an invalid value raises :class:`ttwr.TtwrError` naming the field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass(frozen=True, kw_only=True)
class VehicleParams:
    """Physical parameters of a TTWR, SI units (Table I defaults; ``d0_m``: off-axle hitch)."""

    m0_kg: float = 0.9
    m1_kg: float = 0.33
    i0_kgm2: float = 0.0035
    i1_kgm2: float = 0.00078
    d1_m: float = 0.17
    d0_m: float = 0.0
    r_m: float = 0.026
    b_m: float = 0.119 / 2.0
    a0_m: float = 0.029
    a1_m: float = 0.0

    def to_dict(self) -> dict[str, float]:
        """The fields as a dict (the scenario format's ``[plant]`` table)."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True, kw_only=True)
class Gains:
    """Controller gains and settings (Table II defaults).

    ``k_kinematic`` = (k1, k2, k3) of (18); ``k_dynamic`` the diagonal of K in (52); ``beta`` the
    adaptation gains of (58); ``phi`` the boundary-layer width of ``rafldc-sat``.
    """

    k_kinematic: tuple[float, float, float] = (10.0, 35.0, 15.0)
    k_dynamic: tuple[float, float] = (20.0, 20.0)
    beta: tuple[float, float, float, float] = (100.0, 1000.0, 1000.0, 90.0)
    phi: float = 0.05
    gamma_hat0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    sample_period_s: float = 0.033
    max_abs_e_theta1_rad: float = 1.5
    max_abs_psi_rad: float = 1.5
    min_ref_speed_mps: float = 1e-3
    extra: dict[str, Any] = field(default_factory=dict, repr=False)

    def controller_dict(self, params: VehicleParams | None = None) -> dict[str, Any]:
        """The scenario format's ``[controller]`` table for these gains and nominal ``params``."""
        d: dict[str, Any] = {k: v for k, v in asdict(self).items() if k != "extra"}
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = [float(x) for x in v]
        d["params"] = (params or VehicleParams()).to_dict()
        d.update(self.extra)
        return d

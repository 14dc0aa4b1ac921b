"""One control step evaluated at a given state (:func:`evaluate`), and the flatness map's
reference at a time (:func:`reference`)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence

import numpy as np

from ttwr import _ttwr
from ttwr.control_step import ControlEvaluation, ReferenceState
from ttwr.params import ControllerSettings, VehicleParams
from ttwr.trajectories import FlatFunction, PaperPath, Trajectory

__all__ = ["evaluate", "reference"]


def evaluate(
    t: float,
    q: Sequence[float],
    u: Sequence[float],
    gamma_hat: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    *,
    params: VehicleParams | None = None,
    gains: ControllerSettings | None = None,
    trajectory: Trajectory | FlatFunction | None = None,
    phi: float | None = None,
) -> ControlEvaluation:
    """Every intermediate quantity of one control step at time ``t`` for state ``q``, ``u``, as
    a frozen :class:`ControlEvaluation`: ``ref`` (a :class:`ReferenceState`), ``s``, ``s_dot``,
    ``s_dot_norm``, ``m1bar``, ``m2bar``, ``cbar``, ``bbar``, ``m1dag``, ``m2dag``, ``cdag``,
    ``e``, ``z``, ``w``, ``u_c``, ``du_c`` (along q̇ = S(q)·u), ``eps``, ``tau_fldc``,
    ``tau_rafldc`` (sgn), ``tau_rafldc_sat``, ``gamma_dot``, ``rho``, ``V1``. Defaults: nominal
    parameters (d0 = 0), the paper's path, the Rust core's controller settings (Table II);
    ``phi`` overrides ``gains.phi``. A state the controller refuses raises :class:`TtwrError`.
    """
    g = gains or ControllerSettings()
    if phi is not None:
        g = dataclasses.replace(g, phi=phi)
    controller = json.dumps(g.controller_dict(params))
    traj = PaperPath() if trajectory is None else trajectory
    qv, uv, gv = (np.asarray(v, dtype=float).tolist() for v in (q, u, gamma_hat))
    if isinstance(traj, FlatFunction):
        out = _ttwr.evaluate(t, qv, uv, gv, controller, flat=traj)
    else:
        out = _ttwr.evaluate(t, qv, uv, gv, controller, trajectory_json=json.dumps(traj.spec()))
    return ControlEvaluation.from_native(out)


def reference(
    t: float,
    *,
    trajectory: Trajectory | FlatFunction | None = None,
    params: VehicleParams | None = None,
) -> ReferenceState:
    """The reference of the flatness map (7)–(10) at time ``t``, a frozen
    :class:`ReferenceState`: ``xr, yr, th1r, th0r, u1r, omega1r, u2r, du1r, domega1r, du2r``
    (ERRATA 2, 3). ``params.d1_m`` is the trailer length it is feasible for.
    """
    d = (params or VehicleParams()).d1_m
    traj = PaperPath() if trajectory is None else trajectory
    if isinstance(traj, FlatFunction):
        return ReferenceState.from_native(_ttwr.reference(t, d, flat=traj))
    return ReferenceState.from_native(
        _ttwr.reference(t, d, trajectory_json=json.dumps(traj.spec()))
    )

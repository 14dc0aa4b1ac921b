"""The CasADi code-generation peer: one RK4 step of ttwr's continuous closed loop as C.

From a ttwr scenario (the JSON of `ttwr-peer-bench scenario NAME`) and a controller name, builds
the closed loop's RK4 step over (q, nu, gamma_hat) as CasADi SX, generates it to C with
`casadi.CodeGenerator`, writes the run's constants to `peer_config.h` and compiles both with the
C loop `peer_main.c`. ttwr's semantics that decide the final state are reproduced: the
controller evaluated at every stage, gamma_hat integrated with the plant, a switch (disturbance
onset, parameter jump) in force from the first step starting at or after its time (both decided
in the C loop, per step, as ttwr's plant context), per-wheel saturation, the plant in nu-form.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import casadi as ca
from casadi_laws import ControllerSpec, PaperPath, controller, reference_at
from casadi_model import (
    PARAM_FIELDS,
    Expr,
    Model,
    Params,
    Trig,
    clamp,
    plant_rates_nu,
    reduced_dagger,
    wrap_angle,
)

HERE = Path(__file__).resolve().parent
STATE_SIZE = 10  # q (4), nu (2), gamma_hat (4)
# ttwr's plant context compares switch times with this tolerance (crates/ttwr-sim/src/plant.rs).
SWITCH_TOLERANCE_S = 1e-9
DEFAULT_CFLAGS = ("-O3", "-march=native", "-ffp-contract=off")
# ttwr's `DivergenceLimits::default()` (crates/ttwr-core/src/plant.rs): |v0|, |omega0|, |x|, |y|.
DIVERGENCE_LIMITS = (20.0, 500.0, 100.0)


class PeerError(Exception):
    """A scenario the peer cannot express, or a failed generation or compilation."""


@dataclass(frozen=True)
class Disturbance:
    """`DisturbanceSpec`: amplitude*(sin(a t), sin(b t)) from onset_s, torque or acceleration."""

    amplitude: float
    rates_radps: tuple[float, float]
    onset_s: float
    acceleration_level: bool


@dataclass(frozen=True)
class Workload:
    """Everything the generated step and its C loop need of one scenario and controller."""

    name: str
    dt_s: float
    steps: int
    x0: tuple[float, ...]
    controller: ControllerSpec
    # (start time, parameter values in PARAM_FIELDS order); the first phase starts at -inf.
    phases: tuple[tuple[float, tuple[float, ...]], ...]
    tau_max_nm: float | None
    disturbance: Disturbance | None
    # The kinematic law's domain (max |e_theta1|, max |psi|) [rad].
    domain_limits: tuple[float, float]


def _field(obj: dict[str, Any], key: str, where: str) -> Any:
    if key not in obj:
        raise PeerError(f"scenario: missing field {where}.{key}")
    return obj[key]


def _floats(obj: dict[str, Any], key: str, where: str, n: int) -> list[float]:
    values = _field(obj, key, where)
    if not (isinstance(values, list) and len(values) == n):
        raise PeerError(f"scenario: {where}.{key}: expected {n} numbers, got {values!r}")
    return [float(v) for v in values]


def _params(obj: dict[str, Any], where: str) -> tuple[float, ...]:
    return tuple(float(_field(obj, f, where)) for f in PARAM_FIELDS)


def workload_from_scenario(scenario: dict[str, Any], controller_name: str) -> Workload:
    """The workload of `scenario` (ttwr's serialized Scenario) run with `controller_name`."""
    name = str(_field(scenario, "name", "scenario"))
    trajectory = _field(scenario, "trajectory", name)
    if trajectory.get("kind") != "paper":
        raise PeerError(
            f"scenario {name}: trajectory.kind: expected 'paper', got {trajectory.get('kind')!r}"
        )
    initial = _field(scenario, "initial", name)
    if any(v != 0.0 for v in _floats(initial, "u", "initial", 2)):
        raise PeerError(f"scenario {name}: initial.u: expected [0, 0] (nu(0) = 0)")
    ctrl = _field(scenario, "controller", name)
    ctrl_params = _params(_field(ctrl, "params", "controller"), "controller.params")
    if ctrl_params[PARAM_FIELDS.index("d0_m")] != 0.0:
        raise PeerError(
            f"scenario {name}: controller.params.d0_m: expected 0 (the controllers are on-axle)"
        )
    if controller_name not in ("fldc", "rafldc-sat"):
        raise PeerError(f"controller: expected 'fldc' or 'rafldc-sat', got {controller_name!r}")
    b = _floats(ctrl, "beta", "controller", 4)
    k = _floats(ctrl, "k_kinematic", "controller", 3)
    kd = _floats(ctrl, "k_dynamic", "controller", 2)
    spec = ControllerSpec(
        model=Model.new(Params.from_values(ctrl_params)),
        kinematic_gains=(k[0], k[1], k[2]),
        k_dynamic=(kd[0], kd[1]),
        path=PaperPath(
            r=float(_field(trajectory, "r", "trajectory")),
            period_s=float(_field(trajectory, "period_s", "trajectory")),
            scale_m=float(_field(trajectory, "scale_m", "trajectory")),
        ),
        beta=(b[0], b[1], b[2], b[3]) if controller_name == "rafldc-sat" else None,
        phi=float(_field(ctrl, "phi", "controller")),
    )
    plant = _params(_field(scenario, "plant", name), "plant")
    phases: list[tuple[float, tuple[float, ...]]] = [(-math.inf, plant)]
    jumps = sorted(scenario.get("parameter_jumps") or [], key=lambda j: float(j["t_s"]))
    factor_of = {
        "m0_kg": "m0_factor",
        "m1_kg": "m1_factor",
        "i0_kgm2": "i0_factor",
        "i1_kgm2": "i1_factor",
    }
    for j in jumps:
        prev = dict(zip(PARAM_FIELDS, phases[-1][1], strict=True))
        for field, factor in factor_of.items():
            prev[field] = prev[field] * float(_field(j, factor, "parameter_jumps[]"))
        phases.append((float(j["t_s"]), tuple(prev[f] for f in PARAM_FIELDS)))
    dist = scenario.get("disturbance")
    disturbance = None
    if dist is not None:
        level = _field(dist, "level", "disturbance")
        if level not in ("torque", "acceleration"):
            raise PeerError(
                f"scenario {name}: disturbance.level: expected torque or acceleration, "
                f"got {level!r}"
            )
        rates = _floats(dist, "rates_radps", "disturbance", 2)
        disturbance = Disturbance(
            amplitude=float(_field(dist, "amplitude", "disturbance")),
            rates_radps=(rates[0], rates[1]),
            onset_s=float(_field(dist, "onset_s", "disturbance")),
            acceleration_level=level == "acceleration",
        )
    dt_s = float(_field(scenario, "dt_s", name))
    tau_max = scenario.get("tau_max_nm")
    gamma0 = _floats(ctrl, "gamma_hat0", "controller", 4)
    return Workload(
        name=f"{name}-{controller_name}",
        dt_s=dt_s,
        steps=round(float(_field(scenario, "duration_s", name)) / dt_s),
        x0=tuple(_floats(initial, "q", "initial", 4) + [0.0, 0.0] + gamma0),
        controller=spec,
        phases=tuple(phases),
        tau_max_nm=None if tau_max is None else float(tau_max),
        disturbance=disturbance,
        domain_limits=(
            float(_field(ctrl, "max_abs_e_theta1_rad", "controller")),
            float(_field(ctrl, "max_abs_psi_rad", "controller")),
        ),
    )


def _stage_rate(
    w: Workload, spec: ControllerSpec, plant: Model, disturbance_on: bool, t: Expr, x: Expr
) -> tuple[Expr, Expr]:
    """The continuous loop's stage (closed_loop/continuous.rs `stage`): d(q, nu, gamma_hat)/dt,
    and how far the stage lies outside the kinematic law's domain (positive: outside)."""
    q, nu, gamma_hat = x[0:4], x[4:6], x[6:10]
    trig = Trig.new(q)
    # u = J(psi) nu with the plant's own hitch offset (the measurement).
    u = ca.vertcat(trig.cp * nu[0] + plant.p.d0_m * trig.sp * nu[1], nu[1])
    r = reference_at(spec.path, spec.model.p.d1_m, t)
    tau, gamma_dot = controller(spec, r, q, trig, u, gamma_hat)
    if w.tau_max_nm is not None:
        tau = clamp(tau, -w.tau_max_nm, w.tau_max_nm)
    if disturbance_on and w.disturbance is not None:
        d = w.disturbance
        raw = ca.vertcat(ca.sin(d.rates_radps[0] * t), ca.sin(d.rates_radps[1] * t)) * d.amplitude
        torque = (
            ca.mtimes(reduced_dagger(plant, trig, u).m1dag, raw) if d.acceleration_level else raw
        )
        tau = tau - torque
    nu_dot, q_dot = plant_rates_nu(plant, trig, nu, tau)
    max_e, max_psi = w.domain_limits
    outside = ca.fmax(
        ca.fabs(wrap_angle(q[2] - r.th1r)) - max_e, ca.fabs(wrap_angle(q[3] - q[2])) - max_psi
    )
    return ca.vertcat(q_dot, nu_dot, gamma_dot), outside


def _symbolic_model(name: str) -> tuple[Expr, Model]:
    sym = ca.SX.sym(name, len(PARAM_FIELDS))
    return sym, Model.new(Params.from_values([sym[i] for i in range(len(PARAM_FIELDS))]))


def plant_params_input(w: Workload, params_as_inputs: bool) -> bool:
    """Whether the step takes the plant's parameters as an input (else they are constants)."""
    return params_as_inputs or len(w.phases) > 1


def step_function(
    w: Workload, disturbance_on: bool, params_as_inputs: bool, domain_checks: bool
) -> Any:
    """`peer_step_on`/`_off`: (x, t0, t1[, plant params[, controller params]]) -> x after one
    RK4 step (integrate.rs)[, and the step's largest excursion outside the kinematic law's
    domain or the divergence limits: positive where ttwr would stop]. By default every
    parameter the run never changes is a constant that CasADi folds; `params_as_inputs` makes
    both models inputs, as generated code reused across vehicles would have them."""
    x = ca.SX.sym("x", STATE_SIZE)
    t0 = ca.SX.sym("t0")
    t1 = ca.SX.sym("t1")
    inputs = [x, t0, t1]
    spec = w.controller
    if plant_params_input(w, params_as_inputs):
        pp, plant = _symbolic_model("plant_params")
        inputs.append(pp)
    else:
        plant = Model.new(Params.from_values(w.phases[0][1]))
    if params_as_inputs:
        cp, model = _symbolic_model("controller_params")
        inputs.append(cp)
        spec = replace(spec, model=model)
    h = w.dt_s
    mid = t0 + 0.5 * h
    half = 0.5 * h

    outside: list[Expr] = []

    def f(t: Expr, xs: Expr) -> Expr:
        rate, out = _stage_rate(w, spec, plant, disturbance_on, t, xs)
        outside.append(out)
        return rate

    k1 = f(t0, x)
    k2 = f(mid, x + k1 * half)
    k3 = f(mid, x + k2 * half)
    k4 = f(t1, x + k3 * h)
    x_next = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    name = "peer_step_on" if disturbance_on else "peer_step_off"
    if not domain_checks:
        return ca.Function(name, inputs, [x_next])
    max_v0, max_omega0, max_pos = DIVERGENCE_LIMITS
    diverged = ca.fmax(
        ca.fmax(ca.fabs(x_next[4]) - max_v0, ca.fabs(x_next[5]) - max_omega0),
        ca.fmax(ca.fabs(x_next[0]), ca.fabs(x_next[1])) - max_pos,
    )
    worst = ca.fmax(
        ca.fmax(ca.fmax(outside[0], outside[1]), ca.fmax(outside[2], outside[3])), diverged
    )
    return ca.Function(name, inputs, [x_next, worst])


def _c_array(values: list[float] | tuple[float, ...]) -> str:
    return "{" + ", ".join("-HUGE_VAL" if v == -math.inf else repr(float(v)) for v in values) + "}"


def config_header(
    w: Workload, functions: list[Any], params_as_inputs: bool, domain_checks: bool
) -> str:
    """peer_config.h: the run's grid, initial state, phases, onset and work-array sizes."""
    sz = {k: max(getattr(f, k)() for f in functions) for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    d = w.disturbance
    phase_starts = [p[0] for p in w.phases]
    phase_params = ",\n    ".join(_c_array(p[1]) for p in w.phases)
    controller_params = [float(getattr(w.controller.model.p, f)) for f in PARAM_FIELDS]
    return f"""/* Generated by peer_codegen.py for {w.name}: do not edit. */
#include <math.h>
#define PEER_NAME "{w.name}"
#define PEER_STEPS {w.steps}
#define PEER_DT_S {w.dt_s!r}
#define PEER_STATE_SIZE {STATE_SIZE}
#define PEER_SWITCH_TOLERANCE_S {SWITCH_TOLERANCE_S!r}
#define PEER_CONTROLLER_PARAMS_INPUT {1 if params_as_inputs else 0}
#define PEER_DOMAIN_CHECKS {1 if domain_checks else 0}
#define PEER_N_PHASES {len(w.phases)}
#define PEER_HAS_DISTURBANCE {0 if d is None else 1}
#define PEER_DISTURBANCE_ONSET_S {0.0 if d is None else d.onset_s!r}
#define PEER_SZ_ARG {sz["sz_arg"]}
#define PEER_SZ_RES {sz["sz_res"]}
#define PEER_SZ_IW {sz["sz_iw"]}
#define PEER_SZ_W {sz["sz_w"]}
static const double PEER_X0[PEER_STATE_SIZE] = {_c_array(w.x0)};
static const double PEER_PHASE_START_S[PEER_N_PHASES] = {_c_array(phase_starts)};
static const double PEER_PHASE_PARAMS[PEER_N_PHASES][{len(PARAM_FIELDS)}] = {{
    {phase_params}}};
static const double PEER_CONTROLLER_PARAMS[{len(PARAM_FIELDS)}] = {_c_array(controller_params)};
"""


def build_peer(
    w: Workload,
    build_dir: Path,
    cc: str,
    cflags: tuple[str, ...],
    params_as_inputs: bool = False,
    domain_checks: bool = False,
) -> Path:
    """Generates and compiles the peer of `w` under `build_dir`; returns the executable."""
    suffix = ("-params-as-inputs" if params_as_inputs else "") + (
        "-domain-checks" if domain_checks else ""
    )
    out = build_dir / (w.name + suffix)
    out.mkdir(parents=True, exist_ok=True)
    functions = [step_function(w, False, params_as_inputs, domain_checks)]
    if w.disturbance is not None:
        functions.append(step_function(w, True, params_as_inputs, domain_checks))
    cg = ca.CodeGenerator("peer_step.c", {"with_header": True})
    for f in functions:
        cg.add(f)
    cg.generate(str(out) + "/")
    (out / "peer_config.h").write_text(config_header(w, functions, params_as_inputs, domain_checks))
    exe = out / "peer"
    cmd = [
        cc,
        *cflags,
        "-I",
        str(out),
        "-o",
        str(exe),
        str(HERE / "peer_main.c"),
        str(out / "peer_step.c"),
        "-lm",
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise PeerError(f"{' '.join(cmd)} failed:\n{result.stderr.strip()}")
    return exe

"""ttwr's reference, kinematic law and dynamic controllers as CasADi SX expressions.

Transcriptions of ttwr-core's flat.rs (the paper path), reference.rs (the flatness map (7)-(10)),
kinematic_law.rs (Sec. III.B with the exact u_c derivative) and dynamic_control.rs (FLDC (52),
RAFLDC (57)-(58)), for the peer benchmark (benches/peers/README.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
from casadi_model import Expr, Model, Trig, clamp, reduced_dagger, wrap_angle


@dataclass(frozen=True)
class PaperPath:
    """`PaperPath`: the paper's flat output (11), a wobbling orbit."""

    r: float
    period_s: float
    scale_m: float


def _harmonic(omega: float, angle: Expr) -> tuple[list[Expr], list[Expr]]:
    """`flat::harmonic`: (cos, sin) of omega*t and their first four derivatives."""
    s, c = ca.sin(angle), ca.cos(angle)
    w2 = omega * omega
    w3 = w2 * omega
    w4 = w2 * w2
    return [c, -omega * s, -w2 * c, w3 * s, w4 * c], [s, omega * c, -w2 * s, -w3 * c, w4 * s]


def _product(f: Sequence[Expr], g: Sequence[Expr]) -> list[Expr]:
    """`flat::product`: the derivatives of f*g up to the fourth (Leibniz)."""
    return [
        f[0] * g[0],
        f[1] * g[0] + f[0] * g[1],
        f[2] * g[0] + 2.0 * f[1] * g[1] + f[0] * g[2],
        f[3] * g[0] + 3.0 * (f[2] * g[1] + f[1] * g[2]) + f[0] * g[3],
        f[4] * g[0] + 4.0 * (f[3] * g[1] + f[1] * g[3]) + 6.0 * f[2] * g[2] + f[0] * g[4],
    ]


def paper_path_sample(path: PaperPath, t: Expr) -> tuple[list[Expr], list[Expr]]:
    """`PaperPath::sample`: (x, y) of P1 and their derivatives up to the fourth at t."""
    wobble_rate = 36.0 / path.period_s
    orbit_rate = 6.0 / path.period_s
    cw, _ = _harmonic(wobble_rate, wobble_rate * t)
    radius = [path.scale_m * (path.r + cw[0])] + [path.scale_m * v for v in cw[1:]]
    co, so = _harmonic(orbit_rate, orbit_rate * t)
    return _product(radius, co), _product(radius, so)


@dataclass(frozen=True)
class Reference:
    """`Reference`: the reference configuration, inputs and derivatives at one time."""

    xr: Expr
    yr: Expr
    th1r: Expr
    sin_th1r: Expr
    cos_th1r: Expr
    th0r: Expr
    u1r: Expr
    omega1r: Expr
    du1r: Expr
    domega1r: Expr
    tan_psi_r: Expr
    dtan_psi_r: Expr
    ddtan_psi_r: Expr


def reference_at(path: PaperPath, d_m: Expr, t: Expr) -> Reference:
    """`Reference::at` (forward direction): the flatness map with closed-form derivatives."""
    (x0, x1, x2, x3, x4), (y0, y1, y2, y3, y4) = paper_path_sample(path, t)
    v = ca.sqrt(x1 * x1 + y1 * y1)
    p = x1 * x2 + y1 * y2
    p_dot = x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3
    c = x1 * y2 - y1 * x2
    c_dot = x1 * y3 - y1 * x3
    c_ddot = x2 * y3 - y2 * x3 + x1 * y4 - y1 * x4
    v2 = v * v
    v_dot = p / v
    v_ddot = (p_dot - v_dot * v_dot) / v
    w = c / v2
    w_dot = (c_dot - 2.0 * w * v * v_dot) / v2
    w_ddot = (c_ddot - 4.0 * w_dot * v * v_dot - 2.0 * w * (v_dot * v_dot + v * v_ddot)) / v2
    u1, u1_dot, u1_ddot = v, v_dot, v_ddot
    th1r = ca.atan2(y1, x1)
    d = d_m
    tan_psi_r = d * w / u1
    n = w_dot * u1 - w * u1_dot
    n_dot = w_ddot * u1 - w * u1_ddot
    u1_sq = u1 * u1
    return Reference(
        xr=x0,
        yr=y0,
        th1r=th1r,
        sin_th1r=y1 / v,
        cos_th1r=x1 / v,
        th0r=wrap_angle(th1r + ca.atan(tan_psi_r)),
        u1r=u1,
        omega1r=w,
        du1r=u1_dot,
        domega1r=w_dot,
        tan_psi_r=tan_psi_r,
        dtan_psi_r=d * n / u1_sq,
        ddtan_psi_r=d * (n_dot / u1_sq - 2.0 * n * u1_dot / (u1_sq * u1)),
    )


@dataclass(frozen=True)
class KinematicCommand:
    """What the dynamic controllers use of `KinematicOutput`: u_c and its time derivative."""

    u_c: Expr
    du_c: Expr


def kinematic_law(
    gains: Sequence[float], d_m: Expr, r: Reference, q: Expr, t: Trig, u: Expr
) -> KinematicCommand:
    """`KinematicLaw::evaluate_trig` (its domain checks aside: the benchmark's runs stay inside)."""
    k1, k2, k3 = gains
    d = d_m
    dx, dy = q[0] - r.xr, q[1] - r.yr
    ex = r.cos_th1r * dx + r.sin_th1r * dy
    ey = -r.sin_th1r * dx + r.cos_th1r * dy
    s = t.s1 * r.cos_th1r - t.c1 * r.sin_th1r
    c = t.c1 * r.cos_th1r + t.s1 * r.sin_th1r
    tp = t.sp / t.cp
    tr, tr_dot, tr_ddot = r.tan_psi_r, r.dtan_psi_r, r.ddtan_psi_r
    u1r, omega1r = r.u1r, r.omega1r
    inv_c = 1.0 / c
    inv_c2 = inv_c * inv_c
    inv_c3 = inv_c2 * inv_c
    inv_c4 = inv_c2 * inv_c2
    inv_d = 1.0 / d
    z3 = s * inv_c
    n4 = tp - c * tr
    z4 = n4 * inv_c3 * inv_d + ey
    u1, u2 = u[0], u[1]
    th1_dot = u1 * tp * inv_d
    psi_dot = u2 - th1_dot
    ex_dot = omega1r * ey + u1 * c - u1r
    ey_dot = -omega1r * ex + u1 * s
    e_dot = th1_dot - omega1r
    c_dot = -s * e_dot
    s_dot = c * e_dot
    tp_dot = (1.0 + tp * tp) * psi_dot
    z3_dot = e_dot * inv_c2
    n4_dot = tp_dot - c_dot * tr - c * tr_dot
    z4_dot = (n4_dot * inv_c3 - 3.0 * n4 * c_dot * inv_c4) * inv_d + ey_dot
    q3 = 1.0 + z3 * z3
    q3_dot = 2.0 * z3 * z3_dot
    k1_term = ex + z3 * (z4 + q3 * tr * inv_d)
    k1_term_dot = (
        ex_dot
        + z3_dot * (z4 + q3 * tr * inv_d)
        + z3 * (z4_dot + (q3_dot * tr + q3 * tr_dot) * inv_d)
    )
    speed = ca.fabs(u1r)
    speed_dot = ca.if_else(u1r > 0.0, r.du1r, -r.du1r)
    w1 = -k1 * speed * k1_term
    w1_dot = -k1 * (speed_dot * k1_term + speed * k1_term_dot)
    w2 = -k2 * u1r * z3 - k3 * speed * z4
    w2_dot = -k2 * (r.du1r * z3 + u1r * z3_dot) - k3 * (speed_dot * z4 + speed * z4_dot)
    u1c = (w1 + u1r) * inv_c
    u1c_dot = (w1_dot + r.du1r) * inv_c - (w1 + u1r) * c_dot * inv_c2
    th1_dot_c = u1c * tp * inv_d
    e_dot_c = th1_dot_c - omega1r
    ey_dot_c = -omega1r * ex + u1c * s
    g_e = (3.0 * tp * s * inv_c4 - 2.0 * tr * s * inv_c3) * inv_d
    g_t = -inv_c2 * inv_d
    coef = (1.0 + tp * tp) * inv_c3 * inv_d
    rest = g_e * e_dot_c + g_t * tr_dot + ey_dot_c
    u2c = th1_dot_c + (w2 - rest) / coef
    th1_dot_c_dot = (u1c_dot * tp + u1c * tp_dot) * inv_d
    e_dot_c_dot = th1_dot_c_dot - r.domega1r
    ey_dot_c_dot = -r.domega1r * ex - omega1r * ex_dot + u1c_dot * s + u1c * s_dot
    inv_c5 = inv_c4 * inv_c
    g_e_dot = (
        3.0 * (tp_dot * s + tp * s_dot) * inv_c4
        - 12.0 * tp * s * c_dot * inv_c5
        - 2.0 * (tr_dot * s + tr * s_dot) * inv_c3
        + 6.0 * tr * s * c_dot * inv_c4
    ) * inv_d
    g_t_dot = 2.0 * c_dot * inv_c3 * inv_d
    rest_dot = (
        g_e_dot * e_dot_c + g_e * e_dot_c_dot + g_t_dot * tr_dot + g_t * tr_ddot + ey_dot_c_dot
    )
    coef_dot = (2.0 * tp * tp_dot * inv_c3 - 3.0 * (1.0 + tp * tp) * c_dot * inv_c4) * inv_d
    u2c_dot = th1_dot_c_dot + ((w2_dot - rest_dot) * coef - (w2 - rest) * coef_dot) / (coef * coef)
    return KinematicCommand(u_c=ca.vertcat(u1c, u2c), du_c=ca.vertcat(u1c_dot, u2c_dot))


def spectral_norm_4x2(m: Expr) -> Expr:
    """`math::spectral_norm_4x2`: the largest singular value from the 2x2 Gram matrix."""
    c0, c1 = m[:, 0], m[:, 1]
    a = ca.dot(c0, c0)
    d = ca.dot(c1, c1)
    b = ca.dot(c0, c1)
    half_trace = (a + d) * 0.5
    half_diff = (a - d) * 0.5
    radius = ca.sqrt(half_diff * half_diff + b * b)
    return ca.sqrt(ca.fmax(half_trace + radius, 0.0))


@dataclass(frozen=True)
class ControllerSpec:
    """The controller of a workload: the nominal model, gains, path and the robust term."""

    model: Model
    kinematic_gains: tuple[float, float, float]
    k_dynamic: tuple[float, float]
    path: PaperPath
    # None: FLDC; otherwise RAFLDC with the boundary layer sat(eps/phi).
    beta: tuple[float, float, float, float] | None
    phi: float


def controller(
    spec: ControllerSpec, r: Reference, q: Expr, t: Trig, u: Expr, gamma_hat: Expr
) -> tuple[Expr, Expr]:
    """`Controller::update_with`: the commanded torque and d(gamma_hat)/dt (zero for FLDC)."""
    d_m = spec.model.p.d1_m
    kin = kinematic_law(spec.kinematic_gains, d_m, r, q, t, u)
    dag = reduced_dagger(spec.model, t, u)
    eps = kin.u_c - u
    tau_ff = ca.mtimes(dag.m2dag, u) + ca.mtimes(dag.m1dag, kin.du_c) + dag.cdag
    k = ca.vertcat(*spec.k_dynamic)
    tau = tau_ff + ca.mtimes(dag.m1dag, k * eps)
    if spec.beta is None:
        return tau, ca.SX.zeros(4)
    q_norm = ca.sqrt(q[0] * q[0] + q[1] * q[1] + wrap_angle(q[2]) ** 2 + wrap_angle(q[3]) ** 2)
    u_norm = ca.norm_2(u)
    regressor = ca.vertcat(1.0, q_norm, u_norm * u_norm, spectral_norm_4x2(dag.s_dot) * u_norm)
    rho = ca.dot(gamma_hat, regressor)
    direction = clamp(eps / spec.phi, -1.0, 1.0)
    gamma_dot = ca.vertcat(*spec.beta) * regressor * ca.norm_2(eps)
    return tau + ca.mtimes(dag.m1dag, direction) * rho, gamma_dot

"""ttwr's model and laws written as CasADi SX expressions: the peer of the benchmark.

Every function transcribes the ttwr-core function named in its docstring (same formulas, same
association where it matters for the last bits), so that the generated C integrates the same
closed loop as ttwr's continuous mode: the kinematic law (18) with its exact derivative, FLDC
(52) or RAFLDC (57)-(58) with the boundary layer, the reduced dynamics in u-coordinates for the
controller and in tractor velocities nu for the plant, the paper path's closed-form derivatives.
The paper: *Robust Adaptive Controller for a Tractor-Trailer Mobile Robot*.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca

# A CasADi SX expression, or a Python float where the value is a constant (folded by CasADi).
Expr = Any

PARAM_FIELDS = (
    "m0_kg",
    "m1_kg",
    "i0_kgm2",
    "i1_kgm2",
    "d1_m",
    "d0_m",
    "r_m",
    "b_m",
    "a0_m",
    "a1_m",
)

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Params:
    """VehicleParams of ttwr-core: Table I's ten constants (floats or SX symbols)."""

    m0_kg: Expr
    m1_kg: Expr
    i0_kgm2: Expr
    i1_kgm2: Expr
    d1_m: Expr
    d0_m: Expr
    r_m: Expr
    b_m: Expr
    a0_m: Expr
    a1_m: Expr

    @staticmethod
    def from_values(values: Sequence[Expr]) -> Params:
        """The parameters in the order of PARAM_FIELDS."""
        return Params(*values)


@dataclass(frozen=True)
class Model:
    """ttwr-core `Model`: the parameters and the lumped constants of (26)."""

    p: Params
    mass_total: Expr
    mass_moment_trailer: Expr
    m0_l0: Expr
    inertia_theta1: Expr
    inertia_theta0: Expr

    @staticmethod
    def new(p: Params) -> Model:
        """`Model::from_valid`: M, A, m0*L0, I_theta1, I_theta0 with L0 = a0 + d0."""
        l0 = p.a0_m + p.d0_m
        return Model(
            p=p,
            mass_total=p.m0_kg + p.m1_kg,
            mass_moment_trailer=p.a1_m * p.m1_kg + p.d1_m * p.m0_kg,
            m0_l0=p.m0_kg * l0,
            inertia_theta1=p.m1_kg * p.a1_m * p.a1_m + p.m0_kg * p.d1_m * p.d1_m + p.i1_kgm2,
            inertia_theta0=p.m0_kg * l0 * l0 + p.i0_kgm2,
        )


@dataclass(frozen=True)
class Trig:
    """`Trig::new`: sines and cosines of theta1, theta0 and of the hitch angle psi."""

    s1: Expr
    c1: Expr
    s0: Expr
    c0: Expr
    sp: Expr
    cp: Expr

    @staticmethod
    def new(q: Expr) -> Trig:
        """From q = (x, y, theta1, theta0); psi's by the difference formulas, as ttwr."""
        s1, c1 = ca.sin(q[2]), ca.cos(q[2])
        s0, c0 = ca.sin(q[3]), ca.cos(q[3])
        return Trig(s1, c1, s0, c0, s0 * c1 - c0 * s1, c0 * c1 + s0 * s1)


def mat(rows: Sequence[Sequence[Expr]]) -> Expr:
    """A dense SX matrix from its rows."""
    return ca.vertcat(
        *[ca.horzcat(*[ca.SX(v) if isinstance(v, float) else v for v in r]) for r in rows]
    )


def inverse2(m: Expr) -> Expr:
    """`inverse2` of dynamics.rs without its singularity check (the run stays regular)."""
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    inv_det = 1.0 / det
    return mat([[m[1, 1], -m[0, 1]], [-m[1, 0], m[0, 0]]]) * inv_det


def wrap_angle(a: Expr) -> Expr:
    """`math::wrap_angle`: a - 2pi*ceil((a - pi)/(2pi)), into (-pi, pi]."""
    return a - TWO_PI * ca.ceil((a - math.pi) / TWO_PI)


def clamp(x: Expr, lo: Expr, hi: Expr) -> Expr:
    """`f64::clamp`."""
    return ca.fmin(ca.fmax(x, lo), hi)


def mass_matrix(m: Model, t: Trig) -> Expr:
    """`mass_matrix_trig`: M(q) of (26)."""
    a, m0l0 = m.mass_moment_trailer, m.m0_l0
    m34 = m0l0 * m.p.d1_m * t.cp
    m13, m23 = -a * t.s1, a * t.c1
    m14, m24 = -m0l0 * t.s0, m0l0 * t.c0
    mt = m.mass_total
    return mat(
        [
            [mt, 0.0, m13, m14],
            [0.0, mt, m23, m24],
            [m13, m23, m.inertia_theta1, m34],
            [m14, m24, m34, m.inertia_theta0],
        ]
    )


def coriolis(m: Model, t: Trig, q_dot: Expr) -> Expr:
    """`coriolis_trig`: C(q, q_dot) of (26)."""
    a, m0l0 = m.mass_moment_trailer, m.m0_l0
    w1s = q_dot[2] * q_dot[2]
    w0s = q_dot[3] * q_dot[3]
    k = m0l0 * m.p.d1_m * t.sp
    return ca.vertcat(
        -m0l0 * t.c0 * w0s - a * t.c1 * w1s, -m0l0 * t.s0 * w0s - a * t.s1 * w1s, -k * w0s, k * w1s
    )


def input_matrix(m: Model, t: Trig) -> Expr:
    """`input_matrix_trig`: B(q) of (26)."""
    p = m.p
    inv_r = 1.0 / p.r_m
    bx, by, bth1, bth0 = t.c0 * inv_r, t.s0 * inv_r, p.d1_m * t.sp * inv_r, p.b_m * inv_r
    return mat([[bx, bx], [by, by], [bth1, bth1], [bth0, -bth0]])


def s_matrix(m: Model, t: Trig) -> Expr:
    """`s_matrix_trig`: S(q) of (4)/(71) in u-coordinates."""
    p = m.p
    sec = 1.0 / t.cp
    tp = t.sp * sec
    inv_d1 = 1.0 / p.d1_m
    return mat([[t.c1, 0.0], [t.s1, 0.0], [tp * inv_d1, -p.d0_m * sec * inv_d1], [0.0, 1.0]])


def s_dot(m: Model, t: Trig, u: Expr) -> Expr:
    """`s_dot_trig`: dS/dt along q_dot = S(q)u (ERRATA 4)."""
    p = m.p
    sec = 1.0 / t.cp
    tp = t.sp * sec
    th1_dot = (u[0] * tp - p.d0_m * u[1] * sec) / p.d1_m
    psi_dot = u[1] - th1_dot
    inv_d1 = 1.0 / p.d1_m
    return mat(
        [
            [-t.s1 * th1_dot, 0.0],
            [t.c1 * th1_dot, 0.0],
            [sec * sec * psi_dot * inv_d1, -p.d0_m * sec * tp * psi_dot * inv_d1],
            [0.0, 0.0],
        ]
    )


def s_nu_matrix(m: Model, t: Trig) -> Expr:
    """`s_nu_matrix`: S_nu(q) = S(q)J(psi), q_dot = S_nu nu."""
    p = m.p
    inv_d1 = 1.0 / p.d1_m
    return mat(
        [
            [t.cp * t.c1, p.d0_m * t.sp * t.c1],
            [t.cp * t.s1, p.d0_m * t.sp * t.s1],
            [t.sp * inv_d1, -p.d0_m * t.cp * inv_d1],
            [0.0, 1.0],
        ]
    )


def s_nu_dot(m: Model, t: Trig, nu: Expr) -> Expr:
    """`s_nu_dot`: dS_nu/dt along q_dot = S_nu nu."""
    p = m.p
    d0 = p.d0_m
    th1_dot = (nu[0] * t.sp - d0 * nu[1] * t.cp) / p.d1_m
    psi_dot = nu[1] - th1_dot
    inv_d1 = 1.0 / p.d1_m
    return mat(
        [
            [
                -t.sp * psi_dot * t.c1 - t.cp * t.s1 * th1_dot,
                d0 * (t.cp * psi_dot * t.c1 - t.sp * t.s1 * th1_dot),
            ],
            [
                -t.sp * psi_dot * t.s1 + t.cp * t.c1 * th1_dot,
                d0 * (t.cp * psi_dot * t.s1 + t.sp * t.c1 * th1_dot),
            ],
            [t.cp * psi_dot * inv_d1, d0 * t.sp * psi_dot * inv_d1],
            [0.0, 0.0],
        ]
    )


@dataclass(frozen=True)
class Dagger:
    """`Reduced::from_trig` then `Reduced::dagger`: M1+, M2+, C+ of (31) and S_dot."""

    m1dag: Expr
    m2dag: Expr
    cdag: Expr
    s_dot: Expr


def reduced_dagger(m: Model, t: Trig, u: Expr) -> Dagger:
    """The reduced u-dynamics (27)-(28) and their B_bar^-1 forms (30)-(31)."""
    s = s_matrix(m, t)
    sd = s_dot(m, t, u)
    st = s.T
    st_m = ca.mtimes(st, mass_matrix(m, t))
    m1bar = ca.mtimes(st_m, s)
    m2bar = ca.mtimes(st_m, sd)
    cbar = ca.mtimes(st, coriolis(m, t, ca.mtimes(s, u)))
    bbar_inv = inverse2(ca.mtimes(st, input_matrix(m, t)))
    return Dagger(
        ca.mtimes(bbar_inv, m1bar), ca.mtimes(bbar_inv, m2bar), ca.mtimes(bbar_inv, cbar), sd
    )


def plant_rates_nu(m: Model, t: Trig, nu: Expr, tau: Expr) -> tuple[Expr, Expr]:
    """`rates_nu`: (nu_dot, q_dot), nu_dot = M1nu^-1 (Bnu tau - M2nu nu - Cnu), q_dot = S_nu nu."""
    s_nu = s_nu_matrix(m, t)
    st = s_nu.T
    st_m = ca.mtimes(st, mass_matrix(m, t))
    m1bar = ca.mtimes(st_m, s_nu)
    m2bar = ca.mtimes(st_m, s_nu_dot(m, t, nu))
    cbar = ca.mtimes(st, coriolis(m, t, ca.mtimes(s_nu, nu)))
    bbar = ca.mtimes(st, input_matrix(m, t))
    rhs = ca.mtimes(bbar, tau) - ca.mtimes(m2bar, nu) - cbar
    return ca.mtimes(inverse2(m1bar), rhs), ca.mtimes(s_nu, nu)

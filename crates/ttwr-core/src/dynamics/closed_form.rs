//! The reductions (27)–(28), SᵀMS, SᵀMṠ, SᵀC and SᵀB, in closed form (docs/closed_form.md).
//!
//! Written in the trailer's frame, R = diag(Rot(θ1), 1, 1), the mass matrix M_b = RᵀMR, the
//! Coriolis vector C_b = RᵀC and the input matrix B_b = RᵀB of (26) depend on the hitch angle ψ
//! only, and every column of S = R·S_b has a zero lateral component in that frame. Each reduced
//! entry is then a short sum of products of a few scalars, not the 2×4·4×4·4×2 matrix products
//! of the printed equations: about a third of the floating-point operations, no sin θ1 or cos θ1,
//! and the exact identities (cos²ψ + sin²ψ = 1) that make B̄ν constant are used, not rounded.
//! The matrix products stay the tests' oracle (`tests/closed_form.rs`: agreement to rounding
//! over random states, both forms, any hitch offset).

use crate::Velocity;
use crate::error::Error;
use crate::kinematics::{Trig, angle_rates, angle_rates_nu};
use crate::math::Real;
use crate::model::Model;
use nalgebra::{Matrix2, Vector2};

/// The four reduced terms of one form: M̄1, M̄2, C̄ and B̄.
pub(crate) struct ReducedTerms<T> {
    pub(crate) m1bar: Matrix2<T>,
    pub(crate) m2bar: Matrix2<T>,
    pub(crate) cbar: Vector2<T>,
    pub(crate) bbar: Matrix2<T>,
}

/// A column of S in the trailer's frame, (σ, 0, τ, κ): speed of P1 along the trailer's
/// heading, no lateral speed (the trailer's no-slip constraint), θ̇1 and θ̇0 per unit input.
#[derive(Clone, Copy)]
struct Column<T> {
    sigma: T,
    tau: T,
    kappa: T,
}

/// A column of Ṡ in the trailer's frame, (σ̇, σ·θ̇1, τ̇, κ̇): the lateral entry is the turning of
/// the heading under the longitudinal one; κ̇ = 0 in both forms (the θ0 row of S is constant).
#[derive(Clone, Copy)]
struct ColumnRate<T> {
    sigma_dot: T,
    lateral: T,
    tau_dot: T,
}

/// The ψ-dependent entries of M_b, C_b and B_b (the rest are the model's constants).
struct BodyFrame<T> {
    /// m0·l0·sin ψ: −M_b[0][3].
    h: T,
    /// m0·l0·cos ψ: M_b[1][3].
    g: T,
    /// m0·l0·d1·cos ψ: M_b[2][3].
    gd: T,
    /// m0·l0·d1·sin ψ: the θ-rows of C.
    k: T,
}

impl<T: Real> BodyFrame<T> {
    #[inline(always)]
    fn new(model: &Model<T>, t: &Trig<T>) -> Self {
        let m0l0 = model.m0_l0;
        let m0l0_d1 = m0l0 * model.params().d1_m;
        Self { h: m0l0 * t.sp, g: m0l0 * t.cp, gd: m0l0_d1 * t.cp, k: m0l0_d1 * t.sp }
    }

    /// M_b·c, the lateral entry included (Ṡ has one).
    #[inline(always)]
    fn mass_times(&self, model: &Model<T>, c: &Column<T>) -> [T; 4] {
        let (m, a) = (model.mass_total, model.mass_moment_trailer);
        [
            m * c.sigma - self.h * c.kappa,
            a * c.tau + self.g * c.kappa,
            model.inertia_theta1 * c.tau + self.gd * c.kappa,
            self.gd * c.tau - self.h * c.sigma + model.inertia_theta0 * c.kappa,
        ]
    }

    /// The longitudinal, θ1 and θ0 entries of C_b along (θ̇1, θ̇0) (the lateral one meets only
    /// the zero lateral entries of S).
    #[inline(always)]
    fn coriolis(&self, model: &Model<T>, th1_dot: T, th0_dot: T) -> [T; 3] {
        let (w1s, w0s) = (th1_dot * th1_dot, th0_dot * th0_dot);
        [-(self.g * w0s + model.mass_moment_trailer * w1s), -self.k * w0s, self.k * w1s]
    }
}

#[inline(always)]
fn dot_column<T: Real>(x: &[T; 4], c: &Column<T>) -> T {
    x[0] * c.sigma + x[2] * c.tau + x[3] * c.kappa
}

#[inline(always)]
fn dot_rate<T: Real>(x: &[T; 4], r: &ColumnRate<T>) -> T {
    x[0] * r.sigma_dot + x[1] * r.lateral + x[2] * r.tau_dot
}

/// M̄1 = S_bᵀM_bS_b, M̄2 = (M_bS_b)ᵀṠ_b and C̄ = S_bᵀC_b from the two columns and their rates.
#[inline(always)]
fn reduce<T: Real>(
    model: &Model<T>,
    body: &BodyFrame<T>,
    cols: [Column<T>; 2],
    rates: [ColumnRate<T>; 2],
    angle_rates: (T, T),
) -> (Matrix2<T>, Matrix2<T>, Vector2<T>) {
    let x = [body.mass_times(model, &cols[0]), body.mass_times(model, &cols[1])];
    let m1bar = Matrix2::new(
        dot_column(&x[0], &cols[0]),
        dot_column(&x[1], &cols[0]),
        dot_column(&x[0], &cols[1]),
        dot_column(&x[1], &cols[1]),
    );
    let m2bar = Matrix2::new(
        dot_rate(&x[0], &rates[0]),
        dot_rate(&x[0], &rates[1]),
        dot_rate(&x[1], &rates[0]),
        dot_rate(&x[1], &rates[1]),
    );
    let c = body.coriolis(model, angle_rates.0, angle_rates.1);
    let c_b = [c[0], T::zero(), c[1], c[2]];
    let cbar = Vector2::new(dot_column(&c_b, &cols[0]), dot_column(&c_b, &cols[1]));
    (m1bar, m2bar, cbar)
}

/// The u-form terms (27)–(28) at (q, u), general hitch offset d0 (S of (71)).
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0.
#[inline(always)]
pub(crate) fn reduced_u<T: Real>(
    model: &Model<T>,
    t: &Trig<T>,
    u: &Velocity<T>,
) -> Result<ReducedTerms<T>, Error> {
    let p = model.params();
    let (tp, sec) = t.tan_sec_psi()?;
    let inv_d1 = model.inv_d1;
    let (th1_dot, psi_dot) = angle_rates(model, tp, sec, u);
    // S_b = [(1, 0, tan ψ/d1, 0), (0, 0, −d0·sec ψ/d1, 1)].
    let cols = [
        Column { sigma: T::one(), tau: tp * inv_d1, kappa: T::zero() },
        Column { sigma: T::zero(), tau: -p.d0_m * sec * inv_d1, kappa: T::one() },
    ];
    // d/dt tan ψ = sec²ψ·ψ̇, d/dt sec ψ = sec ψ·tan ψ·ψ̇; σ is constant.
    let rates = [
        ColumnRate { sigma_dot: T::zero(), lateral: th1_dot, tau_dot: sec * sec * psi_dot * inv_d1 },
        ColumnRate {
            sigma_dot: T::zero(),
            lateral: T::zero(),
            tau_dot: -p.d0_m * sec * tp * psi_dot * inv_d1,
        },
    ];
    let body = BodyFrame::new(model, t);
    let (m1bar, m2bar, cbar) = reduce(model, &body, cols, rates, (th1_dot, u[1]));
    // S_bᵀB_b: (cos ψ + tan ψ·sin ψ)/r = sec ψ/r; (±b − d0·tan ψ)/r.
    let inv_r = model.inv_r;
    let (top, offset) = (sec * inv_r, p.d0_m * tp * inv_r);
    let b = p.b_m * inv_r;
    let bbar = Matrix2::new(top, top, b - offset, -b - offset);
    Ok(ReducedTerms { m1bar, m2bar, cbar, bbar })
}

/// B̄⁻¹ of the u-form without a division. B̄ = (1/r)·[[sec ψ, sec ψ], [b − d0·tan ψ, −b − d0·tan ψ]]
/// has the determinant −2b·sec ψ/r², never zero where the u-form exists, so
/// B̄⁻¹ = (r/2)·[[cos ψ + (d0/b)·sin ψ, 1/b], [cos ψ − (d0/b)·sin ψ, −1/b]] (d0·tan ψ·cos ψ = d0·sin ψ;
/// docs/closed_form.md). The general 2×2 inverse it replaces cost a division, a determinant and a
/// conditioning test at every controller evaluation.
#[inline(always)]
pub(crate) fn bbar_inverse_u<T: Real>(model: &Model<T>, t: &Trig<T>) -> Matrix2<T> {
    let offset = model.d0_over_b * t.sp;
    let (inv_b, half_r) = (model.inv_b, model.half_r);
    Matrix2::new(t.cp + offset, inv_b, t.cp - offset, -inv_b) * half_r
}

/// The ν-form terms at (q, ν), general hitch offset d0 (S_ν = S·J).
#[inline(always)]
pub(crate) fn reduced_nu<T: Real>(model: &Model<T>, t: &Trig<T>, nu: &Vector2<T>) -> ReducedTerms<T> {
    let p = model.params();
    let inv_d1 = model.inv_d1;
    let d0 = p.d0_m;
    let (th1_dot, psi_dot) = angle_rates_nu(model, t, nu);
    // S_ν,b = [(cos ψ, 0, sin ψ/d1, 0), (d0·sin ψ, 0, −d0·cos ψ/d1, 1)].
    let cols = [
        Column { sigma: t.cp, tau: t.sp * inv_d1, kappa: T::zero() },
        Column { sigma: d0 * t.sp, tau: -d0 * t.cp * inv_d1, kappa: T::one() },
    ];
    let rates = [
        ColumnRate { sigma_dot: -t.sp * psi_dot, lateral: t.cp * th1_dot, tau_dot: t.cp * psi_dot * inv_d1 },
        ColumnRate {
            sigma_dot: d0 * t.cp * psi_dot,
            lateral: d0 * t.sp * th1_dot,
            tau_dot: d0 * t.sp * psi_dot * inv_d1,
        },
    ];
    let body = BodyFrame::new(model, t);
    let (m1bar, m2bar, cbar) = reduce(model, &body, cols, rates, (th1_dot, nu[1]));
    // S_ν,bᵀB_b: cos²ψ/r + sin²ψ/r = 1/r; d0·(sin ψ cos ψ − cos ψ sin ψ)/r ± b/r = ±b/r.
    let inv_r = model.inv_r;
    let b = p.b_m * inv_r;
    let bbar = Matrix2::new(inv_r, inv_r, b, -b);
    ReducedTerms { m1bar, m2bar, cbar, bbar }
}

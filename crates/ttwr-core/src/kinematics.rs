//! Kinematics: the constraints A(q) (1), the natural orthogonal complement S(q) (4), its time
//! derivative Ṡ, the wheel-rate map (3) (sign corrected, ERRATA 1), the off-axle model (71) and
//! the regular form in tractor velocities ν = (v0, ω0).

use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::math::Real;
use crate::math::lit;
use crate::model::Model;
use crate::{Configuration, Velocity};
use nalgebra::{Matrix2, Matrix2x4, Matrix4x2, Vector2};

/// Below this |cos ψ| the u-coordinates are treated as singular (ψ = ±π/2 exactly, to round-off).
pub(crate) fn singular_cos<T: Real>() -> T {
    lit(1e-9)
}

/// The sines and cosines of a configuration, computed once and shared by every matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig<T> {
    /// sin θ1.
    pub s1: T,
    /// cos θ1.
    pub c1: T,
    /// sin θ0.
    pub s0: T,
    /// cos θ0.
    pub c0: T,
    /// sin ψ, ψ = θ0 − θ1 the hitch angle.
    pub sp: T,
    /// cos ψ.
    pub cp: T,
}

impl<T: Real> Trig<T> {
    /// Evaluates the trigonometry of q = (x, y, θ1, θ0).
    #[inline(always)]
    pub fn new(q: &Configuration<T>) -> Self {
        let (s1, c1) = q[2].sin_cos_fast();
        let (s0, c0) = q[3].sin_cos_fast();
        Self::from_angles((s1, c1), (s0, c0))
    }

    /// From the sines and cosines of θ1 and θ0; sin ψ and cos ψ by the difference formulas.
    #[inline(always)]
    fn from_angles((s1, c1): (T, T), (s0, c0): (T, T)) -> Self {
        Self { s1, c1, s0, c0, sp: s0 * c1 - c0 * s1, cp: c0 * c1 + s0 * s1 }
    }

    /// The trigonometry of `q_new` from this one, which is of `q`: where both angles moved by at
    /// most [`SHIFT_MAX_RAD`] (an RK4 stage's state against its step's start), sin(θ + δ) and
    /// cos(θ + δ) by the angle-addition formulas with a short series for δ; otherwise, and for a
    /// non-finite `q_new`, as [`Trig::new`]. Each sine and cosine is within two ulp of 1 of the
    /// exact value (2⁻⁵² in f64), an absolute bound as sin ψ and cos ψ by the difference formulas
    /// already have (near
    /// a zero of the sine this is more than an ulp of the value itself); at δ = 0 the result is
    /// `self` to the bit. About half the cost of [`Trig::new`]: no argument reduction.
    #[inline(always)]
    pub fn shifted(&self, q: &Configuration<T>, q_new: &Configuration<T>) -> Self {
        // δ = θ_new − θ is exact where the two are within a factor 2 of each other (Sterbenz),
        // so the formulas evaluate the sine of θ_new itself, not of a rounded neighbour.
        let (d1, d0) = (q_new[2] - q[2], q_new[3] - q[3]);
        let limit: T = lit(SHIFT_MAX_RAD);
        // Written so that a NaN step takes the full evaluation.
        if !(d1.abs() <= limit && d0.abs() <= limit) {
            return Self::new(q_new);
        }
        Self::from_angles(rotate(self.s1, self.c1, d1), rotate(self.s0, self.c0, d0))
    }

    /// tan ψ and sec ψ, or [`Error::HitchAngleLimit`] where cos ψ vanishes.
    #[inline]
    pub fn tan_sec_psi(&self) -> Result<(T, T), Error> {
        if self.cp.abs() < singular_cos() {
            return Err(Error::HitchAngleLimit);
        }
        let sec = T::one() / self.cp;
        Ok((self.sp * sec, sec))
    }
}

/// The largest angle step that [`Trig::shifted`] takes by the angle-addition formulas: 1/32 rad,
/// where the series below are exact to far below an ulp (their first omitted terms, δ⁹/9! and
/// δ¹⁰/10!, are under 10⁻¹⁹ there). A 1 ms RK4 stage moves the paper's angles by about 10⁻³.
pub const SHIFT_MAX_RAD: f64 = 0.031_25;

/// (sin(θ + δ), cos(θ + δ)) from s = sin θ, c = cos θ and |δ| ≤ [`SHIFT_MAX_RAD`]: the Taylor
/// series of sin δ to δ⁷ and of cos δ − 1 to δ⁸, added to s and c as small corrections so that
/// their rounding stays far below an ulp of the result.
#[inline(always)]
fn rotate<T: Real>(s: T, c: T, delta: T) -> (T, T) {
    let z = delta * delta;
    let sin_d = delta
        + delta * z * (lit::<T>(-1.0 / 6.0) + z * (lit::<T>(1.0 / 120.0) + z * lit::<T>(-1.0 / 5040.0)));
    let cos_d_minus_1 = z
        * (lit::<T>(-0.5)
            + z * (lit::<T>(1.0 / 24.0) + z * (lit::<T>(-1.0 / 720.0) + z * lit::<T>(1.0 / 40320.0))));
    (s + (s * cos_d_minus_1 + c * sin_d), c + (c * cos_d_minus_1 - s * sin_d))
}

/// Constraint matrix A(q) of (1), general hitch: rows are the no-side-slip conditions of the
/// tractor axle (P0) and of the trailer axle (P1); A(q)·q̇ = 0. With d0 = 0 this is the paper's (1).
pub fn constraint_matrix<T: Real>(model: &Model<T>, q: &Configuration<T>) -> Matrix2x4<T> {
    let p = model.params();
    let t = Trig::new(q);
    Matrix2x4::new(
        t.s0,
        -t.c0,
        -p.d1_m * t.cp,
        -p.d0_m, //
        t.s1,
        -t.c1,
        T::zero(),
        T::zero(),
    )
}

/// S(q) of (4), extended to an off-axle hitch by (71): q̇ = S(q)·u with columns
/// S1 = (cos θ1, sin θ1, tan ψ / d1, 0) and S2 = (0, 0, −d0·sec ψ / d1, 1).
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0 (the u-coordinates are singular there).
pub fn s_matrix<T: Real>(model: &Model<T>, q: &Configuration<T>) -> Result<Matrix4x2<T>, Error> {
    s_matrix_trig(model, &Trig::new(q))
}

#[inline(always)]
pub(crate) fn s_matrix_trig<T: Real>(model: &Model<T>, t: &Trig<T>) -> Result<Matrix4x2<T>, Error> {
    let p = model.params();
    let (tp, sec) = t.tan_sec_psi()?;
    let inv_d1 = model.inv_d1;
    Ok(Matrix4x2::new(
        t.c1,
        T::zero(), //
        t.s1,
        T::zero(),
        tp * inv_d1,
        -p.d0_m * sec * inv_d1,
        T::zero(),
        T::one(),
    ))
}

/// The rates (θ̇1, ψ̇) of (71): θ̇1 = (u1·tan ψ − d0·u2·sec ψ)/d1, ψ̇ = u2 − θ̇1.
#[inline]
pub(crate) fn angle_rates<T: Real>(model: &Model<T>, tp: T, sec: T, u: &Velocity<T>) -> (T, T) {
    let p = model.params();
    let th1_dot = (u[0] * tp - p.d0_m * u[1] * sec) / p.d1_m;
    (th1_dot, u[1] - th1_dot)
}

/// q̇ = S(q)·u, the kinematic model (2), or (71) off-axle.
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0.
pub fn q_dot<T: Real>(
    model: &Model<T>,
    q: &Configuration<T>,
    u: &Velocity<T>,
) -> Result<Configuration<T>, Error> {
    Ok(s_matrix(model, q)? * u)
}

/// The kinematic model (2) driven by a velocity law: q(t) under q̇ = S(q)·u(t) from `q0` at
/// t = 0, in `steps` steps of `h_s` of the one RK4 ([`rk4_step`]), at t_k = k·h. Each step's end
/// (k, q_k), k = 1..=steps, goes to `observe`; the final q is returned. Used to make
/// kinematically exact test motions (synthetic videos) with a known ground truth.
///
/// # Errors
/// [`Error::InvalidParameter`] for a step `h_s` that is not positive and finite;
/// [`Error::NonFinite`] for a non-finite q0 or velocity (the run stops at the first: a caller's
/// failing velocity law can say so with a NaN); [`Error::HitchAngleLimit`] where the motion
/// reaches cos ψ = 0.
pub fn roll_out_kinematics<T: Real>(
    model: &Model<T>,
    q0: &Configuration<T>,
    (h_s, steps): (T, u64),
    mut velocity: impl FnMut(T) -> Velocity<T>,
    mut observe: impl FnMut(u64, &Configuration<T>),
) -> Result<Configuration<T>, Error> {
    if !(h_s.is_finite() && h_s > T::zero()) {
        return Err(Error::InvalidParameter { name: "h_s" });
    }
    if !q0.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite { what: "configuration q0" });
    }
    let mut rate = |t: T, q: &Configuration<T>| {
        let u = velocity(t);
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "velocity u" });
        }
        q_dot(model, q, &u)
    };
    let mut q = *q0;
    for k in 0..steps {
        let start_s = lit::<T>(k as f64) * h_s;
        let end_s = lit::<T>((k + 1) as f64) * h_s;
        let times = StepTimes { start_s, mid_s: start_s + lit::<T>(0.5) * h_s, end_s };
        let k1 = rate(start_s, &q)?;
        q = rk4_step(&q, &k1, h_s, &times, &mut rate)?;
        observe(k + 1, &q);
    }
    Ok(q)
}

/// Ṡ = dS/dt along q̇ = S(q)·u (ERRATA 4: this is the ‖Ṡ‖ of (49)–(58)).
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0.
pub fn s_dot<T: Real>(
    model: &Model<T>,
    q: &Configuration<T>,
    u: &Velocity<T>,
) -> Result<Matrix4x2<T>, Error> {
    s_dot_trig(model, &Trig::new(q), u)
}

#[inline(always)]
pub(crate) fn s_dot_trig<T: Real>(
    model: &Model<T>,
    t: &Trig<T>,
    u: &Velocity<T>,
) -> Result<Matrix4x2<T>, Error> {
    let p = model.params();
    let (tp, sec) = t.tan_sec_psi()?;
    let (th1_dot, psi_dot) = angle_rates(model, tp, sec, u);
    let inv_d1 = model.inv_d1;
    // d/dt tan ψ = sec²ψ·ψ̇ and d/dt sec ψ = sec ψ·tan ψ·ψ̇.
    Ok(Matrix4x2::new(
        -t.s1 * th1_dot,
        T::zero(), //
        t.c1 * th1_dot,
        T::zero(),
        sec * sec * psi_dot * inv_d1,
        -p.d0_m * sec * tp * psi_dot * inv_d1,
        T::zero(),
        T::zero(),
    ))
}

/// The map J(ψ) from tractor velocities ν = (v0, ω0) (speed of P0 along e(θ0), yaw rate) to
/// u = (u1, u2): u1 = v0·cos ψ + d0·ω0·sin ψ, u2 = ω0 (ERRATA, singularities). Regular everywhere.
#[inline]
pub fn u_from_nu_matrix<T: Real>(model: &Model<T>, t: &Trig<T>) -> Matrix2<T> {
    u_from_nu_matrix_with_offset(t, model.params().d0_m)
}

/// J(ψ) of [`u_from_nu_matrix`] for a hitch offset `d0_m` other than the model's (an estimate).
#[inline]
pub fn u_from_nu_matrix_with_offset<T: Real>(t: &Trig<T>, d0_m: T) -> Matrix2<T> {
    Matrix2::new(t.cp, d0_m * t.sp, T::zero(), T::one())
}

/// u = J(ψ)·ν for tractor velocities ν = (v0, ω0).
#[inline]
pub fn u_from_nu<T: Real>(model: &Model<T>, q: &Configuration<T>, nu: &Vector2<T>) -> Velocity<T> {
    u_from_nu_matrix(model, &Trig::new(q)) * nu
}

/// ν = J(ψ)⁻¹·u.
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0: there u1 no longer determines v0.
pub fn nu_from_u<T: Real>(
    model: &Model<T>,
    q: &Configuration<T>,
    u: &Velocity<T>,
) -> Result<Vector2<T>, Error> {
    let t = Trig::new(q);
    let (_, sec) = t.tan_sec_psi()?;
    let omega0 = u[1];
    Ok(Vector2::new((u[0] - model.params().d0_m * omega0 * t.sp) * sec, omega0))
}

/// S_ν(q) = S(q)·J(ψ): q̇ = S_ν(q)·ν, regular for every ψ. Columns
/// (cos ψ cos θ1, cos ψ sin θ1, sin ψ / d1, 0) and (d0 sin ψ cos θ1, d0 sin ψ sin θ1, −d0 cos ψ / d1, 1).
#[inline(always)]
pub fn s_nu_matrix<T: Real>(model: &Model<T>, t: &Trig<T>) -> Matrix4x2<T> {
    let p = model.params();
    let inv_d1 = model.inv_d1;
    Matrix4x2::new(
        t.cp * t.c1,
        p.d0_m * t.sp * t.c1, //
        t.cp * t.s1,
        p.d0_m * t.sp * t.s1,
        t.sp * inv_d1,
        -p.d0_m * t.cp * inv_d1,
        T::zero(),
        T::one(),
    )
}

/// (θ̇1, ψ̇) in tractor velocities: θ̇1 = (v0·sin ψ − d0·ω0·cos ψ)/d1, ψ̇ = ω0 − θ̇1.
#[inline]
pub fn angle_rates_nu<T: Real>(model: &Model<T>, t: &Trig<T>, nu: &Vector2<T>) -> (T, T) {
    // 1/d1 kept in the model: a multiplication instead of a division on the plant's
    // ν → θ̇1 → ν̇ chain, evaluated at every RK4 stage.
    let th1_dot = (nu[0] * t.sp - model.params().d0_m * nu[1] * t.cp) * model.inv_d1;
    (th1_dot, nu[1] - th1_dot)
}

/// (θ̇1, ψ̇) of [`angle_rates_nu`] for a hitch offset `d0_m` other than the model's (an estimate).
#[inline]
pub fn angle_rates_nu_with_offset<T: Real>(t: &Trig<T>, nu: &Vector2<T>, d0_m: T, d1_m: T) -> (T, T) {
    let th1_dot = (nu[0] * t.sp - d0_m * nu[1] * t.cp) / d1_m;
    (th1_dot, nu[1] - th1_dot)
}

/// Ṡ_ν = dS_ν/dt along q̇ = S_ν(q)·ν.
#[inline(always)]
pub fn s_nu_dot<T: Real>(model: &Model<T>, t: &Trig<T>, nu: &Vector2<T>) -> Matrix4x2<T> {
    let p = model.params();
    let (th1_dot, psi_dot) = angle_rates_nu(model, t, nu);
    let inv_d1 = model.inv_d1;
    let d0 = p.d0_m;
    Matrix4x2::new(
        -t.sp * psi_dot * t.c1 - t.cp * t.s1 * th1_dot,
        d0 * (t.cp * psi_dot * t.c1 - t.sp * t.s1 * th1_dot),
        -t.sp * psi_dot * t.s1 + t.cp * t.c1 * th1_dot,
        d0 * (t.cp * psi_dot * t.s1 + t.sp * t.c1 * th1_dot),
        t.cp * psi_dot * inv_d1,
        d0 * t.sp * psi_dot * inv_d1,
        T::zero(),
        T::zero(),
    )
}

/// Tractor velocities from wheel rates: v0 = r(φ̇_r + φ̇_l)/2, ω0 = r(φ̇_r − φ̇_l)/(2b).
#[inline]
pub fn nu_from_wheel_rates<T: Real>(model: &Model<T>, wheel_rates_radps: &Vector2<T>) -> Vector2<T> {
    let p = model.params();
    let half_r: T = p.r_m * lit(0.5);
    Vector2::new(
        half_r * (wheel_rates_radps[0] + wheel_rates_radps[1]),
        half_r / p.b_m * (wheel_rates_radps[0] - wheel_rates_radps[1]),
    )
}

/// Wheel rates (φ̇_r, φ̇_l) from tractor velocities, the inverse of [`nu_from_wheel_rates`].
#[inline]
pub fn wheel_rates_from_nu<T: Real>(model: &Model<T>, nu: &Vector2<T>) -> Vector2<T> {
    let p = model.params();
    let bw = p.b_m * nu[1];
    Vector2::new((nu[0] + bw) / p.r_m, (nu[0] - bw) / p.r_m)
}

/// u from wheel rates, eq. (3) with the sign of u2 corrected (ERRATA 1):
/// u1 = (r/2)(φ̇_r + φ̇_l)·cos ψ (+ d0·ω0·sin ψ off-axle), u2 = (r/2b)(φ̇_r − φ̇_l).
pub fn u_from_wheel_rates<T: Real>(
    model: &Model<T>,
    q: &Configuration<T>,
    wheel_rates_radps: &Vector2<T>,
) -> Velocity<T> {
    u_from_nu(model, q, &nu_from_wheel_rates(model, wheel_rates_radps))
}

/// Wheel rates from u, the inverse of [`u_from_wheel_rates`].
///
/// # Errors
/// [`Error::HitchAngleLimit`] where cos ψ = 0.
pub fn wheel_rates_from_u<T: Real>(
    model: &Model<T>,
    q: &Configuration<T>,
    u: &Velocity<T>,
) -> Result<Vector2<T>, Error> {
    Ok(wheel_rates_from_nu(model, &nu_from_u(model, q, u)?))
}

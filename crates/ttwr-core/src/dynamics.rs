//! Lagrangian dynamics (25)–(26) and their reduction by the natural orthogonal complement
//! (27)–(31), in the paper's u-coordinates and in the regular tractor velocities ν.

use crate::error::Error;
use crate::kinematics::{Trig, s_dot_trig, s_matrix_trig, s_nu_matrix, u_from_nu_matrix};
use crate::math::{Real, mat_mul};
use crate::model::Model;
use crate::{Configuration, Torque, Velocity};
use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2, Vector4};

mod closed_form;

/// Inertia matrix M(q) of (26), for a general hitch (a0 → a0 + d0, d → d1; ERRATA).
pub fn mass_matrix<T: Real>(model: &Model<T>, q: &Configuration<T>) -> Matrix4<T> {
    mass_matrix_trig(model, &Trig::new(q))
}

#[inline(always)]
pub(crate) fn mass_matrix_trig<T: Real>(model: &Model<T>, t: &Trig<T>) -> Matrix4<T> {
    let p = model.params();
    let m = model.mass_total;
    let a = model.mass_moment_trailer;
    let m0l0 = model.m0_l0;
    let m34 = m0l0 * p.d1_m * t.cp;
    let (m13, m23) = (-a * t.s1, a * t.c1);
    let (m14, m24) = (-m0l0 * t.s0, m0l0 * t.c0);
    Matrix4::new(
        m,
        T::zero(),
        m13,
        m14, //
        T::zero(),
        m,
        m23,
        m24,
        m13,
        m23,
        model.inertia_theta1,
        m34,
        m14,
        m24,
        m34,
        model.inertia_theta0,
    )
}

/// Centripetal and Coriolis vector C(q, q̇) of (26), general hitch.
pub fn coriolis<T: Real>(model: &Model<T>, q: &Configuration<T>, q_dot: &Configuration<T>) -> Vector4<T> {
    coriolis_trig(model, &Trig::new(q), q_dot)
}

#[inline(always)]
pub(crate) fn coriolis_trig<T: Real>(model: &Model<T>, t: &Trig<T>, q_dot: &Configuration<T>) -> Vector4<T> {
    let p = model.params();
    let a = model.mass_moment_trailer;
    let m0l0 = model.m0_l0;
    let w1s = q_dot[2] * q_dot[2];
    let w0s = q_dot[3] * q_dot[3];
    let k = m0l0 * p.d1_m * t.sp;
    Vector4::new(-m0l0 * t.c0 * w0s - a * t.c1 * w1s, -m0l0 * t.s0 * w0s - a * t.s1 * w1s, -k * w0s, k * w1s)
}

/// Input matrix B(q) of (26): traction τ/r at each wheel along e(θ0), yaw moment ±b·τ/r.
/// It does not change with d0 (ERRATA).
pub fn input_matrix<T: Real>(model: &Model<T>, q: &Configuration<T>) -> Matrix4x2<T> {
    input_matrix_trig(model, &Trig::new(q))
}

#[inline(always)]
pub(crate) fn input_matrix_trig<T: Real>(model: &Model<T>, t: &Trig<T>) -> Matrix4x2<T> {
    let p = model.params();
    let inv_r = model.inv_r;
    let (bx, by, bth1, bth0) = (t.c0 * inv_r, t.s0 * inv_r, p.d1_m * t.sp * inv_r, p.b_m * inv_r);
    Matrix4x2::new(bx, bx, by, by, bth1, bth1, bth0, -bth0)
}

/// The reduced dynamics (27)–(28) in u-coordinates:
/// M̄1(q)·u̇ + M̄2(q, u)·u + C̄(q, u) = B̄(q)·τ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reduced<T> {
    /// M̄1 = SᵀMS (symmetric, positive definite where regular; Property 2).
    pub m1bar: Matrix2<T>,
    /// M̄2 = SᵀMṠ (depends on u through Ṡ; ERRATA 6).
    pub m2bar: Matrix2<T>,
    /// C̄ = SᵀC(q, S·u).
    pub cbar: Vector2<T>,
    /// B̄ = SᵀB.
    pub bbar: Matrix2<T>,
    /// B̄⁻¹, in closed form (it exists wherever the u-form does).
    pub bbar_inv: Matrix2<T>,
    /// S(q) of (4)/(71).
    pub s: Matrix4x2<T>,
    /// Ṡ along q̇ = S·u.
    pub s_dot: Matrix4x2<T>,
}

/// M1†, M2† and C† of (30)–(31): τ = M1†·u̇ + M2†·u + C†.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dagger<T> {
    /// M1† = B̄⁻¹M̄1.
    pub m1dag: Matrix2<T>,
    /// M2† = B̄⁻¹M̄2.
    pub m2dag: Matrix2<T>,
    /// C† = B̄⁻¹C̄.
    pub cdag: Vector2<T>,
    /// B̄⁻¹ ([`Reduced::bbar_inv`]), for a caller that multiplies by it again.
    pub bbar_inv: Matrix2<T>,
}

#[inline(always)]
pub(crate) fn inverse2<T: Real>(m: &Matrix2<T>, what: &'static str) -> Result<Matrix2<T>, Error> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let scale = m.abs().max();
    if !(det.is_finite() && det.abs() > scale * scale * crate::math::lit(1e-14)) {
        return Err(Error::Singular { what });
    }
    let inv_det = T::one() / det;
    Ok(Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) * inv_det)
}

/// x with m·x = b for a symmetric positive definite 2×2 `m` (Cramer's rule: one division, the
/// adjugate applied to b before the division, not the inverse formed first). The plant solves
/// M̄1ν·ν̇ = … at every RK4 stage; M̄1ν = S_νᵀMS_ν is positive definite for every valid model
/// and hitch angle, so its determinant is positive and needs no conditioning test.
///
/// # Errors
/// [`Error::Singular`] naming `what` when the determinant is not positive and finite (non-finite
/// input, or entries so large that the determinant overflows).
#[inline(always)]
pub(crate) fn solve_positive_definite2<T: Real>(
    m: &Matrix2<T>,
    b: &Vector2<T>,
    what: &'static str,
) -> Result<Vector2<T>, Error> {
    let (a, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let det = a * d - c * m[(1, 0)];
    if !(det > T::zero() && det.is_finite()) {
        return Err(Error::Singular { what });
    }
    let inv_det = T::one() / det;
    Ok(Vector2::new((d * b[0] - c * b[1]) * inv_det, (a * b[1] - m[(1, 0)] * b[0]) * inv_det))
}

impl<T: Real> Reduced<T> {
    /// Evaluates the reduced model at (q, u).
    ///
    /// # Errors
    /// [`Error::HitchAngleLimit`] where cos ψ = 0 (u-coordinates singular).
    pub fn new(model: &Model<T>, q: &Configuration<T>, u: &Velocity<T>) -> Result<Self, Error> {
        Self::from_trig(model, &Trig::new(q), u)
    }

    #[inline(always)]
    pub(crate) fn from_trig(model: &Model<T>, t: &Trig<T>, u: &Velocity<T>) -> Result<Self, Error> {
        let s = s_matrix_trig(model, t)?;
        let s_dot = s_dot_trig(model, t, u)?;
        let terms = closed_form::reduced_u(model, t, u)?;
        let bbar_inv = closed_form::bbar_inverse_u(model, t);
        Ok(Self {
            m1bar: terms.m1bar,
            m2bar: terms.m2bar,
            cbar: terms.cbar,
            bbar: terms.bbar,
            bbar_inv,
            s,
            s_dot,
        })
    }

    /// M1†, M2†, C† of (31). B̄ is regular wherever the u-form exists, so this cannot fail.
    #[inline(always)]
    pub fn dagger(&self) -> Dagger<T> {
        let bbar_inv = self.bbar_inv;
        Dagger {
            m1dag: mat_mul(&bbar_inv, &self.m1bar),
            m2dag: mat_mul(&bbar_inv, &self.m2bar),
            cdag: mat_mul(&bbar_inv, &self.cbar),
            bbar_inv,
        }
    }

    /// Forward dynamics (27): u̇ = M̄1⁻¹(B̄·τ − M̄2·u − C̄) for the torque that drives the wheels.
    ///
    /// # Errors
    /// [`Error::Singular`] if M̄1 is singular.
    pub fn u_dot(&self, u: &Velocity<T>, tau: &Torque<T>) -> Result<Velocity<T>, Error> {
        let m1_inv = inverse2(&self.m1bar, "M1bar")?;
        Ok(m1_inv * (self.bbar * tau - self.m2bar * u - self.cbar))
    }

    /// Forward dynamics with a disturbance D entering as in (33), τ = M1†u̇ + M2†u + C† + D:
    /// u̇ = M̄1⁻¹(B̄·(τ − D) − M̄2·u − C̄).
    ///
    /// # Errors
    /// [`Error::Singular`] if M̄1 is singular.
    pub fn u_dot_disturbed(
        &self,
        u: &Velocity<T>,
        tau: &Torque<T>,
        d: &Torque<T>,
    ) -> Result<Velocity<T>, Error> {
        self.u_dot(u, &(tau - d))
    }

    /// Inverse dynamics (29): τ = B̄⁻¹(M̄1·u̇ + M̄2·u + C̄).
    pub fn torque(&self, u: &Velocity<T>, u_dot: &Velocity<T>) -> Torque<T> {
        self.bbar_inv * (self.m1bar * u_dot + self.m2bar * u + self.cbar)
    }
}

/// The reduced dynamics in tractor velocities ν = (v0, ω0) with S_ν = S·J:
/// M̄1ν·ν̇ + M̄2ν·ν + C̄ν = B̄ν·τ. Unlike [`Reduced`] it is regular for every hitch angle, which
/// is why the simulator's plant integrates it (ERRATA, singularities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedNu<T> {
    /// S_νᵀ M S_ν.
    pub m1bar: Matrix2<T>,
    /// S_νᵀ M Ṡ_ν.
    pub m2bar: Matrix2<T>,
    /// S_νᵀ C(q, S_ν ν).
    pub cbar: Vector2<T>,
    /// S_νᵀ B.
    pub bbar: Matrix2<T>,
    /// S_ν(q).
    pub s_nu: Matrix4x2<T>,
}

impl<T: Real> ReducedNu<T> {
    /// Evaluates the ν-form at (q, ν).
    pub fn new(model: &Model<T>, q: &Configuration<T>, nu: &Vector2<T>) -> Self {
        Self::from_trig(model, &Trig::new(q), nu)
    }

    /// As [`ReducedNu::new`] with the trigonometry of q already evaluated.
    #[inline(always)]
    pub fn from_trig(model: &Model<T>, t: &Trig<T>, nu: &Vector2<T>) -> Self {
        let terms = closed_form::reduced_nu(model, t, nu);
        Self {
            m1bar: terms.m1bar,
            m2bar: terms.m2bar,
            cbar: terms.cbar,
            bbar: terms.bbar,
            s_nu: s_nu_matrix(model, t),
        }
    }

    /// ν̇ with a torque-level disturbance D as in (33): ν̇ = M̄1ν⁻¹(B̄ν·(τ − D) − M̄2ν·ν − C̄ν).
    ///
    /// # Errors
    /// As [`ReducedNu::nu_dot`].
    #[inline(always)]
    pub fn nu_dot_disturbed(
        &self,
        nu: &Vector2<T>,
        tau: &Torque<T>,
        d: &Torque<T>,
    ) -> Result<Vector2<T>, Error> {
        self.nu_dot(nu, &(tau - d))
    }

    /// ν̇ = M̄1ν⁻¹(B̄ν·τ − M̄2ν·ν − C̄ν).
    ///
    /// # Errors
    /// [`Error::Singular`] only on non-finite input (M̄1ν is positive definite).
    #[inline(always)]
    pub fn nu_dot(&self, nu: &Vector2<T>, tau: &Torque<T>) -> Result<Vector2<T>, Error> {
        let rhs = mat_mul(&self.bbar, tau) - mat_mul(&self.m2bar, nu) - self.cbar;
        solve_positive_definite2(&self.m1bar, &rhs, "M1nu")
    }
}

/// The torque that makes the u-dynamics feel an acceleration-level disturbance:
/// τ_D = M1†(q)·D_acc, so that u̇ = M1†⁻¹(τ − τ_D − M2†u − C†) = … − D_acc.
///
/// # Errors
/// [`Error::HitchAngleLimit`] where the u-coordinates are singular.
pub fn torque_equivalent_of_acceleration<T: Real>(
    model: &Model<T>,
    t: &Trig<T>,
    u: &Velocity<T>,
    accel: &Vector2<T>,
) -> Result<Torque<T>, Error> {
    let r = Reduced::from_trig(model, t, u)?;
    Ok(mat_mul(&r.dagger().m1dag, accel))
}

/// u̇ from ν and ν̇: u̇ = J(ψ)·ν̇ + J̇·ν with J̇ = [[−sin ψ·ψ̇, d0·cos ψ·ψ̇], [0, 0]].
pub fn u_dot_from_nu<T: Real>(
    model: &Model<T>,
    t: &Trig<T>,
    nu: &Vector2<T>,
    nu_dot: &Vector2<T>,
) -> Velocity<T> {
    let (_, psi_dot) = crate::kinematics::angle_rates_nu(model, t, nu);
    let j = u_from_nu_matrix(model, t);
    let d0 = model.params().d0_m;
    let j_dot = Matrix2::new(-t.sp * psi_dot, d0 * t.cp * psi_dot, T::zero(), T::zero());
    j * nu_dot + j_dot * nu
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_positive_definite_solve_solves_and_refuses_a_determinant_that_is_not_positive() {
        let m = Matrix2::new(4.0, 1.0, 1.0, 3.0);
        let b = Vector2::new(1.0, -2.0);
        let x = solve_positive_definite2(&m, &b, "m");
        assert!(x.is_ok_and(|x| (m * x - b).abs().max() < 1e-15), "{x:?}");
        let indefinite = Matrix2::new(1.0, 2.0, 2.0, 1.0);
        assert_eq!(solve_positive_definite2(&indefinite, &b, "m"), Err(Error::Singular { what: "m" }));
        let nan = Matrix2::new(f64::NAN, 0.0, 0.0, 1.0);
        assert_eq!(solve_positive_definite2(&nan, &b, "m"), Err(Error::Singular { what: "m" }));
        let huge = Matrix2::new(1e300, 0.0, 0.0, 1e300);
        assert_eq!(solve_positive_definite2(&huge, &b, "m"), Err(Error::Singular { what: "m" }));
    }
}

//! Lagrangian dynamics of the chain, M(q)·q̈ + C(q, q̇) = B(q)·τ + Aᵀ(q)·λ, and its reduction by
//! the natural orthogonal complement: in tractor velocities ν (regular everywhere, what the
//! plant integrates) and in the paper's u-coordinates (for the comparison with N = 1).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

use super::kinematics::ChainTrig;
use super::model::NTrailerModel;
use crate::dynamics::inverse2;
use crate::error::Error;
use crate::math::Real;
use crate::{Torque, Velocity};

impl<T: Real, const N: usize, const D: usize> NTrailerModel<T, N, D> {
    /// The inertia matrix: M_xx = M_yy = Σ m, M_xk = −μ_k sin θ_k, M_yk = μ_k cos θ_k,
    /// M_jk = G_jk cos(θ_j − θ_k) (+ I_k on the diagonal), the Hessian of the bodies' kinetic
    /// energy in q̇.
    pub fn mass_matrix(&self, t: &ChainTrig<T, D>) -> SMatrix<T, D, D> {
        let mut m = SMatrix::<T, D, D>::zeros();
        m[(0, 0)] = self.mass_total;
        m[(1, 1)] = self.mass_total;
        for k in 2..D {
            let (mx, my) = (-self.mass_moment[k] * t.s[k], self.mass_moment[k] * t.c[k]);
            m[(0, k)] = mx;
            m[(k, 0)] = mx;
            m[(1, k)] = my;
            m[(k, 1)] = my;
            for j in 2..D {
                m[(j, k)] = self.inertia[(j, k)] * (t.c[j] * t.c[k] + t.s[j] * t.s[k]);
            }
        }
        m
    }

    /// The centripetal and Coriolis vector: C_x = −Σ μ_k cos θ_k θ̇_k², C_y = −Σ μ_k sin θ_k θ̇_k²,
    /// C_j = Σ_k G_jk sin(θ_j − θ_k) θ̇_k².
    pub fn coriolis(&self, t: &ChainTrig<T, D>, q_dot: &SVector<T, D>) -> SVector<T, D> {
        let mut c = SVector::<T, D>::zeros();
        for k in 2..D {
            let w2 = q_dot[k] * q_dot[k];
            c[0] -= self.mass_moment[k] * t.c[k] * w2;
            c[1] -= self.mass_moment[k] * t.s[k] * w2;
            for j in 2..D {
                c[j] += self.inertia[(j, k)] * (t.s[j] * t.c[k] - t.c[j] * t.s[k]) * w2;
            }
        }
        c
    }

    /// The input matrix of the two wheel torques (τ_right, τ_left): each pushes τ/r along e(θ0)
    /// at P0 ± b·n(θ0), so the rows are (cos θ0, sin θ0)/r, L_k sin(θ0 − θ_k)/r per trailer and
    /// ±b/r for θ0.
    pub fn input_matrix(&self, t: &ChainTrig<T, D>) -> SMatrix<T, D, 2> {
        let (r, b) = self.wheel_geometry();
        let inv_r = T::one() / r;
        let t0 = D - 1;
        let mut m = SMatrix::<T, D, 2>::zeros();
        let (bx, by) = (t.c[t0] * inv_r, t.s[t0] * inv_r);
        m[(0, 0)] = bx;
        m[(0, 1)] = bx;
        m[(1, 0)] = by;
        m[(1, 1)] = by;
        for k in 2..t0 {
            let v = self.length[k] * (t.s[t0] * t.c[k] - t.c[t0] * t.s[k]) * inv_r;
            m[(k, 0)] = v;
            m[(k, 1)] = v;
        }
        m[(t0, 0)] = b * inv_r;
        m[(t0, 1)] = -b * inv_r;
        m
    }

    /// The kinetic energy ½·q̇ᵀM(q)q̇ \[J\].
    pub fn kinetic_energy(&self, t: &ChainTrig<T, D>, q_dot: &SVector<T, D>) -> T {
        (q_dot.transpose() * self.mass_matrix(t) * q_dot)[(0, 0)] * crate::math::lit(0.5)
    }
}

/// The reduced dynamics of the chain in tractor velocities ν = (v0, ω0), q̇ = S_ν·ν:
/// M̄1·ν̇ + M̄2·ν + C̄ = B̄·τ with M̄1 = S_νᵀMS_ν, M̄2 = S_νᵀMṠ_ν, C̄ = S_νᵀC(q, S_νν),
/// B̄ = S_νᵀB. Regular at every hitch angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainReducedNu<T, const D: usize> {
    /// S_νᵀ M S_ν.
    pub m1bar: Matrix2<T>,
    /// S_νᵀ M Ṡ_ν.
    pub m2bar: Matrix2<T>,
    /// S_νᵀ C(q, S_ν ν).
    pub cbar: Vector2<T>,
    /// S_νᵀ B.
    pub bbar: Matrix2<T>,
    /// S_ν(q).
    pub s_nu: SMatrix<T, D, 2>,
}

impl<T: Real, const D: usize> ChainReducedNu<T, D> {
    /// Evaluates the ν-form at (q, ν), the trigonometry of q given.
    pub fn new<const N: usize>(model: &NTrailerModel<T, N, D>, t: &ChainTrig<T, D>, nu: &Vector2<T>) -> Self {
        let s_nu = model.s_nu(t);
        let rates = model.rates(t, nu);
        let s_nu_dot = model.s_nu_dot(t, &rates);
        let m = model.mass_matrix(t);
        let st = s_nu.transpose();
        let st_m = st * m;
        Self {
            m1bar: st_m * s_nu,
            m2bar: st_m * s_nu_dot,
            cbar: st * model.coriolis(t, &(s_nu * nu)),
            bbar: st * model.input_matrix(t),
            s_nu,
        }
    }

    /// ν̇ = M̄1⁻¹(B̄·τ − M̄2·ν − C̄).
    ///
    /// # Errors
    /// [`Error::Singular`] only on non-finite input (M̄1 is positive definite).
    pub fn nu_dot(&self, nu: &Vector2<T>, tau: &Torque<T>) -> Result<Vector2<T>, Error> {
        let m1_inv = inverse2(&self.m1bar, "chain M1nu")?;
        Ok(m1_inv * (self.bbar * tau - self.m2bar * nu - self.cbar))
    }

    /// The computed torque τ = B̄⁻¹(M̄1·ν̇ + M̄2·ν + C̄) that produces the acceleration `nu_dot`.
    ///
    /// # Errors
    /// [`Error::Singular`] where B̄ is singular (only on non-finite input: det B̄ = −2b/r²).
    pub fn torque(&self, nu: &Vector2<T>, nu_dot: &Vector2<T>) -> Result<Torque<T>, Error> {
        let bbar_inv = inverse2(&self.bbar, "chain Bnu")?;
        Ok(bbar_inv * (self.m1bar * nu_dot + self.m2bar * nu + self.cbar))
    }
}

/// The reduced dynamics in the paper's u-coordinates (27)–(28), u1 the speed of P_N:
/// M̄1·u̇ + M̄2·u + C̄ = B̄·τ with S of [`NTrailerModel::s_matrix`]. For N = 1 it is
/// [`crate::dynamics::Reduced`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainReducedU<T, const D: usize> {
    /// SᵀMS.
    pub m1bar: Matrix2<T>,
    /// SᵀMṠ.
    pub m2bar: Matrix2<T>,
    /// SᵀC(q, S·u).
    pub cbar: Vector2<T>,
    /// SᵀB.
    pub bbar: Matrix2<T>,
    /// S(q).
    pub s: SMatrix<T, D, 2>,
    /// Ṡ along q̇ = S·u.
    pub s_dot: SMatrix<T, D, 2>,
}

impl<T: Real, const D: usize> ChainReducedU<T, D> {
    /// Evaluates the u-form at (q, u).
    ///
    /// # Errors
    /// [`Error::HitchAngleLimit`] where some cos ψ vanishes.
    pub fn new<const N: usize>(
        model: &NTrailerModel<T, N, D>,
        t: &ChainTrig<T, D>,
        u: &Velocity<T>,
    ) -> Result<Self, Error> {
        let s = model.s_matrix(t)?;
        let s_dot = model.s_dot(t, u)?;
        let m = model.mass_matrix(t);
        let st = s.transpose();
        let st_m = st * m;
        Ok(Self {
            m1bar: st_m * s,
            m2bar: st_m * s_dot,
            cbar: st * model.coriolis(t, &(s * u)),
            bbar: st * model.input_matrix(t),
            s,
            s_dot,
        })
    }
}

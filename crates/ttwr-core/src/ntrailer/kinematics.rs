//! Kinematics of the chain: the no-side-slip constraint of every axle (A(q)·q̇ = 0), the
//! regular form q̇ = S_ν(q)·ν in tractor velocities and its time derivative, the paper's
//! u-form q̇ = S(q)·u (u1 the speed of the last trailer's axle), and every body's pose.

use nalgebra::{SMatrix, SVector, Vector2};

use super::model::NTrailerModel;
use super::theta_index;
use crate::error::Error;
use crate::kinematics::singular_cos;
use crate::math::Real;

/// The sines and cosines of a chain configuration, computed once: per heading coordinate k
/// (2 ≤ k < D) sin θ_k, cos θ_k, and for each trailer's coordinate its hitch angle
/// ψ = θ_{k+1} − θ_k (the body ahead minus this one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainTrig<T, const D: usize> {
    /// sin θ per coordinate (entries 0, 1 unused).
    pub s: [T; D],
    /// cos θ per coordinate.
    pub c: [T; D],
    /// sin ψ per trailer coordinate (2 ≤ k < D − 1).
    pub sp: [T; D],
    /// cos ψ per trailer coordinate.
    pub cp: [T; D],
}

impl<T: Real, const D: usize> ChainTrig<T, D> {
    /// Evaluates the trigonometry of q.
    pub fn new(q: &SVector<T, D>) -> Self {
        let mut s = [T::zero(); D];
        let mut c = [T::one(); D];
        for k in 2..D {
            let (sk, ck) = q[k].sin_cos_fast();
            s[k] = sk;
            c[k] = ck;
        }
        let mut sp = [T::zero(); D];
        let mut cp = [T::one(); D];
        for k in 2..D.saturating_sub(1) {
            sp[k] = s[k + 1] * c[k] - c[k + 1] * s[k];
            cp[k] = c[k + 1] * c[k] + s[k + 1] * s[k];
        }
        Self { s, c, sp, cp }
    }
}

/// The velocity-dependent terms of the kinematics at (q, ν): every heading's rate, the speed
/// ratios c_k = v_k / v0 (the speed of axle k over the tractor's) and their rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainRates<T, const D: usize> {
    /// θ̇ per heading coordinate [rad/s].
    pub theta_dot: [T; D],
    /// c_k = Π cos ψ from the tractor back to body k (1 at the tractor).
    pub speed_ratio: [T; D],
    /// ċ_k [1/s].
    pub speed_ratio_dot: [T; D],
}

impl<T: Real, const N: usize, const D: usize> NTrailerModel<T, N, D> {
    /// The no-side-slip constraint of body `body` (0 the tractor, N the last trailer) as the row
    /// a with a·q̇ = 0: the velocity of its axle midpoint has no component across the body.
    /// `None` for body > N.
    pub fn constraint_row(&self, q: &SVector<T, D>, body: usize) -> Option<SVector<T, D>> {
        if body > N {
            return None;
        }
        let t = ChainTrig::new(q);
        let k = theta_index(N, body);
        // Ṗ_body = Ṗ_N + Σ_{j behind body} L_j θ̇_j n(θ_j); its component across the body,
        // n(θ_k)·Ṗ_body = 0, with the sign of the single-trailer A(q) (1):
        // sin θ_k·ẋ − cos θ_k·ẏ − Σ L_j cos(θ_k − θ_j)·θ̇_j = 0.
        let mut row = SVector::<T, D>::zeros();
        row[0] = t.s[k];
        row[1] = -t.c[k];
        for j in 2..k {
            row[j] = -self.length[j] * (t.c[k] * t.c[j] + t.s[k] * t.s[j]);
        }
        Some(row)
    }

    /// The rates along q̇ = S_ν(q)·ν.
    pub fn rates(&self, t: &ChainTrig<T, D>, nu: &Vector2<T>) -> ChainRates<T, D> {
        let mut theta_dot = [T::zero(); D];
        let mut ratio = [T::one(); D];
        let mut ratio_dot = [T::zero(); D];
        let t0 = D - 1;
        theta_dot[t0] = nu[1];
        // From the tractor back: θ̇_k = v_{k+1}·sin ψ_k / L_k, v_k = v_{k+1}·cos ψ_k.
        for k in (2..t0).rev() {
            theta_dot[k] = nu[0] * ratio[k + 1] * t.sp[k] * self.inv_length[k];
            ratio[k] = ratio[k + 1] * t.cp[k];
        }
        for k in (2..t0).rev() {
            let psi_dot = theta_dot[k + 1] - theta_dot[k];
            ratio_dot[k] = ratio_dot[k + 1] * t.cp[k] - ratio[k + 1] * t.sp[k] * psi_dot;
        }
        ChainRates { theta_dot, speed_ratio: ratio, speed_ratio_dot: ratio_dot }
    }

    /// S_ν(q): q̇ = S_ν·ν, regular at every hitch angle. Column 1 (per unit v0):
    /// (c_N cos θ_N, c_N sin θ_N, c_{k+1} sin ψ_k / L_k per trailer, 0); column 2: θ̇0 = ω0.
    pub fn s_nu(&self, t: &ChainTrig<T, D>) -> SMatrix<T, D, 2> {
        let mut s = SMatrix::<T, D, 2>::zeros();
        let mut ratio = T::one();
        for k in (2..D - 1).rev() {
            s[(k, 0)] = ratio * t.sp[k] * self.inv_length[k];
            ratio *= t.cp[k];
        }
        s[(0, 0)] = ratio * t.c[2];
        s[(1, 0)] = ratio * t.s[2];
        s[(D - 1, 1)] = T::one();
        s
    }

    /// Ṡ_ν = dS_ν/dt along q̇ = S_ν(q)·ν.
    pub fn s_nu_dot(&self, t: &ChainTrig<T, D>, rates: &ChainRates<T, D>) -> SMatrix<T, D, 2> {
        let mut sd = SMatrix::<T, D, 2>::zeros();
        let (ratio, ratio_dot, th_dot) = (&rates.speed_ratio, &rates.speed_ratio_dot, &rates.theta_dot);
        for k in 2..D - 1 {
            let psi_dot = th_dot[k + 1] - th_dot[k];
            sd[(k, 0)] = (ratio_dot[k + 1] * t.sp[k] + ratio[k + 1] * t.cp[k] * psi_dot) * self.inv_length[k];
        }
        sd[(0, 0)] = ratio_dot[2] * t.c[2] - ratio[2] * t.s[2] * th_dot[2];
        sd[(1, 0)] = ratio_dot[2] * t.s[2] + ratio[2] * t.c[2] * th_dot[2];
        sd
    }

    /// c_N = Π cos ψ over every trailer: u1 = c_N·v0 is the speed of the last axle.
    pub fn last_speed_ratio(&self, t: &ChainTrig<T, D>) -> T {
        (2..D - 1).fold(T::one(), |acc, k| acc * t.cp[k])
    }

    /// ν = (u1 / c_N, u2) from the paper's u = (u1, u2).
    ///
    /// # Errors
    /// [`Error::HitchAngleLimit`] where some cos ψ vanishes (u1 then no longer determines v0).
    pub fn nu_from_u(&self, t: &ChainTrig<T, D>, u: &Vector2<T>) -> Result<Vector2<T>, Error> {
        let c_n = self.last_speed_ratio(t);
        if c_n.abs() < singular_cos() {
            return Err(Error::HitchAngleLimit);
        }
        Ok(Vector2::new(u[0] / c_n, u[1]))
    }

    /// The paper's S(q) (4) for the chain: q̇ = S·u with u1 the speed of P_N, S = S_ν·J⁻¹,
    /// J = diag(c_N, 1).
    ///
    /// # Errors
    /// [`Error::HitchAngleLimit`] where some cos ψ vanishes.
    pub fn s_matrix(&self, t: &ChainTrig<T, D>) -> Result<SMatrix<T, D, 2>, Error> {
        let c_n = self.last_speed_ratio(t);
        if c_n.abs() < singular_cos() {
            return Err(Error::HitchAngleLimit);
        }
        let mut s = self.s_nu(t);
        let inv = T::one() / c_n;
        for k in 0..D {
            s[(k, 0)] *= inv;
        }
        Ok(s)
    }

    /// Ṡ along q̇ = S(q)·u: d/dt (S_ν col 1 / c_N) = (Ṡ_ν col 1·c_N − S_ν col 1·ċ_N) / c_N².
    ///
    /// # Errors
    /// [`Error::HitchAngleLimit`] where some cos ψ vanishes.
    pub fn s_dot(&self, t: &ChainTrig<T, D>, u: &Vector2<T>) -> Result<SMatrix<T, D, 2>, Error> {
        let nu = self.nu_from_u(t, u)?;
        let rates = self.rates(t, &nu);
        let (c_n, c_n_dot) = (rates.speed_ratio[2], rates.speed_ratio_dot[2]);
        let s_nu = self.s_nu(t);
        let mut sd = self.s_nu_dot(t, &rates);
        let inv2 = T::one() / (c_n * c_n);
        for k in 0..D {
            sd[(k, 0)] = (sd[(k, 0)] * c_n - s_nu[(k, 0)] * c_n_dot) * inv2;
        }
        Ok(sd)
    }

    /// The axle midpoint P_body and heading θ_body of body `body` (0 the tractor) as
    /// (x, y, θ) [m, m, rad]; `None` for body > N.
    pub fn body_pose(&self, q: &SVector<T, D>, body: usize) -> Option<[T; 3]> {
        (body <= N).then(|| self.pose_at(q, &ChainTrig::new(q), theta_index(N, body)))
    }

    /// The tractor's axle midpoint P0 and heading θ0 (x, y, θ) [m, m, rad].
    pub fn tractor_pose(&self, q: &SVector<T, D>, t: &ChainTrig<T, D>) -> [T; 3] {
        self.pose_at(q, t, D - 1)
    }

    /// The pose of the body whose heading is coordinate k: P_N plus every hitch bar behind it.
    fn pose_at(&self, q: &SVector<T, D>, t: &ChainTrig<T, D>, k: usize) -> [T; 3] {
        let (mut x, mut y) = (q[0], q[1]);
        for j in 2..k {
            x += self.length[j] * t.c[j];
            y += self.length[j] * t.s[j];
        }
        [x, y, q[k]]
    }
}

//! The chain's tracking error in the last trailer's reference frame and its linearisation in
//! arc length, the plant of the LQ law ([`super::lq_law`]; derivation: `docs/ntrailer.md`,
//! "Reversing: an LQ law on the whole chain").
//!
//! z = (e_s, e_d, δθ_N, …, δθ_0) has D entries: the last axle's position error
//! P_N − P_Nr along and across the reference heading e(θ_Nr), then every heading's error
//! δθ_k = θ_k − θ_kr (index k as in q). Along the motion
//!
//! ```text
//! ė_s = θ̇_Nr·e_d + e(θ_Nr)·(Ṗ_N − Ṗ_Nr),   ė_d = −θ̇_Nr·e_s + n(θ_Nr)·(Ṗ_N − Ṗ_Nr),
//! δθ̇_k = θ̇_k(q, ν) − θ̇_kr.
//! ```
//!
//! Every rate of the chain is proportional to the tractor's speed v0 except θ̇_0 = ω0, so about
//! the reference ż = v0r·Â·z + B̂·δν with Â and B̂ functions of the reference configuration
//! alone: per metre the tractor travels (ds = |v0| dt, σ = sign v0r),
//!
//! ```text
//! dz/ds = σ·Â·z + B̂·δν / |v0r|,
//! ```
//!
//! which is regular at rest (v0r = 0), so a gain designed in s holds through cusps.

use nalgebra::{SMatrix, SVector, Vector2};

use super::flat::ChainReference;
use super::kinematics::ChainTrig;
use super::model::NTrailerModel;
use crate::math::{Real, wrap_angle};

/// The tracking error z of a chain against its reference.
///
/// `q` is the measured configuration, `r` the reference.
pub fn chain_error<T: Real, const D: usize>(q: &SVector<T, D>, r: &ChainReference<T, D>) -> SVector<T, D> {
    let (sr, cr) = r.q[2].sin_cos_fast();
    let (dx, dy) = (q[0] - r.q[0], q[1] - r.q[1]);
    let mut z = SVector::<T, D>::zeros();
    z[0] = cr * dx + sr * dy;
    z[1] = -sr * dx + cr * dy;
    for k in 2..D {
        z[k] = wrap_angle(q[k] - r.q[k]);
    }
    z
}

/// ż, the exact rate of [`chain_error`] when the chain moves with q̇ = S_ν(q)·ν.
pub fn chain_error_rate<T: Real, const N: usize, const D: usize>(
    model: &NTrailerModel<T, N, D>,
    z: &SVector<T, D>,
    t: &ChainTrig<T, D>,
    nu: &Vector2<T>,
    r: &ChainReference<T, D>,
) -> SVector<T, D> {
    let q_dot = model.s_nu(t) * nu;
    let (sr, cr) = r.q[2].sin_cos_fast();
    let turn = r.q_dot[2];
    let (dvx, dvy) = (q_dot[0] - r.q_dot[0], q_dot[1] - r.q_dot[1]);
    let mut z_dot = SVector::<T, D>::zeros();
    z_dot[0] = turn * z[1] + cr * dvx + sr * dvy;
    z_dot[1] = -turn * z[0] - sr * dvx + cr * dvy;
    for k in 2..D {
        z_dot[k] = q_dot[k] - r.q_dot[k];
    }
    z_dot
}

/// Â and B̂ of dz/ds = σ·Â·z + B̂·δν/|v0r| at the reference configuration whose trigonometry is
/// `t`: Â = ∂ż/∂z per unit v0 at z = 0, B̂ = ∂ż/∂ν.
pub fn error_linearisation<T: Real, const N: usize, const D: usize>(
    model: &NTrailerModel<T, N, D>,
    t: &ChainTrig<T, D>,
) -> (SMatrix<T, D, D>, SMatrix<T, D, 2>) {
    let last = D - 2;
    // ∂/∂θ of a function of the hitch angles ψ_j = θ_{j+1} − θ_j (j = 2..=last), given its
    // partials in ψ.
    let by_heading = |d_psi: &[T; D]| {
        let mut d = [T::zero(); D];
        for j in 2..=last {
            d[j + 1] += d_psi[j];
            d[j] -= d_psi[j];
        }
        d
    };
    // Π cos ψ_i over i in lo..=last, leaving out `skip`.
    let cos_product =
        |lo: usize, skip: usize| (lo..=last).filter(|&i| i != skip).fold(T::one(), |acc, i| acc * t.cp[i]);
    let mut a = SMatrix::<T, D, D>::zeros();
    let mut b = SMatrix::<T, D, 2>::zeros();
    let c_last = cos_product(2, usize::MAX);
    let turn_last = cos_product(3, usize::MAX) * t.sp[2] * model.inv_length[2];
    // e_s: the last axle's speed c_N·v0 along its heading (cos δθ_N has zero slope at 0).
    let mut d_psi = [T::zero(); D];
    for (j, d) in d_psi.iter_mut().enumerate().take(last + 1).skip(2) {
        *d = -t.sp[j] * cos_product(2, j);
    }
    let d_c_last = by_heading(&d_psi);
    a[(0, 1)] = turn_last;
    for k in 2..D {
        a[(0, k)] = d_c_last[k];
    }
    b[(0, 0)] = c_last;
    // e_d: the frame turns under it, and the heading error swings the velocity sideways.
    a[(1, 0)] = -turn_last;
    a[(1, 2)] = c_last;
    // Trailer k: θ̇_k = v0·(Π_{j>k} cos ψ_j)·sin ψ_k / L_k.
    for k in 2..=last {
        let mut d_psi = [T::zero(); D];
        d_psi[k] = cos_product(k + 1, usize::MAX) * t.cp[k] * model.inv_length[k];
        for (j, d) in d_psi.iter_mut().enumerate().take(last + 1).skip(k + 1) {
            *d = -t.sp[j] * cos_product(k + 1, j) * t.sp[k] * model.inv_length[k];
        }
        let d = by_heading(&d_psi);
        for j in 2..D {
            a[(k, j)] = d[j];
        }
        b[(k, 0)] = cos_product(k + 1, usize::MAX) * t.sp[k] * model.inv_length[k];
    }
    b[(D - 1, 1)] = T::one();
    (a, b)
}

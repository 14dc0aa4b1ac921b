//! The continuous-time algebraic Riccati equation of an LQ regulator,
//!
//! ```text
//! AᵀX + XA − XGX + H = 0,      G = B·R⁻¹·Bᵀ ⪰ 0,  H = Q ⪰ 0,
//! ```
//!
//! solved for its stabilising solution X (A − GX Hurwitz) by the structure-preserving doubling
//! algorithm after a Cayley transform (Chu, Fan, Lin, *Linear Algebra Appl.* 396, 2005). Only
//! D×D matrices appear (the 2D×2D Hamiltonian is never formed, which const generics could not
//! write), no allocation, and the doubling converges quadratically: about ten steps for the
//! chain laws of [`crate::ntrailer`]. Derivation: `docs/ntrailer.md`, "Reversing".

use nalgebra::SMatrix;

use crate::error::Error;
use crate::math::{Real, lit};

/// The stabilising solution X of AᵀX + XA − XGX + H = 0.
///
/// With γ > ρ(A) (here 1 + the largest absolute row sum of A), A_γ = A − γI and
/// W = A_γ + G·A_γ⁻ᵀ·H, the Cayley transform gives the symplectic starting triple
/// A₀ = I + 2γW⁻¹, G₀ = 2γ·W⁻¹·G·A_γ⁻ᵀ, H₀ = 2γ·W⁻ᵀ·H·A_γ⁻¹, and each doubling step
/// A ← A(I + GH)⁻¹A, G ← G + A(I + GH)⁻¹GAᵀ, H ← H + Aᵀ H (I + GH)⁻¹ A squares the
/// contraction of the closed loop's Cayley image; H converges to X.
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite input; [`Error::Singular`] where the pair is not
/// stabilisable (no stabilising solution within `max_steps` steps, or a matrix to invert is
/// singular).
pub fn solve_care<T: Real, const D: usize>(
    a: &SMatrix<T, D, D>,
    g: &SMatrix<T, D, D>,
    h: &SMatrix<T, D, D>,
    max_steps: usize,
) -> Result<SMatrix<T, D, D>, Error> {
    if !a.iter().chain(g.iter()).chain(h.iter()).all(|v| v.is_finite()) {
        return Err(Error::NonFinite { what: "Riccati equation matrices" });
    }
    let singular = Error::Singular { what: "Riccati doubling" };
    let identity = SMatrix::<T, D, D>::identity();
    let row_sum = (0..D).map(|i| (0..D).fold(T::zero(), |acc, j| acc + a[(i, j)].abs()));
    let gamma = row_sum.fold(T::one(), |m, s| if s + T::one() > m { s + T::one() } else { m });
    let two_gamma = gamma + gamma;
    let a_gamma = a - identity * gamma;
    let a_gamma_inv = a_gamma.try_inverse().ok_or(singular)?;
    let w = a_gamma + g * a_gamma_inv.transpose() * h;
    let w_inv = w.try_inverse().ok_or(singular)?;
    let mut ak = identity + w_inv * two_gamma;
    let mut gk = w_inv * g * a_gamma_inv.transpose() * two_gamma;
    let mut hk = w_inv.transpose() * h * a_gamma_inv * two_gamma;
    // Converged when a step changes H by a few ulp of its size.
    let tolerance = T::default_epsilon() * lit(64.0);
    for _ in 0..max_steps {
        let m = (identity + gk * hk).try_inverse().ok_or(singular)?;
        let am = ak * m;
        let h_next = hk + ak.transpose() * hk * m * ak;
        let g_next = gk + am * gk * ak.transpose();
        ak = am * ak;
        gk = g_next;
        let change = (h_next - hk).abs().max();
        let size = h_next.abs().max();
        // Symmetrise: the doubling keeps H symmetric only up to round-off.
        hk = (h_next + h_next.transpose()) * lit::<T>(0.5);
        if !size.is_finite() {
            return Err(singular);
        }
        // A_k is the closed loop's Cayley image to the power 2^k: it vanishes only for a
        // stabilising solution (an unstabilisable pair converges to another one, with A_k
        // bounded away from 0).
        if change <= tolerance * size && ak.abs().max() <= tolerance.sqrt() {
            return Ok(hk);
        }
    }
    Err(singular)
}

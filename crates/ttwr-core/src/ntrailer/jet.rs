//! Truncated Taylor series ("jets") of a scalar function of time: the arithmetic the flatness
//! map of the chain needs to carry a flat output's derivatives through products, quotients and
//! square roots without writing each derivative by hand.
//!
//! A jet stores the Taylor coefficients a_k = f⁽ᵏ⁾(t)/k!, k < [`JET_LEN`]; every operation
//! works on the first `len` coefficients only (the caller tracks how many are still valid:
//! differentiation loses one).

use crate::math::{Real, lit};

/// Coefficients a jet holds: derivatives of orders 0..=8, enough for N = 5 trailers (N + 3).
pub const JET_LEN: usize = 9;

/// A truncated Taylor series of length ≤ [`JET_LEN`] (entries from `len` on are zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet<T> {
    /// The Taylor coefficients f⁽ᵏ⁾/k!.
    pub coef: [T; JET_LEN],
    /// How many coefficients are valid.
    pub len: usize,
}

/// k! for k < [`JET_LEN`] (a table: the conversions run in every reference evaluation).
const FACTORIAL: [f64; JET_LEN] = [1.0, 1.0, 2.0, 6.0, 24.0, 120.0, 720.0, 5040.0, 40320.0];

fn factorial<T: Real>(k: usize) -> T {
    lit(FACTORIAL[k])
}

impl<T: Real> Jet<T> {
    /// The jet of the derivatives `derivatives[k]` = f⁽ᵏ⁾ (at most [`JET_LEN`] of them).
    pub fn from_derivatives(derivatives: &[T]) -> Self {
        let len = derivatives.len().min(JET_LEN);
        let mut coef = [T::zero(); JET_LEN];
        for k in 0..len {
            coef[k] = derivatives[k] / factorial::<T>(k);
        }
        Self { coef, len }
    }

    /// The k-th derivative f⁽ᵏ⁾ (0 beyond the valid length).
    #[inline]
    pub fn derivative(&self, k: usize) -> T {
        if k < self.len { self.coef[k] * factorial::<T>(k) } else { T::zero() }
    }

    /// The value f.
    #[inline]
    pub fn value(&self) -> T {
        self.coef[0]
    }

    /// The jet of ḟ: one coefficient fewer.
    pub fn dt(&self) -> Self {
        let mut coef = [T::zero(); JET_LEN];
        let len = self.len.saturating_sub(1);
        for (k, c) in coef.iter_mut().enumerate().take(len) {
            *c = self.coef[k + 1] * lit::<T>((k + 1) as f64);
        }
        Self { coef, len }
    }

    /// f + g (as long as the shorter).
    pub fn add(&self, g: &Self) -> Self {
        let len = self.len.min(g.len);
        let mut coef = [T::zero(); JET_LEN];
        for ((c, a), b) in coef.iter_mut().zip(&self.coef).zip(&g.coef).take(len) {
            *c = *a + *b;
        }
        Self { coef, len }
    }

    /// f − g.
    pub fn sub(&self, g: &Self) -> Self {
        self.add(&g.scale(-T::one()))
    }

    /// c·f for a constant c.
    pub fn scale(&self, c: T) -> Self {
        let mut out = *self;
        for k in 0..self.len {
            out.coef[k] *= c;
        }
        out
    }

    /// f·g: the Cauchy product (Leibniz's rule on the coefficients).
    pub fn mul(&self, g: &Self) -> Self {
        let len = self.len.min(g.len);
        let mut coef = [T::zero(); JET_LEN];
        for (k, c) in coef.iter_mut().enumerate().take(len) {
            *c = (0..=k).fold(T::zero(), |acc, j| acc + self.coef[j] * g.coef[k - j]);
        }
        Self { coef, len }
    }

    /// f / g, from g·h = f solved coefficient by coefficient; g(t) must not vanish.
    pub fn div(&self, g: &Self) -> Self {
        let len = self.len.min(g.len);
        let mut coef = [T::zero(); JET_LEN];
        let inv = T::one() / g.coef[0];
        for k in 0..len {
            let mut acc = self.coef[k];
            for j in 1..=k {
                acc -= g.coef[j] * coef[k - j];
            }
            coef[k] = acc * inv;
        }
        Self { coef, len }
    }

    /// √f, from h·h = f; f(t) must be positive.
    pub fn sqrt(&self) -> Self {
        let mut coef = [T::zero(); JET_LEN];
        if self.len == 0 {
            return Self { coef, len: 0 };
        }
        coef[0] = self.coef[0].sqrt();
        let inv = T::one() / (coef[0] * lit(2.0));
        for k in 1..self.len {
            let mut acc = self.coef[k];
            for j in 1..k {
                acc -= coef[j] * coef[k - j];
            }
            coef[k] = acc * inv;
        }
        Self { coef, len: self.len }
    }

    /// (sin f, cos f), from the Taylor recursion of s' = f'·c, c' = −f'·s on the coefficients:
    /// k·s_k = Σ_{j=1..k} j·f_j·c_{k−j} and k·c_k = −Σ_{j=1..k} j·f_j·s_{k−j} (one sine–cosine of
    /// the value, then products only; the planner's paths need the jets of cos θ(s), sin θ(s)).
    pub fn sin_cos(&self) -> (Self, Self) {
        let mut sin = [T::zero(); JET_LEN];
        let mut cos = [T::zero(); JET_LEN];
        if self.len == 0 {
            return (Self { coef: sin, len: 0 }, Self { coef: cos, len: 0 });
        }
        let (s0, c0) = self.coef[0].sin_cos_fast();
        sin[0] = s0;
        cos[0] = c0;
        for k in 1..self.len {
            let mut acc_s = T::zero();
            let mut acc_c = T::zero();
            for j in 1..=k {
                let jf = self.coef[j] * lit::<T>(j as f64);
                acc_s += jf * cos[k - j];
                acc_c -= jf * sin[k - j];
            }
            let inv_k = T::one() / lit::<T>(k as f64);
            sin[k] = acc_s * inv_k;
            cos[k] = acc_c * inv_k;
        }
        (Self { coef: sin, len: self.len }, Self { coef: cos, len: self.len })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sin and cos of f(t) = a + b·t + c·t² at t = 0.3 against their closed-form derivatives:
    /// with g = b + 2c·t, (sin f)' = g·cos f, (sin f)'' = 2c·cos f − g²·sin f,
    /// (sin f)''' = −6c·g·sin f − g³·cos f, (cos f)''' = −6c·g·cos f + g³·sin f.
    #[test]
    fn sin_cos_matches_closed_forms() {
        let (a, b, c, t) = (0.4_f64, -1.3, 0.7, 0.3);
        let f = a + b * t + c * t * t;
        let g = b + 2.0 * c * t;
        let jet = Jet::from_derivatives(&[f, g, 2.0 * c, 0.0, 0.0, 0.0]);
        let (s, co) = jet.sin_cos();
        let (sf, cf) = (f.sin(), f.cos());
        let sin_d = [sf, g * cf, 2.0 * c * cf - g * g * sf, -6.0 * c * g * sf - g * g * g * cf];
        let cos_d = [cf, -g * sf, -2.0 * c * sf - g * g * cf, -6.0 * c * g * cf + g * g * g * sf];
        for k in 0..4 {
            assert!((s.derivative(k) - sin_d[k]).abs() < 1e-12, "sin derivative {k}");
            assert!((co.derivative(k) - cos_d[k]).abs() < 1e-12, "cos derivative {k}");
        }
        // A linear angle f + ω·t: the k-th derivative is ω^k·sin(f + kπ/2).
        let omega = 2.5_f64;
        let (s, co) = Jet::from_derivatives(&[f, omega, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).sin_cos();
        for k in 0..JET_LEN {
            let phase = f + k as f64 * core::f64::consts::FRAC_PI_2;
            assert!((s.derivative(k) - omega.powi(k as i32) * phase.sin()).abs() < 1e-9, "sin {k}");
            assert!((co.derivative(k) - omega.powi(k as i32) * phase.cos()).abs() < 1e-9, "cos {k}");
        }
    }
}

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
}

//! One piece of the spline: a degree-9 (nonic) Hermite polynomial per coordinate, fixed by the
//! values and derivatives 0..=4 at both ends. Neighbouring pieces share their knot's derivatives,
//! so the curve is C⁴ by construction, whatever derivatives the knots carry.

use crate::math::{Real, lit};

/// Derivatives 0..=4 of one coordinate at a knot, in time [m/sᵏ].
pub type KnotJet<T> = [T; 5];

/// A polynomial piece on [`t0_s`, `t0_s + h_s`], in the normalised parameter σ = (t − t0)/h ∈ [0, 1]
/// (normalising keeps the coefficients of the same size in f32 for long pieces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece<T> {
    /// Start time \[s\].
    pub t0_s: T,
    /// Duration h \[s\] (positive).
    pub h_s: T,
    /// x(σ) = Σ cx\[j\]·σʲ \[m\].
    pub cx: [T; 10],
    /// y(σ) = Σ cy\[j\]·σʲ \[m\].
    pub cy: [T; 10],
}

impl<T: Real> Default for Piece<T> {
    fn default() -> Self {
        Self { t0_s: T::zero(), h_s: T::one(), cx: [T::zero(); 10], cy: [T::zero(); 10] }
    }
}

/// Inverse of the 5×5 matrix j!/(j−k)! (rows k = 0..=4 derivatives at σ = 1, columns j = 5..=9),
/// computed exactly in rationals: maps the end residuals to the coefficients 5..=9.
const INV_END: [[f64; 5]; 5] = [
    [126.0, -56.0, 10.5, -1.0, 1.0 / 24.0],
    [-420.0, 196.0, -38.5, 23.0 / 6.0, -1.0 / 6.0],
    [540.0, -260.0, 53.0, -5.5, 0.25],
    [-315.0, 155.0, -32.5, 3.5, -1.0 / 6.0],
    [70.0, -35.0, 7.5, -5.0 / 6.0, 1.0 / 24.0],
];

/// j!/(j−k)! (the k-th derivative's factor of σʲ), zero for j < k.
fn falling(j: usize, k: usize) -> f64 {
    if j < k {
        return 0.0;
    }
    (0..k).map(|i| (j - i) as f64).product()
}

/// k! for k ≤ 4.
const FACTORIAL: [f64; 5] = [1.0, 1.0, 2.0, 6.0, 24.0];

/// The coefficients in σ of the nonic with time derivatives `start` at σ = 0 and `end` at σ = 1
/// over a duration `h_s`.
fn nonic<T: Real>(start: &KnotJet<T>, end: &KnotJet<T>, h_s: T) -> [T; 10] {
    let mut c = [T::zero(); 10];
    // d^k/dσ^k = h^k d^k/dt^k.
    let mut hk = T::one();
    let mut scaled_end = [T::zero(); 5];
    for k in 0..5 {
        c[k] = start[k] * hk / lit(FACTORIAL[k]);
        scaled_end[k] = end[k] * hk;
        hk *= h_s;
    }
    let mut residual = [T::zero(); 5];
    for (k, r) in residual.iter_mut().enumerate() {
        let low = (0..5).fold(T::zero(), |acc, j| acc + c[j] * lit(falling(j, k)));
        *r = scaled_end[k] - low;
    }
    for (row, inv) in INV_END.iter().enumerate() {
        c[5 + row] = inv.iter().zip(residual.iter()).fold(T::zero(), |acc, (a, r)| acc + lit::<T>(*a) * *r);
    }
    c
}

/// Derivatives 0..=4 in σ of Σ c[j]σʲ at σ, by Horner's rule per derivative.
fn eval_sigma<T: Real>(c: &[T; 10], sigma: T) -> [T; 5] {
    let mut out = [T::zero(); 5];
    for (k, o) in out.iter_mut().enumerate() {
        let mut acc = T::zero();
        for j in (k..10).rev() {
            acc = acc * sigma + c[j] * lit(falling(j, k));
        }
        *o = acc;
    }
    out
}

impl<T: Real> Piece<T> {
    /// The piece from `t0_s` over `h_s` joining the knot jets (`x0`, `y0`) to (`x1`, `y1`).
    pub fn hermite(
        t0_s: T,
        h_s: T,
        x0: &KnotJet<T>,
        y0: &KnotJet<T>,
        x1: &KnotJet<T>,
        y1: &KnotJet<T>,
    ) -> Self {
        Self { t0_s, h_s, cx: nonic(x0, x1, h_s), cy: nonic(y0, y1, h_s) }
    }

    /// End time \[s\].
    #[inline]
    pub fn t1_s(&self) -> T {
        self.t0_s + self.h_s
    }

    /// Time derivatives 0..=4 of (x, y) at `t_s` (any t: the polynomial continues outside).
    pub fn eval(&self, t_s: T) -> ([T; 5], [T; 5]) {
        let inv_h = T::one() / self.h_s;
        let sigma = (t_s - self.t0_s) * inv_h;
        let mut x = eval_sigma(&self.cx, sigma);
        let mut y = eval_sigma(&self.cy, sigma);
        let mut scale = T::one();
        for k in 0..5 {
            x[k] *= scale;
            y[k] *= scale;
            scale *= inv_h;
        }
        (x, y)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn the_nonic_meets_both_jets() {
        let a: [f64; 5] = [0.3, -1.0, 0.5, 2.0, -3.0];
        let b: [f64; 5] = [1.1, 0.4, -0.2, 0.7, 1.5];
        let p = Piece::hermite(2.0, 1.7, &a, &b, &b, &a);
        let (x0, y0) = p.eval(2.0);
        let (x1, y1) = p.eval(3.7);
        for k in 0..5 {
            assert!((x0[k] - a[k]).abs() < 1e-9 && (y0[k] - b[k]).abs() < 1e-9, "start k={k}");
            assert!((x1[k] - b[k]).abs() < 1e-9 && (y1[k] - a[k]).abs() < 1e-9, "end k={k}");
        }
    }
}

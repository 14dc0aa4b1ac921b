//! The sparsity of the filter's 13×13 matrices, and their products in it. A = ∂f/∂x is non-zero
//! only where a rate that depends on the state (q̇, ν̇, φ̇) meets a differentiated column, plus
//! the two unit entries δ̇ → δ; F = I + A·h + A²h²/2 and G = I + A·h/2 follow (their patterns
//! are derived here at compile time), and I − K·H of a fusion is the identity but in the
//! measured columns. Most terms of the dense products are zero: the dense products were most of
//! the cost of a run through the camera.
//!
//! [`times_transpose`] sums exactly the terms of nalgebra's dense product of fixed-size matrices,
//! in the same order (c_ij = Σ_k a_ik·b_kj in ascending k, from the first term, no fused
//! multiply–add: `gemv` column by column, nalgebra 0.35), leaving out only terms with a factor
//! that is zero by the pattern. Adding a zero (a finite number times zero) does not change a
//! non-zero sum, so every entry equals the dense one to the bit, except that an entry that is
//! zero may come out with the other sign.

use crate::estimator::state::{
    DELTA_L, DELTA_R, DELTA_RATE_L, DELTA_RATE_R, DIFFERENTIATED, OMEGA0, PHI_L, PHI_R, STATES, THETA0,
    THETA1, V0, X, Y,
};
use crate::math::Real;

/// Which entries of a 13×13 matrix may be non-zero: bit k of row i stands for entry (i, k).
pub(super) type Pattern = [u16; STATES];

/// The bits of `states`.
const fn mask(states: &[usize]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= 1 << states[i];
        i += 1;
    }
    m
}

/// The rates that depend on a differentiated state: q̇ and ν̇ (the plant), φ̇ (through ν). δ̇ is
/// the state δ̇ itself, δ̈ and ḋ0 are zero.
const DRIVEN_ROWS: u16 = mask(&[X, Y, THETA1, THETA0, V0, OMEGA0, PHI_R, PHI_L]);

/// The pattern of [`jacobian`](crate::estimator::filter::jacobian): the driven rows in the
/// differentiated columns, and δ̇ → δ (rows δ_r, δ_l of the model are δ̇ itself). A rate that
/// depends on a state outside it would be a wrong Jacobian pattern, caught by the check of every
/// A (the dense formula then), and by the test that the Jacobian has it.
pub(super) const JACOBIAN: Pattern = {
    let mut rows = [0; STATES];
    let mut i = 0;
    while i < STATES {
        if DRIVEN_ROWS & (1 << i) != 0 {
            rows[i] = mask(&DIFFERENTIATED);
        }
        i += 1;
    }
    rows[DELTA_R] = 1 << DELTA_RATE_R;
    rows[DELTA_L] = 1 << DELTA_RATE_L;
    rows
};

/// The pattern of I + a matrix of pattern `a`.
const fn with_identity(a: &Pattern) -> Pattern {
    let mut rows = *a;
    let mut i = 0;
    while i < STATES {
        rows[i] |= 1 << i;
        i += 1;
    }
    rows
}

/// The pattern of the product of matrices of patterns `a` and `b`, and of their sum with `plus`.
const fn product_plus(a: &Pattern, b: &Pattern, plus: &Pattern) -> Pattern {
    let mut rows = *plus;
    let mut i = 0;
    while i < STATES {
        let mut k = 0;
        while k < STATES {
            if a[i] & (1 << k) != 0 {
                rows[i] |= b[k];
            }
            k += 1;
        }
        i += 1;
    }
    rows
}

/// The terms of column j of A·A that may be non-zero: the k with a_kj in the pattern and a
/// column k of A that is not zero.
pub(super) const SQUARE_TERMS: Pattern = {
    let mut used = 0;
    let mut i = 0;
    while i < STATES {
        used |= JACOBIAN[i];
        i += 1;
    }
    let mut terms = [0; STATES];
    let mut j = 0;
    while j < STATES {
        let mut k = 0;
        while k < STATES {
            if JACOBIAN[k] & (1 << j) != 0 && used & (1 << k) != 0 {
                terms[j] |= 1 << k;
            }
            k += 1;
        }
        j += 1;
    }
    terms
};

/// The pattern of G = I + A·h/2.
pub(super) const G_ROWS: Pattern = with_identity(&JACOBIAN);
/// The pattern of F = I + A·h + A²h²/2.
pub(super) const F_ROWS: Pattern = product_plus(&JACOBIAN, &JACOBIAN, &G_ROWS);

/// A 13×13 matrix as its columns (nalgebra's storage): `m[k][i]` is entry (i, k). The
/// element-wise steps are plain loops over these arrays, which vectorise; nalgebra's
/// element-wise operators on a 13×13 matrix cost about as much as the sparse products.
pub(super) type Columns<T> = [[T; STATES]; STATES];

/// B·Nᵀ for an N whose row j may be non-zero only in `rows[j]`, with n_jk = `n(j, k)`:
/// (B·Nᵀ)_ij = Σ b_ik·n_jk over those k, ascending, as nalgebra sums it; `finish(j, sums,
/// column)` then writes all of column j of `out` from these sums (the element-wise step that
/// follows the product in the dense formula). Column j is a sum of B's columns, contiguous in
/// memory: the loop over i vectorises, and the sums stay in registers. Results go to buffers
/// the caller reuses: a 13×13 temporary returned by value costs a copy.
#[inline(always)]
pub(super) fn times_transpose<T: Real>(
    out: &mut Columns<T>,
    b: &Columns<T>,
    n: impl Fn(usize, usize) -> T,
    rows: &Pattern,
    finish: impl Fn(usize, &[T; STATES], &mut [T; STATES]),
) {
    for (j, (column, &row)) in out.iter_mut().zip(rows).enumerate() {
        let mut rest = row;
        let mut sum = [T::zero(); STATES];
        if rest != 0 {
            // nalgebra starts each sum from its first term, not from zero (the sign of a zero).
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let w = n(j, k);
            sum = b[k].map(|b_ik| b_ik * w);
        }
        while rest != 0 {
            let k = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let w = n(j, k);
            for (s, &b_ik) in sum.iter_mut().zip(&b[k]) {
                *s += b_ik * w;
            }
        }
        finish(j, &sum, column);
    }
}

/// The plain product: column j is the sums themselves.
#[inline(always)]
pub(super) fn as_is<T: Real>(_: usize, sum: &[T; STATES], column: &mut [T; STATES]) {
    *column = *sum;
}

/// `out` = Mᵀ.
#[inline(always)]
pub(super) fn transpose<T: Real>(out: &mut Columns<T>, m: &Columns<T>) {
    for (k, column) in out.iter_mut().enumerate() {
        for (i, v) in column.iter_mut().enumerate() {
            *v = m[i][k];
        }
    }
}

/// The pattern as flags, column by column (`flags[k][i]` for entry (i, k)): the check of a
/// matrix against it is then one branch-free pass that vectorises.
const fn flags(rows: &Pattern) -> [[bool; STATES]; STATES] {
    let mut flags = [[false; STATES]; STATES];
    let mut k = 0;
    while k < STATES {
        let mut i = 0;
        while i < STATES {
            flags[k][i] = rows[i] & (1 << k) != 0;
            i += 1;
        }
        k += 1;
    }
    flags
}

/// [`JACOBIAN`] as flags.
pub(super) const JACOBIAN_FLAGS: [[bool; STATES]; STATES] = flags(&JACOBIAN);

/// Whether every entry of `m` outside the pattern `flags` is zero (a NaN is not).
#[inline(always)]
pub(super) fn has_pattern<T: Real>(m: &Columns<T>, flags: &[[bool; STATES]; STATES]) -> bool {
    let mut ok = true;
    for (column, flags) in m.iter().zip(flags) {
        for (&v, &inside) in column.iter().zip(flags) {
            ok &= inside | (v == T::zero());
        }
    }
    ok
}

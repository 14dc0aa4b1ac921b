//! The covariance updates of [`super::filter`] in the sparsity of its matrices
//! ([`sparsity`]): the prediction's P ← F·P·Fᵀ + Q_d and the fusion's Joseph form, equal
//! to the bit (but for the sign of a zero) to the dense formulas they were written as, which stay
//! here as the reference. The pattern of A is checked on every call and the result for
//! finiteness (0·∞ is not zero, and a non-finite input or an overflow always reaches the result);
//! anything else takes the dense formulas.

use nalgebra::{SMatrix, SVector};

mod sparsity;

use super::state::{Covariance, STATES, StateVector};
use crate::math::{Real, lit};
use sparsity::{
    Columns, F_ROWS, G_ROWS, JACOBIAN_FLAGS, Pattern, SQUARE_TERMS, as_is, has_pattern, times_transpose,
    transpose,
};

/// One substep of the covariance: P ← F·P·Fᵀ + Q_d, symmetrised, with F = I + A·h + A²h²/2,
/// Q_d = G·diag(q)·Gᵀ·h, G = I + A·h/2 (see [`super::filter::Filter::predict`]). Equal to
/// [`propagate_dense`] to the bit (but for the sign of a zero): by the pattern when `a` has it
/// and the result is finite, by the dense formula otherwise.
pub(super) fn propagate<T: Real>(p: &mut Covariance<T>, a: &Covariance<T>, density: &StateVector<T>, h: T) {
    let mut scratch = [[[T::zero(); STATES]; STATES]; 3];
    if has_pattern(&a.data.0, &JACOBIAN_FLAGS)
        && propagate_structured(&mut scratch, &p.data.0, &a.data.0, density, h)
    {
        p.data.0 = scratch[0];
    } else {
        *p = propagate_dense(p, a, density, h);
    }
}

/// [`propagate`] for an `a` of the Jacobian's pattern, into `scratch[0]`; whether that is
/// finite. The dense formula's operations, entry by entry, on the entries the pattern leaves. A
/// non-finite entry of P, A, G·Q or F·P would make the result non-finite: each product keeps its
/// diagonal's terms (j ∈ `rows[j]`), and the symmetrisation keeps every entry.
fn propagate_structured<T: Real>(
    scratch: &mut [Columns<T>; 3],
    p: &Columns<T>,
    a: &Columns<T>,
    density: &StateVector<T>,
    h: T,
) -> bool {
    let [s0, s1, s2] = scratch;
    let (half_h2, half_h) = (h * h * lit::<T>(0.5), h * lit::<T>(0.5));
    // F = I + A·h + A²·h²/2 as nalgebra adds it: (0 + a_ij·h) + (A²)_ij·h²/2 off the diagonal,
    // (1 + a_jj·h) + (A²)_jj·h²/2 on it; A·A = A·(Aᵀ)ᵀ, n_jk = a_kj.
    let mut f = [[T::zero(); STATES]; STATES];
    times_transpose(
        &mut f,
        a,
        |j, k| a[j][k],
        &SQUARE_TERMS,
        |j, aa, column| {
            for ((v, &a_ij), &aa_ij) in column.iter_mut().zip(&a[j]).zip(aa) {
                *v = (T::zero() + a_ij * h) + aa_ij * half_h2;
            }
            column[j] = (T::one() + a[j][j] * h) + aa[j] * half_h2;
        },
    );
    // G·Q, G = I + A·h/2 (as F), in s0.
    let g = |i: usize, k: usize| (if i == k { T::one() } else { T::zero() }) + a[k][i] * half_h;
    for (k, (column, &q)) in s0.iter_mut().zip(density.iter()).enumerate() {
        for (v, &a_ik) in column.iter_mut().zip(&a[k]) {
            *v = (T::zero() + a_ik * half_h) * q;
        }
        column[k] = g(k, k) * q;
    }
    // Q_d in s1. A state without process noise of its own (δ: its noise enters through δ̇)
    // leaves a zero column in G·Q (G being finite: else F, and the result, would not be).
    let noisy =
        density.iter().enumerate().fold(0u16, |m, (k, &q)| if q == T::zero() { m } else { m | (1 << k) });
    times_transpose(s1, s0, g, &G_ROWS.map(|row| row & noisy), |_, sum, column| *column = sum.map(|s| s * h));
    // F·P = (Pᵀ·Fᵀ)ᵀ (the sparsity of F is in its rows, which Fᵀ makes the combining weights),
    // then F·P·Fᵀ + Q_d in s2, as the dense formula adds them.
    transpose(s0, p);
    times_transpose(s2, s0, |j, k| f[k][j], &F_ROWS, as_is);
    transpose(s0, s2);
    times_transpose(
        s2,
        s0,
        |j, k| f[k][j],
        &F_ROWS,
        |j, sum, column| {
            for ((v, &s), &q) in column.iter_mut().zip(sum).zip(&s1[j]) {
                *v = s + q;
            }
        },
    );
    let mut finite = true;
    for (k, column) in s0.iter_mut().enumerate() {
        for (i, v) in column.iter_mut().enumerate() {
            *v = (s2[k][i] + s2[i][k]) * lit::<T>(0.5);
            finite &= v.is_finite();
        }
    }
    finite
}

/// [`propagate`] by dense products: the reference (and the path of anything outside the
/// pattern).
pub(super) fn propagate_dense<T: Real>(
    p: &Covariance<T>,
    a: &Covariance<T>,
    density: &StateVector<T>,
    h: T,
) -> Covariance<T> {
    let half_h2 = h * h * lit::<T>(0.5);
    let f = Covariance::<T>::identity() + a * h + (a * a) * half_h2;
    // Q_d = G·Q_c·Gᵀ·h with G = I + A·h/2: Q_c·h + (A·Q_c + Q_c·Aᵀ)·h²/2 to second order, and
    // positive semi-definite at any step (the plain expansion is not once A·h is large, as in a
    // yaw channel of 700 rad/s² per N·m).
    let g = Covariance::<T>::identity() + a * (h * lit::<T>(0.5));
    let gq = Covariance::<T>::from_fn(|i, j| g[(i, j)] * density[j]);
    let qd = gq * g.transpose() * h;
    let p = f * p * f.transpose() + qd;
    (p + p.transpose()) * lit::<T>(0.5)
}

/// Joseph's form of a fusion of the states `idx` (valid indices) with gain `k` and noise
/// variances `variance`: (I − K·H)·P·(I − K·H)ᵀ + K·R·Kᵀ, not yet symmetrised. Equal to
/// [`joseph_dense`] to the bit (but for the sign of a zero), as [`propagate`]: row i of I − K·H
/// is zero but on the diagonal and in the measured columns.
pub(super) fn joseph<T: Real, const M: usize>(
    p: &Covariance<T>,
    k: &SMatrix<T, STATES, M>,
    idx: &[usize; M],
    variance: &SVector<T, M>,
) -> Covariance<T> {
    let i_kh = identity_minus_kh(k, idx);
    let l = &i_kh.data.0;
    let measured = idx.iter().fold(0u16, |m, &j| m | (1 << j));
    let rows: Pattern = core::array::from_fn(|i| measured | (1 << i));
    let (mut pt, mut lpt) = ([[T::zero(); STATES]; STATES], [[T::zero(); STATES]; STATES]);
    transpose(&mut pt, &p.data.0);
    times_transpose(&mut lpt, &pt, |j, c| l[c][j], &rows, as_is);
    transpose(&mut pt, &lpt);
    let krk = k_r_kt(k, variance);
    let mut out = Covariance::zeros();
    times_transpose(
        &mut out.data.0,
        &pt,
        |j, c| l[c][j],
        &rows,
        |j, sum, column| {
            for ((v, &s), &r) in column.iter_mut().zip(sum).zip(&krk.data.0[j]) {
                *v = s + r;
            }
        },
    );
    if finite(&out) { out } else { joseph_dense(p, k, idx, variance) }
}

/// Whether every entry is finite, in one pass without early exits.
fn finite<T: Real>(m: &Covariance<T>) -> bool {
    m.as_slice().iter().fold(true, |ok, v| ok & v.is_finite())
}

/// [`joseph`] by dense products: the reference (and the path of a non-finite result).
pub(super) fn joseph_dense<T: Real, const M: usize>(
    p: &Covariance<T>,
    k: &SMatrix<T, STATES, M>,
    idx: &[usize; M],
    variance: &SVector<T, M>,
) -> Covariance<T> {
    let i_kh = identity_minus_kh(k, idx);
    i_kh * p * i_kh.transpose() + k_r_kt(k, variance)
}

/// I − K·H for H the selection of the states `idx`.
fn identity_minus_kh<T: Real, const M: usize>(k: &SMatrix<T, STATES, M>, idx: &[usize; M]) -> Covariance<T> {
    let mut i_kh = Covariance::<T>::identity();
    for (j, &col) in idx.iter().enumerate() {
        for i in 0..STATES {
            i_kh[(i, col)] -= k[(i, j)];
        }
    }
    i_kh
}

/// K·R·Kᵀ for R = diag(`variance`).
fn k_r_kt<T: Real, const M: usize>(k: &SMatrix<T, STATES, M>, variance: &SVector<T, M>) -> Covariance<T> {
    let kr = SMatrix::<T, STATES, M>::from_fn(|i, j| k[(i, j)] * variance[j]);
    kr * k.transpose()
}

#[cfg(test)]
mod tests {
    use nalgebra::{ArrayStorage, SMatrix, SVector};

    use super::sparsity::{JACOBIAN, JACOBIAN_FLAGS, has_pattern};
    use super::{joseph, joseph_dense, propagate, propagate_dense, propagate_structured};
    use crate::Torque;
    use crate::estimator::filter::{
        Covariance, DELTA_L, DELTA_R, DELTA_RATE_L, DELTA_RATE_R, HITCH_OFFSET, PHI_L, PHI_R, STATES,
        StateVector, THETA0, THETA1, V0, X, Y, jacobian,
    };
    use crate::math::{Real, lit};
    use crate::model::Model;

    /// Reproducible numbers, uniform in [−1, 1) (SplitMix64: no dependency).
    struct Draws(u64);

    impl Draws {
        fn next<T: Real>(&mut self) -> T {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            lit(((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
        }
    }

    /// Entry by entry `==`: two floats that are neither zero nor NaN are equal only with the same
    /// bits, so this is equality to the bit but for the sign of a zero.
    fn same<T: Real>(a: &Covariance<T>, b: &Covariance<T>) -> bool {
        a.iter().zip(b.iter()).all(|(x, y)| x == y)
    }

    /// A matrix of the Jacobian's pattern, entries over six decades (the yaw channel's is
    /// 700 rad/s² per N·m), with its unit entries δ̇ → δ.
    fn jacobian_like<T: Real>(d: &mut Draws) -> Covariance<T> {
        let mut a = Covariance::from_fn(|i, k| {
            let v: T = d.next::<T>() * lit::<T>(10.0).powf(d.next::<T>() * lit(3.0));
            if JACOBIAN[i] & (1 << k) != 0 { v } else { T::zero() }
        });
        a[(DELTA_R, DELTA_RATE_R)] = T::one();
        a[(DELTA_L, DELTA_RATE_L)] = T::one();
        a
    }

    /// A symmetric covariance, in half the draws with the wheel angles forgotten (their rows and
    /// columns zero, as the estimator leaves them without encoders).
    fn covariance<T: Real>(d: &mut Draws) -> Covariance<T> {
        let m = Covariance::<T>::from_fn(|_, _| d.next::<T>() * lit(0.1));
        let mut p = m * m.transpose();
        if d.next::<T>() > T::zero() {
            for i in [PHI_R, PHI_L] {
                p.row_mut(i).fill(T::zero());
                p.column_mut(i).fill(T::zero());
            }
        }
        p
    }

    /// Process noise as the estimator's: none of its own on δ.
    fn density<T: Real>(d: &mut Draws) -> StateVector<T> {
        StateVector::from_fn(|i, _| {
            let v = (d.next::<T>() + lit(1.5)) * lit(1e-3);
            if i == DELTA_R || i == DELTA_L { T::zero() } else { v }
        })
    }

    /// [`propagate`] of a copy.
    fn propagated<T: Real>(p: &Covariance<T>, a: &Covariance<T>, q: &StateVector<T>, h: T) -> Covariance<T> {
        let mut p = *p;
        propagate(&mut p, a, q, h);
        p
    }

    /// The structured path alone, if its result is finite.
    fn structured<T: Real>(
        p: &Covariance<T>,
        a: &Covariance<T>,
        q: &StateVector<T>,
        h: T,
    ) -> Option<Covariance<T>> {
        let mut scratch = [[[T::zero(); STATES]; STATES]; 3];
        propagate_structured(&mut scratch, &p.data.0, &a.data.0, q, h)
            .then(|| Covariance::from_data(ArrayStorage(scratch[0])))
    }

    fn prediction_matches<T: Real>(cases: usize) {
        let mut d = Draws(7);
        for _ in 0..cases {
            let (a, p, q) = (jacobian_like::<T>(&mut d), covariance::<T>(&mut d), density::<T>(&mut d));
            let h = (d.next::<T>() + lit(1.01)) * lit(0.0084);
            let dense = propagate_dense(&p, &a, &q, h);
            assert!(has_pattern(&a.data.0, &JACOBIAN_FLAGS));
            assert!(same(&structured(&p, &a, &q, h).expect("finite"), &dense));
            assert!(same(&propagated(&p, &a, &q, h), &dense));
        }
    }

    #[test]
    fn the_structured_prediction_is_the_dense_one_to_the_bit() {
        prediction_matches::<f64>(400);
        prediction_matches::<f32>(400);
    }

    #[test]
    fn an_entry_outside_the_pattern_is_caught_and_takes_the_dense_formula() {
        let mut d = Draws(11);
        let (p, q) = (covariance::<f64>(&mut d), density::<f64>(&mut d));
        // A zero column (x, φ), a rate that depends on no state (d0, δ̇) or on δ̇ alone (δ).
        for (i, k) in [(V0, X), (X, PHI_R), (HITCH_OFFSET, THETA1), (DELTA_RATE_R, V0), (DELTA_L, THETA0)] {
            let mut a = jacobian_like::<f64>(&mut d);
            a[(i, k)] = 0.3;
            assert!(!has_pattern(&a.data.0, &JACOBIAN_FLAGS));
            let dense = propagate_dense(&p, &a, &q, 0.0167);
            // What the pattern would give is wrong here; the check keeps it from being used.
            assert!(!same(&structured(&p, &a, &q, 0.0167).expect("finite"), &dense));
            assert!(same(&propagated(&p, &a, &q, 0.0167), &dense));
        }
    }

    #[test]
    fn a_non_finite_input_gives_the_dense_result() {
        let mut d = Draws(13);
        let (a, mut p, q) = (jacobian_like::<f64>(&mut d), covariance::<f64>(&mut d), density::<f64>(&mut d));
        p[(PHI_R, Y)] = f64::INFINITY;
        let bits = |m: &Covariance<f64>| m.map(f64::to_bits);
        assert_eq!(bits(&propagated(&p, &a, &q, 0.01)), bits(&propagate_dense(&p, &a, &q, 0.01)));
        let k = SMatrix::<f64, STATES, 2>::from_fn(|_, _| d.next());
        let r = SVector::<f64, 2>::new(1e-6, 2e-6);
        let idx = [PHI_R, PHI_L];
        assert_eq!(bits(&joseph(&p, &k, &idx, &r)), bits(&joseph_dense(&p, &k, &idx, &r)));
    }

    fn fusion_matches<T: Real, const M: usize>(idx: [usize; M], cases: usize) {
        let mut d = Draws(17);
        for _ in 0..cases {
            let p = covariance::<T>(&mut d);
            let k = SMatrix::<T, STATES, M>::from_fn(|_, _| d.next());
            let r = SVector::<T, M>::from_fn(|_, _| (d.next::<T>() + lit(1.5)) * lit(1e-6));
            assert!(same(&joseph(&p, &k, &idx, &r), &joseph_dense(&p, &k, &idx, &r)));
        }
    }

    #[test]
    fn the_structured_joseph_update_is_the_dense_one_to_the_bit() {
        fusion_matches::<f64, 4>([X, Y, THETA1, THETA0], 200);
        fusion_matches::<f64, 2>([PHI_R, PHI_L], 200);
        // Any order of the measured states.
        fusion_matches::<f64, 2>([THETA0, X], 200);
        fusion_matches::<f32, 4>([X, Y, THETA1, THETA0], 200);
    }

    fn jacobians_have_the_pattern<T: Real>(cases: usize) {
        let model = Model::<T>::paper();
        let mut d = Draws(19);
        let scale = [1.0, 1.0, 20.0, 20.0, 0.3, 3.0, 1.0, 1.0, 1.0, 1.0, 100.0, 100.0, 0.05];
        for _ in 0..cases {
            let x = StateVector::<T>::from_fn(|i, _| d.next::<T>() * lit(scale[i]));
            let tau = Torque::new(d.next(), d.next());
            let a = jacobian(&model, &x, &tau).unwrap_or_else(|e| panic!("{e:?}"));
            assert!(has_pattern(&a.data.0, &JACOBIAN_FLAGS), "{a}");
        }
    }

    /// The products skip by the pattern only after checking it, and fall back to the dense
    /// formula otherwise: the Jacobian must have it for the fast path to be the one taken.
    #[test]
    fn the_jacobian_has_the_pattern_the_products_assume() {
        jacobians_have_the_pattern::<f64>(300);
        jacobians_have_the_pattern::<f32>(300);
    }
}

//! The filter's prediction and fusion against the dense formulas they were first written as
//! (nalgebra's 13×13 products, a Jacobian of seven plain `rate` calls, RK4 with all four stages
//! evaluated): equal to the bit, but for the sign of a zero, in f64 and f32, over chains of
//! predictions and fusions of camera poses and encoder angles. The filter computes the same sums
//! in the sparsity of its matrices (`estimator/covariance.rs`); the simulator's summaries and
//! logs, and the README's tables from them, depend on it being the same numbers.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{SMatrix, SVector, Vector2, Vector4};
use ttwr_core::Torque;
use ttwr_core::estimator::filter::{
    Covariance, Filter, PHI_L, PHI_R, ProcessNoise, STATES, StateVector, THETA0, THETA1, X, Y, jacobian, rate,
};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::math::{Real, lit};
use ttwr_core::model::Model;

/// The prediction as first written.
fn predict_dense<T: Real>(
    f: &mut Filter<T>,
    model: &Model<T>,
    noise: &ProcessNoise<T>,
    dt_s: T,
    max_substep_s: T,
) {
    let steps = (dt_s / max_substep_s).ceil().max(T::one());
    let h = dt_s / steps;
    let n = steps.to_subset().unwrap_or(1.0) as u32;
    let half_h2 = h * h * lit::<T>(0.5);
    let tau = f.tau;
    for _ in 0..n.max(1) {
        let k1 = rate(model, &f.x, &tau).unwrap();
        let a = jacobian(model, &(f.x + k1 * (h * lit::<T>(0.5))), &tau).unwrap();
        let ff = Covariance::<T>::identity() + a * h + (a * a) * half_h2;
        let g = Covariance::<T>::identity() + a * (h * lit::<T>(0.5));
        let gq = SMatrix::<T, STATES, STATES>::from_fn(|i, j| g[(i, j)] * noise.density[j]);
        let qd = gq * g.transpose() * h;
        f.x = rk4_step(&f.x, &k1, h, &StepTimes::new(T::zero(), h), |_, x| rate(model, x, &tau)).unwrap();
        f.p = ff * f.p * ff.transpose() + qd;
        f.p = (f.p + f.p.transpose()) * lit::<T>(0.5);
    }
    f.t_s += dt_s;
}

/// The fusion as first written (never gated here).
fn fuse_dense<T: Real, const M: usize>(
    f: &mut Filter<T>,
    idx: [usize; M],
    y: &SVector<T, M>,
    variance: &SVector<T, M>,
) {
    let ph: SMatrix<T, STATES, M> = SMatrix::from_fn(|i, j| f.p[(i, idx[j])]);
    let s: SMatrix<T, M, M> = SMatrix::from_fn(|i, j| ph[(idx[i], j)]) + SMatrix::from_diagonal(variance);
    let chol = s.cholesky().unwrap();
    let k: SMatrix<T, STATES, M> = chol.solve(&ph.transpose()).transpose();
    f.x += k * y;
    let mut i_kh = Covariance::<T>::identity();
    for (j, &col) in idx.iter().enumerate() {
        for i in 0..STATES {
            i_kh[(i, col)] -= k[(i, j)];
        }
    }
    let kr = SMatrix::<T, STATES, M>::from_fn(|i, j| k[(i, j)] * variance[j]);
    let p = i_kh * f.p * i_kh.transpose() + kr * k.transpose();
    f.p = (p + p.transpose()) * lit::<T>(0.5);
}

/// Entry by entry `==`: for floats that are neither zero nor NaN, the same bits.
fn same<T: Real, const R: usize, const C: usize>(a: &SMatrix<T, R, C>, b: &SMatrix<T, R, C>) -> bool {
    a.iter().zip(b.iter()).all(|(u, v)| u == v)
}

/// Deterministic pseudo-noise in [−1, 1].
fn wobble(i: usize) -> f64 {
    ((i as f64 * 12.9898).sin() * 43_758.545_3).rem_euclid(1.0) * 2.0 - 1.0
}

fn chain_matches<T: Real>() {
    let model = Model::<T>::paper();
    let mut density = StateVector::<T>::from_element(lit(1e-6));
    density[4] = lit(4e-4);
    density[5] = lit(4e-2);
    density[6] = T::zero();
    density[7] = T::zero();
    let noise = ProcessNoise { density };
    let mut x = StateVector::<T>::zeros();
    x[THETA1] = lit(0.3);
    x[THETA0] = lit(0.5);
    let diagonal = [1e-8, 1e-8, 1e-6, 1e-6, 2.5e-5, 4e-4, 4e-4, 4e-4, 0.0, 0.0, 0.0, 0.0, 4e-4];
    let p = Covariance::from_diagonal(&StateVector::from_fn(|i, _| lit(diagonal[i])));
    let (tau, next_event, encoder_base) = (Torque::zeros(), 0, None);
    let mut filter = Filter { t_s: T::zero(), x, p, tau, next_event, encoder_base };
    let mut reference = filter;
    for step in 0..300 {
        let w = |k: usize| lit::<T>(wobble(7 * step + k));
        // Intervals of a fraction of a substep up to three of them, as events cut them.
        let dt = (w(0) + lit(1.05)) * lit(0.025);
        filter.tau = Torque::new(w(1) * lit(0.05), w(2) * lit(0.05));
        reference.tau = filter.tau;
        filter.predict(&model, &noise, dt, lit(0.0167)).unwrap();
        predict_dense(&mut reference, &model, &noise, dt, lit(0.0167));
        assert!(same(&filter.x, &reference.x) && same(&filter.p, &reference.p), "prediction {step}");
        if step % 3 == 0 {
            let y = Vector4::new(w(3) * lit(1e-4), w(4) * lit(1e-4), w(5) * lit(1e-3), w(6) * lit(1e-3));
            let variance = Vector4::new(lit(2.5e-9), lit(2.5e-9), lit(8e-7), lit(8e-7));
            filter.fuse([X, Y, THETA1, THETA0], &y, &variance, T::max_value().unwrap()).unwrap();
            fuse_dense(&mut reference, [X, Y, THETA1, THETA0], &y, &variance);
        } else {
            let y = Vector2::new(w(3) * lit(1e-3), w(4) * lit(1e-3));
            let variance = Vector2::new(lit(3e-6), lit(3e-6));
            filter.fuse([PHI_R, PHI_L], &y, &variance, T::max_value().unwrap()).unwrap();
            fuse_dense(&mut reference, [PHI_R, PHI_L], &y, &variance);
        }
        assert!(same(&filter.x, &reference.x) && same(&filter.p, &reference.p), "fusion {step}");
    }
}

#[test]
fn predictions_and_fusions_are_the_dense_formulas_to_the_bit() {
    chain_matches::<f64>();
    chain_matches::<f32>();
}

//! One extended Kalman filter over the augmented state of [`super`]: the nominal ν-form plant
//! driven by the applied torque, the lumped disturbance as a random walk and the two wheel
//! angles (docs/estimator.md, §2–§4). A [`Filter`] is a value (mean, covariance, time, the
//! torque in force): the estimator keeps two of them, one at the last fused camera frame and
//! one at the present.

use nalgebra::{SMatrix, SVector, Vector2};

use super::covariance;
pub use super::state::{
    Covariance, DELTA_L, DELTA_R, DELTA_RATE_L, DELTA_RATE_R, DIFFERENTIATED, HITCH_OFFSET, OMEGA0, PHI_L,
    PHI_R, STATES, StateVector, THETA0, THETA1, V0, X, Y,
};

use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::kinematics::{Trig, wheel_rates_from_nu};
use crate::math::{Real, lit};
use crate::model::Model;
use crate::plant::{PlantState, rates_nu};
use crate::{Configuration, Torque};

/// The rate ẋ = f(x, τ) of the augmented model: q̇ = S_ν(q)·ν, ν̇ = M̄1ν⁻¹(B̄ν(τ − δ) − M̄2ν·ν −
/// C̄ν) (the plant's own [`rates_nu`]), δ locally linear in time (dδ/dt = δ̇, dδ̇/dt = 0: a
/// slowly varying disturbance is tracked without lag), φ̇ = ((v0 + b·ω0)/r, (v0 − b·ω0)/r),
/// ḋ0 = 0; the model's d0 is the state's (kinematics (71) and dynamics alike).
///
/// # Errors
/// [`Error::Singular`] for a non-finite state.
#[inline]
pub fn rate<T: Real>(model: &Model<T>, x: &StateVector<T>, tau: &Torque<T>) -> Result<StateVector<T>, Error> {
    rate_with(&model.with_hitch_offset(x[HITCH_OFFSET]), &Trig::new(&configuration(x)), x, tau)
}

/// q of the state vector.
#[inline(always)]
fn configuration<T: Real>(x: &StateVector<T>) -> Configuration<T> {
    Configuration::new(x[X], x[Y], x[THETA1], x[THETA0])
}

/// [`rate`] with the model at x's d0 and the trigonometry of x's q given: the Jacobian's columns
/// that change neither share them with f(x).
#[inline(always)]
fn rate_with<T: Real>(
    model_at_x: &Model<T>,
    trig: &Trig<T>,
    x: &StateVector<T>,
    tau: &Torque<T>,
) -> Result<StateVector<T>, Error> {
    let q = configuration(x);
    let nu = Vector2::new(x[V0], x[OMEGA0]);
    let delta = Torque::new(x[DELTA_R], x[DELTA_L]);
    let r = rates_nu(model_at_x, trig, &PlantState { q, nu }, tau, &delta)?;
    let w = wheel_rates_from_nu(model_at_x, &nu);
    let mut out = StateVector::zeros();
    out.fixed_rows_mut::<4>(X).copy_from(&r.q_dot);
    out[V0] = r.nu_dot[0];
    out[OMEGA0] = r.nu_dot[1];
    out[DELTA_R] = x[DELTA_RATE_R];
    out[DELTA_L] = x[DELTA_RATE_L];
    out[PHI_R] = w[0];
    out[PHI_L] = w[1];
    Ok(out)
}

/// A = ∂f/∂x at (x, τ). f does not depend on x, y or φ: the columns of θ1, θ0, v0, ω0, δ_r,
/// δ_l and d0 are forward differences with step √ε·max(1, |x_j|) (√ε for the angles, in which f
/// is periodic; the optimal step of a forward
/// difference in the float type: a relative error of about 1e-8 in f64, 3e-4 in f32, far below
/// what a covariance needs; exact up to rounding for δ, in which f is linear), those of δ̇ the
/// identity into δ, the others zero. Seven evaluations of f besides f(x) itself.
///
/// # Errors
/// As [`rate`].
pub fn jacobian<T: Real>(
    model: &Model<T>,
    x: &StateVector<T>,
    tau: &Torque<T>,
) -> Result<Covariance<T>, Error> {
    jacobian_and_rate(model, x, tau).map(|(a, _)| a)
}

/// [`jacobian`] and f(x) (the rate it differences against), to the bit as [`jacobian`] and
/// [`rate`]: a column that changes neither an angle nor d0 reuses the trigonometry and the
/// model of f(x), which are the same values.
fn jacobian_and_rate<T: Real>(
    model: &Model<T>,
    x: &StateVector<T>,
    tau: &Torque<T>,
) -> Result<(Covariance<T>, StateVector<T>), Error> {
    let root_eps = T::default_epsilon().sqrt();
    let model_at_x = model.with_hitch_offset(x[HITCH_OFFSET]);
    let trig = Trig::new(&configuration(x));
    let base = rate_with(&model_at_x, &trig, x, tau)?;
    let mut a = Covariance::zeros();
    for j in DIFFERENTIATED {
        let mut plus = *x;
        // Angles count turns but f is periodic in them: their step is not scaled by |θ|.
        let scale = if j == THETA1 || j == THETA0 { T::one() } else { x[j].abs().max(T::one()) };
        let step = root_eps * scale;
        plus[j] += step;
        // The step actually taken (x + h rounds): dividing by it removes that error.
        let taken = plus[j] - x[j];
        let moved = match j {
            THETA1 | THETA0 => rate_with(&model_at_x, &Trig::new(&configuration(&plus)), &plus, tau)?,
            HITCH_OFFSET => rate_with(&model.with_hitch_offset(plus[HITCH_OFFSET]), &trig, &plus, tau)?,
            _ => rate_with(&model_at_x, &trig, &plus, tau)?,
        };
        let column = (moved - base) / taken;
        a.set_column(j, &column);
    }
    a[(DELTA_R, DELTA_RATE_R)] = T::one();
    a[(DELTA_L, DELTA_RATE_L)] = T::one();
    Ok((a, base))
}

/// Whether every value is finite: one pass without early exits over the contiguous storage, which
/// vectorises (the check runs after every prediction and fusion).
#[inline(always)]
fn finite<T: Real>(values: &[T]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// The most substeps one prediction may take (a longer one is an error, not a hang): 10⁶ s of
/// blindness at 1/60 s, far beyond any history.
pub const MAX_SUBSTEPS: u32 = 1 << 26;

/// One filter: the estimate at `t_s`, its covariance, the torque applied from `t_s` on, and the
/// sequence number of the first event it has not yet processed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filter<T> {
    /// The time of the estimate \[s\].
    pub t_s: T,
    /// The mean.
    pub x: StateVector<T>,
    /// The covariance.
    pub p: Covariance<T>,
    /// The torque in force from `t_s` on [N·m].
    pub tau: Torque<T>,
    /// The first event (sequence number) not yet applied to this filter.
    pub next_event: u64,
    /// The encoder counts the wheel-angle states are relative to, once an encoder reading was
    /// processed.
    pub encoder_base: Option<[i64; 2]>,
}

/// The process noise as continuous-time spectral densities, one per state (the diagonal of Q_c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessNoise<T> {
    /// The diagonal of Q_c, in the units of each state squared per second.
    pub density: StateVector<T>,
}

impl<T: Real> Filter<T> {
    /// Predicts over `dt_s` ≥ 0 with the torque in force, in substeps no longer than
    /// `max_substep_s`: the mean by the classical RK4 ([`rk4_step`]), the covariance by
    /// P ← F·P·Fᵀ + Q_d with F = I + A·h + A²h²/2 (A at the Euler midpoint of the substep) and
    /// Q_d = G·Q_c·Gᵀ·h, G = I + A·h/2 (the second-order Van Loan expansion in a form that stays
    /// positive semi-definite, so that a disturbance's uncertainty reaches ν and q within one
    /// substep). The products skip the terms that the sparsity of A makes zero and give the
    /// dense formula's numbers to the bit (`estimator/covariance.rs`) in about 0.6 of its time.
    ///
    /// # Errors
    /// As [`rate`].
    pub fn predict(
        &mut self,
        model: &Model<T>,
        noise: &ProcessNoise<T>,
        dt_s: T,
        max_substep_s: T,
    ) -> Result<(), Error> {
        if dt_s <= T::zero() {
            return Ok(());
        }
        if !(dt_s.is_finite() && max_substep_s.is_finite() && max_substep_s > T::zero()) {
            return Err(Error::NonFinite { what: "prediction interval or substep" });
        }
        let steps = (dt_s / max_substep_s).ceil().max(T::one());
        if steps > lit(MAX_SUBSTEPS as f64) {
            return Err(Error::InvalidParameter { name: "max_substep_s" });
        }
        let h = dt_s / steps;
        let n = steps.to_subset().unwrap_or(1.0) as u32;
        let tau = self.tau;
        for _ in 0..n.max(1) {
            let k1 = rate(model, &self.x, &tau)?;
            // A at the substep's midpoint: then F is the prediction's Jacobian to O(h³) (at the
            // start, F would miss the rate of change of A along the motion, an O(h²) error).
            let mid = self.x + k1 * (h * lit::<T>(0.5));
            let (a, k_mid) = jacobian_and_rate(model, &mid, &tau)?;
            // RK4's second stage is the rate at that same midpoint: f(mid) is reused for a stage
            // at exactly that state (bit for bit, the sign of a zero included), any other stage
            // is evaluated.
            let at_mid = |x: &StateVector<T>| {
                x.iter().zip(mid.iter()).all(|(u, v)| u == v && u.is_sign_negative() == v.is_sign_negative())
            };
            self.x = rk4_step(&self.x, &k1, h, &StepTimes::new(T::zero(), h), |_, x| {
                if at_mid(x) { Ok(k_mid) } else { rate(model, x, &tau) }
            })?;
            covariance::propagate(&mut self.p, &a, &noise.density, h);
        }
        if !(finite(self.x.as_slice()) && finite(self.p.as_slice())) {
            return Err(Error::NonFinite { what: "estimator prediction" });
        }
        self.t_s += dt_s;
        Ok(())
    }

    /// Fuses a measurement of the states `idx` with residual `y` (measurement minus
    /// prediction, angles already wrapped) and independent noise variances `variance`, unless
    /// its squared Mahalanobis distance d² = yᵀS⁻¹y exceeds `gate` (S = H·P·Hᵀ + R). Returns d²
    /// and whether it was fused. The covariance update is Joseph's form, which keeps P symmetric
    /// positive semi-definite in single precision.
    ///
    /// # Errors
    /// [`Error::Singular`] if S is not positive definite (a non-finite covariance).
    pub fn fuse<const M: usize>(
        &mut self,
        idx: [usize; M],
        y: &SVector<T, M>,
        variance: &SVector<T, M>,
        gate: T,
    ) -> Result<(T, bool), Error> {
        if idx.iter().any(|&i| i >= STATES) {
            return Err(Error::InvalidParameter { name: "measured state index" });
        }
        let ph: SMatrix<T, STATES, M> = SMatrix::from_fn(|i, j| self.p[(i, idx[j])]);
        let s: SMatrix<T, M, M> = SMatrix::from_fn(|i, j| ph[(idx[i], j)]) + SMatrix::from_diagonal(variance);
        let chol = s.cholesky().ok_or(Error::Singular { what: "innovation covariance S" })?;
        let s_inv_y = chol.solve(y);
        let d2 = y.dot(&s_inv_y);
        if !d2.is_finite() {
            return Err(Error::NonFinite { what: "innovation" });
        }
        if d2 > gate {
            return Ok((d2, false));
        }
        // K = P·Hᵀ·S⁻¹, solved rather than inverted.
        let k: SMatrix<T, STATES, M> = chol.solve(&ph.transpose()).transpose();
        let x = self.x + k * y;
        // Joseph: (I − KH)·P·(I − KH)ᵀ + K·R·Kᵀ.
        let p = covariance::joseph(&self.p, &k, &idx, variance);
        if !(finite(x.as_slice()) && finite(p.as_slice())) {
            return Err(Error::NonFinite { what: "estimate after a fusion" });
        }
        self.x = x;
        self.p = (p + p.transpose()) * lit::<T>(0.5);
        Ok((d2, true))
    }

    /// Keeps the hitch offset inside ±`half_d1_m` (half the trailer length, where the model
    /// stays meaningful): a fusion far from the linearisation can push the state beyond it, and
    /// a prediction with such a d0 diverges.
    pub fn bound_hitch_offset(&mut self, half_d1_m: T) {
        self.x[HITCH_OFFSET] = self.x[HITCH_OFFSET].clamp(-half_d1_m, half_d1_m);
    }
}

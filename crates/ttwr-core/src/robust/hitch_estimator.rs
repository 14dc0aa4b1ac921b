//! Online estimate of the hitch offset d0 (docs/robust.md, §6).
//!
//! The trailer's yaw rate with the hitch a distance d0 behind the tractor axle is
//! d1·θ̇1 = v0·sin ψ − d0·ω0·cos ψ (`kinematics::angle_rates_nu`). Integrated over a window
//! [t_a, t_b] of about one second this is one linear measurement of d0 that needs no derivative
//! of the measured heading (differencing a camera's θ1 every 33 ms would amplify its noise
//! thirtyfold):
//!
//!   y = ∫ v0·sin ψ dt − d1·(θ1(t_b) − θ1(t_a)) = d0·∫ ω0·cos ψ dt = d0·φ
//!
//! (integrals by the trapezoidal rule over the samples). d̂0 is its least-squares solution with
//! exponential forgetting (time constant T_f): P ← λP + φ², Q ← λQ + φy, d̂0 = Q/P,
//! λ = e^(−W/T_f) per window of length W, once P has seen enough turning (P ≥ (φ_min·W)²·T_f/W,
//! a yaw rate of φ_min = 0.05 rad/s held for about T_f), projected onto |d̂0| ≤ d1/2. The estimate
//! that the kinematic law uses is faded in between 2 and 4 mm
//! ([`HitchEstimator::offset_in_use_m`]): an on-axle robot keeps the paper's law exactly.

use crate::math::{Real, lit, wrap_angle};
use nalgebra::Vector2;

/// An estimate d̂0 as the kinematic law uses it: faded in linearly between 2 mm and 4 mm, so
/// that noise around an on-axle hitch leaves the law exactly the paper's (this estimator's and
/// the state estimator's d̂0 alike).
pub fn faded_offset_m<T: Real>(estimate_m: T) -> T {
    let (lo, hi): (T, T) = (lit(0.002), lit(0.004));
    let weight = ((estimate_m.abs() - lo) / (hi - lo)).clamp(T::zero(), T::one());
    estimate_m * weight
}

/// The integration window W \[s\].
pub const WINDOW_S: f64 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Last<T> {
    t_s: T,
    theta1_rad: T,
    /// v0·sin ψ.
    drive: T,
    /// ω0·cos ψ.
    regressor: T,
}

/// The running window: its start and the integrals so far.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window<T> {
    start_s: T,
    /// ∫ v0·sin ψ dt.
    drive_integral: T,
    /// ∫ ω0·cos ψ dt.
    regressor_integral: T,
    /// θ1 unwrapped along the window (sum of wrapped sample-to-sample changes).
    theta1_change_rad: T,
}

/// The estimator's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HitchEstimator<T> {
    forgetting_s: T,
    d1_m: T,
    information: T,
    correlation: T,
    estimate_m: T,
    last: Option<Last<T>>,
    window: Option<Window<T>>,
}

impl<T: Real> HitchEstimator<T> {
    /// A new estimator starting from `prior_m` (validated by the caller: finite, |prior| ≤ d1/2).
    pub fn new(prior_m: T, forgetting_s: T, d1_m: T) -> Self {
        Self {
            forgetting_s,
            d1_m,
            information: T::zero(),
            correlation: T::zero(),
            estimate_m: prior_m,
            last: None,
            window: None,
        }
    }

    /// The current estimate d̂0 \[m\].
    pub fn estimate_m(&self) -> T {
        self.estimate_m
    }

    /// The offset the kinematic law uses: d̂0 faded in linearly between 2 mm and 4 mm, so that
    /// noise around an on-axle hitch leaves the law exactly the paper's.
    pub fn offset_in_use_m(&self) -> T {
        faded_offset_m(self.estimate_m)
    }

    /// Pauses the estimate at rest (inside a stop window): the running window is dropped and the
    /// next [`HitchEstimator::update`] opens a new one, so that a dwell neither enters the
    /// integrals nor forgets (through λ) what was learnt before it; d̂0 and its information are
    /// kept.
    pub fn pause(&mut self) {
        self.last = None;
        self.window = None;
    }

    /// Processes the sample at `t_s` with the measured θ1, sin ψ, cos ψ and ν.
    pub fn update(&mut self, t_s: T, theta1_rad: T, sin_psi: T, cos_psi: T, nu: &Vector2<T>) {
        let now = Last { t_s, theta1_rad, drive: nu[0] * sin_psi, regressor: nu[1] * cos_psi };
        if !(t_s.is_finite() && now.drive.is_finite() && now.regressor.is_finite() && theta1_rad.is_finite())
        {
            return;
        }
        let Some(last) = self.last.replace(now) else {
            self.window = Some(Self::open(&now));
            return;
        };
        let h = t_s - last.t_s;
        let Some(mut w) = self.window else {
            self.window = Some(Self::open(&now));
            return;
        };
        if h <= T::zero() {
            return;
        }
        let half: T = lit(0.5);
        w.drive_integral += (last.drive + now.drive) * half * h;
        w.regressor_integral += (last.regressor + now.regressor) * half * h;
        w.theta1_change_rad += wrap_angle(theta1_rad - last.theta1_rad);
        let length = t_s - w.start_s;
        if length < lit(WINDOW_S) {
            self.window = Some(w);
            return;
        }
        let phi = w.regressor_integral;
        let y = w.drive_integral - self.d1_m * w.theta1_change_rad;
        let lambda = (-length / self.forgetting_s).exp();
        self.information = self.information * lambda + phi * phi;
        self.correlation = self.correlation * lambda + phi * y;
        // Enough turning: a yaw rate of φ_min held over about one forgetting time.
        let turning: T = lit::<T>(0.05) * length;
        if self.information >= turning * turning * self.forgetting_s / length {
            let max = self.d1_m * half;
            self.estimate_m = (self.correlation / self.information).clamp(-max, max);
        }
        self.window = Some(Self::open(&now));
    }

    fn open(at: &Last<T>) -> Window<T> {
        Window {
            start_s: at.t_s,
            drive_integral: T::zero(),
            regressor_integral: T::zero(),
            theta1_change_rad: T::zero(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact trailer kinematics with a known d0 under a turning tractor: the estimate converges.
    #[test]
    fn converges_to_the_true_offset_and_ignores_an_on_axle_hitch() {
        for (d0, h) in [(0.04_f64, 0.001_f64), (0.04, 0.033), (0.0, 0.033), (-0.03, 0.01)] {
            let d1 = 0.17;
            let mut est = HitchEstimator::new(0.0, 5.0, d1);
            let (mut th1, mut th0) = (0.3_f64, 0.5_f64);
            let mut t = 0.0_f64;
            // Fine Euler substeps for the "true" motion between samples.
            let sub = 100;
            for _ in 0..((30.0 / h) as usize) {
                let nu = Vector2::new(0.05, 0.4 * (0.7 * t).sin());
                let psi = th0 - th1;
                est.update(t, th1, psi.sin(), psi.cos(), &nu);
                for _ in 0..sub {
                    let nu = Vector2::new(0.05, 0.4 * (0.7 * t).sin());
                    let psi = th0 - th1;
                    let dt = h / sub as f64;
                    th1 += (nu[0] * psi.sin() - d0 * nu[1] * psi.cos()) / d1 * dt;
                    th0 += nu[1] * dt;
                    t += dt;
                }
            }
            assert!((est.estimate_m() - d0).abs() < 2e-3, "d0 = {d0}, h = {h}: {}", est.estimate_m());
            if d0 == 0.0 {
                assert_eq!(est.offset_in_use_m(), 0.0);
            } else {
                assert!((est.offset_in_use_m() - d0).abs() < 2e-3);
            }
        }
    }

    /// The camera's heading noise (0.5 mrad on θ1) must not make an on-axle robot look
    /// off-axle: the estimate stays below the 2 mm where the law starts using it.
    #[test]
    fn heading_noise_does_not_fake_an_offset() {
        let d1 = 0.17;
        let h = 0.033;
        let mut est = HitchEstimator::new(0.0_f64, 5.0, d1);
        let (mut th1, mut th0) = (0.3_f64, 0.5_f64);
        let mut t = 0.0_f64;
        // A deterministic pseudo-random sequence (no allocation, no dependency).
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut noise = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 0.87e-3 // uniform, σ = 0.5 mrad
        };
        let mut worst = 0.0_f64;
        for _ in 0..((60.0 / h) as usize) {
            let nu = Vector2::new(0.05, 0.4 * (0.7 * t).sin());
            let psi = th0 - th1;
            est.update(t, th1 + noise(), psi.sin(), psi.cos(), &nu);
            worst = worst.max(est.estimate_m().abs());
            for _ in 0..100 {
                let psi = th0 - th1;
                let dt = h / 100.0;
                th1 += nu[0] * psi.sin() / d1 * dt;
                th0 += nu[1] * dt;
                t += dt;
            }
        }
        assert!(worst < 2e-3, "worst estimate {worst} m");
        assert_eq!(est.offset_in_use_m(), 0.0);
    }

    #[test]
    fn no_turning_no_estimate() {
        let mut est = HitchEstimator::new(0.01_f64, 5.0, 0.17);
        for k in 0..1000 {
            est.update(k as f64 * 0.033, 0.2, 0.0, 1.0, &Vector2::new(0.05, 0.0));
        }
        assert_eq!(est.estimate_m(), 0.01, "straight driving carries no information about d0");
    }
}

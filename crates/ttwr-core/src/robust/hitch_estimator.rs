//! Online estimate of the hitch offset d0 (docs/robust.md, §6).
//!
//! The trailer's yaw rate with the hitch a distance d0 behind the tractor axle is
//! d1·θ̇1 = v0·sin ψ − d0·ω0·cos ψ (`kinematics::angle_rates_nu`). Between two samples the change
//! of the measured θ1 gives the mean θ̇1; with the trapezoidal means of v0·sin ψ and ω0·cos ψ over
//! the same period this is one linear measurement of d0:
//!
//!   y = ⟨v0·sin ψ⟩ − d1·Δθ1/h = d0·⟨ω0·cos ψ⟩ = d0·φ,
//!
//! and d̂0 is its least-squares solution with exponential forgetting (time constant T_f):
//! P ← λP + φ², Q ← λQ + φy, d̂0 = Q/P, λ = e^(−h/T_f), once P has seen enough turning
//! (P ≥ φ_min²·T_f/h, i.e. a yaw rate of φ_min held for about one time constant). It is projected
//! onto |d̂0| ≤ d1/2. The estimate that the kinematic law uses is faded in between 2 and 4 mm
//! ([`HitchEstimator::offset_in_use_m`]): an on-axle robot keeps the paper's law exactly.

use crate::math::{Real, lit, wrap_angle};
use nalgebra::Vector2;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Last<T> {
    t_s: T,
    theta1_rad: T,
    /// v0·sin ψ.
    drive: T,
    /// ω0·cos ψ.
    regressor: T,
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
        }
    }

    /// The current estimate d̂0 [m].
    pub fn estimate_m(&self) -> T {
        self.estimate_m
    }

    /// The offset the kinematic law uses: d̂0 faded in linearly between 2 mm and 4 mm, so that
    /// round-off around an on-axle hitch leaves the law exactly the paper's.
    pub fn offset_in_use_m(&self) -> T {
        let (lo, hi): (T, T) = (lit(0.002), lit(0.004));
        let weight = ((self.estimate_m.abs() - lo) / (hi - lo)).clamp(T::zero(), T::one());
        self.estimate_m * weight
    }

    /// Processes the sample at `t_s` with the measured θ1, hitch angle terms sin ψ, cos ψ and ν.
    pub fn update(&mut self, t_s: T, theta1_rad: T, sin_psi: T, cos_psi: T, nu: &Vector2<T>) {
        let now = Last { t_s, theta1_rad, drive: nu[0] * sin_psi, regressor: nu[1] * cos_psi };
        let Some(last) = self.last.replace(now) else { return };
        let h = t_s - last.t_s;
        if !h.is_finite() || h <= T::zero() {
            return;
        }
        let half: T = lit(0.5);
        let phi = (last.regressor + now.regressor) * half;
        let y = (last.drive + now.drive) * half - self.d1_m * wrap_angle(theta1_rad - last.theta1_rad) / h;
        if !(phi.is_finite() && y.is_finite()) {
            return;
        }
        let lambda = (-h / self.forgetting_s).exp();
        self.information = self.information * lambda + phi * phi;
        self.correlation = self.correlation * lambda + phi * y;
        // Enough turning: a yaw rate of 0.05 rad/s held over about one forgetting time.
        let phi_min: T = lit(0.05);
        if self.information >= phi_min * phi_min * self.forgetting_s / h {
            let max = self.d1_m * half;
            self.estimate_m = (self.correlation / self.information).clamp(-max, max);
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

    #[test]
    fn no_turning_no_estimate() {
        let mut est = HitchEstimator::new(0.01_f64, 5.0, 0.17);
        for k in 0..1000 {
            est.update(k as f64 * 0.033, 0.2, 0.0, 1.0, &Vector2::new(0.05, 0.0));
        }
        assert_eq!(est.estimate_m(), 0.01, "straight driving carries no information about d0");
    }
}

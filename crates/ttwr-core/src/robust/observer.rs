//! The discrete-time disturbance observer of the robust controller (docs/robust.md, §3).
//!
//! The plant in tractor velocities ν = (v0, ω0) is M̄1ν(q)·ν̇ + M̄2ν(q, ν)·ν + C̄ν(q, ν) =
//! B̄ν(q)·(τ − δ), where δ [N·m per wheel] lumps everything the nominal model misses: the
//! torque-level disturbance D of (33), the effect of mass and inertia errors, of an unmodelled
//! hitch offset, and of the zero-order hold itself. Over one sample period h with the torque τ_k
//! held, the Euler model gives the δ that explains the measured change of ν:
//!
//!   δ_k = τ_k − B̄ν⁻¹(M̄1ν·(ν_{k+1} − ν_k)/h + M̄2ν·ν_k + C̄ν)   (all terms at sample k),
//!
//! The measurement is the mean of δ over the period, i.e. δ near the middle of the period. The
//! disturbance is modelled as locally linear in time (δ, δ̇), and a steady-state α–β filter —
//! the discrete Kalman filter of that model — tracks it:
//!
//!   predict  δ̂⁻ = δ̂ + h·δ̂̇,            r = δ_k − δ̂⁻,
//!   correct  δ̂ = δ̂⁻ + α·r,  δ̂̇ = δ̂̇ + (β/h)·r,   α = 1 − p², β = (1 − p)²,  p = e^(−ω_o·h),
//!
//! which places both poles of the estimation error at p: the exact discretisation of a
//! continuous-time observer with a double pole at −ω_o, at any period h (1 ms or 33 ms), never an
//! unstable forward-Euler step. A ramp (and so a constant) disturbance is tracked without
//! steady-state error. The torque to cancel over the coming period is the estimate one period
//! ahead of the last measurement, δ̂ + h·δ̂̇ ([`DisturbanceObserver::compensation_nm`]),
//! projected onto |δ_i| ≤ δ_max. The observer is driven by the torque actually applied (after
//! allocation), so saturation cannot wind it up; the rate estimate is bounded by δ_max/h·(1 − p)
//! per sample and the estimate itself by its projection.

use nalgebra::{Matrix2, Vector2};

use crate::Torque;
use crate::math::Real;

/// One correction of the observer: the raw measurement δ_k, its innovation δ_k − (δ̂ + h·δ̂̇)
/// and the gains (α, β) used for the period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correction<T> {
    /// The raw one-period measurement δ_k [N·m].
    pub measured_nm: Torque<T>,
    /// The innovation against the prediction [N·m].
    pub innovation_nm: Torque<T>,
    /// (α, β) of the period.
    pub gains: (T, T),
}

/// What the observer keeps of sample k to process sample k + 1.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending<T> {
    t_s: T,
    nu: Vector2<T>,
    tau_applied: Torque<T>,
    /// G = B̄ν⁻¹M̄1ν at sample k.
    gain: Matrix2<T>,
    /// h = B̄ν⁻¹(M̄2ν·ν + C̄ν) at sample k.
    bias: Vector2<T>,
}

/// The observer's state: the estimate δ̂ and what it needs of the last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceObserver<T> {
    bandwidth_radps: T,
    max_abs_nm: T,
    estimate_nm: Torque<T>,
    rate_nmps: Torque<T>,
    /// The period of the last correction [s] (for the one-period-ahead compensation).
    last_period_s: T,
    pending: Option<Pending<T>>,
}

impl<T: Real> DisturbanceObserver<T> {
    /// A new observer with δ̂ = 0 (`bandwidth_radps` and `max_abs_nm` validated by the caller).
    pub fn new(bandwidth_radps: T, max_abs_nm: T) -> Self {
        Self {
            bandwidth_radps,
            max_abs_nm,
            estimate_nm: Torque::zeros(),
            rate_nmps: Torque::zeros(),
            last_period_s: T::zero(),
            pending: None,
        }
    }

    /// The current estimate δ̂ of the mean disturbance over the last period [N·m per wheel,
    /// (right, left)].
    pub fn estimate_nm(&self) -> &Torque<T> {
        &self.estimate_nm
    }

    /// The estimated rate δ̂̇ [N·m/s].
    pub fn rate_nmps(&self) -> &Torque<T> {
        &self.rate_nmps
    }

    /// The torque to cancel over the coming period: δ̂ + h·δ̂̇, within ±δ_max.
    pub fn compensation_nm(&self) -> Torque<T> {
        let max = self.max_abs_nm;
        (self.estimate_nm + self.rate_nmps * self.last_period_s).map(|v| v.clamp(-max, max))
    }

    /// The gains (α, β) of the α–β filter for a period `h_s`: both error poles at e^(−ω_o·h).
    pub fn gains_for_period(&self, h_s: T) -> (T, T) {
        let p = (-self.bandwidth_radps * h_s).exp();
        let one = T::one();
        (one - p * p, (one - p) * (one - p))
    }

    /// Processes the measurement ν at `t_s` against the last recorded sample and updates δ̂.
    /// Returns the raw one-period measurement δ_k, if there was a previous sample.
    pub fn correct(&mut self, t_s: T, nu: &Vector2<T>) -> Option<Torque<T>> {
        self.correct_detailed(t_s, nu).map(|c| c.measured_nm)
    }

    /// [`DisturbanceObserver::correct`], returning also the innovation and the gains of the
    /// period (what the inertia estimate learns from, `inertia_adapter`).
    pub fn correct_detailed(&mut self, t_s: T, nu: &Vector2<T>) -> Option<Correction<T>> {
        let p = self.pending.take()?;
        let h = t_s - p.t_s;
        if !h.is_finite() || h <= T::zero() {
            // Same instant (or time went back): nothing to learn; keep the sample for later.
            self.pending = Some(p);
            return None;
        }
        let measured = p.tau_applied - p.gain * ((nu - p.nu) / h) - p.bias;
        if !measured.iter().all(|v| v.is_finite()) {
            return None;
        }
        let (alpha, beta) = self.gains_for_period(h);
        let predicted = self.estimate_nm + self.rate_nmps * h;
        let residual = measured - predicted;
        let max = self.max_abs_nm;
        self.estimate_nm = (predicted + residual * alpha).map(|v| v.clamp(-max, max));
        // The rate can never need to exceed what crosses the whole range in one period.
        let max_rate = max / h;
        self.rate_nmps = (self.rate_nmps + residual * (beta / h)).map(|v| v.clamp(-max_rate, max_rate));
        self.last_period_s = h;
        Some(Correction { measured_nm: measured, innovation_nm: residual, gains: (alpha, beta) })
    }

    /// Records sample k: the measured ν, the torque applied from now on, and the model terms
    /// G = B̄ν⁻¹M̄1ν and h = B̄ν⁻¹(M̄2ν·ν + C̄ν) at this sample.
    pub fn record(
        &mut self,
        t_s: T,
        nu: &Vector2<T>,
        tau_applied: &Torque<T>,
        gain: &Matrix2<T>,
        bias: &Vector2<T>,
    ) {
        self.pending = Some(Pending { t_s, nu: *nu, tau_applied: *tau_applied, gain: *gain, bias: *bias });
    }

    /// Forgets the last sample (the next [`DisturbanceObserver::correct`] learns nothing), e.g.
    /// after a measurement gap.
    pub fn forget_sample(&mut self) {
        self.pending = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant ν̇ = G⁻¹(τ − δ(t) − h) integrated with the same Euler model, so that each raw
    /// measurement is exactly δ at the start of its period.
    fn run(
        h: f64,
        bandwidth: f64,
        delta: impl Fn(f64) -> Torque<f64>,
        samples: usize,
    ) -> Vec<(f64, Torque<f64>)> {
        let mut obs = DisturbanceObserver::<f64>::new(bandwidth, 10.0);
        let gain = Matrix2::new(0.02, 0.001, 0.001, 0.004);
        let bias = Vector2::new(0.01, -0.02);
        let gain_inv = gain.try_inverse().unwrap();
        let mut nu = Vector2::new(0.05, 0.1);
        let tau = Torque::new(0.1, 0.2);
        let mut t = 0.0;
        let mut errors = Vec::new();
        for _ in 0..samples {
            obs.correct(t, &nu);
            errors.push((t, obs.estimate_nm() - delta(t - h)));
            obs.record(t, &nu, &tau, &gain, &bias);
            nu += gain_inv * (tau - delta(t) - bias) * h;
            t += h;
        }
        errors
    }

    #[test]
    fn error_poles_are_at_the_designed_place() {
        for h in [0.001_f64, 0.033] {
            let obs = DisturbanceObserver::<f64>::new(50.0, 1.0);
            let (alpha, beta) = obs.gains_for_period(h);
            // Error dynamics of the α–β filter: [[1 − α, h(1 − α)], [−β/h, 1 − β]].
            let a = nalgebra::Matrix2::new(1.0 - alpha, h * (1.0 - alpha), -beta / h, 1.0 - beta);
            let trace = a.trace();
            let det = a.determinant();
            let p = (-50.0 * h).exp();
            assert!((trace - 2.0 * p).abs() < 1e-12 && (det - p * p).abs() < 1e-12, "h = {h}");
        }
    }

    #[test]
    fn constant_disturbance_converges_at_both_periods() {
        let delta = Torque::new(0.3, -0.6);
        for h in [0.001_f64, 0.033] {
            let n = (1.0 / h) as usize; // one second
            let errors = run(h, 50.0, |_| delta, n);
            let last = errors.last().unwrap().1.norm();
            assert!(last < 1e-9, "h = {h}: {last}");
        }
    }

    #[test]
    fn ramp_disturbance_has_no_steady_state_error() {
        let ramp = |t: f64| Torque::new(0.1 + 0.13 * t, -0.2 - 0.05 * t);
        for h in [0.001_f64, 0.033] {
            let errors = run(h, 50.0, ramp, (2.0 / h) as usize);
            let last = errors.last().unwrap().1.norm();
            assert!(last < 1e-8, "h = {h}: {last}");
        }
    }

    #[test]
    fn compensation_and_rate_are_bounded_under_any_measurement() {
        let mut obs = DisturbanceObserver::<f64>::new(1e3, 0.8);
        let g = Matrix2::identity();
        let mut t = 0.0;
        for k in 0..200 {
            obs.record(t, &Vector2::zeros(), &Torque::new(0.0, 0.0), &g, &Vector2::zeros());
            t += 0.01;
            // Velocity jumps that only huge, alternating disturbances could explain.
            let jump = if k % 3 == 0 { 1e3 } else { -50.0 };
            obs.correct(t, &Vector2::new(jump, -jump));
            assert!(obs.estimate_nm().iter().all(|v| v.abs() <= 0.8));
            assert!(obs.compensation_nm().iter().all(|v| v.abs() <= 0.8));
            assert!(obs.rate_nmps().iter().all(|v| v.abs() <= 0.8 / 0.01 + 1e-9));
        }
    }

    #[test]
    fn no_previous_sample_or_zero_period_learns_nothing() {
        let mut obs = DisturbanceObserver::<f64>::new(50.0, 1.0);
        assert!(obs.correct(0.0, &Vector2::new(1.0, 1.0)).is_none());
        let g = Matrix2::identity();
        obs.record(0.0, &Vector2::zeros(), &Torque::zeros(), &g, &Vector2::zeros());
        assert!(obs.correct(0.0, &Vector2::new(1.0, 1.0)).is_none());
        assert!(obs.correct(0.01, &Vector2::zeros()).is_some());
        assert_eq!(*obs.estimate_nm(), Torque::zeros());
    }
}

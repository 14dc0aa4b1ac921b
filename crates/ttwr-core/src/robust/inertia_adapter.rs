//! Online estimate of the plant's masses and inertias for the robust controller's inner loop
//! (docs/robust.md, §3.2).
//!
//! The reduced dynamics are linear in the inertial parameters p = (m0, m1, I0, I1): with the
//! geometry (d1, a0, a1, r, b) fixed, B̄ν⁻¹(M̄1ν·ν̇ + M̄2ν·ν + C̄ν) = Σ_j p_j·Y_j(q, ν, ν̇). Over one
//! period the observer measures δ_k = τ_k − Ĝ·a_k − b̂ (a_k = (ν_{k+1} − ν_k)/h, Ĝ and b̂ of the
//! model in use); a plant whose parameters differ by θ_j·p_j (θ relative) adds Σ_j θ_j·φ_j with
//! φ_j = p_j·(Y_j at (q_k, ν_k, a_k)). The observer's innovation r = δ_k − (δ̂ + h·δ̂̇) is what its
//! locally linear disturbance model could not predict: for a constant error θ̃ = θ − θ̂ it is
//! (Φ − Φ̂⁻)·θ̃ plus the disturbance's own surprise, where Φ̂⁻ is the prediction of Φ = [φ_1 … φ_4]
//! (2×4) by the same α–β filter. A normalised least-mean-squares step on that regressor,
//! Ψ = Φ − Φ̂⁻, learns θ:
//!
//!   θ̂ ← Π(θ̂ + γ·Ψᵀ·r / (μ + ‖Ψ‖²)),   γ = 1 − e^(−h/T_a),
//!
//! μ = (0.01 N·m)² so that nothing is learnt from a regressor below the noise, Π the box
//! θ_j ∈ [−0.75, 3] (a plant between a quarter and four times the model). A slowly varying Φ·θ̃
//! is predicted, and cancelled, by the observer itself and teaches nothing; correlating the
//! innovation with Φ instead attributed the case-1 torque step to the parameters (a plant 1.4×
//! the model learnt 0.25× and lost the path). What Ψ sees is the period-to-period surprise a
//! poorly damped inner loop shows on a plant lighter than the model — exactly the case the
//! adaptation is for (docs/robust.md, §3.1). The model in use is then p·(1 + θ̂):
//! Ĝ = G + Σ θ̂_j·∂G/∂θ_j, b̂ likewise, exactly, since both are linear in p (the derivative is
//! the difference to the model with p_j doubled). γ makes T_a a time constant at any period.

use nalgebra::{Matrix2, Vector2};

use crate::Configuration;
use crate::dynamics::{ReducedNu, inverse2};
use crate::error::Error;
use crate::kinematics::Trig;
use crate::math::{Real, lit};
use crate::model::Model;
use crate::params::VehicleParams;
use crate::robust::observer::Correction;

/// The number of parameters learnt: m0, m1, I0, I1.
pub const PARAMETERS: usize = 4;

/// Lower bound of each relative parameter error θ_j (the plant at least a quarter of the model).
pub const MIN_RELATIVE_ERROR: f64 = -0.75;

/// Upper bound of each θ_j (the plant at most four times the model).
pub const MAX_RELATIVE_ERROR: f64 = 3.0;

/// μ of the normalised step [N²·m²].
pub const REGULARISATION_NM2: f64 = 1e-4;

/// ∂G/∂θ_j and ∂b/∂θ_j at one sample, G = B̄ν⁻¹M̄1ν and b = B̄ν⁻¹(M̄2ν·ν + C̄ν).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivities<T> {
    /// ∂G/∂θ_j (in the units of G, N·m per rad/s² or per m/s²).
    pub gain: [Matrix2<T>; PARAMETERS],
    /// ∂b/∂θ_j \[N·m\].
    pub bias: [Vector2<T>; PARAMETERS],
}

/// The model's parameters with the j-th inertial parameter doubled.
fn doubled<T: Real>(p: &VehicleParams<T>, j: usize) -> VehicleParams<T> {
    let mut q = *p;
    let two: T = lit(2.0);
    match j {
        0 => q.m0_kg *= two,
        1 => q.m1_kg *= two,
        2 => q.i0_kgm2 *= two,
        _ => q.i1_kgm2 *= two,
    }
    q
}

/// G and b of `model` at (trig, ν).
///
/// # Errors
/// [`Error::Singular`] on a singular B̄ν (non-finite input only).
#[inline(always)]
pub fn gain_and_bias<T: Real>(
    model: &Model<T>,
    trig: &Trig<T>,
    nu: &Vector2<T>,
) -> Result<(Matrix2<T>, Vector2<T>), Error> {
    let reduced = ReducedNu::from_trig(model, trig, nu);
    let b_inv = inverse2(&reduced.bbar, "Bnu")?;
    Ok((b_inv * reduced.m1bar, b_inv * (reduced.m2bar * nu + reduced.cbar)))
}

/// ∂G/∂θ_j, ∂b/∂θ_j at (trig, ν) for the nominal `params`, whose G and b are given.
///
/// # Errors
/// As [`gain_and_bias`], and [`Model::new`] (never for validated parameters).
pub fn sensitivities<T: Real>(
    params: &VehicleParams<T>,
    trig: &Trig<T>,
    nu: &Vector2<T>,
    gain: &Matrix2<T>,
    bias: &Vector2<T>,
) -> Result<Sensitivities<T>, Error> {
    let mut s = Sensitivities { gain: [Matrix2::zeros(); PARAMETERS], bias: [Vector2::zeros(); PARAMETERS] };
    for j in 0..PARAMETERS {
        let (g, b) = gain_and_bias(&Model::new(doubled(params, j))?, trig, nu)?;
        s.gain[j] = g - gain;
        s.bias[j] = b - bias;
    }
    Ok(s)
}

/// What the adapter keeps of sample k to learn at sample k + 1 (the sensitivities there are
/// recomputed from q and ν when learning: a smaller state for every controller, the cost only
/// for one that adapts).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending<T> {
    t_s: T,
    q: Configuration<T>,
    nu: Vector2<T>,
}

/// The adapter's state: θ̂ and the last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertiaAdapter<T> {
    time_constant_s: T,
    relative_error: [T; PARAMETERS],
    /// The observer's α–β filter run on each regressor column φ_j: estimate and rate.
    regressor_estimate: [Vector2<T>; PARAMETERS],
    regressor_rate: [Vector2<T>; PARAMETERS],
    pending: Option<Pending<T>>,
}

impl<T: Real> InertiaAdapter<T> {
    /// θ̂ = 0 (the model as given), learning with time constant `time_constant_s` (> 0,
    /// validated by the caller).
    pub fn new(time_constant_s: T) -> Self {
        Self {
            time_constant_s,
            relative_error: [T::zero(); PARAMETERS],
            regressor_estimate: [Vector2::zeros(); PARAMETERS],
            regressor_rate: [Vector2::zeros(); PARAMETERS],
            pending: None,
        }
    }

    /// θ̂: the estimated relative error of (m0, m1, I0, I1) of the model; the plant's is
    /// p_j·(1 + θ̂_j).
    pub fn relative_error(&self) -> &[T; PARAMETERS] {
        &self.relative_error
    }

    /// G and b of the model in use, p·(1 + θ̂), from the nominal ones and their sensitivities.
    pub fn adjusted(
        &self,
        gain: &Matrix2<T>,
        bias: &Vector2<T>,
        s: &Sensitivities<T>,
    ) -> (Matrix2<T>, Vector2<T>) {
        let mut g = *gain;
        let mut b = *bias;
        for j in 0..PARAMETERS {
            g += s.gain[j] * self.relative_error[j];
            b += s.bias[j] * self.relative_error[j];
        }
        (g, b)
    }

    /// Learns from the observer's innovation `innovation_nm` of the period that ends at `t_s`
    /// with velocities `nu`, the observer's gains (α, β) for that period given (nothing without
    /// a previous sample).
    ///
    /// The innovation is what the observer's prediction missed: for a constant θ̃ = θ − θ̂ it is
    /// (Φ − Φ̂⁻)·θ̃ plus the disturbance's own surprise, Φ̂⁻ the prediction of Φ by the same
    /// α–β filter. So the regressor of the step is ψ = Φ − Φ̂⁻, the surprise of Φ, not Φ: a
    /// slowly varying Φ·θ̃ is cancelled by the observer anyway, and correlating it with the
    /// innovation would attribute every disturbance step to the parameters.
    ///
    /// # Errors
    /// As [`sensitivities`] at the recorded sample (non-finite input only).
    pub fn learn(
        &mut self,
        t_s: T,
        nu: &Vector2<T>,
        innovation_nm: &Vector2<T>,
        gains: (T, T),
        model: &Model<T>,
    ) -> Result<(), Error> {
        let Some(p) = self.pending.take() else { return Ok(()) };
        let h = t_s - p.t_s;
        if !(h.is_finite() && h > T::zero()) {
            return Ok(());
        }
        let trig = Trig::new(&p.q);
        let (gain, bias) = gain_and_bias(model, &trig, &p.nu)?;
        let sensitivities = sensitivities(model.params(), &trig, &p.nu, &gain, &bias)?;
        let a = (nu - p.nu) / h;
        let (alpha, beta) = gains;
        let psi: [Vector2<T>; PARAMETERS] = core::array::from_fn(|j| {
            let phi = sensitivities.gain[j] * a + sensitivities.bias[j];
            let predicted = self.regressor_estimate[j] + self.regressor_rate[j] * h;
            let surprise = phi - predicted;
            self.regressor_estimate[j] = predicted + surprise * alpha;
            self.regressor_rate[j] += surprise * (beta / h);
            surprise
        });
        let norm2 = psi.iter().fold(lit::<T>(REGULARISATION_NM2), |acc, f| acc + f.norm_squared());
        let gamma = T::one() - (-h / self.time_constant_s).exp();
        let (low, high) = (lit::<T>(MIN_RELATIVE_ERROR), lit::<T>(MAX_RELATIVE_ERROR));
        for (theta, surprise) in self.relative_error.iter_mut().zip(&psi) {
            let step = gamma * surprise.dot(innovation_nm) / norm2;
            if step.is_finite() {
                *theta = (*theta + step).clamp(low, high);
            }
        }
        Ok(())
    }

    /// One controller update's use of the adapter (kept out of line: a controller that does not
    /// adapt pays nothing for it): learns from the period that ends now (the observer's
    /// `correction`, if it made one), returns G and b of the model in use at (trig, ν) from the
    /// nominal `model`'s, and records this sample.
    ///
    /// # Errors
    /// As [`InertiaAdapter::learn`] and [`sensitivities`].
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn step(
        &mut self,
        t_s: T,
        q: &Configuration<T>,
        trig: &Trig<T>,
        nu: &Vector2<T>,
        correction: Option<&Correction<T>>,
        model: &Model<T>,
        gain: &Matrix2<T>,
        bias: &Vector2<T>,
    ) -> Result<(Matrix2<T>, Vector2<T>), Error> {
        if let Some(c) = correction {
            self.learn(t_s, nu, &c.innovation_nm, c.gains, model)?;
        }
        let s = sensitivities(model.params(), trig, nu, gain, bias)?;
        let adjusted = self.adjusted(gain, bias, &s);
        self.record(t_s, q, nu);
        Ok(adjusted)
    }

    /// Records sample k: its time, q and ν.
    pub fn record(&mut self, t_s: T, q: &Configuration<T>, nu: &Vector2<T>) {
        self.pending = Some(Pending { t_s, q: *q, nu: *nu });
    }

    /// Forgets the last sample (after a measurement gap).
    pub fn forget_sample(&mut self) {
        self.pending = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_and_bias_are_linear_in_the_inertial_parameters() {
        // G(p·(1 + θ)) = G(p) + Σ θ_j·∂G/∂θ_j exactly, at random states and θ.
        let params = VehicleParams::<f64>::paper();
        let mut seed = 7_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let q = Configuration::new(0.0, 0.0, 6.0 * uniform() - 3.0, 2.8 * uniform() - 1.4);
            let nu = Vector2::new(0.4 * uniform() - 0.2, 4.0 * uniform() - 2.0);
            let theta: [f64; 4] = core::array::from_fn(|_| 1.5 * uniform() - 0.6);
            let trig = Trig::new(&q);
            let (g, b) = gain_and_bias(&Model::new(params).unwrap(), &trig, &nu).unwrap();
            let s = sensitivities(&params, &trig, &nu, &g, &b).unwrap();
            let mut adapter = InertiaAdapter::new(1.0);
            adapter.relative_error = theta;
            let (g_lin, b_lin) = adapter.adjusted(&g, &b, &s);
            let mut plant = params;
            plant.m0_kg *= 1.0 + theta[0];
            plant.m1_kg *= 1.0 + theta[1];
            plant.i0_kgm2 *= 1.0 + theta[2];
            plant.i1_kgm2 *= 1.0 + theta[3];
            let (g_true, b_true) = gain_and_bias(&Model::new(plant).unwrap(), &trig, &nu).unwrap();
            assert!((g_lin - g_true).abs().max() < 1e-12 * (1.0 + g_true.abs().max()), "{g_lin} {g_true}");
            assert!((b_lin - b_true).abs().max() < 1e-12 * (1.0 + b_true.abs().max()));
        }
    }

    /// ν at sample k of a motion that excites the parameters: a smooth path plus a
    /// period-to-period jitter such as a poorly damped inner loop shows.
    fn exciting_nu(k: u32, h: f64) -> Vector2<f64> {
        let t = f64::from(k) * h;
        let mut z = u64::from(k).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
        z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let (u1, u2) =
            ((z >> 40) as f64 / (1u64 << 24) as f64, ((z >> 16) & 0xFF_FFFF) as f64 / (1u64 << 24) as f64);
        Vector2::new(
            0.1 + 0.05 * (2.1 * t).sin() + 0.01 * (u1 - 0.5),
            1.5 * (0.9 * t).cos() + 0.3 * (u2 - 0.5),
        )
    }

    /// Runs the adapter (T_a = 0.2 s) against the observer's α–β filter (ω_o = 50 rad/s at
    /// 33 ms) tracking y = Φ·(θ − θ̂) for `samples` samples of `nu_at`; returns θ̂ and the mean
    /// square of y over the first and the last 100 samples.
    fn adapt(
        theta: [f64; 4],
        samples: u32,
        nu_at: impl Fn(u32, f64) -> Vector2<f64>,
    ) -> ([f64; 4], f64, f64) {
        let params = VehicleParams::<f64>::paper();
        let mut adapter = InertiaAdapter::new(0.2);
        let h = 0.033_f64;
        let p = (-50.0_f64 * h).exp();
        let gains = (1.0 - p * p, (1.0 - p) * (1.0 - p));
        let (mut estimate, mut rate) = (Vector2::zeros(), Vector2::zeros());
        let (mut first, mut last) = (0.0, 0.0);
        for k in 0..samples {
            let t = f64::from(k) * h;
            let q = Configuration::new(0.0, 0.0, 0.3 * t, 0.6 * (1.3 * t).sin());
            let (nu, nu_next) = (nu_at(k, h), nu_at(k + 1, h));
            let trig = Trig::new(&q);
            let (g, b) = gain_and_bias(&Model::new(params).unwrap(), &trig, &nu).unwrap();
            let s = sensitivities(&params, &trig, &nu, &g, &b).unwrap();
            adapter.record(t, &q, &nu);
            let a = (nu_next - nu) / h;
            let error: [f64; 4] = core::array::from_fn(|j| theta[j] - adapter.relative_error[j]);
            let y = (0..4).fold(Vector2::zeros(), |acc, j| acc + (s.gain[j] * a + s.bias[j]) * error[j]);
            let predicted = estimate + rate * h;
            let innovation = y - predicted;
            estimate = predicted + innovation * gains.0;
            rate += innovation * (gains.1 / h);
            if k < 100 {
                first += y.norm_squared() / 100.0;
            } else if k >= samples - 100 {
                last += y.norm_squared() / 100.0;
            }
            adapter.learn(t + h, &nu_next, &innovation, gains, &Model::new(params).unwrap()).unwrap();
            assert!(adapter.relative_error.iter().all(|v| (-0.75..=3.0).contains(v)));
        }
        (adapter.relative_error, first, last)
    }

    #[test]
    fn learns_a_constant_parameter_error_from_exciting_motion() {
        // What the plant's torque needs is learnt — the tractor's mass and yaw inertia, which
        // dominate G, to within 5 % — and the unexplained torque (RMS) falls by more than seven
        // times; θ̂ stays in its box.
        let theta = [-0.4, 0.3, -0.35, 0.2];
        let (e, first, last) = adapt(theta, 3000, exciting_nu);
        assert!((e[0] - theta[0]).abs() < 0.05 && (e[2] - theta[2]).abs() < 0.05, "{e:?}");
        assert!(last < first / 50.0, "{last} vs {first}");
    }

    #[test]
    fn a_smooth_motion_teaches_nothing_the_observer_does_not_already_cancel() {
        // Without period-to-period surprise in Φ the observer predicts Φ·θ̃ itself; the
        // adapter then stays near the model rather than fitting the observer's residue.
        let smooth = |k: u32, h: f64| {
            let t = f64::from(k) * h;
            Vector2::new(0.1 + 0.05 * (2.1 * t).sin(), 1.5 * (0.9 * t).cos())
        };
        let (e, _, _) = adapt([-0.4, 0.3, -0.35, 0.2], 3000, smooth);
        assert!(e.iter().all(|v| v.abs() < 0.01), "{e:?}");
    }

    #[test]
    fn no_previous_sample_or_a_zero_period_learns_nothing() {
        let mut adapter = InertiaAdapter::<f64>::new(1.0);
        let model = Model::new(VehicleParams::paper()).unwrap();
        adapter.learn(1.0, &Vector2::new(1.0, 1.0), &Vector2::new(5.0, 5.0), (0.5, 0.5), &model).unwrap();
        assert_eq!(adapter.relative_error, [0.0; 4]);
        adapter.record(1.0, &Configuration::new(0.0, 0.0, 0.0, 0.2), &Vector2::zeros());
        adapter.learn(1.0, &Vector2::new(1.0, 1.0), &Vector2::new(5.0, 5.0), (0.5, 0.5), &model).unwrap();
        assert_eq!(adapter.relative_error, [0.0; 4]);
    }
}

//! The chain's closed loop: the true chain integrated in tractor velocities with the one RK4 of
//! [`crate::integrate`], a chain law evaluated at every stage (continuous) or once per
//! sample period with its torque held (sampled), an optional symmetric torque saturation.
//! No allocation: every step is reported to a callback.

use core::ops::{Add, Mul};

use nalgebra::{SVector, Vector2};

use super::dynamics::ChainReducedNu;
use super::kinematics::ChainTrig;
use super::law::ChainControlOutput;
use super::model::NTrailerModel;
use super::source::ChainLaw;
use crate::Torque;
use crate::closed_loop::Timing;
use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::math::{Real, lit};

/// The plant state: configuration q and tractor velocities ν = (v0, ω0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainState<T, const D: usize> {
    /// q = (x, y, θ_N, …, θ_0).
    pub q: SVector<T, D>,
    /// ν = (v0, ω0).
    pub nu: Vector2<T>,
}

impl<T: Real, const D: usize> Add for ChainState<T, D> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self { q: self.q + o.q, nu: self.nu + o.nu }
    }
}

impl<T: Real, const D: usize> Mul<T> for ChainState<T, D> {
    type Output = Self;
    fn mul(self, h: T) -> Self {
        Self { q: self.q * h, nu: self.nu * h }
    }
}

/// The chain's rate (q̇, ν̇) = (S_ν·ν, M̄1⁻¹(B̄τ − M̄2ν − C̄)) under the torque `tau`.
///
/// # Errors
/// [`Error::Singular`] on non-finite input.
pub fn chain_rate<T: Real, const N: usize, const D: usize>(
    plant: &NTrailerModel<T, N, D>,
    x: &ChainState<T, D>,
    t: &ChainTrig<T, D>,
    tau: &Torque<T>,
) -> Result<ChainState<T, D>, Error> {
    let reduced = ChainReducedNu::new(plant, t, &x.nu);
    Ok(ChainState { q: reduced.s_nu * x.nu, nu: reduced.nu_dot(&x.nu, tau)? })
}

/// When the controller acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainMode<T> {
    /// At every RK4 stage.
    Continuous,
    /// Once per period \[s\] (a multiple of the plant step), torque held in between.
    Sampled {
        /// The sampling period \[s\].
        period_s: T,
    },
}

/// One logged step: the time, the state at its start and the controller's output there
/// (the torque actually applied is `tau_applied`, after saturation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSample<T, const D: usize> {
    /// t \[s\].
    pub t_s: T,
    /// The state at t.
    pub state: ChainState<T, D>,
    /// The controller's output at t (for a sampled run: at the last sample instant).
    pub control: ChainControlOutput<T, D>,
    /// The torque applied to the plant [N·m].
    pub tau_applied: Torque<T>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainRunEnd<T> {
    /// The error that stopped the run early, with its time; `None` if it ran to the end.
    pub failure: Option<(T, Error)>,
    /// The number of steps integrated.
    pub steps_done: u64,
}

/// A chain closed loop: plant, controller (any [`ChainLaw`]: the cascade
/// [`super::law::ChainController`] or the LQ law [`super::lq_law::ChainLqController`]), mode,
/// saturation.
#[derive(Debug, Clone, Copy)]
pub struct ChainLoop<'a, T, const N: usize, const D: usize, C> {
    /// The true chain.
    pub plant: &'a NTrailerModel<T, N, D>,
    /// The controller (with its own nominal model).
    pub controller: &'a C,
    /// Continuous or sampled.
    pub mode: ChainMode<T>,
    /// |τ_i| ≤ this [N·m] where set.
    pub tau_max_nm: Option<T>,
}

impl<T: Real, const N: usize, const D: usize, C: ChainLaw<T, D>> ChainLoop<'_, T, N, D, C> {
    fn saturate(&self, tau: Torque<T>) -> Torque<T> {
        match self.tau_max_nm {
            Some(m) => tau.map(|v| v.clamp(-m, m)),
            None => tau,
        }
    }

    /// Runs from `x0` over `timing`, handing every step's start to `observe` (and the final
    /// state as a last sample). A controller or plant error ends the run and is reported in
    /// [`ChainRunEnd::failure`]; only `observe`'s errors are errors.
    ///
    /// # Errors
    /// The first error of `observe`.
    pub fn run<E>(
        &self,
        x0: ChainState<T, D>,
        timing: Timing<T>,
        mut observe: impl FnMut(&ChainSample<T, D>) -> Result<(), E>,
    ) -> Result<ChainRunEnd<T>, E> {
        let h = timing.dt_s;
        let steps_per_sample = match self.mode {
            ChainMode::Continuous => 1,
            ChainMode::Sampled { period_s } => {
                let ratio = (period_s / h).round();
                // A period shorter than a step samples every step.
                let n: f64 = nalgebra::try_convert(ratio).unwrap_or(1.0);
                if n >= 1.0 { n as u64 } else { 1 }
            }
        };
        let mut x = x0;
        let mut held: Option<ChainControlOutput<T, D>> = None;
        // The reference at a step's end is the next step's start (the same time, t_{k+1}):
        // evaluated once.
        let mut start_reference: Option<C::Reference> = None;
        for k in 0..=timing.steps {
            let start_s = timing.time_s(k);
            let times = StepTimes { start_s, mid_s: start_s + h * lit(0.5), end_s: timing.time_s(k + 1) };
            let trig = ChainTrig::new(&x.q);
            let control = match (self.mode, held) {
                (ChainMode::Sampled { .. }, Some(c)) if k % steps_per_sample != 0 => Ok(c),
                _ => match start_reference.take() {
                    Some(r) => Ok(r),
                    None => self.controller.law_reference(start_s),
                }
                .and_then(|r| self.controller.law_update(&r, &x.q, &trig, &x.nu)),
            };
            let control = match control {
                Ok(c) => c,
                Err(e) => return Ok(ChainRunEnd { failure: Some((times.start_s, e)), steps_done: k }),
            };
            held = Some(control);
            let tau = self.saturate(control.tau);
            observe(&ChainSample { t_s: times.start_s, state: x, control, tau_applied: tau })?;
            if k == timing.steps {
                break;
            }
            let k1 = match chain_rate(self.plant, &x, &trig, &tau) {
                Ok(r) => r,
                Err(e) => return Ok(ChainRunEnd { failure: Some((times.start_s, e)), steps_done: k }),
            };
            let stepped = match self.mode {
                ChainMode::Sampled { .. } => rk4_step(&x, &k1, h, &times, |_, s: &ChainState<T, D>| {
                    chain_rate(self.plant, s, &ChainTrig::new(&s.q), &tau)
                }),
                ChainMode::Continuous => {
                    let mid = self.controller.law_reference(times.mid_s);
                    let end = self.controller.law_reference(times.end_s);
                    match (mid, end) {
                        (Ok(mid), Ok(end)) => {
                            start_reference = Some(end);
                            rk4_step(&x, &k1, h, &times, |ts, s: &ChainState<T, D>| {
                                let r = if ts == times.end_s { &end } else { &mid };
                                let trig = ChainTrig::new(&s.q);
                                let c = self.controller.law_update(r, &s.q, &trig, &s.nu)?;
                                chain_rate(self.plant, s, &trig, &self.saturate(c.tau))
                            })
                        }
                        (Err(e), _) | (_, Err(e)) => Err(e),
                    }
                }
            };
            match stepped {
                Ok(next) if next.q.iter().chain(next.nu.iter()).all(|v| v.is_finite()) => x = next,
                Ok(_) => {
                    let e = Error::NonFinite { what: "chain plant state" };
                    return Ok(ChainRunEnd { failure: Some((times.end_s, e)), steps_done: k + 1 });
                }
                Err(e) => return Ok(ChainRunEnd { failure: Some((times.start_s, e)), steps_done: k }),
            }
        }
        Ok(ChainRunEnd { failure: None, steps_done: timing.steps })
    }
}

//! The chain's closed loop: the true chain integrated in tractor velocities with the one RK4 of
//! [`crate::integrate`], a chain law evaluated at every stage (continuous) or once per
//! sample period with its torque held (sampled), an optional symmetric torque saturation, run
//! by the engine of every closed loop ([`crate::closed_loop::engine`]): the same time grid,
//! sample schedule, failures and divergence limits as the single trailer's. No allocation:
//! every step is reported to a callback.

use core::num::NonZeroU64;
use core::ops::{Add, Mul};

use nalgebra::{SVector, Vector2};

use super::dynamics::ChainReducedNu;
use super::kinematics::ChainTrig;
use super::law::ChainControlOutput;
use super::model::NTrailerModel;
use super::source::ChainLaw;
use crate::Torque;
use crate::closed_loop::engine::{LoopSystem, Stop, drive};
use crate::closed_loop::{FailureCause, RunFailure, Timing};
use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::math::Real;
use crate::plant::{Divergence, DivergenceLimits};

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
    /// Why and when the run stopped early (the law refused a state, the plant's rates failed,
    /// the state left the [`DivergenceLimits`]), as a single-trailer run reports it; `None` if
    /// it ran to the end.
    pub failure: Option<RunFailure<T>>,
    /// The number of steps integrated.
    pub steps_done: u64,
}

/// A chain closed loop: plant, controller (any [`ChainLaw`]: the cascade
/// [`super::law::ChainController`] or the LQ law [`super::lq_law::ChainLqController`]), mode,
/// saturation and the limits beyond which a run has diverged.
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
    /// The tractor's speed, yaw rate and position beyond which the run has diverged (the
    /// single trailer's, applied to the tractor of the chain).
    pub limits: DivergenceLimits<T>,
}

impl<T: Real, const N: usize, const D: usize, C: ChainLaw<T, D>> ChainLoop<'_, T, N, D, C> {
    fn saturate(&self, tau: Torque<T>) -> Torque<T> {
        match self.tau_max_nm {
            Some(m) => tau.map(|v| v.clamp(-m, m)),
            None => tau,
        }
    }

    /// Plant steps per sample: the period over the step, rounded (every step in continuous
    /// mode, and for a period shorter than a step).
    fn per_sample(&self, dt_s: T) -> NonZeroU64 {
        match self.mode {
            ChainMode::Continuous => NonZeroU64::MIN,
            ChainMode::Sampled { period_s } => {
                let n: f64 = nalgebra::try_convert((period_s / dt_s).round()).unwrap_or(1.0);
                NonZeroU64::new(if n >= 1.0 { n as u64 } else { 1 }).unwrap_or(NonZeroU64::MIN)
            }
        }
    }

    /// Runs from `x0` over `timing` in the engine of the closed loops
    /// ([`crate::closed_loop::engine::drive`]), handing every step's start to `observe` (and the
    /// final state as a last sample). A controller or plant error, or a state beyond
    /// [`ChainLoop::limits`], ends the run and is reported in [`ChainRunEnd::failure`]; only
    /// `observe`'s errors are errors.
    ///
    /// # Errors
    /// The first error of `observe`.
    pub fn run<E>(
        &self,
        x0: ChainState<T, D>,
        timing: Timing<T>,
        observe: impl FnMut(&ChainSample<T, D>) -> Result<(), E>,
    ) -> Result<ChainRunEnd<T>, E> {
        let mut system = ChainSystem { run: self, observe, start_reference: None };
        let driven = drive(&mut system, &timing, self.per_sample(timing.dt_s), x0)?;
        Ok(ChainRunEnd { failure: driven.failure, steps_done: driven.steps_done })
    }
}

/// The chain loop as the engine runs it: the loop's configuration, the observer, and in
/// continuous mode the reference at the step's end, which is the next step's start (the same
/// time, t_{k+1}: evaluated once).
struct ChainSystem<'r, 'a, T, const N: usize, const D: usize, C: ChainLaw<T, D>, F> {
    run: &'r ChainLoop<'a, T, N, D, C>,
    observe: F,
    start_reference: Option<C::Reference>,
}

impl<T, const N: usize, const D: usize, C, F, E> LoopSystem<T> for ChainSystem<'_, '_, T, N, D, C, F>
where
    T: Real,
    C: ChainLaw<T, D>,
    F: FnMut(&ChainSample<T, D>) -> Result<(), E>,
{
    type State = ChainState<T, D>;
    /// The state's trigonometry.
    type Step = ChainTrig<T, D>;
    /// The law's output and the torque applied.
    type Held = (ChainControlOutput<T, D>, Torque<T>);
    type Error = E;

    fn begin(&mut self, _k: u64, _t: T, x: &ChainState<T, D>) -> Result<ChainTrig<T, D>, Stop<T, E>> {
        Ok(ChainTrig::new(&x.q))
    }

    fn sample(
        &mut self,
        _k: u64,
        t: T,
        x: &ChainState<T, D>,
        trig: &ChainTrig<T, D>,
    ) -> Result<Self::Held, Stop<T, E>> {
        let law = self.run.controller;
        let reference = match self.start_reference.take() {
            Some(r) => r,
            None => law.law_reference(t).map_err(|e| failed_at(t, FailureCause::Reference(e)))?,
        };
        let control = law
            .law_update(&reference, &x.q, trig, &x.nu)
            .map_err(|e| failed_at(t, FailureCause::Controller(e)))?;
        Ok((control, self.run.saturate(control.tau)))
    }

    fn record(
        &mut self,
        _k: u64,
        t: T,
        x: &ChainState<T, D>,
        _trig: &ChainTrig<T, D>,
        (control, tau): &Self::Held,
    ) -> Result<(), Stop<T, E>> {
        (self.observe)(&ChainSample { t_s: t, state: *x, control: *control, tau_applied: *tau })
            .map_err(Stop::Observer)
    }

    fn advance(
        &mut self,
        times: &StepTimes<T>,
        h: T,
        x: &ChainState<T, D>,
        trig: &ChainTrig<T, D>,
        (_, tau): &Self::Held,
    ) -> Result<ChainState<T, D>, Stop<T, E>> {
        let (plant, law) = (self.run.plant, self.run.controller);
        let k1 =
            chain_rate(plant, x, trig, tau).map_err(|e| failed_at(times.start_s, FailureCause::Plant(e)))?;
        let inside = |e| Stop::Failed(RunFailure::inside_step(times.start_s, e));
        match self.run.mode {
            ChainMode::Sampled { .. } => rk4_step(x, &k1, h, times, |_, s: &ChainState<T, D>| {
                chain_rate(plant, s, &ChainTrig::new(&s.q), tau)
            })
            .map_err(|e| inside(FailureCause::Plant(e))),
            ChainMode::Continuous => {
                let mid = law.law_reference(times.mid_s).map_err(|e| inside(FailureCause::Reference(e)))?;
                let end = law.law_reference(times.end_s).map_err(|e| inside(FailureCause::Reference(e)))?;
                self.start_reference = Some(end);
                // Stages 2 and 3 share the midpoint's reference.
                let mut later_stage = 0;
                rk4_step(x, &k1, h, times, |_, s: &ChainState<T, D>| {
                    later_stage += 1;
                    let r = if later_stage < 3 { &mid } else { &end };
                    let trig = ChainTrig::new(&s.q);
                    let c = law.law_update(r, &s.q, &trig, &s.nu).map_err(FailureCause::Controller)?;
                    chain_rate(plant, s, &trig, &self.run.saturate(c.tau)).map_err(FailureCause::Plant)
                })
                .map_err(inside)
            }
        }
    }

    fn diverged(&self, x: &ChainState<T, D>) -> Option<Divergence<T>> {
        self.run.limits.check_tractor(&x.q, &x.nu)
    }
}

/// A failure at `t_s` that ends the run.
fn failed_at<T, E>(t_s: T, cause: FailureCause<T>) -> Stop<T, E> {
    Stop::Failed(RunFailure::at(t_s, cause))
}

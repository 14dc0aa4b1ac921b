//! The loop written once: the time grid t_k = k·dt, the sample schedule (a sample every
//! `per_sample` steps, k = 0 among them), the zero-order hold between samples, the end of a run
//! at the first failure or divergence, and the last sample at t = steps·dt. What a step
//! evaluates, samples, records and integrates is the [`LoopSystem`]'s: the single trailer's
//! sampled and continuous loops ([`super::run_sampled_sensed`], [`super::run_continuous`]) and
//! the N-trailer chain's ([`crate::ntrailer::simulate::ChainLoop`]) are its instances.
//!
//! A continuous loop is one sampled at every step (`per_sample` = 1) whose integration
//! evaluates its controller at the inner RK4 stages too.

use core::num::NonZeroU64;

use super::{RunFailure, Timing};
use crate::integrate::StepTimes;
use crate::math::{Real, lit};
use crate::plant::Divergence;

/// Why a hook ends the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop<T, E> {
    /// The run's own failure: part of its result.
    Failed(RunFailure<T>),
    /// The observer's error: the caller's.
    Observer(E),
}

/// A closed loop as [`drive`] runs it: the hooks of one plant step.
pub trait LoopSystem<T: Real> {
    /// The state the loop integrates.
    type State: Copy;
    /// What a step evaluates once at its start (the plant's context, the trigonometry of the
    /// state, a measurement), shared by the sample, the record and the integration.
    type Step;
    /// What a sample leaves held until the next one (the controller's output, the applied
    /// torque).
    type Held;
    /// The observer's error.
    type Error;

    /// The step's times: by default t_k, t_k + dt/2 and t_{k+1} = (k + 1)·dt of the grid.
    #[inline(always)]
    fn step_times(timing: &Timing<T>, k: u64, t_s: T) -> StepTimes<T> {
        StepTimes { start_s: t_s, mid_s: t_s + lit::<T>(0.5) * timing.dt_s, end_s: timing.time_s(k + 1) }
    }

    /// The start of step `k` at `t_s` in state `x`.
    ///
    /// # Errors
    /// A failure that ends the run there, or the observer's error.
    fn begin(&mut self, k: u64, t_s: T, x: &Self::State) -> Result<Self::Step, Stop<T, Self::Error>>;

    /// A sample at step `k`: what is held until the next.
    ///
    /// # Errors
    /// A failure that ends the run there, or the observer's error.
    fn sample(
        &mut self,
        k: u64,
        t_s: T,
        x: &Self::State,
        step: &Self::Step,
    ) -> Result<Self::Held, Stop<T, Self::Error>>;

    /// The record of step `k` with what is held (every step, sampled or not).
    ///
    /// # Errors
    /// A failure that ends the run there, or the observer's error.
    fn record(
        &mut self,
        k: u64,
        t_s: T,
        x: &Self::State,
        step: &Self::Step,
        held: &Self::Held,
    ) -> Result<(), Stop<T, Self::Error>>;

    /// The state at the step's end (`times`, of length `dt_s`).
    ///
    /// # Errors
    /// A failure that ends the run there, or the observer's error.
    fn advance(
        &mut self,
        times: &StepTimes<T>,
        dt_s: T,
        x: &Self::State,
        step: &Self::Step,
        held: &Self::Held,
    ) -> Result<Self::State, Stop<T, Self::Error>>;

    /// How `x` left the loop's limits, if it did.
    fn diverged(&self, x: &Self::State) -> Option<Divergence<T>>;
}

/// How [`drive`] ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driven<T, S> {
    /// Why it stopped early, `None` if it ran to the end.
    pub failure: Option<RunFailure<T>>,
    /// The time of the last step recorded \[s\].
    pub t_end_s: T,
    /// The state of the last step begun (the last recorded, or the one a failure arose in).
    pub state: S,
    /// The number of steps integrated.
    pub steps_done: u64,
}

/// Runs `system` from `x0` over `timing`, sampling every `per_sample` steps; the run stops at
/// the first failure of a hook or when a step's end leaves the system's limits.
///
/// # Errors
/// Only the observer's errors; the run's own failures are in [`Driven::failure`].
#[inline(always)]
pub fn drive<T: Real, S: LoopSystem<T>>(
    system: &mut S,
    timing: &Timing<T>,
    per_sample: NonZeroU64,
    x0: S::State,
) -> Result<Driven<T, S::State>, S::Error> {
    let mut x = x0;
    let mut t_end_s = T::zero();
    let stop = |s: Stop<T, S::Error>, t_end_s, state, steps_done| match s {
        Stop::Failed(f) => Ok(Driven { failure: Some(f), t_end_s, state, steps_done }),
        Stop::Observer(e) => Err(e),
    };
    // The hold is replaced in place and read by reference: it is large (a whole controller
    // output), and copying it at every plant step cost more than the step's bookkeeping.
    let mut held: Option<S::Held> = None;
    for k in 0..=timing.steps {
        let t = timing.time_s(k);
        let step = match system.begin(k, t, &x) {
            Ok(s) => s,
            Err(s) => return stop(s, t_end_s, x, k),
        };
        // A sample is due every `per_sample` steps; k = 0 is one, so something is always held.
        let hold: &S::Held = match held {
            Some(ref h) if k % per_sample != 0 => h,
            _ => match system.sample(k, t, &x, &step) {
                Ok(h) => held.insert(h),
                Err(s) => return stop(s, t_end_s, x, k),
            },
        };
        if let Err(s) = system.record(k, t, &x, &step, hold) {
            return stop(s, t_end_s, x, k);
        }
        t_end_s = t;
        if k == timing.steps {
            break;
        }
        let times = S::step_times(timing, k, t);
        let next = match system.advance(&times, timing.dt_s, &x, &step, hold) {
            Ok(next) => next,
            Err(s) => return stop(s, t_end_s, x, k),
        };
        if let Some(d) = system.diverged(&next) {
            let failure = RunFailure::at(times.end_s, super::FailureCause::Diverged(d));
            return stop(Stop::Failed(failure), t_end_s, x, k + 1);
        }
        x = next;
    }
    Ok(Driven { failure: None, t_end_s, state: x, steps_done: timing.steps })
}

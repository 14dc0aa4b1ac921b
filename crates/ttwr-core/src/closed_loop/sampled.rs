//! The sampled loop: the controller evaluated once per sample period on the measured state, its
//! torque held (zero-order hold) while the plant alone is integrated step by step.

use core::num::NonZeroU64;

use nalgebra::Vector4;

use nalgebra::Vector2;

use super::engine::{LoopSystem, Stop, drive};
use super::{
    EstimateRecord, FailureCause, LoopEnd, LoopObserver, LoopRecord, Measurement, PerfectFeedback,
    RunFailure, SampleRecord, SampledControl, Sensed, Sensing, Timing,
};
use crate::dynamic_control::ControlOutput;
use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::kinematic_law::{KinematicOutput, pose_error, tracking_error};
use crate::kinematics::Trig;
use crate::math::{Real, lit};
use crate::plant::{Divergence, DivergenceLimits, Plant, PlantState};
use crate::reference::Reference;
use crate::{Configuration, Torque, Velocity};

/// One RK4 step of the plant alone over `times` (of length `h`) with a held, already
/// saturated torque.
///
/// # Errors
/// The plant's errors.
pub fn hold_step<T: Real, P: Plant<T>>(
    plant: &P,
    ctx: &P::Context<'_>,
    times: &StepTimes<T>,
    h: T,
    x: &PlantState<T>,
    tau_applied: &Torque<T>,
) -> Result<PlantState<T>, Error> {
    hold_step_with(plant, ctx, times, h, (x, &Trig::new(&x.q)), tau_applied)
}

/// The plant alone from `x` at `start_s` over `duration_s` with a held, already saturated
/// torque, in the fewest equal [`hold_step`]s of at most `max_step_s` ([`hold_steps`]; none for
/// a zero duration, at least one for any other): a prediction through a model, such as a
/// latency compensator's.
///
/// # Errors
/// [`Error::InvalidParameter`] for a negative or non-finite duration, a step that is not
/// positive, or more than 10⁹ steps; the plant's errors.
pub fn hold_over<T: Real, P: Plant<T>>(
    plant: &P,
    x: &PlantState<T>,
    tau_applied: &Torque<T>,
    start_s: T,
    duration_s: T,
    max_step_s: T,
) -> Result<PlantState<T>, Error> {
    if !(duration_s.is_finite() && duration_s >= T::zero()) {
        return Err(Error::InvalidParameter { name: "duration_s" });
    }
    if !(max_step_s.is_finite() && max_step_s > T::zero()) {
        return Err(Error::InvalidParameter { name: "max_step_s" });
    }
    if duration_s == T::zero() {
        return Ok(*x);
    }
    // A duration that is a whole number of steps can divide to a hair above that number, which
    // would add one more (equal, so shorter) step: the ratio is shrunk by a few units in its
    // last place first. The inputs are checked, so the ratio is positive, finite or +∞.
    let shrink = T::one() - lit::<T>(4.0) * T::default_epsilon();
    let ratio: f64 =
        nalgebra::try_convert((duration_s / max_step_s * shrink).ceil_fast()).unwrap_or(f64::INFINITY);
    if ratio > 1e9 {
        return Err(Error::InvalidParameter { name: "max_step_s" });
    }
    // At most 10⁹: a u32.
    let steps = if ratio >= 1.0 { ratio as u32 } else { 1 };
    let h = duration_s / lit::<T>(f64::from(steps));
    hold_steps(plant, x, tau_applied, start_s, (h, steps))
}

/// The plant alone from `x` at `start_s` over `steps` [`hold_step`]s of `h` with a held, already
/// saturated torque, the k-th starting at `start_s + k·h` (a product, so that no rounding
/// accumulates), as [`hold_over`] takes them.
///
/// # Errors
/// The plant's errors.
#[inline]
pub fn hold_steps<T: Real, P: Plant<T>>(
    plant: &P,
    x: &PlantState<T>,
    tau_applied: &Torque<T>,
    start_s: T,
    (h, steps): (T, u32),
) -> Result<PlantState<T>, Error> {
    let mut state = *x;
    // A u32 count: on a 32-bit target a u64's conversion to a float is a longer library call.
    for k in 0..steps {
        let t = start_s + h * lit::<T>(f64::from(k));
        state = hold_step(plant, &plant.context(t), &StepTimes::new(t, h), h, &state, tau_applied)?;
    }
    Ok(state)
}

/// As [`hold_step`] with the trigonometry of `x` already evaluated (the loop has it from the
/// measurement), so that the first stage does not evaluate it again.
#[inline(always)]
fn hold_step_with<T: Real, P: Plant<T>>(
    plant: &P,
    ctx: &P::Context<'_>,
    times: &StepTimes<T>,
    h: T,
    (x, trig): (&PlantState<T>, &Trig<T>),
    tau_applied: &Torque<T>,
) -> Result<PlantState<T>, Error> {
    let rate = |t: T, xs: &PlantState<T>| {
        plant.rates(ctx, t, xs, &trig.shifted(&x.q, &xs.q), tau_applied).map(|r| r.as_state())
    };
    let k1 = plant.rates(ctx, times.start_s, x, trig, tau_applied)?.as_state();
    rk4_step(x, &k1, h, times, rate)
}

/// The zero-order hold: the last controller output, the torque it applies, which wheels
/// saturate, and the γ̂ that output was computed with.
#[derive(Clone, Copy)]
struct Held<T> {
    out: ControlOutput<T>,
    tau_applied: Torque<T>,
    saturated: [bool; 2],
    gamma_used: Vector4<T>,
}

/// A sample's outcome: the new hold, or the run's failure with the γ̂ the update used.
type SampleOutcome<T> = Result<Held<T>, (RunFailure<T>, Vector4<T>)>;

/// A sample at step `k`: the update on the measurement, its torque through the actuator, and
/// its loop record. A failure comes back with the γ̂ the update used.
#[allow(clippy::too_many_arguments)]
fn sample<T: Real, C: SampledControl<T>, P: Plant<T>, S: Sensing<T>, O: LoopObserver<T>>(
    (controller, state): (&C, &mut C::State),
    plant: &P,
    ctx: &P::Context<'_>,
    (k, t): (u64, T),
    x: &PlantState<T>,
    (trig, u): (&Trig<T>, Velocity<T>),
    sensing: &mut S,
    observer: &mut O,
) -> Result<SampleOutcome<T>, O::Error> {
    let gamma_used = C::estimates(state);
    let truth = Measurement { q: x.q, u, nu: Some(x.nu), disturbance_nm: None, hitch_offset_m: None };
    let fail = |cause| Ok(Err((RunFailure::at(t, cause), gamma_used)));
    let sensed = match sensing.measure(t, &truth) {
        Ok(s) => s,
        Err(e) => return fail(FailureCause::Sensing(e)),
    };
    let out = match &sensed {
        Sensed::Measured { measurement, .. } => match controller.update(t, measurement, state) {
            Ok(out) => out,
            Err(e) => return fail(FailureCause::Controller(e)),
        },
        Sensed::Waiting => match controller.reference(t) {
            Ok(r) => idle_output(r, &x.q),
            Err(e) => return fail(FailureCause::Reference(e)),
        },
    };
    if let Err(e) = sensing.commanded(t, &out.tau) {
        return fail(FailureCause::Sensing(e));
    }
    let (tau_applied, saturated) = plant.saturate(&out.tau);
    let disturbance_torque = match plant.rates(ctx, t, x, trig, &tau_applied) {
        Ok(r) => r.disturbance_torque,
        Err(e) => return fail(FailureCause::Plant(e)),
    };
    if let Sensed::Measured { estimate: Some(estimate), pose, .. } = &sensed {
        observer.on_estimate(&EstimateRecord {
            t_s: t,
            step: k,
            estimate,
            truth: x,
            disturbance_torque,
            pose: *pose,
        })?;
    }
    let plant_params = plant.model(ctx).params();
    observer.on_loop(&LoopRecord {
        t_s: t,
        step: k,
        q: x.q,
        u,
        nu: x.nu,
        out: &out,
        gamma_hat: gamma_used,
        tau_applied,
        saturated,
        disturbance_torque,
        plant_params,
    })?;
    Ok(Ok(Held { out, tau_applied, saturated, gamma_used }))
}

/// The output held while there is nothing to measure yet: zero torque, the reference and the
/// true tracking error for the logs, every other term zero.
fn idle_output<T: Real>(reference: Reference<T>, q: &Configuration<T>) -> ControlOutput<T> {
    let kinematic = KinematicOutput {
        e: tracking_error(&reference, q),
        z: Vector4::zeros(),
        w: Vector2::zeros(),
        u_c: Velocity::zeros(),
        du_c: Velocity::zeros(),
        v1: T::zero(),
    };
    ControlOutput {
        reference,
        kinematic,
        eps: Vector2::zeros(),
        tau_feedforward: Torque::zeros(),
        tau_feedback: Torque::zeros(),
        tau_robust: Torque::zeros(),
        tau: Torque::zeros(),
        rho: T::zero(),
        regressor: Vector4::zeros(),
        gamma_dot: Vector4::zeros(),
        s_dot_norm: T::zero(),
    }
}

/// The sample record of step `k` with the held control; a reference failure is the run's.
// Inlined: called, it returned the record through a memcpy, 6 % of a sampled step.
#[inline(always)]
fn sample_record<T: Real, C: SampledControl<T>>(
    controller: &C,
    (k, t): (u64, T),
    x: &PlantState<T>,
    u: Velocity<T>,
    held: &Held<T>,
) -> Result<SampleRecord<T>, RunFailure<T>> {
    let r = controller.reference_pose(t).map_err(|e| RunFailure::at(t, FailureCause::Reference(e)))?;
    let (tau_cmd, u_c) = (held.out.tau, held.out.kinematic.u_c);
    let (tau_applied, saturated, gamma_hat) = (held.tau_applied, held.saturated, held.gamma_used);
    Ok(SampleRecord {
        t_s: t,
        step: k,
        q: x.q,
        q_ref: r.q(),
        u,
        u_c,
        e: pose_error(&r, &x.q),
        tau_cmd,
        tau_applied,
        saturated,
        gamma_hat,
    })
}

/// Runs `controller` (its state `state`, advanced in place) sampled every `per_sample` plant
/// steps on `plant` from `x0` over `timing`, its torque held in between, on perfect state
/// feedback; reports every sample to `observer`. The run stops at the first failure or when the
/// state leaves `limits`.
///
/// # Errors
/// Only the observer's errors; the run's own failures are in [`LoopEnd::failure`].
#[allow(clippy::too_many_arguments)]
pub fn run_sampled<T, C, P, O>(
    controller: &C,
    state: &mut C::State,
    per_sample: NonZeroU64,
    plant: &P,
    timing: &Timing<T>,
    x0: PlantState<T>,
    limits: &DivergenceLimits<T>,
    observer: &mut O,
) -> Result<LoopEnd<T>, O::Error>
where
    T: Real,
    C: SampledControl<T>,
    P: Plant<T>,
    O: LoopObserver<T>,
{
    let run = (controller, state, per_sample);
    run_sampled_sensed(run, plant, timing, x0, limits, &mut PerfectFeedback, observer)
}

/// As [`run_sampled`], the controller measuring through `sensing` (sensor models and a state
/// estimator, docs/estimator.md): the sensing sees the true state at every plant step, gives
/// the controller its measurement at every sample (zero torque is held while it has none) and
/// is told the torque commanded. A sensing failure (a blind estimator) ends the run.
///
/// # Errors
/// Only the observer's errors; the run's own failures are in [`LoopEnd::failure`].
pub fn run_sampled_sensed<T, C, P, S, O>(
    (controller, state, per_sample): (&C, &mut C::State, NonZeroU64),
    plant: &P,
    timing: &Timing<T>,
    x0: PlantState<T>,
    limits: &DivergenceLimits<T>,
    sensing: &mut S,
    observer: &mut O,
) -> Result<LoopEnd<T>, O::Error>
where
    T: Real,
    C: SampledControl<T>,
    P: Plant<T>,
    S: Sensing<T>,
    O: LoopObserver<T>,
{
    let mut system =
        SampledSystem { controller, state, plant, limits, sensing, observer, gamma_failed: None };
    let driven = drive(&mut system, timing, per_sample, x0)?;
    let gamma_hat = system.gamma_failed.unwrap_or_else(|| C::estimates(system.state));
    Ok(LoopEnd { failure: driven.failure, t_end_s: driven.t_end_s, gamma_hat })
}

/// The sampled loop as the engine runs it: the controller, its state, the plant, the sensing
/// and the observer; a failed sample's γ̂ for the run's end.
struct SampledSystem<'a, T: Real, C: SampledControl<T>, P, S, O> {
    controller: &'a C,
    state: &'a mut C::State,
    plant: &'a P,
    limits: &'a DivergenceLimits<T>,
    sensing: &'a mut S,
    observer: &'a mut O,
    gamma_failed: Option<Vector4<T>>,
}

impl<'a, T, C, P, S, O> LoopSystem<T> for SampledSystem<'a, T, C, P, S, O>
where
    T: Real,
    C: SampledControl<T>,
    P: Plant<T>,
    S: Sensing<T>,
    O: LoopObserver<T>,
{
    type State = PlantState<T>;
    /// The plant's context, the state's trigonometry and u as measured.
    type Step = (P::Context<'a>, Trig<T>, Velocity<T>);
    type Held = Held<T>;
    type Error = O::Error;

    /// The plant's steps: end t + dt (as [`hold_step`] takes them).
    #[inline(always)]
    fn step_times(timing: &Timing<T>, _k: u64, t_s: T) -> StepTimes<T> {
        StepTimes::new(t_s, timing.dt_s)
    }

    #[inline(always)]
    fn begin(&mut self, _k: u64, t: T, x: &PlantState<T>) -> Result<Self::Step, Stop<T, O::Error>> {
        let ctx = self.plant.context(t);
        let trig = Trig::new(&x.q);
        let u = self.plant.measured_u(&ctx, x, &trig);
        if let Err(e) = self.sensing.plant_step(t, x, self.plant.model(&ctx)) {
            return Err(Stop::Failed(RunFailure::at(t, FailureCause::Sensing(e))));
        }
        Ok((ctx, trig, u))
    }

    #[inline(always)]
    fn sample(
        &mut self,
        k: u64,
        t: T,
        x: &PlantState<T>,
        (ctx, trig, u): &Self::Step,
    ) -> Result<Held<T>, Stop<T, O::Error>> {
        let run = (self.controller, &mut *self.state);
        match sample(run, self.plant, ctx, (k, t), x, (trig, *u), self.sensing, self.observer) {
            Ok(Ok(h)) => Ok(h),
            Ok(Err((failure, gamma))) => {
                self.gamma_failed = Some(gamma);
                Err(Stop::Failed(failure))
            }
            Err(e) => Err(Stop::Observer(e)),
        }
    }

    #[inline(always)]
    fn record(
        &mut self,
        k: u64,
        t: T,
        x: &PlantState<T>,
        (_, _, u): &Self::Step,
        held: &Held<T>,
    ) -> Result<(), Stop<T, O::Error>> {
        let record = sample_record(self.controller, (k, t), x, *u, held).map_err(Stop::Failed)?;
        self.observer.on_sample(&record).map_err(Stop::Observer)
    }

    #[inline(always)]
    fn advance(
        &mut self,
        times: &StepTimes<T>,
        dt: T,
        x: &PlantState<T>,
        (ctx, trig, _): &Self::Step,
        held: &Held<T>,
    ) -> Result<PlantState<T>, Stop<T, O::Error>> {
        hold_step_with(self.plant, ctx, times, dt, (x, trig), &held.tau_applied)
            .map_err(|e| Stop::Failed(RunFailure::at(times.start_s, FailureCause::Plant(e))))
    }

    #[inline(always)]
    fn diverged(&self, x: &PlantState<T>) -> Option<Divergence<T>> {
        self.limits.check(x)
    }
}

//! The continuous loop: the controller evaluated at every RK4 stage on the stage's state, its
//! estimates γ̂ integrated together with the plant.

use core::num::NonZeroU64;
use core::ops::{Add, Mul};

use nalgebra::Vector4;

use super::engine::{LoopSystem, Stop, drive};
use super::{
    ContinuousControl, FailureCause, LoopEnd, LoopObserver, LoopRecord, RunFailure, SampleRecord, Timing,
};
use crate::dynamic_control::ControlOutput;
use crate::integrate::{StepTimes, rk4_step};
use crate::kinematics::Trig;
use crate::math::Real;
use crate::plant::{Divergence, DivergenceLimits, Plant, PlantRates, PlantState};
use crate::reference::Reference;
use crate::{Torque, Velocity};

/// The state the continuous loop integrates: the plant's (q, ν) and the controller's γ̂.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopState<T> {
    /// The plant's state.
    pub plant: PlantState<T>,
    /// γ̂ of (58).
    pub gamma_hat: Vector4<T>,
}

impl<T: Real> Add for LoopState<T> {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self { plant: self.plant + rhs.plant, gamma_hat: self.gamma_hat + rhs.gamma_hat }
    }
}

impl<T: Real> Mul<T> for LoopState<T> {
    type Output = Self;
    fn mul(self, h: T) -> Self {
        Self { plant: self.plant * h, gamma_hat: self.gamma_hat * h }
    }
}

/// One evaluation of the closed loop at a stage.
struct Stage<T> {
    out: ControlOutput<T>,
    u: Velocity<T>,
    rates: PlantRates<T>,
    tau_applied: Torque<T>,
    saturated: [bool; 2],
}

impl<T: Real> Stage<T> {
    /// The stage's rate of the loop state.
    fn rate(&self) -> LoopState<T> {
        LoopState { plant: self.rates.as_state(), gamma_hat: self.out.gamma_dot }
    }
}

#[inline(always)]
fn stage<T: Real, C: ContinuousControl<T>, P: Plant<T>>(
    controller: &C,
    plant: &P,
    ctx: &P::Context<'_>,
    t: T,
    reference: &Reference<T>,
    (x, trig): (&LoopState<T>, &Trig<T>),
) -> Result<Stage<T>, FailureCause<T>> {
    // One evaluation of the state's sines and cosines (`trig`) serves the measurement, the
    // controller and the plant.
    let u = plant.measured_u(ctx, &x.plant, trig);
    let out = controller
        .evaluate(reference, &x.plant.q, trig, &u, &x.gamma_hat)
        .map_err(FailureCause::Controller)?;
    let (tau_applied, saturated) = plant.saturate(&out.tau);
    let rates = plant.rates(ctx, t, &x.plant, trig, &tau_applied).map_err(FailureCause::Plant)?;
    Ok(Stage { out, u, rates, tau_applied, saturated })
}

/// The RK4 step from `x` (its trigonometry `trig`) whose first stage `s1` is evaluated; the
/// reference at the step's end comes back for the next step's first stage. The later stages'
/// trigonometry is `trig` shifted ([`Trig::shifted`]): their angles are a stage away.
// Inlined: called, it returned the next state and reference through memory, 7 % of a step.
#[inline(always)]
fn step<T: Real, C: ContinuousControl<T>, P: Plant<T>>(
    controller: &C,
    plant: &P,
    ctx: &P::Context<'_>,
    times: &StepTimes<T>,
    dt: T,
    (x, trig): (&LoopState<T>, &Trig<T>),
    s1: &Stage<T>,
) -> Result<(LoopState<T>, Reference<T>), FailureCause<T>> {
    // The midpoint's stages are never recorded: their reference can skip θ1r and θ0r.
    let r_mid = controller.stage_reference(times.mid_s).map_err(FailureCause::Reference)?;
    let r_end = controller.reference(times.end_s).map_err(FailureCause::Reference)?;
    // Stages 2 and 3 share the midpoint's reference.
    let mut later_stage = 0;
    let next = rk4_step(x, &s1.rate(), dt, times, |t, xs| {
        later_stage += 1;
        let r = if later_stage < 3 { &r_mid } else { &r_end };
        let stage_trig = trig.shifted(&x.plant.q, &xs.plant.q);
        stage(controller, plant, ctx, t, r, (xs, &stage_trig)).map(|s| s.rate())
    })?;
    Ok((next, r_end))
}

fn report<T: Real, P: Plant<T>, O: LoopObserver<T>>(
    observer: &mut O,
    plant: &P,
    ctx: &P::Context<'_>,
    (k, t): (u64, T),
    x: &LoopState<T>,
    s1: &Stage<T>,
) -> Result<(), O::Error> {
    let (q, gamma_hat) = (x.plant.q, x.gamma_hat);
    let (tau_applied, saturated) = (s1.tau_applied, s1.saturated);
    let plant_params = plant.model(ctx).params();
    let disturbance_torque = s1.rates.disturbance_torque;
    observer.on_loop(&LoopRecord {
        t_s: t,
        step: k,
        q,
        u: s1.u,
        nu: x.plant.nu,
        out: &s1.out,
        gamma_hat,
        tau_applied,
        saturated,
        disturbance_torque,
        plant_params,
    })?;
    let (q_ref, u_c, e, tau_cmd) =
        (s1.out.reference.q(), s1.out.kinematic.u_c, s1.out.kinematic.e, s1.out.tau);
    observer.on_sample(&SampleRecord {
        t_s: t,
        step: k,
        q,
        q_ref,
        u: s1.u,
        u_c,
        e,
        tau_cmd,
        tau_applied,
        saturated,
        gamma_hat,
    })
}

/// Runs `controller` on `plant` from `x0` and γ̂(0) = `gamma_hat0` over `timing`, the
/// controller evaluated at every RK4 stage; reports every step to `observer`. The run stops at
/// the first failure or when the state leaves `limits`.
///
/// # Errors
/// Only the observer's errors; the run's own failures are in [`LoopEnd::failure`].
pub fn run_continuous<T, C, P, O>(
    controller: &C,
    plant: &P,
    timing: &Timing<T>,
    x0: PlantState<T>,
    gamma_hat0: Vector4<T>,
    limits: &DivergenceLimits<T>,
    observer: &mut O,
) -> Result<LoopEnd<T>, O::Error>
where
    T: Real,
    C: ContinuousControl<T>,
    P: Plant<T>,
    O: LoopObserver<T>,
{
    let x = LoopState { plant: x0, gamma_hat: gamma_hat0 };
    // The reference at the end of a step is the one at the start of the next.
    let r_start = match controller.reference(T::zero()) {
        Ok(r) => r,
        Err(e) => {
            let failure = Some(RunFailure::at(T::zero(), FailureCause::Reference(e)));
            return Ok(LoopEnd { failure, t_end_s: T::zero(), gamma_hat: x.gamma_hat });
        }
    };
    let mut system = ContinuousSystem { controller, plant, limits, observer, r_start };
    let every_step = NonZeroU64::MIN;
    let driven = drive(&mut system, timing, every_step, x)?;
    Ok(LoopEnd { failure: driven.failure, t_end_s: driven.t_end_s, gamma_hat: driven.state.gamma_hat })
}

/// The continuous loop as the engine runs it: sampled at every step (the first stage), the
/// controller evaluated again at the inner stages; the reference of the step's start.
struct ContinuousSystem<'a, T, C, P, O> {
    controller: &'a C,
    plant: &'a P,
    limits: &'a DivergenceLimits<T>,
    observer: &'a mut O,
    r_start: Reference<T>,
}

impl<'a, T, C, P, O> LoopSystem<T> for ContinuousSystem<'a, T, C, P, O>
where
    T: Real,
    C: ContinuousControl<T>,
    P: Plant<T>,
    O: LoopObserver<T>,
{
    type State = LoopState<T>;
    /// The plant's context and the state's trigonometry.
    type Step = (P::Context<'a>, Trig<T>);
    /// The first stage.
    type Held = Stage<T>;
    type Error = O::Error;

    #[inline(always)]
    fn begin(&mut self, _k: u64, t: T, x: &LoopState<T>) -> Result<Self::Step, Stop<T, O::Error>> {
        Ok((self.plant.context(t), Trig::new(&x.plant.q)))
    }

    #[inline(always)]
    fn sample(
        &mut self,
        _k: u64,
        t: T,
        x: &LoopState<T>,
        (ctx, trig): &Self::Step,
    ) -> Result<Stage<T>, Stop<T, O::Error>> {
        stage(self.controller, self.plant, ctx, t, &self.r_start, (x, trig))
            .map_err(|cause| Stop::Failed(RunFailure::at(t, cause)))
    }

    #[inline(always)]
    fn record(
        &mut self,
        k: u64,
        t: T,
        x: &LoopState<T>,
        (ctx, _): &Self::Step,
        s1: &Stage<T>,
    ) -> Result<(), Stop<T, O::Error>> {
        report(self.observer, self.plant, ctx, (k, t), x, s1).map_err(Stop::Observer)
    }

    #[inline(always)]
    fn advance(
        &mut self,
        times: &StepTimes<T>,
        dt: T,
        x: &LoopState<T>,
        (ctx, trig): &Self::Step,
        s1: &Stage<T>,
    ) -> Result<LoopState<T>, Stop<T, O::Error>> {
        let (next, r_end) = step(self.controller, self.plant, ctx, times, dt, (x, trig), s1)
            .map_err(|cause| Stop::Failed(RunFailure::inside_step(times.start_s, cause)))?;
        self.r_start = r_end;
        Ok(next)
    }

    #[inline(always)]
    fn diverged(&self, x: &LoopState<T>) -> Option<Divergence<T>> {
        self.limits.check(&x.plant)
    }
}

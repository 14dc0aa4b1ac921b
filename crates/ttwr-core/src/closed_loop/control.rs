//! The two interfaces a controller offers the closed loops: [`SampledControl`] (every
//! controller: one update per sample, its own state advanced over the period) and
//! [`ContinuousControl`] (a continuous-time law whose estimates γ̂ are integrated with the plant).

use nalgebra::{Vector2, Vector4};

use crate::dynamic_control::{ControlOutput, Controller, SampledController, euler_estimates};
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::kinematics::{Trig, nu_from_u};
use crate::math::Real;
use crate::reference::{Reference, ReferencePose};
use crate::robust::{RobustController, RobustOutput, RobustState};
use crate::{Configuration, Torque, Velocity};

/// What a controller measures at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T> {
    /// Configuration q = (x, y, θ1, θ0).
    pub q: Configuration<T>,
    /// u = (u1, u2): speed of the trailer axle midpoint P1 and tractor yaw rate (2).
    pub u: Velocity<T>,
    /// ν = (v0, ω0) where it is measured directly (wheel encoders); `None` where only u is
    /// (a camera): a controller that needs ν then derives it from u with its own model.
    pub nu: Option<Vector2<T>>,
    /// A state estimator's lumped disturbance torque δ̂ [N·m] (docs/estimator.md), where there
    /// is one: `robust` then compensates it instead of running its own observer.
    pub disturbance_nm: Option<Torque<T>>,
    /// A state estimator's hitch offset d̂0 \[m\], where there is one: `robust` then uses it
    /// (faded in as its own d0 estimate is) instead of running its own d0 estimator.
    pub hitch_offset_m: Option<T>,
}

/// A controller run once per sample on a measurement, with a state of its own that the update
/// advances over one sample period (configuration in `&self`, state apart).
pub trait SampledControl<T: Real> {
    /// The controller's state: γ̂ for RAFLDC (58), the observer and supervisor for `robust`.
    type State: Copy;

    /// The reference at `t_s` (the same one the update tracks).
    ///
    /// # Errors
    /// The reference's errors.
    fn reference(&self, t_s: T) -> Result<Reference<T>, Error>;

    /// The reference's pose at `t_s`, what the loop records at every plant step (the pose of
    /// [`SampledControl::reference`], to the bit; a controller may skip the rates).
    ///
    /// # Errors
    /// The reference's errors.
    fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        self.reference(t_s).map(|r| r.pose())
    }

    /// One update at `t_s`: the output, and `state` advanced over one period. A failed update
    /// leaves `state` as it was.
    ///
    /// # Errors
    /// The controller's errors (domain, non-finite input).
    fn update(
        &self,
        t_s: T,
        measurement: &Measurement<T>,
        state: &mut Self::State,
    ) -> Result<ControlOutput<T>, Error>;

    /// The adaptive estimates γ̂ of `state`, for the logs (zero for a controller without them).
    fn estimates(state: &Self::State) -> Vector4<T>;
}

/// A continuous-time law: a pure evaluation on (reference, q, u, γ̂) whose dγ̂/dt
/// ([`ControlOutput::gamma_dot`]) the loop integrates together with the plant.
pub trait ContinuousControl<T: Real> {
    /// The reference at `t_s`.
    ///
    /// # Errors
    /// The reference's errors.
    fn reference(&self, t_s: T) -> Result<Reference<T>, Error>;

    /// The reference for the inner stages of an RK4 step at `t_s`, whose outputs are never
    /// recorded: [`ContinuousControl::reference`] unless the controller can skip what only a
    /// recorded output needs (FLDC and RAFLDC skip θ1r and θ0r,
    /// [`Reference::at_without_angles`]). [`ContinuousControl::evaluate`] on it gives the same
    /// torque and rates as on the full reference, to the bit.
    ///
    /// # Errors
    /// The reference's errors.
    fn stage_reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        self.reference(t_s)
    }

    /// The law at one RK4 stage (`trig` = `Trig::new(q)`, shared with the plant).
    ///
    /// # Errors
    /// The controller's errors.
    fn evaluate(
        &self,
        reference: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error>;
}

impl<T: Real, F: FlatOutput<T>> ContinuousControl<T> for Controller<T, F> {
    #[inline(always)]
    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        Controller::reference(self, t_s)
    }

    #[inline(always)]
    fn stage_reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        Controller::stage_reference(self, t_s)
    }

    #[inline(always)]
    fn evaluate(
        &self,
        reference: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        self.update_with(reference, q, trig, u, gamma_hat)
    }
}

/// FLDC / RAFLDC sampled (Sec. VII.A): γ̂ advanced by forward Euler over the period,
/// γ̂ ← γ̂ + Ts·dγ̂/dt.
impl<T: Real, F: FlatOutput<T>> SampledControl<T> for SampledController<T, F> {
    type State = Vector4<T>;

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        self.controller().reference(t_s)
    }

    // Inlined: the sampled loop records the pose at every plant step, and called it returned
    // the pose through memory.
    #[inline(always)]
    fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        self.controller().reference_pose(t_s)
    }

    fn update(
        &self,
        t_s: T,
        m: &Measurement<T>,
        gamma_hat: &mut Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let out = self.controller().update(t_s, &m.q, &m.u, gamma_hat)?;
        euler_estimates(gamma_hat, &out.gamma_dot, self.period_s());
        Ok(out)
    }

    fn estimates(gamma_hat: &Vector4<T>) -> Vector4<T> {
        *gamma_hat
    }
}

/// One `robust` update (plain or stop-and-go) from a measurement: ν measured, or from u with
/// the nominal `model`; on the estimator's δ̂ and d̂0 (`step_estimated`) when the measurement
/// has them, else on the controller's own observer (`step`); the output in the log's vocabulary.
///
/// # Errors
/// The conversion's and the step's.
#[inline]
pub(crate) fn robust_update<T: Real, S>(
    model: &crate::model::Model<T>,
    m: &Measurement<T>,
    state: &mut S,
    step: impl FnOnce(&mut S, &Vector2<T>) -> Result<RobustOutput<T>, Error>,
    step_estimated: impl FnOnce(&mut S, &Vector2<T>, &Torque<T>, T) -> Result<RobustOutput<T>, Error>,
) -> Result<ControlOutput<T>, Error> {
    let nu = match m.nu {
        Some(nu) => nu,
        None => nu_from_u(model, &m.q, &m.u)?,
    };
    match (&m.disturbance_nm, m.hitch_offset_m) {
        (Some(d), Some(d0)) => step_estimated(state, &nu, d, d0),
        _ => step(state, &nu),
    }
    .map(|out| out.to_control_output())
}

/// The `robust` controller: it measures ν (from u with its nominal model when ν is not
/// measured); its output in the log's vocabulary ([`RobustOutput::to_control_output`]).
impl<T: Real, F: FlatOutput<T>> SampledControl<T> for RobustController<T, F> {
    type State = RobustState<T>;

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        RobustController::reference(self, t_s)
    }

    fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        RobustController::reference_pose(self, t_s)
    }

    fn update(
        &self,
        t_s: T,
        m: &Measurement<T>,
        state: &mut RobustState<T>,
    ) -> Result<ControlOutput<T>, Error> {
        robust_update(
            self.model(),
            m,
            state,
            |state, nu| self.step(state, t_s, &m.q, nu),
            |state, nu, d, d0| self.step_estimated(state, t_s, &m.q, nu, d, d0),
        )
    }

    fn estimates(_state: &RobustState<T>) -> Vector4<T> {
        Vector4::zeros()
    }
}

impl<T: Real> RobustOutput<T> {
    /// The update in the log's vocabulary: ε = ν_c − ν, the compensation δ̂ in `tau_robust`, no
    /// adaptive bound (ρ̂, regressor and dγ̂/dt zero).
    pub fn to_control_output(&self) -> ControlOutput<T> {
        ControlOutput {
            reference: self.reference,
            kinematic: self.kinematic,
            eps: self.eps,
            tau_feedforward: self.tau_feedforward,
            tau_feedback: self.tau_feedback,
            tau_robust: self.tau_compensation,
            tau: self.tau,
            rho: T::zero(),
            regressor: Vector4::zeros(),
            gamma_dot: Vector4::zeros(),
            s_dot_norm: T::zero(),
        }
    }
}

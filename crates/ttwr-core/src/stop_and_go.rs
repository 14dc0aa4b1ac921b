//! The stop-and-go controller: a reference in segments of opposite direction joined at a stop,
//! tracked by one FLDC / RAFLDC whose reference switches at the stop (docs/reverse.md, §4).
//!
//! Before the stop window the reference is the flat output's in the forward direction, after it
//! in reverse, and inside it the stop's pose at rest ([`Reference::standstill`]). At rest the
//! kinematic law's command is exactly zero and its terms are all finite (the gains scale with
//! |u1r|, the feedforward with the reference's rates), so no division by u1r = 0 occurs: the
//! dynamic controller brakes the vehicle to rest and holds it until the reverse segment starts.

use nalgebra::Vector4;

use crate::closed_loop::{ContinuousControl, Measurement, SampledControl};
use crate::dynamic_control::{ControlOutput, Controller, euler_estimates};
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::forward_reverse::StopWindow;
use crate::kinematics::Trig;
use crate::math::Real;
use crate::reference::{Direction, Reference};
use crate::{Configuration, Velocity};

/// FLDC / RAFLDC on a two-segment reference with a stop in between.
#[derive(Debug, Clone, Copy)]
pub struct StopAndGo<T, F> {
    forward: Controller<T, F>,
    reverse: Controller<T, F>,
    window: StopWindow<T>,
    period_s: T,
}

impl<T: Real, F: FlatOutput<T> + Clone> StopAndGo<T, F> {
    /// Tracks `controller`'s flat output forward before `window`, at rest inside it and in
    /// reverse after it; `period_s` is the sample period of the sampled mode (its Euler step of
    /// γ̂).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a window that does not run forward in time or a
    /// non-positive period.
    pub fn new(controller: Controller<T, F>, window: StopWindow<T>, period_s: T) -> Result<Self, Error> {
        if !(window.start_s.is_finite() && window.end_s.is_finite() && window.start_s < window.end_s) {
            return Err(Error::InvalidParameter { name: "stop_window" });
        }
        if !(period_s.is_finite() && period_s > T::zero()) {
            return Err(Error::InvalidParameter { name: "period_s" });
        }
        let forward = controller.clone().with_direction(Direction::Forward);
        let reverse = controller.with_direction(Direction::Reverse);
        Ok(Self { forward, reverse, window, period_s })
    }
}

impl<T: Real, F: FlatOutput<T>> StopAndGo<T, F> {
    /// The stop window.
    pub fn window(&self) -> &StopWindow<T> {
        &self.window
    }

    /// The reference at `t_s`: the segment's, or the stop's pose at rest.
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        let w = &self.window;
        match w.direction_at(t_s) {
            Some(Direction::Forward) => self.forward.reference(t_s),
            Some(Direction::Reverse) => self.reverse.reference(t_s),
            None => Ok(Reference::standstill(t_s, w.x_m, w.y_m, w.th1_rad, w.psi_rad)),
        }
    }

    /// One update at `t_s` (as [`Controller::update`]).
    ///
    /// # Errors
    /// As [`Controller::update`].
    pub fn update(
        &self,
        t_s: T,
        q: &Configuration<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let r = self.reference(t_s)?;
        // The law and the dynamics do not depend on the direction: only the reference does.
        self.forward.update_with(&r, q, &Trig::new(q), u, gamma_hat)
    }
}

impl<T: Real, F: FlatOutput<T>> ContinuousControl<T> for StopAndGo<T, F> {
    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        StopAndGo::reference(self, t_s)
    }

    fn evaluate(
        &self,
        reference: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        self.forward.update_with(reference, q, trig, u, gamma_hat)
    }
}

/// Sampled as [`crate::dynamic_control::SampledController`]: γ̂ advanced by forward Euler.
impl<T: Real, F: FlatOutput<T>> SampledControl<T> for StopAndGo<T, F> {
    type State = Vector4<T>;

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        StopAndGo::reference(self, t_s)
    }

    fn update(
        &self,
        t_s: T,
        m: &Measurement<T>,
        gamma_hat: &mut Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let out = StopAndGo::update(self, t_s, &m.q, &m.u, gamma_hat)?;
        euler_estimates(gamma_hat, &out.gamma_dot, self.period_s);
        Ok(out)
    }

    fn estimates(gamma_hat: &Vector4<T>) -> Vector4<T> {
        *gamma_hat
    }
}

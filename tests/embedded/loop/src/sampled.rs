//! What both loops share: the sampling period (measure, controller update, zero-order hold, the
//! plant over Ts), the final state with a failing reference mapped to a [`LoopError`], and the
//! whole run.
//!
//! A loop ([`crate::ClosedLoop`], [`crate::robust::RobustLoop`]) supplies its own pieces
//! through [`SampledLoop`]; the sequence that strings them together lives here once, so that
//! the host check, the firmware and the benchmark all run the same period.

use ttwr_core::closed_loop::{FailureCause, RunFailure};
use ttwr_core::reference::Reference;
use ttwr_core::{Configuration, Error};

use crate::{LoopError, ReportReal};

/// What a controller samples: (t [s], q, the measured velocity pair). The pair is u = J(ψ)·ν for
/// the RAFLDC loop and ν itself for the robust loop (wheel encoders give ν).
pub type Measurement<T> = (T, Configuration<T>, nalgebra::Vector2<T>);

/// A closed loop run one sampling period at a time.
///
/// The required methods are the loop's own pieces, public so that the benchmark can time the
/// controller update ([`SampledLoop::update`]) apart from the plant ([`SampledLoop::advance`]);
/// the provided ones are the sequence of a period and the final state.
pub trait SampledLoop: Sized {
    /// The float type it runs in.
    type Real: ReportReal;
    /// What one controller update returns (its torque among other things).
    type Output;
    /// The state at the end of a run, with everything the firmware reports.
    type Final;

    /// The time of the current sampling instant [s].
    fn time_s(&self) -> Self::Real;

    /// Sampling periods completed so far.
    fn steps(&self) -> u32;

    /// What the controller samples now.
    fn measurement(&self) -> Measurement<Self::Real>;

    /// One controller update on the measurement (t, q, velocity pair), without holding its
    /// torque.
    ///
    /// # Errors
    /// The controller's error.
    fn update(
        &mut self,
        t_s: Self::Real,
        q: &Configuration<Self::Real>,
        velocity: &nalgebra::Vector2<Self::Real>,
    ) -> Result<Self::Output, Error>;

    /// Sets the torque that the zero-order hold applies over the next period.
    fn hold(&mut self, out: &Self::Output);

    /// Integrates the plant over one period with the held torque and counts the period.
    ///
    /// # Errors
    /// [`Error::Singular`] if the plant's mass matrix is singular (only on non-finite state).
    fn advance(&mut self) -> Result<(), Error>;

    /// The reference at `t_s`, which the final state measures its errors against.
    ///
    /// # Errors
    /// The reference's error.
    fn reference(&self, t_s: Self::Real) -> Result<Reference<Self::Real>, Error>;

    /// The state now, measured against `reference` (the reference at [`SampledLoop::time_s`]).
    fn final_state(&self, reference: &Reference<Self::Real>) -> Self::Final;

    /// One controller update on the current measurement; its torque is held.
    ///
    /// # Errors
    /// As [`SampledLoop::update`].
    fn control(&mut self) -> Result<Self::Output, Error> {
        let (t, q, velocity) = self.measurement();
        // Held through a borrow of the result itself: a borrow of an unwrapped copy would give
        // the output a second stack slot in every caller (264 B more in a whole f32 run).
        let out = self.update(t, &q, &velocity);
        if let Ok(out) = &out {
            self.hold(out);
        }
        out
    }

    /// One sampling period: controller update, then the plant over Ts.
    ///
    /// # Errors
    /// The failing stage's error, tagged with the period.
    fn step(&mut self) -> Result<(), LoopError<Self::Real>> {
        let (t, period) = (self.time_s(), self.steps());
        self.control().map_err(|e| LoopError::at(period, t, FailureCause::Controller(e)))?;
        self.advance().map_err(|e| LoopError::at(period, t, FailureCause::Plant(e)))
    }

    /// The state now.
    ///
    /// # Errors
    /// [`LoopError::Run`] with [`FailureCause::Reference`]: the reference at the current time
    /// could not be evaluated.
    fn state(&self) -> Result<Self::Final, LoopError<Self::Real>> {
        let t = self.time_s();
        let reference =
            self.reference(t).map_err(|e| LoopError::at(self.steps(), t, FailureCause::Reference(e)))?;
        Ok(self.final_state(&reference))
    }
}

/// A scenario that builds its loop and says how long to run it.
pub trait LoopScenario {
    /// The loop it builds.
    type Loop: SampledLoop;

    /// Builds the loop at the scenario's start.
    ///
    /// # Errors
    /// The loop's refusal of the scenario ([`Error::InvalidParameter`]).
    fn build(&self) -> Result<Self::Loop, Error>;

    /// Number of controller updates (sampling periods) to run.
    fn control_steps(&self) -> u32;
}

/// The final state of scenario `S`'s loop.
pub type FinalOf<S> = <<S as LoopScenario>::Loop as SampledLoop>::Final;

/// The float type of scenario `S`'s loop.
pub type RealOf<S> = <<S as LoopScenario>::Loop as SampledLoop>::Real;

/// Runs `scenario` to the end and returns the final state.
///
/// # Errors
/// The first [`LoopError`].
pub fn run<S: LoopScenario>(scenario: &S) -> Result<FinalOf<S>, LoopError<RealOf<S>>> {
    let mut closed = scenario.build().map_err(LoopError::Setup)?;
    for _ in 0..scenario.control_steps() {
        closed.step()?;
    }
    closed.state()
}

/// Distance from the trailer axle P1 (q's x, y) to the reference point [m].
pub fn position_error_m<T: ReportReal>(reference: &Reference<T>, q: &Configuration<T>) -> T {
    let (dx, dy) = (q[0] - reference.xr, q[1] - reference.yr);
    (dx * dx + dy * dy).sqrt()
}

impl<T> LoopError<T> {
    /// The run stopped in sampling period `period` (0-based) at `t_s` because of `cause`.
    pub fn at(period: u32, t_s: T, cause: FailureCause<T>) -> Self {
        LoopError::Run { period, failure: RunFailure::at(t_s, cause) }
    }
}

/// Assertions that the loops' tests share.
#[cfg(test)]
pub(crate) mod testing {
    use super::{LoopScenario, run};
    use crate::LoopError;
    use ttwr_core::Error;

    /// Asserts that `scenario` is refused at setup, naming the parameter `name`.
    pub(crate) fn assert_refused<S: LoopScenario>(scenario: &S, name: &'static str) {
        match run(scenario) {
            Err(LoopError::Setup(error)) => assert_eq!(error, Error::InvalidParameter { name }),
            Err(other) => panic!("expected a setup error naming {name}, got {other:?}"),
            Ok(_) => panic!("expected a setup error naming {name}, the run succeeded"),
        }
    }
}

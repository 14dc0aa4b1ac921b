//! [`RunFailure`]: why and when a closed loop stopped, shared by the simulator, the stepper and
//! the firmware. Its `Display` is the text of a run summary's `failure`.

use core::fmt;

use crate::error::Error;
use crate::plant::Divergence;

use super::SensingFailure;

/// Where in a run a failure arose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureStage {
    /// Building the initial state (before the first step).
    Initial,
    /// At a sample instant, or at the end of a step (the state it reached).
    Sample,
    /// At a later stage of an RK4 step (the controller or the plant refused a stage's state).
    InsideStep,
}

/// What failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureCause<T> {
    /// The initial state (e.g. u(0) at |ψ(0)| = π/2 does not determine ν(0)).
    InitialState(Error),
    /// The controller refused its input (outside its domain, non-finite).
    Controller(Error),
    /// The plant's rates could not be evaluated.
    Plant(Error),
    /// The reference could not be evaluated.
    Reference(Error),
    /// The state left the divergence limits.
    Diverged(Divergence<T>),
    /// The sensors and the estimator could not give a measurement (blind, refused input).
    Sensing(SensingFailure<T>),
}

/// Why and when a run stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunFailure<T> {
    /// Time \[s\]: the sample instant, or the start of the step that failed inside, or the end of
    /// a step whose result diverged.
    pub t_s: T,
    /// Where.
    pub stage: FailureStage,
    /// What.
    pub cause: FailureCause<T>,
}

impl<T> RunFailure<T> {
    /// A failure at sample instant (or step end) `t_s`.
    pub fn at(t_s: T, cause: FailureCause<T>) -> Self {
        Self { t_s, stage: FailureStage::Sample, cause }
    }

    /// A failure inside the RK4 step that starts at `t_s`.
    pub fn inside_step(t_s: T, cause: FailureCause<T>) -> Self {
        Self { t_s, stage: FailureStage::InsideStep, cause }
    }

    /// The core error behind the failure (`None` for a divergence).
    pub fn error(&self) -> Option<Error> {
        match self.cause {
            FailureCause::InitialState(e)
            | FailureCause::Controller(e)
            | FailureCause::Plant(e)
            | FailureCause::Reference(e) => Some(e),
            FailureCause::Sensing(SensingFailure::Estimator(e)) => Some(e),
            FailureCause::Diverged(_) | FailureCause::Sensing(_) => None,
        }
    }
}

impl<T: fmt::Display + fmt::LowerExp> fmt::Display for FailureCause<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureCause::InitialState(e) => write!(f, "{e}"),
            FailureCause::Controller(e) => write!(f, "controller: {e}"),
            FailureCause::Plant(e) => write!(f, "plant: {e}"),
            FailureCause::Reference(e) => write!(f, "reference: {e}"),
            FailureCause::Diverged(d) => write!(f, "{d}"),
            FailureCause::Sensing(s) => write!(f, "{s}"),
        }
    }
}

impl<T: fmt::Display + fmt::LowerExp> fmt::Display for RunFailure<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = &self.t_s;
        match self.stage {
            FailureStage::Initial => write!(f, "initial state: {}", self.cause),
            FailureStage::Sample => write!(f, "t = {t:.3} s: {}", self.cause),
            FailureStage::InsideStep => write!(f, "t = {t:.3} s (inside the RK4 step): {}", self.cause),
        }
    }
}

impl<T: fmt::Debug + fmt::Display + fmt::LowerExp> core::error::Error for RunFailure<T> {}

//! The closed-loop engine of ttwr: a controller, a plant and the one integrator
//! ([`crate::integrate`]), run either continuously (the controller evaluated at every RK4
//! stage, γ̂ integrated with the plant: [`run_continuous`]) or sampled (the controller evaluated
//! once per sample period and its torque held, zero-order hold: [`run_sampled`]). The simulator,
//! the stepper of loops closed through something else, and the firmware all run these.
//!
//! Everything is generic over the float type, `no_std` and allocation-free. A run reports to a
//! [`LoopObserver`] and ends with a [`LoopEnd`]; a failure of the run (the controller refused a
//! state, the plant diverged) is part of the result ([`RunFailure`]), only the observer's own
//! errors are errors.

mod continuous;
mod control;
pub mod engine;
mod failure;
mod record;
mod sampled;
mod sensing;

pub use continuous::{LoopState, run_continuous};
pub(crate) use control::robust_update;
pub use control::{ContinuousControl, Measurement, SampledControl};
pub use failure::{FailureCause, FailureStage, RunFailure};
pub use record::{EstimateRecord, IgnoreRecords, LoopObserver, LoopRecord, SampleRecord};
pub use sampled::{hold_over, hold_step, hold_steps, run_sampled, run_sampled_sensed};
pub use sensing::{PerfectFeedback, Sensed, Sensing, SensingFailure};

use nalgebra::Vector4;

use crate::math::{Real, lit};

/// The time grid of a run: plant steps of `dt_s` at t_k = k·dt (a product, so that no rounding
/// accumulates), k = 0..=steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing<T> {
    /// The plant's RK4 step \[s\].
    pub dt_s: T,
    /// The number of steps: the run covers [0, steps·dt].
    pub steps: u64,
}

impl<T: Real> Timing<T> {
    /// t_k = k·dt \[s\].
    pub fn time_s(&self, k: u64) -> T {
        // Exact for k < 2⁵³: the conversion of k is exact, and the one product rounds once.
        lit::<T>(k as f64) * self.dt_s
    }
}

/// How a run ended: its failure (if any), the time of its last sample and its final γ̂.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopEnd<T> {
    /// Why it stopped early, `None` if it ran to the end.
    pub failure: Option<RunFailure<T>>,
    /// The time of the last sample \[s\].
    pub t_end_s: T,
    /// The adaptive estimates γ̂ at the end.
    pub gamma_hat: Vector4<T>,
}

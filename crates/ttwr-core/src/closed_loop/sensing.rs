//! What a sampled controller measures: the plant's true state ([`PerfectFeedback`], the paper's
//! assumption) or what sensors and a state estimator make of it (a [`Sensing`] of the
//! simulator's sensor models, docs/estimator.md). The loop shows the sensing the true state at
//! every plant step (a camera exposes its frames, encoders count), asks it for the measurement
//! at every sample, and tells it the torque commanded there (the estimator's input).

use core::fmt;

use crate::Torque;
use crate::error::Error;
use crate::estimator::{CameraPose, Estimate};
use crate::math::Real;
use crate::model::Model;
use crate::plant::PlantState;

use super::Measurement;

/// What the sensing gives the controller at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sensed<T> {
    /// A measurement, with the estimate it came from (none for perfect feedback) and the camera
    /// pose delivered last at this sample, if one was (for the logs).
    Measured {
        /// What the controller sees.
        measurement: Measurement<T>,
        /// The estimator's estimate at the sample.
        estimate: Option<Estimate<T>>,
        /// The newest camera pose delivered at this sample.
        pose: Option<CameraPose<T>>,
    },
    /// Nothing to measure yet (no camera pose has arrived): the loop holds zero torque.
    Waiting,
}

/// Why sensing ended a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensingFailure<T> {
    /// No camera pose was fused for longer than the estimator's limit: (seconds since the last
    /// fused capture, the limit).
    Blind(T, T),
    /// The estimator refused its input.
    Estimator(Error),
}

impl<T: fmt::Display> fmt::Display for SensingFailure<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SensingFailure::Blind(since, limit) => {
                write!(f, "estimator blind: no camera pose fused for {since:.3} s (limit {limit} s)")
            }
            SensingFailure::Estimator(e) => write!(f, "estimator: {e}"),
        }
    }
}

/// The measurement path of a sampled loop.
pub trait Sensing<T: Real> {
    /// The true state at the start of plant step `t_s` (before that step's sample, if any), with
    /// the plant model in force.
    ///
    /// # Errors
    /// A sensor that cannot measure the state.
    fn plant_step(&mut self, t_s: T, x: &PlantState<T>, model: &Model<T>) -> Result<(), SensingFailure<T>>;

    /// What the controller measures at the sample `t_s`; `truth` is the plant's true
    /// measurement there (what perfect feedback returns).
    ///
    /// # Errors
    /// Blindness, or the estimator's errors.
    fn measure(&mut self, t_s: T, truth: &Measurement<T>) -> Result<Sensed<T>, SensingFailure<T>>;

    /// The torque the controller commanded at `t_s`, held until the next sample.
    ///
    /// # Errors
    /// The estimator's errors.
    fn commanded(&mut self, t_s: T, tau: &Torque<T>) -> Result<(), SensingFailure<T>>;
}

/// Perfect state feedback: the controller measures the true q, u and ν (the paper's
/// simulations).
#[derive(Debug, Default, Clone, Copy)]
pub struct PerfectFeedback;

impl<T: Real> Sensing<T> for PerfectFeedback {
    #[inline(always)]
    fn plant_step(
        &mut self,
        _t_s: T,
        _x: &PlantState<T>,
        _model: &Model<T>,
    ) -> Result<(), SensingFailure<T>> {
        Ok(())
    }

    #[inline(always)]
    fn measure(&mut self, _t_s: T, truth: &Measurement<T>) -> Result<Sensed<T>, SensingFailure<T>> {
        Ok(Sensed::Measured { measurement: *truth, estimate: None, pose: None })
    }

    #[inline(always)]
    fn commanded(&mut self, _t_s: T, _tau: &Torque<T>) -> Result<(), SensingFailure<T>> {
        Ok(())
    }
}

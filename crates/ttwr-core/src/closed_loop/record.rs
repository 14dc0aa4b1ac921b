//! What a closed loop reports while it runs: one [`LoopRecord`] per controller evaluation that
//! is logged and one [`SampleRecord`] per plant step, delivered to a [`LoopObserver`].

use nalgebra::{Vector2, Vector4};

use crate::dynamic_control::ControlOutput;
use crate::estimator::{CameraPose, Estimate};
use crate::params::VehicleParams;
use crate::plant::PlantState;
use crate::{Configuration, Torque, Velocity};

/// One controller evaluation with the plant state it saw.
#[derive(Debug, Clone, Copy)]
pub struct LoopRecord<'a, T> {
    /// Time \[s\].
    pub t_s: T,
    /// Plant step index (t = step·dt).
    pub step: u64,
    /// True configuration q.
    pub q: Configuration<T>,
    /// Measured u = (u1, u2).
    pub u: Velocity<T>,
    /// Tractor velocities ν = (v0, ω0).
    pub nu: Vector2<T>,
    /// Every term of the controller.
    pub out: &'a ControlOutput<T>,
    /// γ̂ used by this evaluation.
    pub gamma_hat: Vector4<T>,
    /// Torque applied after saturation [N·m].
    pub tau_applied: Torque<T>,
    /// Which wheels saturated (right, left).
    pub saturated: [bool; 2],
    /// Disturbance felt, as a wheel torque [N·m].
    pub disturbance_torque: Torque<T>,
    /// Plant parameters in force.
    pub plant_params: &'a VehicleParams<T>,
}

/// The plant at one sample instant t = step·dt, with the control in force.
#[derive(Debug, Clone, Copy)]
pub struct SampleRecord<T> {
    /// Time \[s\].
    pub t_s: T,
    /// Step index.
    pub step: u64,
    /// True configuration q.
    pub q: Configuration<T>,
    /// Reference configuration q_r.
    pub q_ref: Configuration<T>,
    /// Measured u.
    pub u: Velocity<T>,
    /// The command u_c in force (18).
    pub u_c: Velocity<T>,
    /// The tracking error e (11) (angles wrapped).
    pub e: Vector4<T>,
    /// Commanded torque [N·m].
    pub tau_cmd: Torque<T>,
    /// Applied torque [N·m].
    pub tau_applied: Torque<T>,
    /// Saturated wheels.
    pub saturated: [bool; 2],
    /// γ̂ (58).
    pub gamma_hat: Vector4<T>,
}

/// Receives what a closed loop reports; its error stops the run (an I/O failure of a log).
pub trait LoopObserver<T> {
    /// The observer's own error.
    type Error;

    /// Every controller evaluation that is logged: each plant step in continuous mode, each
    /// sample in sampled mode.
    ///
    /// # Errors
    /// The observer's own failure.
    fn on_loop(&mut self, record: &LoopRecord<'_, T>) -> Result<(), Self::Error>;

    /// Every plant step's sample.
    ///
    /// # Errors
    /// The observer's own failure.
    fn on_sample(&mut self, record: &SampleRecord<T>) -> Result<(), Self::Error>;

    /// Every sample of a loop closed through a state estimator (docs/estimator.md): the
    /// estimate the controller used, the true state, and the newest camera pose.
    ///
    /// # Errors
    /// The observer's own failure.
    fn on_estimate(&mut self, record: &EstimateRecord<'_, T>) -> Result<(), Self::Error> {
        let _ = record;
        Ok(())
    }
}

/// The estimator at one sample, against the truth.
#[derive(Debug, Clone, Copy)]
pub struct EstimateRecord<'a, T> {
    /// Time \[s\].
    pub t_s: T,
    /// Plant step index.
    pub step: u64,
    /// The estimate (q̂, ν̂, δ̂, standard deviations, status).
    pub estimate: &'a Estimate<T>,
    /// The true state.
    pub truth: &'a PlantState<T>,
    /// The disturbance the plant felt there, as a wheel torque [N·m] (the truth of δ̂ when the
    /// model is otherwise exact).
    pub disturbance_torque: Torque<T>,
    /// The newest camera pose delivered at this sample.
    pub pose: Option<CameraPose<T>>,
}

/// An observer that keeps nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct IgnoreRecords;

impl<T> LoopObserver<T> for IgnoreRecords {
    type Error = core::convert::Infallible;
    fn on_loop(&mut self, _record: &LoopRecord<'_, T>) -> Result<(), Self::Error> {
        Ok(())
    }
    fn on_sample(&mut self, _record: &SampleRecord<T>) -> Result<(), Self::Error> {
        Ok(())
    }
}

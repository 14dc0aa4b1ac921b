//! What a run reports while it runs: one record per control loop and one per plant sample,
//! delivered to a [`Sink`] (an MCAP log, an in-memory recorder, or nothing).

use nalgebra::{Vector2, Vector4};
use ttwr_core::dynamic_control::ControlOutput;
use ttwr_core::params::VehicleParams;
use ttwr_core::{Config, Torque, Velocity};

use crate::error::SimError;
use crate::summary::Summary;

/// One controller evaluation with the plant state it saw.
#[derive(Debug, Clone, Copy)]
pub struct LoopRecord<'a> {
    /// Time [s].
    pub t_s: f64,
    /// Plant step index (t = step·dt).
    pub step: u64,
    /// True configuration.
    pub q: Config<f64>,
    /// Measured u.
    pub u: Velocity<f64>,
    /// Tractor velocities ν.
    pub nu: Vector2<f64>,
    /// Every term of the controller.
    pub out: &'a ControlOutput<f64>,
    /// γ̂ used by this evaluation.
    pub gamma_hat: Vector4<f64>,
    /// Torque applied after saturation [N·m].
    pub tau_applied: Torque<f64>,
    /// Which wheels saturated (right, left).
    pub saturated: [bool; 2],
    /// Disturbance felt, as a wheel torque [N·m].
    pub disturbance_torque: Torque<f64>,
    /// Plant parameters in force.
    pub plant_params: &'a VehicleParams<f64>,
}

/// The plant at one sample instant t = step·dt, with the control in force.
#[derive(Debug, Clone, Copy)]
pub struct SampleRecord {
    /// Time [s].
    pub t_s: f64,
    /// Step index.
    pub step: u64,
    /// True configuration.
    pub q: Config<f64>,
    /// Reference configuration.
    pub q_ref: Config<f64>,
    /// Measured u.
    pub u: Velocity<f64>,
    /// The command u_c in force.
    pub u_c: Velocity<f64>,
    /// The tracking error e (angles wrapped).
    pub e: Vector4<f64>,
    /// Commanded torque [N·m].
    pub tau_cmd: Torque<f64>,
    /// Applied torque [N·m].
    pub tau_applied: Torque<f64>,
    /// Saturated wheels.
    pub saturated: [bool; 2],
    /// γ̂.
    pub gamma_hat: Vector4<f64>,
}

/// Receives what a run reports. Every method has a no-op default.
pub trait Sink {
    /// Once before the first step.
    ///
    /// # Errors
    /// A sink's own failure (e.g. I/O) stops the run.
    fn begin(&mut self) -> Result<(), SimError> {
        Ok(())
    }
    /// Every controller evaluation that is logged: each plant step in continuous mode, each
    /// sample in sampled mode.
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn on_loop(&mut self, _record: &LoopRecord<'_>) -> Result<(), SimError> {
        Ok(())
    }
    /// Every plant sample (each dt).
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn on_sample(&mut self, _record: &SampleRecord) -> Result<(), SimError> {
        Ok(())
    }
    /// Once at the end, also when the run failed.
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn end(&mut self, _summary: &Summary) -> Result<(), SimError> {
        Ok(())
    }
}

/// A sink that keeps nothing (benchmarks, metrics only).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl Sink for NullSink {}

impl<A: Sink, B: Sink> Sink for (A, B) {
    fn begin(&mut self) -> Result<(), SimError> {
        self.0.begin()?;
        self.1.begin()
    }
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        self.0.on_loop(r)?;
        self.1.on_loop(r)
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.on_sample(r)?;
        self.1.on_sample(r)
    }
    fn end(&mut self, s: &Summary) -> Result<(), SimError> {
        self.0.end(s)?;
        self.1.end(s)
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self) -> Result<(), SimError> {
        (**self).begin()
    }
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        (**self).on_loop(r)
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        (**self).on_sample(r)
    }
    fn end(&mut self, s: &Summary) -> Result<(), SimError> {
        (**self).end(s)
    }
}

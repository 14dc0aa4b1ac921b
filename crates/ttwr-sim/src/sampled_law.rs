//! The controllers the sampled loop can run: the paper's laws with γ̂ advanced by forward Euler
//! per period, and the `robust` controller with its own state. Both produce a [`ControlOutput`]
//! for the logs and report the adaptive estimates they used.

use nalgebra::Vector4;
use ttwr_core::Error;
use ttwr_core::Velocity;
use ttwr_core::dynamic_control::{ControlOutput, SampledController};
use ttwr_core::flat::FlatOutput;
use ttwr_core::robust::{RobustController, RobustOutput, RobustState};

use crate::plant::PlantState;

/// A controller evaluated once per sample on the measured plant state.
pub trait SampledLaw {
    /// The adaptive estimates the next sample will use (γ̂ for RAFLDC; zero for the others).
    fn estimates(&self) -> Vector4<f64>;

    /// One sample at `t_s` on the plant state with the measured `u`.
    ///
    /// # Errors
    /// The controller's errors.
    fn sample(
        &mut self,
        t_s: f64,
        state: &PlantState,
        u: &Velocity<f64>,
    ) -> Result<ControlOutput<f64>, Error>;
}

impl<F: FlatOutput<f64>> SampledLaw for SampledController<f64, F> {
    fn estimates(&self) -> Vector4<f64> {
        *self.gamma_hat()
    }

    fn sample(
        &mut self,
        t_s: f64,
        state: &PlantState,
        u: &Velocity<f64>,
    ) -> Result<ControlOutput<f64>, Error> {
        self.step(t_s, &state.q, u)
    }
}

/// The `robust` controller with its state, as a [`SampledLaw`]: it measures ν (wheel encoders).
#[derive(Debug, Clone)]
pub struct RobustLaw<F> {
    /// The controller.
    pub controller: RobustController<f64, F>,
    /// Its state.
    pub state: RobustState<f64>,
}

impl<F: FlatOutput<f64>> SampledLaw for RobustLaw<F> {
    fn estimates(&self) -> Vector4<f64> {
        Vector4::zeros()
    }

    fn sample(
        &mut self,
        t_s: f64,
        state: &PlantState,
        _u: &Velocity<f64>,
    ) -> Result<ControlOutput<f64>, Error> {
        let out = self.controller.step(&mut self.state, t_s, &state.q, &state.nu)?;
        Ok(control_output(&out))
    }
}

/// The robust update in the log's vocabulary: ε = ν_c − ν, the compensation δ̂ in
/// `tau_robust`, no adaptive bound (ρ̂, regressor and dγ̂/dt zero).
pub fn control_output(out: &RobustOutput<f64>) -> ControlOutput<f64> {
    ControlOutput {
        reference: out.reference,
        kinematic: out.kinematic,
        eps: out.eps,
        tau_feedforward: out.tau_feedforward,
        tau_feedback: out.tau_feedback,
        tau_robust: out.tau_compensation,
        tau: out.tau,
        rho: 0.0,
        regressor: Vector4::zeros(),
        gamma_dot: Vector4::zeros(),
        s_dot_norm: 0.0,
    }
}

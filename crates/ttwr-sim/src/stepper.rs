//! A plant you step by hand and a sampled controller you feed with your own measurements: the
//! building block of loops closed through something else (a camera, a network, hardware).

use nalgebra::Vector4;
use ttwr_core::dynamic_control::{ControlOutput, Controller};
use ttwr_core::flat::Trajectory;
use ttwr_core::{Config, Torque, Velocity};

use crate::choice::{ControllerChoice, Mode};
use crate::error::SimError;
use crate::plant::PlantState;
use crate::sampled_law::{RobustLaw, control_output};
use crate::scenario::Scenario;
use crate::sim::{Simulation, robust_config};
use ttwr_core::kinematics::nu_from_u;
use ttwr_core::robust::RobustController;

/// The scenario's plant and a sampled controller, advanced explicitly: [`Stepper::control`]
/// evaluates the controller once on a measured state at the current time and latches the torque
/// (zero-order hold); [`Stepper::advance`] integrates the plant with it.
///
/// The adaptive estimates are advanced by forward Euler over the time that actually passed: each
/// `control` first adds (t − t_previous)·dγ̂/dt of the previous update, then evaluates. With
/// calls every Ts this is exactly the simulator's sampled mode, whatever Ts the caller uses.
#[derive(Debug, Clone)]
pub struct Stepper {
    sim: Simulation,
    controller: Controller<f64, Trajectory<f64>>,
    /// The `robust` controller and its state when it is the choice.
    robust: Option<RobustLaw<Trajectory<f64>>>,
    gamma_hat: Vector4<f64>,
    /// Time and dγ̂/dt of the last successful update.
    last_update: Option<(f64, Vector4<f64>)>,
    state: PlantState,
    step: u64,
    tau_cmd: Torque<f64>,
    tau_applied: Torque<f64>,
    failure: Option<String>,
}

impl Stepper {
    /// The plant of `scenario` at its initial state, zero torque latched.
    ///
    /// # Errors
    /// The scenario's validation errors and an initial state at a singularity.
    pub fn new(scenario: &Scenario, choice: ControllerChoice) -> Result<Self, SimError> {
        let sim = Simulation::new(scenario, choice, Mode::Sampled)?;
        let controller = *sim.controller();
        let robust = match choice {
            ControllerChoice::Robust => {
                // Designed for the scenario's sample period, the period a camera loop runs at.
                let config = robust_config(&scenario.controller, scenario.controller.sample_period_s);
                let controller = RobustController::new(config, scenario.trajectory.to_core())?;
                Some(RobustLaw { state: controller.initial_state(), controller })
            }
            _ => None,
        };
        let state = sim.plant().initial_state(Config::from(scenario.initial.q), scenario.initial.u.into())?;
        Ok(Self {
            sim,
            controller,
            robust,
            gamma_hat: Vector4::from(scenario.controller.gamma_hat0),
            last_update: None,
            state,
            step: 0,
            tau_cmd: Torque::zeros(),
            tau_applied: Torque::zeros(),
            failure: None,
        })
    }

    /// Current plant time [s].
    pub fn t(&self) -> f64 {
        self.step as f64 * self.sim.scenario().dt_s
    }

    /// The true plant state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The true u = (speed of P1, tractor yaw rate).
    pub fn u(&self) -> Velocity<f64> {
        let ctx = self.sim.plant().context(self.t());
        self.sim.plant().measured_u(&ctx, &self.state)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        self.sim.scenario()
    }

    /// Current γ̂.
    pub fn gamma_hat(&self) -> &Vector4<f64> {
        &self.gamma_hat
    }

    /// Latched commanded and applied torques.
    pub fn torques(&self) -> (Torque<f64>, Torque<f64>) {
        (self.tau_cmd, self.tau_applied)
    }

    /// Why the run stopped, if it did.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    /// Evaluates the controller at the current time on a measured (q, u) and latches its
    /// torque. On a controller error the stepper records the failure and keeps the old torque.
    ///
    /// # Errors
    /// The failure reason.
    pub fn control(&mut self, q: &Config<f64>, u: &Velocity<f64>) -> Result<ControlOutput<f64>, String> {
        if let Some(f) = &self.failure {
            return Err(f.clone());
        }
        let t = self.t();
        if let Some(law) = &mut self.robust {
            // robust measures ν; from the measured u with the controller's (on-axle) model.
            let result = nu_from_u(law.controller.model(), q, u)
                .and_then(|nu| law.controller.step(&mut law.state, t, q, &nu));
            return match result {
                Ok(out) => {
                    self.tau_cmd = out.tau;
                    self.tau_applied = self.sim.plant().saturate(&out.tau).0;
                    Ok(control_output(&out))
                }
                Err(e) => {
                    let reason = format!("t = {t:.3} s: controller: {e}");
                    self.failure = Some(reason.clone());
                    Err(reason)
                }
            };
        }
        let gamma = match self.last_update {
            Some((t_prev, rate)) => self.gamma_hat + rate * (t - t_prev),
            None => self.gamma_hat,
        };
        match self.controller.update(t, q, u, &gamma) {
            Ok(out) => {
                self.gamma_hat = gamma;
                self.last_update = Some((t, out.gamma_dot));
                self.tau_cmd = out.tau;
                self.tau_applied = self.sim.plant().saturate(&out.tau).0;
                Ok(out)
            }
            Err(e) => {
                let reason = format!("t = {t:.3} s: controller: {e}");
                self.failure = Some(reason.clone());
                Err(reason)
            }
        }
    }

    /// Integrates the plant for `duration_s` (rounded to whole steps) with the latched torque.
    /// Does nothing once the run has failed.
    pub fn advance(&mut self, duration_s: f64) {
        let dt = self.sim.scenario().dt_s;
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            self.failure.get_or_insert_with(|| format!("advance: invalid duration {duration_s}"));
            return;
        }
        let steps = (duration_s / dt).round() as u64;
        for _ in 0..steps {
            if self.failure.is_some() {
                return;
            }
            let t = self.t();
            let ctx = self.sim.plant().context(t);
            match self.sim.hold_step(&ctx, t, &self.state, &self.tau_applied) {
                Ok(next) if next.q.iter().chain(next.nu.iter()).all(|v| v.is_finite()) => {
                    self.state = next;
                    self.step += 1;
                }
                Ok(_) => self.failure = Some(format!("t = {t:.3} s: diverged: plant state not finite")),
                Err(e) => self.failure = Some(format!("t = {t:.3} s: plant: {e}")),
            }
        }
    }
}

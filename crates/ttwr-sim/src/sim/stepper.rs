//! A plant you step by hand and a sampled controller you feed with your own measurements: the
//! building block of loops closed through something else (a camera, a network, hardware).

use nalgebra::Vector4;
use ttwr_core::closed_loop::{FailureCause, Measurement, RunFailure, SampledControl};
use ttwr_core::dynamic_control::{ControlOutput, Controller, euler_estimates};
use ttwr_core::kinematics::Trig;
use ttwr_core::plant::{DivergenceLimits, Plant as _};
use ttwr_core::robust::{RobustController, RobustState};
use ttwr_core::{Configuration, Torque, Velocity};

use crate::error::SimError;
use crate::plant::PlantState;
use crate::scenario::Scenario;
use crate::scenario::choice::{ControllerChoice, Mode};
use crate::scenario::controller::robust_config;
use crate::scenario::flat_output::ScenarioFlat;
use crate::sim::Simulation;

/// The `robust` controller and its state.
#[derive(Debug, Clone)]
struct Robust {
    controller: RobustController<f64, ScenarioFlat>,
    state: RobustState<f64>,
}

/// The scenario's plant and a sampled controller, advanced explicitly: [`Stepper::control`]
/// evaluates the controller once on a measured state at the current time and latches the torque
/// (zero-order hold); [`Stepper::advance`] integrates the plant with it, by the core's
/// [`ttwr_core::closed_loop::hold_step`] and within the simulator's [`DivergenceLimits`].
///
/// The adaptive estimates are advanced by forward Euler over the time that actually passed: each
/// `control` first adds (t − t_previous)·dγ̂/dt of the previous update, then evaluates. With
/// calls every Ts this is exactly the simulator's sampled mode, whatever Ts the caller uses.
#[derive(Debug, Clone)]
pub struct Stepper {
    sim: Simulation,
    controller: Controller<f64, ScenarioFlat>,
    /// The `robust` controller and its state when it is the choice.
    robust: Option<Robust>,
    gamma_hat: Vector4<f64>,
    /// Time and dγ̂/dt of the last successful update.
    last_update: Option<(f64, Vector4<f64>)>,
    state: PlantState,
    step: u64,
    tau_cmd: Torque<f64>,
    tau_applied: Torque<f64>,
    failure: Option<RunFailure<f64>>,
}

impl Stepper {
    /// The plant of `scenario` at its initial state, zero torque latched.
    ///
    /// # Errors
    /// The scenario's validation errors and an initial state at a singularity.
    pub fn new(scenario: &Scenario, choice: ControllerChoice) -> Result<Self, SimError> {
        if matches!(
            scenario.trajectory,
            crate::scenario::trajectory::TrajectorySpec::Builtin(
                ttwr_core::flat::Trajectory::ForwardReverse(_)
            )
        ) {
            return Err(SimError::invalid(
                "trajectory",
                "the stepper does not run forward-reverse (stop-and-go) trajectories; use Simulation",
            ));
        }
        if matches!(&scenario.trajectory, crate::scenario::trajectory::TrajectorySpec::Spline(s) if !s.stops.is_empty())
        {
            return Err(SimError::invalid(
                "trajectory.stops",
                "the stepper does not run splines with stops (stop-and-go); use Simulation",
            ));
        }
        let sim = Simulation::new(scenario, choice, Mode::Sampled)?;
        let controller = sim.controller().clone();
        let robust = match choice {
            ControllerChoice::Robust => {
                // Designed for the scenario's sample period, the period a camera loop runs at.
                let config = robust_config(&scenario.controller, scenario.controller.sample_period_s);
                let controller = RobustController::new(config, sim.controller().flat().clone())?
                    .with_direction(scenario.direction);
                Some(Robust { state: controller.initial_state(), controller })
            }
            _ => None,
        };
        let state =
            sim.plant().initial_state(Configuration::from(scenario.initial.q), scenario.initial.u.into())?;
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

    /// Current plant time \[s\].
    pub fn t(&self) -> f64 {
        self.sim.timing().time_s(self.step)
    }

    /// The true plant state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The true u = (speed of P1, tractor yaw rate).
    pub fn u(&self) -> Velocity<f64> {
        let ctx = self.sim.plant().context(self.t());
        self.sim.plant().measured_u(&ctx, &self.state, &Trig::new(&self.state.q))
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
    pub fn failure(&self) -> Option<&RunFailure<f64>> {
        self.failure.as_ref()
    }

    /// Evaluates the controller at the current time on a measured (q, u) and latches its
    /// torque. On a controller error the stepper records the failure and keeps the old torque.
    ///
    /// # Errors
    /// The run's failure (this one, or the earlier one that stopped it).
    pub fn control(
        &mut self,
        q: &Configuration<f64>,
        u: &Velocity<f64>,
    ) -> Result<ControlOutput<f64>, RunFailure<f64>> {
        // robust measures ν; from the measured u with the controller's (on-axle) model.
        self.control_measured(&Measurement {
            q: *q,
            u: *u,
            nu: None,
            disturbance_nm: None,
            hitch_offset_m: None,
        })
    }

    /// As [`Stepper::control`] on a whole measurement: a state estimator's q̂, u, ν̂ and, for
    /// `robust`, its δ̂ and d̂0 (docs/estimator.md, §7).
    ///
    /// # Errors
    /// As [`Stepper::control`].
    pub fn control_measured(&mut self, m: &Measurement<f64>) -> Result<ControlOutput<f64>, RunFailure<f64>> {
        if let Some(f) = self.failure {
            return Err(f);
        }
        let t = self.t();
        let (q, u) = (&m.q, &m.u);
        let result = match &mut self.robust {
            Some(r) => r.controller.update(t, m, &mut r.state),
            None => {
                let mut gamma = self.gamma_hat;
                if let Some((t_prev, rate)) = self.last_update {
                    euler_estimates(&mut gamma, &rate, t - t_prev);
                }
                self.controller.update(t, q, u, &gamma).inspect(|out| {
                    self.gamma_hat = gamma;
                    self.last_update = Some((t, out.gamma_dot));
                })
            }
        };
        match result {
            Ok(out) => {
                self.tau_cmd = out.tau;
                self.tau_applied = self.sim.plant().saturate(&out.tau).0;
                Ok(out)
            }
            Err(e) => Err(*self.failure.insert(RunFailure::at(t, FailureCause::Controller(e)))),
        }
    }

    /// Integrates the plant for `duration_s` (rounded to whole steps) with the latched torque.
    /// Does nothing once the run has failed; a plant failure or divergence is recorded as the
    /// run's failure ([`Stepper::failure`]).
    ///
    /// # Errors
    /// [`SimError::InvalidArgument`] for a negative or non-finite duration.
    pub fn advance(&mut self, duration_s: f64) -> Result<(), SimError> {
        let dt = self.sim.scenario().dt_s;
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(SimError::InvalidArgument {
                option: "duration_s".into(),
                reason: format!("must be finite and >= 0, got {duration_s}"),
            });
        }
        let steps = (duration_s / dt).round() as u64;
        let limits = DivergenceLimits::default();
        for _ in 0..steps {
            if self.failure.is_some() {
                break;
            }
            let t = self.t();
            let ctx = self.sim.plant().context(t);
            match self.sim.hold_step(&ctx, t, &self.state, &self.tau_applied) {
                Ok(next) => match limits.check(&next) {
                    Some(d) => self.failure = Some(RunFailure::at(t + dt, FailureCause::Diverged(d))),
                    None => {
                        self.state = next;
                        self.step += 1;
                    }
                },
                Err(e) => self.failure = Some(RunFailure::at(t, FailureCause::Plant(e))),
            }
        }
        Ok(())
    }
}

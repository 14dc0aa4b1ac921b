//! The closed-loop simulator: classical fixed-step RK4 of the true plant with the controller
//! either evaluated at every stage (continuous) or held over a sample period (sampled).

use nalgebra::Vector4;
use ttwr_core::dynamic_control::{ControlOutput, Controller, ControllerConfig, SampledController};
use ttwr_core::flat::{FlatOutput, Trajectory};
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, tracking_error};
use ttwr_core::kinematics::{Trig, u_from_nu_matrix};
use ttwr_core::reference::Reference;
use ttwr_core::robust::{RobustConfig, RobustController};
use ttwr_core::{Config, Torque, Velocity};

use crate::choice::{ControllerChoice, Mode};
use crate::error::SimError;
use crate::plant::{Plant, PlantRates, PlantState, StepContext};
use crate::record::{LoopRecord, SampleRecord, Sink};
use crate::sampled_law::{RobustLaw, SampledLaw};
use crate::scenario::{ControllerSpec, Scenario};
use crate::summary::{MetricsAccumulator, Summary};

/// Above these the run is declared diverged: |v0| [m/s], |ω0| [rad/s], |x|, |y| [m].
const DIVERGED_SPEED_MPS: f64 = 20.0;
const DIVERGED_YAW_RATE_RADPS: f64 = 500.0;
const DIVERGED_POSITION_M: f64 = 100.0;

/// The core controller configuration of a scenario's controller settings for a choice of law.
pub fn controller_config(spec: &ControllerSpec, choice: ControllerChoice) -> ControllerConfig<f64> {
    ControllerConfig {
        params: spec.params,
        kinematic_gains: KinematicGains {
            k1: spec.k_kinematic[0],
            k2: spec.k_kinematic[1],
            k3: spec.k_kinematic[2],
        },
        limits: DomainLimits {
            max_abs_e_theta1_rad: spec.max_abs_e_theta1_rad,
            max_abs_psi_rad: spec.max_abs_psi_rad,
        },
        k_dynamic: spec.k_dynamic,
        kind: choice.kind(spec),
        min_ref_speed_mps: spec.min_ref_speed_mps,
    }
}

/// The `robust` controller's configuration of a scenario's controller settings at sample
/// period `period_s` (the plant step in continuous mode, the sample period in sampled mode).
pub fn robust_config(spec: &ControllerSpec, period_s: f64) -> RobustConfig<f64> {
    let c = controller_config(spec, ControllerChoice::Robust);
    RobustConfig {
        params: c.params,
        kinematic_gains: c.kinematic_gains,
        limits: c.limits,
        min_ref_speed_mps: c.min_ref_speed_mps,
        k_velocity_per_s: c.k_dynamic,
        observer_bandwidth_radps: spec.robust.observer_bandwidth_radps,
        disturbance_max_nm: spec.robust.disturbance_max_nm,
        tau_max_nm: spec.robust.tau_max_nm,
        period_s,
        supervisor: spec.robust.supervisor,
        hitch_offset_m: spec.robust.hitch_offset_m,
        estimate_hitch_offset: spec.robust.estimate_hitch_offset,
        hitch_forgetting_s: spec.robust.hitch_forgetting_s,
    }
}

/// The controller of a scenario, for a given choice of law.
///
/// # Errors
/// [`SimError::Core`] if the controller configuration is invalid.
pub fn build_controller(
    scenario: &Scenario,
    choice: ControllerChoice,
) -> Result<Controller<f64, Trajectory<f64>>, SimError> {
    Ok(Controller::new(controller_config(&scenario.controller, choice), scenario.trajectory.to_core())?)
}

/// A run: scenario, controller and mode, validated and ready. Running it does not change it,
/// so the same simulation can be run many times (and gives the same bits each time).
///
/// `F` is the flat output tracked: the scenario's built-in trajectory by default, or any
/// [`FlatOutput`] given to [`Simulation::with_flat`] (a closure, a Python function, a spline).
#[derive(Clone)]
pub struct Simulation<F = Trajectory<f64>> {
    scenario: Scenario,
    choice: ControllerChoice,
    mode: Mode,
    plant: Plant,
    controller: Controller<f64, F>,
    /// The `robust` controller when it is the choice (`controller` then only gives references).
    robust: Option<RobustController<f64, F>>,
}

impl<F> std::fmt::Debug for Simulation<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario.name)
            .field("controller", &self.choice)
            .field("mode", &self.mode)
            .finish_non_exhaustive()
    }
}

/// One evaluation of the closed loop at a stage.
struct Stage {
    out: ControlOutput<f64>,
    u: Velocity<f64>,
    rates: PlantRates,
    tau_applied: Torque<f64>,
    saturated: [bool; 2],
}

fn diverged(state: &PlantState) -> Option<String> {
    let finite = state.q.iter().chain(state.nu.iter()).all(|v| v.is_finite());
    if !finite {
        return Some("diverged: the plant state is no longer finite".into());
    }
    if state.nu[0].abs() > DIVERGED_SPEED_MPS {
        return Some(format!(
            "diverged: |v0| = {:.3e} m/s exceeds {DIVERGED_SPEED_MPS} m/s",
            state.nu[0].abs()
        ));
    }
    if state.nu[1].abs() > DIVERGED_YAW_RATE_RADPS {
        return Some(format!(
            "diverged: |omega0| = {:.3e} rad/s exceeds {DIVERGED_YAW_RATE_RADPS} rad/s",
            state.nu[1].abs()
        ));
    }
    if state.q[0].abs().max(state.q[1].abs()) > DIVERGED_POSITION_M {
        return Some(format!("diverged: the robot left the {DIVERGED_POSITION_M} m box"));
    }
    None
}

/// How a run's step loop ended: the failure (if any), the time of the last sample and the
/// final estimates γ̂.
struct LoopEnd {
    failure: Option<String>,
    t_end: f64,
    gamma: Vector4<f64>,
}

/// Shorthand for the loops' `return Ok(end(...))`.
fn end(failure: Option<String>, t_end: f64, gamma: Vector4<f64>) -> LoopEnd {
    LoopEnd { failure, t_end, gamma }
}

/// The sampled mode's zero-order hold: the last controller output, the torque it applies, which
/// wheels saturate, and the γ̂ that output was computed with.
#[derive(Clone, Copy)]
struct Held {
    out: ControlOutput<f64>,
    tau_applied: Torque<f64>,
    saturated: [bool; 2],
    gamma_used: Vector4<f64>,
}

fn add(state: &PlantState, rates: &PlantRates, h: f64) -> PlantState {
    PlantState { q: state.q + rates.q_dot * h, nu: state.nu + rates.nu_dot * h }
}

impl Simulation {
    /// Validates `scenario` and builds the plant and the controller tracking the scenario's
    /// trajectory.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] or [`SimError::Core`] naming what is wrong.
    pub fn new(scenario: &Scenario, choice: ControllerChoice, mode: Mode) -> Result<Self, SimError> {
        Simulation::with_flat(scenario, choice, mode, scenario.trajectory.to_core())
    }
}

impl<F: FlatOutput<f64> + Clone> Simulation<F> {
    /// As [`Simulation::new`], tracking `flat` instead of the scenario's trajectory (which is
    /// then ignored).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] or [`SimError::Core`] naming what is wrong.
    pub fn with_flat(
        scenario: &Scenario,
        choice: ControllerChoice,
        mode: Mode,
        flat: F,
    ) -> Result<Self, SimError> {
        scenario.validate()?;
        let plant = Plant::new(scenario)?;
        let robust = match choice {
            ControllerChoice::Robust => {
                let period_s = match mode {
                    Mode::Continuous => scenario.dt_s,
                    Mode::Sampled => scenario.controller.sample_period_s,
                };
                Some(RobustController::new(robust_config(&scenario.controller, period_s), flat.clone())?)
            }
            _ => None,
        };
        let controller = Controller::new(controller_config(&scenario.controller, choice), flat)?;
        Ok(Self { scenario: scenario.clone(), choice, mode, plant, controller, robust })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The controller choice.
    pub fn choice(&self) -> ControllerChoice {
        self.choice
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<f64, F> {
        &self.controller
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    fn stage(
        &self,
        ctx: &StepContext<'_>,
        t: f64,
        reference: &Reference<f64>,
        state: &PlantState,
        gamma: &Vector4<f64>,
    ) -> Result<Stage, String> {
        // One evaluation of the state's sines and cosines serves the measurement, the controller
        // and the plant.
        let trig = Trig::new(&state.q);
        let u = u_from_nu_matrix(ctx.model, &trig) * state.nu;
        let out = self
            .controller
            .update_with(reference, &state.q, &trig, &u, gamma)
            .map_err(|e| format!("controller: {e}"))?;
        let (tau_applied, saturated) = self.plant.saturate(&out.tau);
        let rates =
            self.plant.rates_trig(ctx, t, state, &trig, &tau_applied).map_err(|e| format!("plant: {e}"))?;
        Ok(Stage { out, rates, tau_applied, saturated, u })
    }

    fn reference(&self, t: f64) -> Result<Reference<f64>, String> {
        self.controller.reference(t).map_err(|e| format!("reference: {e}"))
    }

    /// Runs the simulation, reporting to `sink`. A run that leaves the controller's domain or
    /// diverges stops with its reason in [`Summary::failure`]; the sink has seen every sample up
    /// to then and its `end` is always called.
    ///
    /// # Errors
    /// Only the sink's own errors (e.g. I/O); the run's failures are part of the summary.
    pub fn run<S: Sink>(&self, sink: &mut S) -> Result<Summary, SimError> {
        sink.begin()?;
        let q0 = Config::from(self.scenario.initial.q);
        let u0 = self.scenario.initial.u.into();
        let mut metrics = MetricsAccumulator::new(&self.scenario.windows, self.scenario.dt_s);
        let LoopEnd { failure, t_end, gamma } = match self.plant.initial_state(q0, u0) {
            Err(e) => end(
                Some(format!("initial state: {e}")),
                0.0,
                Vector4::from(self.scenario.controller.gamma_hat0),
            ),
            Ok(state) => match (&self.robust, self.mode) {
                (Some(controller), mode) => {
                    // A sampled-data controller by construction: in continuous mode it samples at
                    // every plant step.
                    let per_sample =
                        if mode == Mode::Continuous { 1 } else { self.scenario.steps_per_sample() };
                    let state0 = controller.initial_state();
                    let mut law = RobustLaw { controller: controller.clone(), state: state0 };
                    self.run_sampled(&mut law, per_sample, state, sink, &mut metrics)?
                }
                (None, Mode::Continuous) => self.run_continuous(state, sink, &mut metrics)?,
                (None, Mode::Sampled) => {
                    let mut law = SampledController::new(
                        self.controller.clone(),
                        self.scenario.controller.sample_period_s,
                        Vector4::from(self.scenario.controller.gamma_hat0),
                    )?;
                    self.run_sampled(&mut law, self.scenario.steps_per_sample(), state, sink, &mut metrics)?
                }
            },
        };
        let summary = Summary {
            scenario: self.scenario.name.clone(),
            controller: self.choice.name().into(),
            mode: self.mode.name().into(),
            survived: failure.is_none(),
            t_end,
            failure,
            gamma_hat: gamma.into(),
            windows: metrics.finish(),
        };
        sink.end(&summary)?;
        Ok(summary)
    }

    fn run_continuous<S: Sink>(
        &self,
        mut state: PlantState,
        sink: &mut S,
        metrics: &mut MetricsAccumulator,
    ) -> Result<LoopEnd, SimError> {
        let dt = self.scenario.dt_s;
        let steps = self.scenario.steps();
        let mut gamma = Vector4::from(self.scenario.controller.gamma_hat0);
        let mut t_last = 0.0;
        // The reference at the end of a step is the one at the start of the next.
        let mut r_start = match self.reference(0.0) {
            Ok(r) => r,
            Err(reason) => return Ok(end(Some(format!("t = 0.000 s: {reason}")), t_last, gamma)),
        };
        for k in 0..=steps {
            let t = k as f64 * dt;
            let ctx = self.plant.context(t);
            let s1 = match self.stage(&ctx, t, &r_start, &state, &gamma) {
                Ok(s) => s,
                Err(reason) => return Ok(end(Some(format!("t = {t:.3} s: {reason}")), t_last, gamma)),
            };
            sink.on_loop(&LoopRecord {
                t_s: t,
                step: k,
                q: state.q,
                u: s1.u,
                nu: state.nu,
                out: &s1.out,
                gamma_hat: gamma,
                tau_applied: s1.tau_applied,
                saturated: s1.saturated,
                disturbance_torque: s1.rates.disturbance_torque,
                plant_params: ctx.model.params(),
            })?;
            let sample = SampleRecord {
                t_s: t,
                step: k,
                q: state.q,
                q_ref: s1.out.reference.q(),
                u: s1.u,
                u_c: s1.out.kinematic.u_c,
                e: s1.out.kinematic.e,
                tau_cmd: s1.out.tau,
                tau_applied: s1.tau_applied,
                saturated: s1.saturated,
                gamma_hat: gamma,
            };
            metrics.add(&sample);
            sink.on_sample(&sample)?;
            t_last = t;
            if k == steps {
                break;
            }
            let half = 0.5 * dt;
            let t_end = (k + 1) as f64 * dt;
            let step = || -> Result<(PlantState, Vector4<f64>, Reference<f64>), String> {
                let r_mid = self.reference(t + half)?;
                let r_end = self.reference(t_end)?;
                let g1 = s1.out.gamma_dot;
                let s2 =
                    self.stage(&ctx, t + half, &r_mid, &add(&state, &s1.rates, half), &(gamma + g1 * half))?;
                let g2 = s2.out.gamma_dot;
                let s3 =
                    self.stage(&ctx, t + half, &r_mid, &add(&state, &s2.rates, half), &(gamma + g2 * half))?;
                let g3 = s3.out.gamma_dot;
                let s4 = self.stage(&ctx, t_end, &r_end, &add(&state, &s3.rates, dt), &(gamma + g3 * dt))?;
                let g4 = s4.out.gamma_dot;
                let sixth = dt / 6.0;
                let next = PlantState {
                    q: state.q
                        + (s1.rates.q_dot + (s2.rates.q_dot + s3.rates.q_dot) * 2.0 + s4.rates.q_dot) * sixth,
                    nu: state.nu
                        + (s1.rates.nu_dot + (s2.rates.nu_dot + s3.rates.nu_dot) * 2.0 + s4.rates.nu_dot)
                            * sixth,
                };
                Ok((next, gamma + (g1 + (g2 + g3) * 2.0 + g4) * sixth, r_end))
            };
            match step() {
                Ok((next, g, r_end)) => {
                    if let Some(reason) = diverged(&next) {
                        return Ok(end(Some(format!("t = {t_end:.3} s: {reason}")), t_last, gamma));
                    }
                    state = next;
                    gamma = g;
                    r_start = r_end;
                }
                Err(reason) => {
                    return Ok(end(
                        Some(format!("t = {t:.3} s (inside the RK4 step): {reason}")),
                        t_last,
                        gamma,
                    ));
                }
            }
        }
        Ok(end(None, t_last, gamma))
    }

    fn run_sampled<S: Sink, L: SampledLaw>(
        &self,
        sampled: &mut L,
        per_sample: u64,
        mut state: PlantState,
        sink: &mut S,
        metrics: &mut MetricsAccumulator,
    ) -> Result<LoopEnd, SimError> {
        let dt = self.scenario.dt_s;
        let steps = self.scenario.steps();
        let mut held: Option<Held> = None;
        let mut t_last = 0.0;
        for k in 0..=steps {
            let t = k as f64 * dt;
            let ctx = self.plant.context(t);
            let u = self.plant.measured_u(&ctx, &state);
            if k % per_sample == 0 {
                let gamma_used = sampled.estimates();
                match sampled.sample(t, &state, &u) {
                    Ok(out) => {
                        let (tau_applied, saturated) = self.plant.saturate(&out.tau);
                        let disturbance_torque = match self.plant.rates(&ctx, t, &state, &tau_applied) {
                            Ok(r) => r.disturbance_torque,
                            Err(e) => {
                                return Ok(end(
                                    Some(format!("t = {t:.3} s: plant: {e}")),
                                    t_last,
                                    gamma_used,
                                ));
                            }
                        };
                        sink.on_loop(&LoopRecord {
                            t_s: t,
                            step: k,
                            q: state.q,
                            u,
                            nu: state.nu,
                            out: &out,
                            gamma_hat: gamma_used,
                            tau_applied,
                            saturated,
                            disturbance_torque,
                            plant_params: ctx.model.params(),
                        })?;
                        held = Some(Held { out, tau_applied, saturated, gamma_used });
                    }
                    Err(e) => {
                        return Ok(end(Some(format!("t = {t:.3} s: controller: {e}")), t_last, gamma_used));
                    }
                }
            }
            let Some(Held { out, tau_applied, saturated, gamma_used }) = held else {
                return Ok(end(Some("no control sample at t = 0".into()), t_last, sampled.estimates()));
            };
            let (q_ref, e) = match self.controller.reference(t) {
                Ok(r) => (r.q(), tracking_error(&r, &state.q)),
                Err(err) => {
                    return Ok(end(
                        Some(format!("t = {t:.3} s: reference: {err}")),
                        t_last,
                        sampled.estimates(),
                    ));
                }
            };
            let sample = SampleRecord {
                t_s: t,
                step: k,
                q: state.q,
                q_ref,
                u,
                u_c: out.kinematic.u_c,
                e,
                tau_cmd: out.tau,
                tau_applied,
                saturated,
                gamma_hat: gamma_used,
            };
            metrics.add(&sample);
            sink.on_sample(&sample)?;
            t_last = t;
            if k == steps {
                break;
            }
            match self.hold_step(&ctx, t, &state, &tau_applied) {
                Ok(next) => {
                    if let Some(reason) = diverged(&next) {
                        return Ok(end(
                            Some(format!("t = {:.3} s: {reason}", t + dt)),
                            t_last,
                            sampled.estimates(),
                        ));
                    }
                    state = next;
                }
                Err(e) => {
                    return Ok(end(Some(format!("t = {t:.3} s: plant: {e}")), t_last, sampled.estimates()));
                }
            }
        }
        Ok(end(None, t_last, sampled.estimates()))
    }

    /// One RK4 step of the plant alone with a held (already saturated) torque.
    ///
    /// # Errors
    /// The plant's errors (non-finite state, singular acceleration-level disturbance).
    pub fn hold_step(
        &self,
        ctx: &StepContext<'_>,
        t: f64,
        state: &PlantState,
        tau_applied: &Torque<f64>,
    ) -> Result<PlantState, ttwr_core::Error> {
        let dt = self.scenario.dt_s;
        let half = 0.5 * dt;
        let r1 = self.plant.rates(ctx, t, state, tau_applied)?;
        let r2 = self.plant.rates(ctx, t + half, &add(state, &r1, half), tau_applied)?;
        let r3 = self.plant.rates(ctx, t + half, &add(state, &r2, half), tau_applied)?;
        let r4 = self.plant.rates(ctx, t + dt, &add(state, &r3, dt), tau_applied)?;
        let sixth = dt / 6.0;
        Ok(PlantState {
            q: state.q + (r1.q_dot + (r2.q_dot + r3.q_dot) * 2.0 + r4.q_dot) * sixth,
            nu: state.nu + (r1.nu_dot + (r2.nu_dot + r3.nu_dot) * 2.0 + r4.nu_dot) * sixth,
        })
    }
}

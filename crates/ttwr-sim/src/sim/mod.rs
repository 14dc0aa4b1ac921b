//! The closed-loop simulator: a scenario's plant (parameter phases, disturbance, saturation) and
//! controller run by the core's closed-loop engine ([`ttwr_core::closed_loop`]), continuous (the
//! controller at every RK4 stage) or sampled (held over a sample period), reported to a
//! [`Sink`] and summarised.

pub(crate) mod stepper;

mod observer;

pub use stepper::Stepper;

use crate::scenario::controller::{controller_config, robust_config};

use std::num::NonZeroU64;

use nalgebra::Vector4;
use ttwr_core::closed_loop::{
    FailureCause, FailureStage, LoopEnd, RunFailure, Timing, hold_step, run_continuous, run_sampled,
    run_sampled_sensed,
};
use ttwr_core::dynamic_control::{Controller, SampledController};
use ttwr_core::flat::{FlatOutput, Trajectory};
use ttwr_core::integrate::StepTimes;
use ttwr_core::plant::DivergenceLimits;
use ttwr_core::reference::Direction;
use ttwr_core::robust::RobustController;
use ttwr_core::robust::stop_and_go::RobustStopAndGo;
use ttwr_core::stop_and_go::{Stop, StopAndGo};
use ttwr_core::{Configuration, Torque};

use crate::error::SimError;
use crate::plant::{PlantState, ScenarioPlant, StepContext, plant_of};
use crate::record::Sink;
use crate::record::summary::{MetricsAccumulator, Summary};
use crate::scenario::Scenario;
use crate::scenario::choice::{ControllerChoice, Mode};
use crate::scenario::flat_output::ScenarioFlat;
use crate::scenario::trajectory::{MAX_STOPS, TrajectorySpec};
use crate::sensors::{EstimatorMetrics, SensorLoop};
use observer::RunObserver;

/// A run: scenario, controller and mode, validated and ready. Running it does not change it,
/// so the same simulation can be run many times (and gives the same bits each time).
///
/// `F` is the flat output tracked: the scenario's built-in trajectory by default, or any
/// [`FlatOutput`] given to [`Simulation::with_flat`] (a closure, a Python function, a spline).
#[derive(Clone)]
pub struct Simulation<F = ScenarioFlat> {
    scenario: Scenario,
    choice: ControllerChoice,
    mode: Mode,
    plant: ScenarioPlant,
    controller: Controller<f64, F>,
    /// The `robust` controller when it is the choice (`controller` then only gives references).
    robust: Option<RobustController<f64, F>>,
    /// Plant steps per controller sample (1 for `robust` in continuous mode).
    per_sample: NonZeroU64,
    /// The stop-and-go controller of a `forward-reverse` trajectory or a spline with stops
    /// (docs/reverse.md, §4; docs/spline.md, §8).
    stop_and_go: Option<StopAndGo<f64, F, MAX_STOPS>>,
    /// `robust` on a `forward-reverse` trajectory or a spline with stops (docs/robust.md, §9).
    robust_stop_and_go: Option<RobustStopAndGo<f64, F, MAX_STOPS>>,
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

impl Simulation {
    /// Validates `scenario` and builds the plant and the controller tracking the scenario's
    /// trajectory.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] or [`SimError::Core`] naming what is wrong.
    pub fn new(scenario: &Scenario, choice: ControllerChoice, mode: Mode) -> Result<Self, SimError> {
        Simulation::with_flat(scenario, choice, mode, scenario.trajectory.flat(&scenario.controller)?)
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
        if scenario.sensors.is_some() && choice != ControllerChoice::Robust && mode == Mode::Continuous {
            return Err(SimError::invalid(
                "sensors",
                "a controller behind sensors is sampled: run robust (either mode) or --mode sampled",
            ));
        }
        let plant = plant_of(scenario)?;
        // A sampled-data controller by construction, `robust` samples at every plant step in
        // continuous mode.
        let (period_s, steps) = match (choice, mode) {
            (ControllerChoice::Robust, Mode::Continuous) => (scenario.dt_s, 1),
            _ => (scenario.controller.sample_period_s, scenario.steps_per_sample()),
        };
        let per_sample = NonZeroU64::new(steps).ok_or_else(|| {
            SimError::invalid("controller.sample_period_s", "must be at least one plant step dt_s")
        })?;
        let robust = match choice {
            ControllerChoice::Robust => Some(
                RobustController::new(robust_config(&scenario.controller, period_s), flat.clone())?
                    .with_direction(scenario.direction),
            ),
            _ => None,
        };
        let controller = Controller::new(controller_config(&scenario.controller, choice), flat)?
            .with_direction(scenario.direction)
            .with_jackknife_guard(scenario.controller.jackknife)?;
        let period_s = scenario.controller.sample_period_s;
        // The stops of a segmented reference: the first segment's direction and each window.
        let stops = match &scenario.trajectory {
            TrajectorySpec::Builtin(Trajectory::ForwardReverse(fr)) => {
                Some((Direction::Forward, vec![Stop { window: fr.stop_window(), after: Direction::Reverse }]))
            }
            TrajectorySpec::Spline(s) if !s.stops.is_empty() => {
                let spline = s.build(&scenario.controller)?;
                Some((scenario.direction, s.stops_of(&spline, &scenario.controller, scenario.direction)?))
            }
            _ => None,
        };
        let (stop_and_go, robust_stop_and_go) = match (stops, &robust) {
            (None, _) => (None, None),
            (Some((initial, stops)), Some(robust)) => {
                (None, Some(RobustStopAndGo::with_stops(robust.clone(), initial, &stops)?))
            }
            (Some((initial, stops)), None) => {
                (Some(StopAndGo::with_stops(controller.clone(), initial, &stops, period_s)?), None)
            }
        };
        if (stop_and_go.is_some() || robust_stop_and_go.is_some()) && scenario.sensors.is_some() {
            return Err(SimError::invalid(
                "sensors",
                "a trajectory with stops runs on perfect feedback only",
            ));
        }
        if let Some(spec) = &scenario.sensors {
            let control_period_s = per_sample.get() as f64 * scenario.dt_s;
            crate::sensors::check_reachable(spec, controller.model(), control_period_s)?;
        }
        Ok(Self {
            scenario: scenario.clone(),
            choice,
            mode,
            plant,
            controller,
            robust,
            per_sample,
            stop_and_go,
            robust_stop_and_go,
        })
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
    pub fn plant(&self) -> &ScenarioPlant {
        &self.plant
    }

    /// The run's time grid.
    pub fn timing(&self) -> Timing<f64> {
        Timing { dt_s: self.scenario.dt_s, steps: self.scenario.steps() }
    }

    /// One RK4 step of the plant alone from `t` with a held (already saturated) torque: the
    /// core's [`hold_step`] over [t, t + dt].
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
        hold_step(&self.plant, ctx, &StepTimes::new(t, dt), dt, state, tau_applied)
    }

    /// Runs the simulation, reporting to `sink`. A run that leaves the controller's domain or
    /// diverges stops with its reason in [`Summary::failure`]; the sink has seen every sample up
    /// to then and its `end` is always called.
    ///
    /// # Errors
    /// Only the sink's own errors (e.g. I/O); the run's failures are part of the summary.
    pub fn run<S: Sink>(&self, sink: &mut S) -> Result<Summary, SimError> {
        sink.begin()?;
        let mut metrics = MetricsAccumulator::new(&self.scenario.windows, self.scenario.dt_s);
        let mut estimator_metrics = EstimatorMetrics::default();
        let gamma_hat0 = Vector4::from(self.scenario.controller.gamma_hat0);
        let q0 = Configuration::from(self.scenario.initial.q);
        let mut sensors = match &self.scenario.sensors {
            Some(spec) => Some(SensorLoop::new(spec, self.controller.model())?),
            None => None,
        };
        let end = match self.plant.initial_state(q0, self.scenario.initial.u.into()) {
            Ok(x0) => {
                let mut observer =
                    RunObserver { sink, metrics: &mut metrics, estimator: &mut estimator_metrics };
                self.run_from(x0, gamma_hat0, sensors.as_mut(), &mut observer)?
            }
            Err(e) => {
                let failure = RunFailure {
                    t_s: 0.0,
                    stage: FailureStage::Initial,
                    cause: FailureCause::InitialState(e),
                };
                LoopEnd { failure: Some(failure), t_end_s: 0.0, gamma_hat: gamma_hat0 }
            }
        };
        let summary = Summary {
            scenario: self.scenario.name.clone(),
            controller: self.choice.name().into(),
            mode: self.mode.name().into(),
            survived: end.failure.is_none(),
            t_end: end.t_end_s,
            failure: end.failure.map(|f| f.to_string()),
            gamma_hat: end.gamma_hat.into(),
            windows: metrics.finish(),
            estimator: sensors.as_ref().map(|s| estimator_metrics.finish(s.frames(), &s.counts())),
        };
        sink.end(&summary)?;
        Ok(summary)
    }

    /// The core loop of the mode and controller, from the plant state `x0`.
    fn run_from<S: Sink>(
        &self,
        x0: PlantState,
        gamma_hat0: Vector4<f64>,
        sensors: Option<&mut SensorLoop>,
        observer: &mut RunObserver<'_, S>,
    ) -> Result<LoopEnd<f64>, SimError> {
        let (plant, timing, limits) = (&self.plant, self.timing(), DivergenceLimits::default());
        if let Some(sensing) = sensors {
            // Validated in `with_flat`: through sensors only sampled controllers, no stops.
            return match &self.robust {
                Some(robust) => {
                    let mut state = robust.initial_state();
                    let run = (robust, &mut state, self.per_sample);
                    run_sampled_sensed(run, plant, &timing, x0, &limits, sensing, observer)
                }
                None => {
                    let period_s = self.scenario.controller.sample_period_s;
                    let law = SampledController::new(self.controller.clone(), period_s, gamma_hat0)?;
                    let mut gamma_hat = gamma_hat0;
                    let run = (&law, &mut gamma_hat, self.per_sample);
                    run_sampled_sensed(run, plant, &timing, x0, &limits, sensing, observer)
                }
            };
        }
        if let Some(robust) = &self.robust_stop_and_go {
            // Sampled-data by construction, in both modes (every plant step in continuous mode).
            let mut state = robust.initial_state();
            return run_sampled(robust, &mut state, self.per_sample, plant, &timing, x0, &limits, observer);
        }
        if let Some(sg) = &self.stop_and_go {
            let mut gamma_hat = gamma_hat0;
            return match self.mode {
                Mode::Continuous => run_continuous(sg, plant, &timing, x0, gamma_hat0, &limits, observer),
                Mode::Sampled => {
                    run_sampled(sg, &mut gamma_hat, self.per_sample, plant, &timing, x0, &limits, observer)
                }
            };
        }
        match (&self.robust, self.mode) {
            (Some(robust), _) => {
                let mut state = robust.initial_state();
                run_sampled(robust, &mut state, self.per_sample, plant, &timing, x0, &limits, observer)
            }
            (None, Mode::Continuous) => {
                run_continuous(&self.controller, plant, &timing, x0, gamma_hat0, &limits, observer)
            }
            (None, Mode::Sampled) => {
                let period_s = self.scenario.controller.sample_period_s;
                let law = SampledController::new(self.controller.clone(), period_s, gamma_hat0)?;
                let mut gamma_hat = gamma_hat0;
                run_sampled(&law, &mut gamma_hat, self.per_sample, plant, &timing, x0, &limits, observer)
            }
        }
    }
}

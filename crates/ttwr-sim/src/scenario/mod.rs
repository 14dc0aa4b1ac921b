//! Scenarios: everything that defines a run, as a TOML document with a default for every field.
//!
//! Configuration only: no state lives here. [`Scenario::validate`] checks a scenario once; the
//! simulator then trusts it.

pub mod builtins;
pub(crate) mod chain;
pub(crate) mod choice;
pub(crate) mod controller;
pub(crate) mod flat_output;
pub(crate) mod name;
pub(crate) mod plan;
pub(crate) mod plausibility;
pub(crate) mod schedule;
pub(crate) mod sensors;
pub(crate) mod trajectory;

pub use chain::{ChainLawKind, ChainScenario, ChainTrack};
pub use choice::{ControllerChoice, Mode};
pub use controller::{controller_config, robust_config};
pub use flat_output::{ReferenceKey, ReferenceTable, ScenarioFlat, VecSpline};
pub use name::{MAX_NAME_LEN, validate_name};
pub use plan::{GoalSpec, LimitsSpec, ObstacleSpec, PlanDriver, PlanFile, PlanSpec, StartSpec, TrackSpec};
pub use schedule::{DisturbanceLevel, DisturbanceSpec, ParameterJump};
pub use sensors::{CameraSpec, EncodersSpec, EstimatorSpec, MAX_LATENCY_S, SensorsSpec};
pub use trajectory::{DEFAULT_HOLD_SPEED_MPS, MAX_STOPS, SplineSpec};

use serde::{Deserialize, Serialize};
use ttwr_core::dynamic_control::{BOUNDARY_LAYER_PHI, ControllerConfig, ControllerKind};
use ttwr_core::flat::Trajectory;
use ttwr_core::jackknife::JackknifeGuard;
use ttwr_core::kinematic_law::KinematicGains;
use ttwr_core::params::VehicleParams;
use ttwr_core::reference::Direction;
use ttwr_core::robust::RobustSettings;

use crate::error::SimError;

/// A complete simulation scenario. Every field has a default (the paper's nominal case without
/// uncertainty), so a TOML file only names what it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier, e.g. `paper-case1`.
    pub name: String,
    /// One sentence on what the scenario shows.
    pub description: String,
    /// Simulated time \[s\] (default 50).
    pub duration_s: f64,
    /// Fixed RK4 step of the plant \[s\] (default 0.001).
    pub dt_s: f64,
    /// Initial state of the plant.
    pub initial: Initial,
    /// The flat output to track.
    pub trajectory: TrajectorySpec,
    /// Which way the trajectory is tracked: `forward` (default, u1r > 0) or `reverse` (u1r < 0,
    /// the trailer leads; docs/reverse.md). Written out only when `reverse`.
    #[serde(skip_serializing_if = "is_forward")]
    pub direction: Direction,
    /// The true vehicle parameters of the plant (Table I by default; `d0_m` off-axle).
    pub plant: VehicleParams<f64>,
    /// Controller settings (nominal model, gains, sampling).
    pub controller: ControllerSpec,
    /// External disturbance D(t) of (33), if any.
    pub disturbance: Option<DisturbanceSpec>,
    /// Parameter jumps of the plant, applied in order (each multiplies the current values).
    pub parameter_jumps: Vec<ParameterJump>,
    /// Per-wheel torque saturation |τ| ≤ `tau_max_nm` [N·m]; none if absent.
    pub tau_max_nm: Option<f64>,
    /// Metric windows [start, end] \[s\] of `summary.json` (default 0–50, 25–50, 40–50).
    pub windows: Vec<[f64; 2]>,
    /// Period of the 3D-view messages (transforms and scene) in the MCAP log \[s\] (default 0.02).
    pub viz_period_s: f64,
    /// Runs parameters far outside a tractor–trailer's envelope (see `scenario::plausibility`)
    /// instead of refusing them (default false; written out only when true).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub allow_implausible: bool,
    /// What the controller measures (docs/estimator.md): absent, perfect state feedback; with
    /// a `[sensors.camera]` (and optionally `[sensors.encoders]`), only what the state estimator
    /// makes of their measurements.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<crate::scenario::sensors::SensorsSpec>,
}

/// Initial plant state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// q(0) = (x, y, θ1, θ0) [m, m, rad, rad]; default (69): (0.35, −0.58, 0.4π, 0.4π).
    pub q: [f64; 4],
    /// u(0) = (u1, u2) [m/s, rad/s]; default 0.
    pub u: [f64; 2],
}

impl Default for Initial {
    fn default() -> Self {
        Self { q: ttwr_core::case_studies::initial_configuration_69().into(), u: [0.0, 0.0] }
    }
}

pub use trajectory::TrajectorySpec;

/// Controller settings: the nominal model it believes in and its gains (Table II defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSpec {
    /// The controller's nominal parameters (Table I; must be on-axle, d0 = 0).
    pub params: VehicleParams<f64>,
    /// Kinematic gains (k1, k2, k3) of (18) (10, 35, 15), written as an array.
    pub k_kinematic: KinematicGains<f64>,
    /// Diagonal of K in (52) (20, 20).
    pub k_dynamic: [f64; 2],
    /// Adaptation gains β0..β3 of (58) (100, 1000, 1000, 90).
    pub beta: [f64; 4],
    /// Boundary-layer width φ of `rafldc-sat` (0.05).
    pub phi: f64,
    /// Initial estimates γ̂(0) (0).
    pub gamma_hat0: [f64; 4],
    /// Sampling period of the `sampled` mode \[s\] (0.033, the camera's frame period).
    pub sample_period_s: f64,
    /// Largest |e_θ1| the kinematic law accepts \[rad\] (1.5).
    pub max_abs_e_theta1_rad: f64,
    /// Largest |ψ| the kinematic law accepts \[rad\] (1.5).
    pub max_abs_psi_rad: f64,
    /// Smallest reference speed [m/s] (0.001).
    pub min_ref_speed_mps: f64,
    /// Settings of the `robust` controller that the paper has no value for (docs/robust.md).
    pub robust: RobustSpec,
    /// Jackknife protection, the `[controller.jackknife]` table (docs/reverse.md, §3); none by
    /// default (written out only when set). It governs `fldc`, `rafldc` and `rafldc-sat`; the
    /// `robust` controller keeps its own supervisor (docs/robust.md) and does not use it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jackknife: Option<JackknifeGuard<f64>>,
}

impl Default for ControllerSpec {
    fn default() -> Self {
        let paper = ControllerConfig::<f64>::paper(ControllerKind::Fldc);
        Self {
            params: VehicleParams::<f64>::default(),
            k_kinematic: paper.kinematic_gains,
            k_dynamic: paper.k_dynamic,
            beta: ControllerKind::paper_beta(),
            phi: BOUNDARY_LAYER_PHI,
            gamma_hat0: [0.0; 4],
            sample_period_s: 0.033,
            max_abs_e_theta1_rad: paper.limits.max_abs_e_theta1_rad,
            max_abs_psi_rad: paper.limits.max_abs_psi_rad,
            min_ref_speed_mps: paper.min_ref_speed_mps,
            robust: RobustSpec::default(),
            jackknife: None,
        }
    }
}

impl ControllerSpec {
    /// Checks every field: the laws' rules through the core's own validation
    /// ([`ControllerConfig::validate`],
    /// [`RobustConfig::validate`](ttwr_core::robust::RobustConfig::validate); one
    /// implementation of each rule), then what only a scenario has (γ̂(0), the sample period as a
    /// multiple of `dt_s`).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field as written in the scenario.
    pub fn validate(&self, dt_s: f64) -> Result<(), SimError> {
        // rafldc-sat's configuration holds every setting of the paper's laws (β and φ too).
        controller_config(self, ControllerChoice::RafldcSat)
            .validate()
            .map_err(|e| core_field("controller", &e))?;
        robust_config(self, dt_s).validate().map_err(|e| core_field("controller", &e))?;
        if let Some(guard) = &self.jackknife {
            guard.validate().map_err(|e| core_field("controller", &e))?;
        }
        for g in self.gamma_hat0 {
            finite("controller.gamma_hat0", g)?;
        }
        positive("controller.sample_period_s", self.sample_period_s)?;
        let ratio = self.sample_period_s / dt_s;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(SimError::invalid("controller.sample_period_s", "must be a whole multiple of dt_s"));
        }
        Ok(())
    }
}

/// Where a setting the core names lives in a scenario, below its section.
fn scenario_path(core_name: &str) -> String {
    let path = match core_name {
        "k1" => "k_kinematic[0]",
        "k2" => "k_kinematic[1]",
        "k3" => "k_kinematic[2]",
        "d_m" => "params.d1_m",
        "min_speed_mps" => "min_ref_speed_mps",
        "period_s" => "sample_period_s",
        "m0_kg" | "m1_kg" | "i0_kgm2" | "i1_kgm2" | "d1_m" | "d0_m" | "r_m" | "b_m" | "a0_m" | "a1_m" => {
            return format!("params.{core_name}");
        }
        "observer_bandwidth_radps"
        | "disturbance_max_nm"
        | "tau_max_nm"
        | "hitch_offset_m"
        | "hitch_forgetting_s"
        | "inertia_uncertainty"
        | "inertia_adaptation_s" => {
            return format!("robust.{core_name}");
        }
        name if name.starts_with("supervisor.") => return format!("robust.{name}"),
        name => name,
    };
    path.to_owned()
}

/// What the core's rule for the setting `core_name` requires, in the scenario's words.
fn requirement(core_name: &str) -> &'static str {
    match core_name {
        "max_abs_e_theta1_rad"
        | "max_abs_psi_rad"
        | "supervisor.enter_abs_e_theta1_rad"
        | "supervisor.enter_abs_psi_rad"
        | "supervisor.max_psi_rad" => "must lie in (0, pi/2)",
        name if name.starts_with("beta") => "must be finite and non-negative",
        "jackknife.limit_psi_rad" => "must lie between activation_psi_rad and pi/2",
        "lead_in_s" | "cruise_s" | "dwell_s" => "must be finite and non-negative",
        "hold_speed_mps" => "must be positive and below speed_mps",
        "heading_rad" | "offset_m" | "s_offset_m" => "must be finite",
        name if name.starts_with("supervisor.exit_") => {
            "must be positive and below the matching enter threshold"
        }
        "hitch_offset_m" => "must be finite, at most half the trailer length d1_m in size",
        "inertia_uncertainty" => "must lie in [0, 1)",
        "inertia_adaptation_s" => "must be finite and non-negative (0: off)",
        "phase_rad" | "cx_m" | "cy_m" | "x0_m" | "y0_m" | "vx_mps" | "vy_mps" | "rate_radps" => {
            "must be finite"
        }
        _ => "must be finite and positive",
    }
}

/// A core validation error as a scenario error on the field under `section`.
fn core_field(section: &str, e: &ttwr_core::Error) -> SimError {
    match e {
        ttwr_core::Error::InvalidParameter { name } => {
            let reason = requirement(name);
            SimError::invalid(&format!("{section}.{}", scenario_path(name)), reason)
        }
        ttwr_core::Error::OffAxleModel => SimError::invalid(
            &format!("{section}.params.d0_m"),
            "the kinematic law needs an on-axle model (0)",
        ),
        other => SimError::invalid(section, &other.to_string()),
    }
}

/// The `robust` controller's own settings, the `[controller.robust]` table: the core's
/// [`RobustSettings`] (its kinematic law, Table I model and velocity gain K = `k_dynamic` are
/// shared with the paper's controllers). Defaults: docs/robust.md, §6. Its `tau_max_nm` is the
/// actuator rating the controller allocates within, independent of the scenario's
/// `tau_max_nm`, which is the plant's.
pub type RobustSpec = RobustSettings<f64>;

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "custom".into(),
            description: String::new(),
            duration_s: 50.0,
            dt_s: 0.001,
            initial: Initial::default(),
            trajectory: TrajectorySpec::default(),
            direction: Direction::Forward,
            plant: VehicleParams::<f64>::default(),
            controller: ControllerSpec::default(),
            disturbance: None,
            parameter_jumps: Vec::new(),
            tau_max_nm: None,
            windows: vec![[0.0, 50.0], [25.0, 50.0], [40.0, 50.0]],
            viz_period_s: 0.02,
            allow_implausible: false,
            sensors: None,
        }
    }
}

/// Whether `d` is the default direction (so that existing scenarios write out as before).
fn is_forward(d: &Direction) -> bool {
    *d == Direction::Forward
}

fn finite(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() { Ok(()) } else { Err(SimError::invalid(name, "must be finite")) }
}

fn positive(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(name, "must be finite and positive"))
    }
}

impl Scenario {
    /// Parses a TOML document.
    ///
    /// # Errors
    /// [`SimError::Toml`] for malformed TOML or unknown fields; [`SimError::InvalidScenario`] if
    /// it parses but [`Scenario::validate`] rejects it.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let s: Scenario = toml::from_str(text).map_err(|e| SimError::toml(text, &e))?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as TOML, every field written out.
    ///
    /// # Errors
    /// Only if serialization fails (it does not for a valid scenario).
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Toml(e.to_string()))
    }

    /// Number of plant steps of the run.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).round() as u64
    }

    /// Plant steps per controller sample in the `sampled` mode.
    pub fn steps_per_sample(&self) -> u64 {
        (self.controller.sample_period_s / self.dt_s).round() as u64
    }

    /// Checks every number once; the simulator then trusts the scenario.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        crate::scenario::name::validate_name(&self.name)?;
        positive("duration_s", self.duration_s)?;
        positive("dt_s", self.dt_s)?;
        let steps = self.duration_s / self.dt_s;
        if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) || steps > 1e9 {
            return Err(SimError::invalid(
                "duration_s",
                "must be a whole number of dt_s steps (at most 1e9)",
            ));
        }
        for (i, v) in self.initial.q.iter().chain(self.initial.u.iter()).enumerate() {
            finite(if i < 4 { "initial.q" } else { "initial.u" }, *v)?;
        }
        if let TrajectorySpec::Builtin(t) = &self.trajectory {
            t.validate().map_err(|e| core_field("trajectory", &e))?;
        }
        if matches!(self.trajectory, TrajectorySpec::Builtin(Trajectory::ForwardReverse(_)))
            && self.direction != Direction::Forward
        {
            return Err(SimError::invalid(
                "direction",
                "a forward-reverse trajectory sets its segments' directions itself (leave it forward)",
            ));
        }
        let plant: VehicleParams<f64> = self.plant;
        plant.validate().map_err(|e| SimError::invalid("plant", &e.to_string()))?;
        self.controller.validate(self.dt_s)?;
        // After the controller: a spline's default limits come from its model and law.
        if let TrajectorySpec::Spline(spline) = &self.trajectory {
            spline.validate(&self.controller, self.duration_s)?;
        }
        if let Some(d) = &self.disturbance {
            finite("disturbance.amplitude", d.amplitude)?;
            finite("disturbance.onset_s", d.onset_s)?;
            for r in d.rates_radps {
                finite("disturbance.rates_radps", r)?;
            }
        }
        let mut p = plant;
        for j in &self.parameter_jumps {
            finite("parameter_jumps.t_s", j.t_s)?;
            for f in [j.m0_factor, j.m1_factor, j.i0_factor, j.i1_factor] {
                positive("parameter_jumps factor", f)?;
            }
            p = j.apply(&p);
            p.validate().map_err(|e| SimError::invalid("parameter_jumps", &e.to_string()))?;
        }
        if let Some(t) = self.tau_max_nm {
            positive("tau_max_nm", t)?;
        }
        for (i, w) in self.windows.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[1] >= w[0]) {
                return Err(SimError::invalid(
                    "windows",
                    "each window is [start, end] with 0 <= start <= end",
                ));
            }
            if self.windows[..i].contains(w) {
                return Err(SimError::invalid("windows", "a window is listed twice"));
            }
        }
        positive("viz_period_s", self.viz_period_s)?;
        if let Some(s) = &self.sensors {
            s.validate()?;
        }
        if !self.allow_implausible {
            crate::scenario::plausibility::check(self)?;
        }
        Ok(())
    }
}

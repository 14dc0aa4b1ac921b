//! Scenarios: everything that defines a run, as a TOML document with a default for every field.
//!
//! Configuration only: no state lives here. [`Scenario::validate`] checks a scenario once; the
//! simulator then trusts it.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use ttwr_core::flat::{Circle, Lemniscate, Line, PaperPath, Trajectory};
use ttwr_core::params::VehicleParams;
use ttwr_core::robust::RobustConfig;
use ttwr_core::robust::supervisor::SupervisorConfig;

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
    /// The true vehicle parameters of the plant (Table I by default; `d0_m` off-axle).
    pub plant: ParamsSpec,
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
    /// Runs parameters far outside a tractor–trailer's envelope (see [`crate::plausibility`])
    /// instead of refusing them (default false; written out only when true).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub allow_implausible: bool,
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

/// A built-in flat output, tagged by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// The paper's path (Sec. VII.B): x = s(R + cos(36t/T))cos(6t/T), y = s(R + cos(36t/T))sin(6t/T).
    Paper {
        /// R, dimensionless (Table II: 20).
        #[serde(default = "default_r")]
        r: f64,
        /// T \[s\] (Table II: 50).
        #[serde(default = "default_period")]
        period_s: f64,
        /// s \[m\] (0.02).
        #[serde(default = "default_scale")]
        scale_m: f64,
    },
    /// A circle.
    Circle {
        /// Centre x \[m\].
        cx_m: f64,
        /// Centre y \[m\].
        cy_m: f64,
        /// Radius \[m\].
        radius_m: f64,
        /// Angular rate [rad/s].
        rate_radps: f64,
        /// Phase at t = 0 \[rad\].
        #[serde(default)]
        phase_rad: f64,
    },
    /// A straight line at constant velocity.
    Line {
        /// Start x \[m\].
        x0_m: f64,
        /// Start y \[m\].
        y0_m: f64,
        /// Velocity x [m/s].
        vx_mps: f64,
        /// Velocity y [m/s].
        vy_mps: f64,
    },
    /// A figure-eight.
    Lemniscate {
        /// Centre x \[m\].
        cx_m: f64,
        /// Centre y \[m\].
        cy_m: f64,
        /// Half-width \[m\].
        half_width_m: f64,
        /// Rate [rad/s].
        rate_radps: f64,
    },
}

fn default_r() -> f64 {
    20.0
}
fn default_period() -> f64 {
    50.0
}
fn default_scale() -> f64 {
    0.02
}

impl Default for TrajectorySpec {
    fn default() -> Self {
        TrajectorySpec::Paper { r: default_r(), period_s: default_period(), scale_m: default_scale() }
    }
}

impl TrajectorySpec {
    /// The core flat output.
    pub fn to_core(&self) -> Trajectory<f64> {
        match *self {
            TrajectorySpec::Paper { r, period_s, scale_m } => {
                Trajectory::Paper(PaperPath { r, period_s, scale_m })
            }
            TrajectorySpec::Circle { cx_m, cy_m, radius_m, rate_radps, phase_rad } => {
                Trajectory::Circle(Circle { cx_m, cy_m, radius_m, rate_radps, phase_rad })
            }
            TrajectorySpec::Line { x0_m, y0_m, vx_mps, vy_mps } => {
                Trajectory::Line(Line { x0_m, y0_m, vx_mps, vy_mps })
            }
            TrajectorySpec::Lemniscate { cx_m, cy_m, half_width_m, rate_radps } => {
                Trajectory::Lemniscate(Lemniscate { cx_m, cy_m, half_width_m, rate_radps })
            }
        }
    }

    fn numbers(&self) -> Vec<(&'static str, f64)> {
        match *self {
            TrajectorySpec::Paper { r, period_s, scale_m } => {
                vec![("trajectory.r", r), ("trajectory.period_s", period_s), ("trajectory.scale_m", scale_m)]
            }
            TrajectorySpec::Circle { cx_m, cy_m, radius_m, rate_radps, phase_rad } => vec![
                ("trajectory.cx_m", cx_m),
                ("trajectory.cy_m", cy_m),
                ("trajectory.radius_m", radius_m),
                ("trajectory.rate_radps", rate_radps),
                ("trajectory.phase_rad", phase_rad),
            ],
            TrajectorySpec::Line { x0_m, y0_m, vx_mps, vy_mps } => vec![
                ("trajectory.x0_m", x0_m),
                ("trajectory.y0_m", y0_m),
                ("trajectory.vx_mps", vx_mps),
                ("trajectory.vy_mps", vy_mps),
            ],
            TrajectorySpec::Lemniscate { cx_m, cy_m, half_width_m, rate_radps } => vec![
                ("trajectory.cx_m", cx_m),
                ("trajectory.cy_m", cy_m),
                ("trajectory.half_width_m", half_width_m),
                ("trajectory.rate_radps", rate_radps),
            ],
        }
    }
}

/// Vehicle parameters as written in a scenario: the fields of [`VehicleParams`] (SI units,
/// Table I defaults, e.g. `m0_kg = 0.9`, `d0_m = 0.04` for the off-axle hitch).
pub type ParamsSpec = VehicleParams<f64>;

/// Controller settings: the nominal model it believes in and its gains (Table II defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSpec {
    /// The controller's nominal parameters (Table I; must be on-axle, d0 = 0).
    pub params: ParamsSpec,
    /// Kinematic gains (k1, k2, k3) of (18) (10, 35, 15).
    pub k_kinematic: [f64; 3],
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
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            params: ParamsSpec::default(),
            k_kinematic: [10.0, 35.0, 15.0],
            k_dynamic: [20.0, 20.0],
            beta: [100.0, 1000.0, 1000.0, 90.0],
            phi: 0.05,
            gamma_hat0: [0.0; 4],
            sample_period_s: 0.033,
            max_abs_e_theta1_rad: 1.5,
            max_abs_psi_rad: 1.5,
            min_ref_speed_mps: 1e-3,
            robust: RobustSpec::default(),
        }
    }
}

/// The `robust` controller's own settings (its kinematic law, Table I model and velocity gain
/// K = `k_dynamic` are shared with the paper's controllers). Defaults: docs/robust.md, §6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobustSpec {
    /// Bandwidth ω_o of the disturbance observer [rad/s] (default 50).
    pub observer_bandwidth_radps: f64,
    /// Bound of each component of the disturbance estimate [N·m] (default 1).
    pub disturbance_max_nm: f64,
    /// The actuator limit the controller allocates within [N·m] (default 1, the robot's rating;
    /// independent of the scenario's `tau_max_nm`, which is the plant's).
    pub tau_max_nm: f64,
    /// The recovery supervisor.
    pub supervisor: SupervisorConfig<f64>,
    /// The hitch offset d0 the kinematic law corrects for, or the estimator's starting value
    /// \[m\] (default 0).
    pub hitch_offset_m: f64,
    /// Whether d0 is estimated online (default true).
    pub estimate_hitch_offset: bool,
    /// Forgetting time constant of the d0 estimator \[s\] (default 5).
    pub hitch_forgetting_s: f64,
}

impl Default for RobustSpec {
    fn default() -> Self {
        let c = RobustConfig::<f64>::paper(0.001);
        Self {
            observer_bandwidth_radps: c.observer_bandwidth_radps,
            disturbance_max_nm: c.disturbance_max_nm,
            tau_max_nm: c.tau_max_nm,
            supervisor: c.supervisor,
            hitch_offset_m: c.hitch_offset_m,
            estimate_hitch_offset: c.estimate_hitch_offset,
            hitch_forgetting_s: c.hitch_forgetting_s,
        }
    }
}

/// Where the disturbance enters the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisturbanceLevel {
    /// At torque level as in (33): the wheels feel τ − D [N·m] (the paper's reading).
    Torque,
    /// At acceleration level: u̇ = … − D [m/s², rad/s²] (ERRATA's reading).
    Acceleration,
}

/// D(t) = amplitude·[sin(ω_a t), sin(ω_b t)]ᵀ·U(t − onset), Sec. VII.B.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Amplitude (0.65).
    pub amplitude: f64,
    /// Angular rates (ω_a, ω_b) [rad/s] (1/5, 1/15).
    pub rates_radps: [f64; 2],
    /// Onset time \[s\] (25).
    pub onset_s: f64,
    /// Torque or acceleration level.
    pub level: DisturbanceLevel,
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        Self {
            amplitude: 0.65,
            rates_radps: [0.2, 1.0 / 15.0],
            onset_s: 25.0,
            level: DisturbanceLevel::Torque,
        }
    }
}

/// A jump of the plant's mass parameters at `t_s`: g → factor·g (Sec. VII.B.1: m0, m1 × 1.5 at 40 s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParameterJump {
    /// Time of the jump \[s\].
    pub t_s: f64,
    /// Factor on m0.
    pub m0_factor: f64,
    /// Factor on m1.
    pub m1_factor: f64,
    /// Factor on I0.
    pub i0_factor: f64,
    /// Factor on I1.
    pub i1_factor: f64,
}

impl Default for ParameterJump {
    fn default() -> Self {
        Self { t_s: 40.0, m0_factor: 1.0, m1_factor: 1.0, i0_factor: 1.0, i1_factor: 1.0 }
    }
}

impl ParameterJump {
    /// Applies the jump to `p`.
    pub fn apply(&self, p: &VehicleParams<f64>) -> VehicleParams<f64> {
        VehicleParams {
            m0_kg: p.m0_kg * self.m0_factor,
            m1_kg: p.m1_kg * self.m1_factor,
            i0_kgm2: p.i0_kgm2 * self.i0_factor,
            i1_kgm2: p.i1_kgm2 * self.i1_factor,
            ..*p
        }
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "custom".into(),
            description: String::new(),
            duration_s: 50.0,
            dt_s: 0.001,
            initial: Initial::default(),
            trajectory: TrajectorySpec::default(),
            plant: ParamsSpec::default(),
            controller: ControllerSpec::default(),
            disturbance: None,
            parameter_jumps: Vec::new(),
            tau_max_nm: None,
            windows: vec![[0.0, 50.0], [25.0, 50.0], [40.0, 50.0]],
            viz_period_s: 0.02,
            allow_implausible: false,
        }
    }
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
        toml::to_string_pretty(self).map_err(|e| SimError::Toml(e.to_string()))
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
        crate::name::validate_name(&self.name)?;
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
        for (name, v) in self.trajectory.numbers() {
            finite(name, v)?;
        }
        let plant: VehicleParams<f64> = self.plant;
        plant.validate().map_err(|e| SimError::invalid("plant", &e.to_string()))?;
        let c = &self.controller;
        let nominal: VehicleParams<f64> = c.params;
        nominal.validate().map_err(|e| SimError::invalid("controller.params", &e.to_string()))?;
        if nominal.d0_m != 0.0 {
            return Err(SimError::invalid(
                "controller.params.d0_m",
                "the kinematic law needs an on-axle model (0)",
            ));
        }
        for k in c.k_kinematic {
            positive("controller.k_kinematic", k)?;
        }
        for k in c.k_dynamic {
            positive("controller.k_dynamic", k)?;
        }
        for b in c.beta {
            if !(b.is_finite() && b >= 0.0) {
                return Err(SimError::invalid("controller.beta", "must be finite and non-negative"));
            }
        }
        positive("controller.phi", c.phi)?;
        for g in c.gamma_hat0 {
            finite("controller.gamma_hat0", g)?;
        }
        positive("controller.sample_period_s", c.sample_period_s)?;
        let ratio = c.sample_period_s / self.dt_s;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(SimError::invalid("controller.sample_period_s", "must be a whole multiple of dt_s"));
        }
        for (name, v) in [
            ("controller.max_abs_e_theta1_rad", c.max_abs_e_theta1_rad),
            ("controller.max_abs_psi_rad", c.max_abs_psi_rad),
        ] {
            if !(v.is_finite() && v > 0.0 && v < PI / 2.0) {
                return Err(SimError::invalid(name, "must lie in (0, pi/2)"));
            }
        }
        positive("controller.min_ref_speed_mps", c.min_ref_speed_mps)?;
        positive("controller.robust.observer_bandwidth_radps", c.robust.observer_bandwidth_radps)?;
        positive("controller.robust.disturbance_max_nm", c.robust.disturbance_max_nm)?;
        positive("controller.robust.tau_max_nm", c.robust.tau_max_nm)?;
        finite("controller.robust.hitch_offset_m", c.robust.hitch_offset_m)?;
        positive("controller.robust.hitch_forgetting_s", c.robust.hitch_forgetting_s)?;
        c.robust.supervisor.validate().map_err(|e| SimError::invalid("controller.robust", &e.to_string()))?;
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
        if !self.allow_implausible {
            crate::plausibility::check(self)?;
        }
        Ok(())
    }
}

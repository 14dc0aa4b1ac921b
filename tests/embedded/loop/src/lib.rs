//! # ttwr-embedded-loop
//!
//! The closed loop that the Cortex-M firmware runs and the host re-runs to check it: the
//! scenario "paper-ideal" (nominal plant = controller model, Table I; q(0) = (0.35, −0.58,
//! 0.4π, 0.4π); ν(0) = 0; the paper's reference path; RAFLDC with the boundary layer φ = 0.05;
//! γ̂(0) = 0; no disturbance, no saturation), for 3 s.
//!
//! - The controller is [`ttwr_core::dynamic_control::SampledController`]: it samples (t, q, u)
//!   every Ts and its torque is held (zero-order hold) for one period, while γ̂ advances by one
//!   Euler step per period.
//! - The plant is the regular ν-form of the reduced dynamics ([`ttwr_core::plant`]) integrated
//!   with the held torque by the core's one RK4 step ([`ttwr_core::closed_loop::hold_step`]),
//!   the same code the simulator runs.
//!
//! Ts is 1 ms, not the camera's 33 ms: sampled at 33 ms, RAFLDC with the paper's β diverges
//! within 0.1 s (γ̂ jumps by Ts·β·‖q‖·‖ε‖ ≈ 70 in the first period, and the robust term's
//! gain ρ̂/φ times Ts is then far above the stability limit 2 of a sampled loop); ttwr-sim's
//! sampled mode shows the same (`ttwr-sim run paper-ideal --mode sampled`). At 1 ms the loop
//! tracks over the 3 s run (test `sampling_at_33_ms_diverges` pins the difference).
//!
//! A second loop, [`robust`], runs the `robust` controller ([`ttwr_core::robust`]) on the
//! scenario paper-case1 (disturbance from 25 s, masses × 1.5 from 40 s, |τ| ≤ 1 N·m) sampled at
//! the camera's 33 ms, for the whole 50 s.
//!
//! Everything is generic over [`ReportReal`] (`f32`, `f64`), `no_std`, allocation-free and
//! panic-free, so the same code is compiled for the firmware and for the host; [`report`]
//! prints a final state so that it can be read back bit for bit, and [`compare`] judges two
//! of them.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(test)]
extern crate std;

pub mod compare;
pub mod report;
pub mod robust;
pub mod sampled;

pub use sampled::{LoopScenario, Measurement, SampledLoop, run};

use core::fmt;
use nalgebra::{Vector2, Vector4};
use ttwr_core::case_studies::initial_configuration_69;
use ttwr_core::closed_loop::{RunFailure, hold_step};
use ttwr_core::dynamic_control::{
    ControlOutput, Controller, ControllerConfig, ControllerKind, SampledController,
};
use ttwr_core::flat::{PaperPath, Trajectory};
use ttwr_core::integrate::StepTimes;
use ttwr_core::kinematics::u_from_nu;
use ttwr_core::math::lit;
use ttwr_core::model::Model;
use ttwr_core::plant::{NominalPlant, Plant, PlantState};
use ttwr_core::reference::Reference;
use ttwr_core::{Configuration, Error, Torque, Velocity};

/// A float type the loop runs in, with the exact bit access the report needs.
pub trait ReportReal: ttwr_core::math::Real + fmt::Display + fmt::LowerExp {
    /// `"f32"` or `"f64"`: the tag of this type's lines in a report.
    const NAME: &'static str;
    /// Width of the bit pattern: 32 or 64.
    const BITS: u32;
    /// The IEEE-754 bit pattern, zero-extended to 64 bits.
    fn to_bits_u64(self) -> u64;
    /// The value with bit pattern `bits`, or `None` if `bits` does not fit the type.
    fn from_bits_u64(bits: u64) -> Option<Self>;
    /// The value as an `f64` (exact for both implementors).
    fn to_f64(self) -> f64;
}

impl ReportReal for f32 {
    const NAME: &'static str = "f32";
    const BITS: u32 = 32;
    fn to_bits_u64(self) -> u64 {
        u64::from(self.to_bits())
    }
    fn from_bits_u64(bits: u64) -> Option<Self> {
        u32::try_from(bits).ok().map(f32::from_bits)
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl ReportReal for f64 {
    const NAME: &'static str = "f64";
    const BITS: u32 = 64;
    fn to_bits_u64(self) -> u64 {
        self.to_bits()
    }
    fn from_bits_u64(bits: u64) -> Option<Self> {
        Some(f64::from_bits(bits))
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// The closed-loop scenario: initial state, controller and timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealLoopScenario<T> {
    /// q(0) = (x, y, θ1, θ0) [m, m, rad, rad].
    pub q0: Configuration<T>,
    /// ν(0) = (v0, ω0) [m/s, rad/s].
    pub nu0: Vector2<T>,
    /// γ̂(0), the adaptive estimates of (58).
    pub gamma_hat0: Vector4<T>,
    /// Which dynamic controller (FLDC or RAFLDC with its robust term).
    pub kind: ControllerKind<T>,
    /// Controller sampling period Ts [s].
    pub period_s: T,
    /// RK4 steps of the plant per sampling period.
    pub substeps: u32,
    /// Number of controller updates (sampling periods) to run.
    pub control_steps: u32,
}

impl<T: ReportReal> IdealLoopScenario<T> {
    /// "paper-ideal" sampled at Ts = 1 ms (see the crate documentation for why not 33 ms), one
    /// plant RK4 step of 1 ms per period, 3000 periods (3 s).
    pub fn paper_ideal() -> Self {
        Self {
            q0: initial_configuration_69(),
            nu0: Vector2::zeros(),
            gamma_hat0: Vector4::zeros(),
            kind: ControllerKind::rafldc_sat(),
            period_s: lit(0.001),
            substeps: 1,
            control_steps: 3000,
        }
    }
}

/// An error of a firmware loop: building it failed, or the run stopped with the core's
/// [`RunFailure`] (the simulator's and the stepper's failure type) in a sampling period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopError<T> {
    /// Building the controller or the loop refused its configuration.
    Setup(Error),
    /// The run stopped.
    Run {
        /// The sampling period (0-based) in which it happened.
        period: u32,
        /// Why and when.
        failure: RunFailure<T>,
    },
}

impl<T> LoopError<T> {
    /// The core error behind it (`None` only for a divergence).
    pub fn error(&self) -> Option<Error> {
        match self {
            LoopError::Setup(e) => Some(*e),
            LoopError::Run { failure, .. } => failure.error(),
        }
    }

    /// The sampling period it happened in (0 for a setup error).
    pub fn period(&self) -> u32 {
        match self {
            LoopError::Setup(_) => 0,
            LoopError::Run { period, .. } => *period,
        }
    }
}

impl<T: fmt::Display + fmt::LowerExp> fmt::Display for LoopError<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoopError::Setup(e) => write!(f, "setup failed: {e}"),
            LoopError::Run { period, failure } => write!(f, "period {period}: {failure}"),
        }
    }
}

/// The state at the end of a run, with everything the firmware reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalState<T> {
    /// Controller updates done.
    pub steps: u32,
    /// Final time [s].
    pub t_s: T,
    /// Final configuration q.
    pub q: Configuration<T>,
    /// Final tractor velocities ν = (v0, ω0).
    pub nu: Vector2<T>,
    /// Final u = J(ψ)·ν, what the controller would measure next.
    pub u: Velocity<T>,
    /// γ̂ after the last update.
    pub gamma_hat: Vector4<T>,
    /// The last commanded (held) torque τ.
    pub tau: Torque<T>,
    /// Distance from the trailer axle P1 to the reference point at the final time [m].
    pub position_error_m: T,
}

/// The number of reported values of a [`FinalState`] besides `steps`.
pub const FIELD_COUNT: usize = 16;

/// The names of [`FinalState::values`], in order.
pub const FIELD_NAMES: [&str; FIELD_COUNT] = [
    "t", "x", "y", "theta1", "theta0", "v0", "omega0", "u1", "u2", "gamma0", "gamma1", "gamma2", "gamma3",
    "tau_r", "tau_l", "e_pos",
];

impl<T: ReportReal> FinalState<T> {
    /// The reported values in the order of [`FIELD_NAMES`].
    pub fn values(&self) -> [T; FIELD_COUNT] {
        let (q, g) = (&self.q, &self.gamma_hat);
        [
            self.t_s,
            q[0],
            q[1],
            q[2],
            q[3],
            self.nu[0],
            self.nu[1],
            self.u[0],
            self.u[1],
            g[0],
            g[1],
            g[2],
            g[3],
            self.tau[0],
            self.tau[1],
            self.position_error_m,
        ]
    }

    /// The inverse of [`FinalState::values`].
    pub fn from_values(steps: u32, v: &[T; FIELD_COUNT]) -> Self {
        Self {
            steps,
            t_s: v[0],
            q: Configuration::new(v[1], v[2], v[3], v[4]),
            nu: Vector2::new(v[5], v[6]),
            u: Velocity::new(v[7], v[8]),
            gamma_hat: Vector4::new(v[9], v[10], v[11], v[12]),
            tau: Torque::new(v[13], v[14]),
            position_error_m: v[15],
        }
    }
}

/// The sampled controller on the reference path, as the loop holds it.
pub type LoopController<T> = SampledController<T, Trajectory<T>>;

/// The closed loop: a sampled controller, a zero-order hold and the RK4 plant.
///
/// It is a [`SampledLoop`]: [`SampledLoop::step`] is one sampling period, and the pieces are
/// public so that the benchmark can time the controller update alone.
#[derive(Debug, Clone, Copy)]
pub struct ClosedLoop<T: ReportReal> {
    plant: Model<T>,
    controller: LoopController<T>,
    q: Configuration<T>,
    nu: Vector2<T>,
    tau: Torque<T>,
    steps: u32,
    period_s: T,
    substeps: u32,
    h_s: T,
}

impl<T: ReportReal> ClosedLoop<T> {
    /// Builds the loop for `scenario`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad controller configuration, period or γ̂(0), or for
    /// zero substeps.
    pub fn new(scenario: &IdealLoopScenario<T>) -> Result<Self, Error> {
        let config = ControllerConfig::<T>::paper(scenario.kind);
        let controller = Controller::new(config, Trajectory::Paper(PaperPath::default()))?;
        let controller = SampledController::new(controller, scenario.period_s, scenario.gamma_hat0)?;
        if scenario.substeps == 0 {
            return Err(Error::InvalidParameter { name: "substeps" });
        }
        let period_s = scenario.period_s;
        Ok(Self {
            plant: Model::paper(),
            controller,
            q: scenario.q0,
            nu: scenario.nu0,
            tau: Torque::zeros(),
            steps: 0,
            period_s,
            substeps: scenario.substeps,
            h_s: period_s / nalgebra::convert(f64::from(scenario.substeps)),
        })
    }

    /// The sampled controller (it owns γ̂), for the benchmark's breakdown of an update.
    pub fn controller(&self) -> &LoopController<T> {
        &self.controller
    }

    /// The sampled controller, for a caller that runs the update itself (the benchmark); it
    /// must then [`SampledLoop::hold`] the torque.
    pub fn controller_mut(&mut self) -> &mut LoopController<T> {
        &mut self.controller
    }
}

impl<T: ReportReal> SampledLoop for ClosedLoop<T> {
    type Real = T;
    type Output = ControlOutput<T>;
    type Final = FinalState<T>;

    /// The time of the current sampling instant, k·Ts (a product, so that no rounding
    /// accumulates over the periods).
    fn time_s(&self) -> T {
        self.period_s * nalgebra::convert(f64::from(self.steps))
    }

    fn steps(&self) -> u32 {
        self.steps
    }

    /// (t, q, u) with u = J(ψ)·ν.
    fn measurement(&self) -> Measurement<T> {
        (self.time_s(), self.q, u_from_nu(&self.plant, &self.q, &self.nu))
    }

    /// As [`SampledController::step`].
    fn update(&mut self, t_s: T, q: &Configuration<T>, u: &Velocity<T>) -> Result<ControlOutput<T>, Error> {
        self.controller.step(t_s, q, u)
    }

    fn hold(&mut self, out: &ControlOutput<T>) {
        self.tau = out.tau;
    }

    fn advance(&mut self) -> Result<(), Error> {
        let h = self.h_s;
        let plant = NominalPlant { model: self.plant };
        let mut x = PlantState { q: self.q, nu: self.nu };
        let t0 = self.time_s();
        for i in 0..self.substeps {
            let t = t0 + h * nalgebra::convert::<f64, T>(f64::from(i));
            x = hold_step(&plant, &plant.context(t), &StepTimes::new(t, h), h, &x, &self.tau)?;
        }
        (self.q, self.nu) = (x.q, x.nu);
        self.steps += 1;
        Ok(())
    }

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        self.controller.controller().reference(t_s)
    }

    fn final_state(&self, reference: &Reference<T>) -> FinalState<T> {
        let (t_s, q, u) = self.measurement();
        FinalState {
            steps: self.steps,
            t_s,
            q,
            nu: self.nu,
            u,
            gamma_hat: *self.controller.gamma_hat(),
            tau: self.tau,
            position_error_m: sampled::position_error_m(reference, &q),
        }
    }
}

impl<T: ReportReal> LoopScenario for IdealLoopScenario<T> {
    type Loop = ClosedLoop<T>;

    fn build(&self) -> Result<ClosedLoop<T>, Error> {
        ClosedLoop::new(self)
    }

    fn control_steps(&self) -> u32 {
        self.control_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampled::testing::assert_refused;
    use ttwr_core::closed_loop::FailureCause;

    #[test]
    fn paper_ideal_tracks_the_reference() {
        let scenario = IdealLoopScenario::<f64>::paper_ideal();
        let start = ClosedLoop::new(&scenario).unwrap().state().unwrap();
        let end = run(&scenario).unwrap();
        assert_eq!(end.steps, 3000);
        assert!((end.t_s - 3.0).abs() < 1e-12);
        // From 0.58 m to about 0.14 m in 3 s (ttwr-sim's continuous run is as slow: the
        // kinematic law converges on the time scale of the path, 50 s per lap).
        assert!(start.position_error_m > 0.58, "{}", start.position_error_m);
        assert!(end.position_error_m < 0.15, "{}", end.position_error_m);
        assert!(end.gamma_hat.iter().all(|g| *g > 0.0), "γ̂ adapts upward: {:?}", end.gamma_hat);
    }

    #[test]
    fn sampling_at_33_ms_diverges() {
        // Why paper_ideal samples at 1 ms: at the camera's 33 ms the same loop blows up in
        // its first periods (as ttwr-sim's sampled mode does). If this starts to pass, the
        // scenario can go back to 33 ms.
        let mut scenario = IdealLoopScenario::<f64>::paper_ideal();
        scenario.period_s = 0.033;
        scenario.substeps = 33;
        scenario.control_steps = 91;
        let err = run(&scenario).unwrap_err();
        assert!(err.period() < 5, "{err}");
    }

    #[test]
    fn runs_are_deterministic() {
        let scenario = IdealLoopScenario::<f32>::paper_ideal();
        let (a, b) = (run(&scenario).unwrap(), run(&scenario).unwrap());
        assert_eq!(a.values().map(f32::to_bits), b.values().map(f32::to_bits));
    }

    #[test]
    fn setup_errors_are_reported_as_such() {
        let mut scenario = IdealLoopScenario::<f32>::paper_ideal();
        scenario.period_s = 0.0;
        assert_refused(&scenario, "period_s");
        scenario = IdealLoopScenario::paper_ideal();
        scenario.substeps = 0;
        assert_refused(&scenario, "substeps");
    }

    #[test]
    fn a_domain_error_names_its_period() {
        // A trailer heading 0.55π off the reference is outside the kinematic law's domain.
        let mut scenario = IdealLoopScenario::<f64>::paper_ideal();
        scenario.q0[2] = -0.05 * core::f64::consts::PI;
        scenario.q0[3] = scenario.q0[2];
        let err = run(&scenario).unwrap_err();
        let LoopError::Run { period: 0, failure } = err else { panic!("{err}") };
        assert_eq!(failure.cause, FailureCause::Controller(Error::TrailerHeadingErrorLimit));
    }

    #[test]
    fn values_round_trip() {
        let s = run(&IdealLoopScenario::<f64>::paper_ideal()).unwrap();
        assert_eq!(FinalState::from_values(s.steps, &s.values()), s);
    }
}

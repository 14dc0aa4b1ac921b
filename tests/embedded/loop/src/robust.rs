//! The second loop: the `robust` controller ([`ttwr_core::robust`]) on the scenario
//! "paper-case1", sampled at the camera's Ts = 33 ms, as ttwr-sim runs it
//! (`ttwr-sim run paper-case1 --controller robust --mode sampled`).
//!
//! - **Plant.** The core's [`ScheduledPlant`] (the plant ttwr-sim builds for paper-case1): the
//!   ν-form of the reduced dynamics integrated by classical RK4 at 1 ms, 33 steps per sample,
//!   with the controller's torque held and clamped per wheel to |τ| ≤ 1 N·m, case 1's
//!   torque-level disturbance D(t) = 0.65·[sin(t/5), sin(t/15)] N·m from 25 s and the masses m0,
//!   m1 × 1.5 from 40 s (inertias unchanged), all taken from [`ttwr_core::case_studies`]. The
//!   controller's model stays the nominal one (Table I).
//! - **Switches** follow the core's rule ([`ttwr_core::plant::schedule`]): a switch takes effect
//!   from the first 1 ms step that starts at or after its time. With the step times j·dt, 25 s and
//!   40 s land on the steps 25,000 and 40,000 in f32 and in f64 alike (tested below).
//! - **Time.** The plant step j starts at t = j·dt (a product, as in ttwr-sim, so no rounding
//!   accumulates); RK4 evaluates D at t, t + dt/2 and t + dt. The controller samples at
//!   j = 33·k, with the measured q and ν (wheel encoders give ν).
//! - **Start.** q(0) = (0.35, −0.58, 0.4π, 0.4π), ν(0) = 0, the paper's reference path, the
//!   controller's [`RobustConfig::paper`] at Ts = 33 ms and its initial state.
//!
//! The run is 1,515 samples of 33 ms (49.995 s): the whole of paper-case1 (ttwr-sim's last
//! sample is the same, at 49.995 s; its remaining five 1 ms steps to 50 s carry no new control).
//!
//! In f64 the final state agrees with ttwr-sim's state at its last sample to about 10⁻¹⁵ (checked
//! once by hand, docs/embedded.md); not bit for bit, because ttwr-sim's sines are std's and these
//! are libm's.

use core::fmt;
use nalgebra::Vector2;
use ttwr_core::case_studies::{
    CASE1_MASS_JUMP_S, CASE1_TAU_MAX_NM, case1_disturbance, case1_jumped_params, initial_configuration_69,
};
use ttwr_core::closed_loop::hold_step;
use ttwr_core::flat::{PaperPath, Trajectory};
use ttwr_core::integrate::StepTimes;
use ttwr_core::kinematic_law::tracking_error;
use ttwr_core::math::lit;
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::plant::schedule::{Phase, ScheduledPlant, SineDisturbance};
use ttwr_core::plant::{Plant, PlantState};
use ttwr_core::reference::Reference;
use ttwr_core::robust::{RobustConfig, RobustController, RobustOutput, RobustState};
use ttwr_core::{Configuration, Error, Torque};

use crate::ReportReal;
use crate::sampled::{LoopScenario, Measurement, SampledLoop, position_error_m};

/// A jump of the plant's masses: m0, m1 → factor·m0, factor·m1 from `start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassJump<T> {
    /// When the masses jump \[s\] (the core's switching rule).
    pub start_s: T,
    /// The plant's parameters after the jump.
    pub params: VehicleParams<T>,
}

/// The robust loop's scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustScenario<T> {
    /// q(0) = (x, y, θ1, θ0) [m, m, rad, rad].
    pub q0: Configuration<T>,
    /// ν(0) = (v0, ω0) [m/s, rad/s].
    pub nu0: Vector2<T>,
    /// The plant's RK4 step dt [s] (1 ms).
    pub plant_step_s: T,
    /// Plant steps per controller sample (33: Ts = 33 ms).
    pub substeps: u32,
    /// Number of controller samples to run.
    pub control_steps: u32,
    /// The disturbance (none if `None`).
    pub disturbance: Option<SineDisturbance<T>>,
    /// The plant's mass jump (none if `None`).
    pub mass_jump: Option<MassJump<T>>,
    /// The plant's per-wheel saturation |τ| ≤ τ_max [N·m].
    pub tau_max_nm: T,
}

impl<T: ReportReal> RobustScenario<T> {
    /// paper-case1 (Sec. VII.B.1 as ttwr-sim builds it) sampled at Ts = 33 ms for 1,515
    /// samples (49.995 s).
    pub fn paper_case1() -> Self {
        Self {
            q0: initial_configuration_69(),
            nu0: Vector2::zeros(),
            plant_step_s: lit(0.001),
            substeps: 33,
            control_steps: 1515,
            disturbance: Some(case1_disturbance()),
            mass_jump: Some(MassJump {
                start_s: lit(CASE1_MASS_JUMP_S),
                params: case1_jumped_params(&VehicleParams::paper()),
            }),
            tau_max_nm: lit(CASE1_TAU_MAX_NM),
        }
    }

    /// The controller's sample period Ts = substeps·dt [s].
    pub fn period_s(&self) -> T {
        self.plant_step_s * nalgebra::convert::<f64, T>(f64::from(self.substeps))
    }
}

/// The robust controller on the reference path, as the loop holds it.
pub type RobustLoopController<T> = RobustController<T, Trajectory<T>>;

/// The closed loop: the robust controller, a zero-order hold with saturation and the RK4 plant
/// with its disturbance and mass jump.
///
/// It is a [`SampledLoop`]: [`SampledLoop::step`] is one sample, and the pieces are public so
/// that the benchmark can time the controller update alone.
#[derive(Debug, Clone, Copy)]
pub struct RobustLoop<T: ReportReal> {
    controller: RobustLoopController<T>,
    state: RobustState<T>,
    plant: CaseOnePlant<T>,
    scenario: RobustScenario<T>,
    q: Configuration<T>,
    nu: Vector2<T>,
    /// The applied (saturated) held torque.
    tau: Torque<T>,
    /// Plant steps done: the next one starts at plant_step·dt.
    plant_step: u32,
    steps: u32,
    limited: u32,
    recovering: u32,
}

/// The loop's plant: the nominal model, then (with a mass jump) the jumped one.
type CaseOnePlant<T> = ScheduledPlant<T, [Phase<T>; 1]>;

impl<T: ReportReal> RobustLoop<T> {
    /// Builds the loop for `scenario`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad controller configuration, plant step or mass factor,
    /// or for zero substeps.
    pub fn new(scenario: &RobustScenario<T>) -> Result<Self, Error> {
        if scenario.substeps == 0 {
            return Err(Error::InvalidParameter { name: "substeps" });
        }
        if !(scenario.plant_step_s.is_finite() && scenario.plant_step_s > T::zero()) {
            return Err(Error::InvalidParameter { name: "plant_step_s" });
        }
        if !(scenario.tau_max_nm.is_finite() && scenario.tau_max_nm > T::zero()) {
            return Err(Error::InvalidParameter { name: "tau_max_nm" });
        }
        let config = RobustConfig::<T>::paper(scenario.period_s());
        let controller = RobustController::new(config, Trajectory::Paper(PaperPath::default()))?;
        let state = controller.initial_state();
        let nominal = Model::new(VehicleParams::<T>::paper())?;
        // Without a jump the one phase is the nominal model again: the same plant throughout.
        let phase = match scenario.mass_jump {
            Some(j) => Phase { start_s: j.start_s, model: Model::new(j.params)? },
            None => Phase { start_s: T::zero(), model: nominal },
        };
        let plant = ScheduledPlant::new(nominal, [phase], scenario.disturbance, Some(scenario.tau_max_nm))?;
        Ok(Self {
            controller,
            state,
            plant,
            scenario: *scenario,
            q: scenario.q0,
            nu: scenario.nu0,
            tau: Torque::zeros(),
            plant_step: 0,
            steps: 0,
            limited: 0,
            recovering: 0,
        })
    }

    /// The start time of plant step `j`, j·dt.
    fn plant_time(&self, j: u32) -> T {
        self.scenario.plant_step_s * nalgebra::convert::<f64, T>(f64::from(j))
    }

    /// The controller and its state, for the benchmark's breakdown of an update.
    pub fn controller(&self) -> (&RobustLoopController<T>, &RobustState<T>) {
        (&self.controller, &self.state)
    }

    /// The controller and its state, for a caller that runs the update itself (the benchmark);
    /// it must then [`SampledLoop::hold`] the torque.
    pub fn controller_mut(&mut self) -> (&RobustLoopController<T>, &mut RobustState<T>) {
        (&self.controller, &mut self.state)
    }
}

impl<T: ReportReal> SampledLoop for RobustLoop<T> {
    type Real = T;
    type Output = RobustOutput<T>;
    type Final = RobustFinal<T>;

    /// The start of the next plant step.
    fn time_s(&self) -> T {
        self.plant_time(self.plant_step)
    }

    fn steps(&self) -> u32 {
        self.steps
    }

    /// (t, q, ν).
    fn measurement(&self) -> Measurement<T> {
        (self.time_s(), self.q, self.nu)
    }

    /// As [`RobustController::step`]; it advances the controller's state.
    fn update(&mut self, t_s: T, q: &Configuration<T>, nu: &Vector2<T>) -> Result<RobustOutput<T>, Error> {
        self.controller.step(&mut self.state, t_s, q, nu)
    }

    /// Clamps the torque per wheel to the plant's |τ| ≤ τ_max (the robust controller's torque
    /// already fits) and counts the update's allocation and mode.
    fn hold(&mut self, out: &RobustOutput<T>) {
        self.tau = self.plant.saturate(&out.tau).0;
        self.limited += u32::from(out.limited);
        self.recovering += u32::from(out.mode.code() != 0);
    }

    /// The scenario's RK4 steps, each with the model and disturbance in force at its step (the
    /// plant's context).
    fn advance(&mut self) -> Result<(), Error> {
        let dt = self.scenario.plant_step_s;
        let mut x = PlantState { q: self.q, nu: self.nu };
        for _ in 0..self.scenario.substeps {
            let t = self.plant_time(self.plant_step);
            let ctx = self.plant.context(t);
            x = hold_step(&self.plant, &ctx, &StepTimes::new(t, dt), dt, &x, &self.tau)?;
            self.plant_step += 1;
        }
        (self.q, self.nu) = (x.q, x.nu);
        self.steps += 1;
        Ok(())
    }

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        self.controller.reference(t_s)
    }

    fn final_state(&self, reference: &Reference<T>) -> RobustFinal<T> {
        let (t_s, q, nu) = self.measurement();
        let e = tracking_error(reference, &q);
        let observer = self.state.observer();
        let count = |n: u32| nalgebra::convert::<f64, T>(f64::from(n));
        RobustFinal {
            steps: self.steps,
            t_s,
            q,
            nu,
            disturbance_nm: *observer.estimate_nm(),
            disturbance_rate_nmps: *observer.rate_nmps(),
            tau: self.tau,
            position_error_m: position_error_m(reference, &q),
            heading_error_rad: e[2],
            mode: count(u32::from(self.state.mode().code())),
            limited_samples: count(self.limited),
            recovering_samples: count(self.recovering),
        }
    }
}

impl<T: ReportReal> LoopScenario for RobustScenario<T> {
    type Loop = RobustLoop<T>;

    fn build(&self) -> Result<RobustLoop<T>, Error> {
        RobustLoop::new(self)
    }

    fn control_steps(&self) -> u32 {
        self.control_steps
    }
}

/// The state at the end of a robust run, with everything the firmware reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustFinal<T> {
    /// Controller samples done.
    pub steps: u32,
    /// Final time [s].
    pub t_s: T,
    /// Final configuration q.
    pub q: Configuration<T>,
    /// Final tractor velocities ν = (v0, ω0).
    pub nu: Vector2<T>,
    /// The observer's disturbance estimate δ̂ after the last update [N·m, (right, left)].
    pub disturbance_nm: Torque<T>,
    /// Its rate estimate δ̂̇ [N·m/s].
    pub disturbance_rate_nmps: Torque<T>,
    /// The last applied (held) torque τ [N·m].
    pub tau: Torque<T>,
    /// Distance from the trailer axle P1 to the reference point at the final time [m].
    pub position_error_m: T,
    /// The trailer heading error e_θ1 = θ1 − θ1r at the final time [rad].
    pub heading_error_rad: T,
    /// The supervisor's mode after the last update (0 tracking, 1 recovering).
    pub mode: T,
    /// Samples whose torque the allocation had to reshape (an integer).
    pub limited_samples: T,
    /// Samples in recovery mode (an integer).
    pub recovering_samples: T,
}

/// The number of reported values of a [`RobustFinal`] besides `steps`.
pub const ROBUST_FIELD_COUNT: usize = 18;

/// The names of [`RobustFinal::values`], in order.
pub const ROBUST_FIELD_NAMES: [&str; ROBUST_FIELD_COUNT] = [
    "t",
    "x",
    "y",
    "theta1",
    "theta0",
    "v0",
    "omega0",
    "delta_r",
    "delta_l",
    "ddelta_r",
    "ddelta_l",
    "tau_r",
    "tau_l",
    "e_pos",
    "e_theta1",
    "mode",
    "limited",
    "recovering",
];

impl<T: ReportReal> RobustFinal<T> {
    /// The reported values in the order of [`ROBUST_FIELD_NAMES`].
    pub fn values(&self) -> [T; ROBUST_FIELD_COUNT] {
        let q = &self.q;
        [
            self.t_s,
            q[0],
            q[1],
            q[2],
            q[3],
            self.nu[0],
            self.nu[1],
            self.disturbance_nm[0],
            self.disturbance_nm[1],
            self.disturbance_rate_nmps[0],
            self.disturbance_rate_nmps[1],
            self.tau[0],
            self.tau[1],
            self.position_error_m,
            self.heading_error_rad,
            self.mode,
            self.limited_samples,
            self.recovering_samples,
        ]
    }

    /// The inverse of [`RobustFinal::values`].
    pub fn from_values(steps: u32, v: &[T; ROBUST_FIELD_COUNT]) -> Self {
        Self {
            steps,
            t_s: v[0],
            q: Configuration::new(v[1], v[2], v[3], v[4]),
            nu: Vector2::new(v[5], v[6]),
            disturbance_nm: Torque::new(v[7], v[8]),
            disturbance_rate_nmps: Torque::new(v[9], v[10]),
            tau: Torque::new(v[11], v[12]),
            position_error_m: v[13],
            heading_error_rad: v[14],
            mode: v[15],
            limited_samples: v[16],
            recovering_samples: v[17],
        }
    }
}

impl<T: ReportReal> fmt::Display for RobustFinal<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "robust {} steps={}", T::NAME, self.steps)?;
        for (name, value) in ROBUST_FIELD_NAMES.iter().zip(self.values()) {
            write!(f, " {name}={value}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IdealLoopScenario;
    use crate::compare::{ROBUST_F32_VS_F64, f32_vs_f64_of, mismatches_of};
    use crate::report::{RobustLine, StateLine, parse_robust, parse_state};
    use crate::run;
    use crate::sampled::testing::assert_refused;
    use std::string::ToString;
    use std::vec::Vec;
    use std::{format, println};

    /// The largest position error over the samples at or after `from_s`, and the final state.
    fn worst_error_from(scenario: &RobustScenario<f64>, from_s: f64) -> (f64, RobustFinal<f64>) {
        let mut closed = RobustLoop::new(scenario).unwrap();
        let mut worst = 0.0_f64;
        for _ in 0..scenario.control_steps {
            closed.step().unwrap();
            let s = closed.state().unwrap();
            if s.t_s >= from_s {
                worst = worst.max(s.position_error_m);
            }
        }
        (worst, closed.state().unwrap())
    }

    #[test]
    fn paper_case1_at_33_ms_survives_and_tracks() {
        let scenario = RobustScenario::<f64>::paper_case1();
        assert_eq!(scenario.period_s(), 0.033);
        let start = RobustLoop::new(&scenario).unwrap().state().unwrap();
        let (worst_after_jump, end) = worst_error_from(&scenario, 40.0);
        println!("final {end}\nworst e_pos from 40 s: {worst_after_jump}");
        assert_eq!(end.steps, 1515);
        // The run crosses the disturbance onset (25 s) and the mass jump (40 s).
        assert!((end.t_s - 49.995).abs() < 1e-9, "{}", end.t_s);
        // From 0.58 m to a few millimetres (measured 1.9 mm at 49.995 s and at most 5.9 mm
        // after the mass jump; ttwr-sim's rms lateral error over 40-50 s is 3.3 mm): the bounds
        // are generous, ten times or more.
        assert!(start.position_error_m > 0.58, "{}", start.position_error_m);
        assert!(end.position_error_m < 0.02, "{}", end.position_error_m);
        assert!(worst_after_jump < 0.05, "{worst_after_jump}");
        assert!(end.heading_error_rad.abs() < 0.05, "{}", end.heading_error_rad);
        assert_eq!(end.mode, 0.0, "tracking at the end");
        // |τ| ≤ 1 N·m is the controller's own promise.
        assert!(end.tau.iter().all(|t| t.abs() <= 1.0));
    }

    #[test]
    fn the_observer_sees_the_disturbance() {
        // At 49.995 s, D = 0.65·(sin 9.999, sin 3.333) = (−0.354, −0.124) N·m; δ̂ lumps D with
        // the mass error, so it is close to D (within 0.02 N·m). Without the disturbance and the
        // mass jump, δ̂ is near zero: the effects are wired into the plant.
        let end = run(&RobustScenario::<f64>::paper_case1()).unwrap();
        let t = end.t_s;
        let d = Torque::new((0.2 * t).sin(), (t / 15.0).sin()) * 0.65;
        assert!((end.disturbance_nm - d).amax() < 0.02, "{:?} vs {d:?}", end.disturbance_nm);
        let mut nominal = RobustScenario::<f64>::paper_case1();
        nominal.disturbance = None;
        nominal.mass_jump = None;
        let quiet = run(&nominal).unwrap();
        assert!(quiet.disturbance_nm.amax() < 0.01, "{:?}", quiet.disturbance_nm);
        assert!(quiet.position_error_m < 0.02, "{}", quiet.position_error_m);
    }

    /// The first plant step whose context has the disturbance on, and the first with the jumped
    /// masses.
    fn switch_steps<T: ReportReal>() -> (u32, u32) {
        let closed = RobustLoop::new(&RobustScenario::<T>::paper_case1()).unwrap();
        let heavy = VehicleParams::<T>::paper().m0_kg * lit(1.5);
        let (mut onset, mut jump) = (None, None);
        for j in 24_990..40_010_u32 {
            let ctx = closed.plant.context(closed.plant_time(j));
            onset = onset.or(ctx.disturbance_on.then_some(j));
            jump = jump.or((ctx.model.params().m0_kg == heavy).then_some(j));
        }
        (onset.unwrap(), jump.unwrap())
    }

    #[test]
    fn switches_land_on_the_same_steps_in_f32_and_f64() {
        // The simulator's rule: the first 1 ms step starting at or after the switch.
        assert_eq!(switch_steps::<f64>(), (25_000, 40_000));
        assert_eq!(switch_steps::<f32>(), (25_000, 40_000));
    }

    #[test]
    fn f32_agrees_with_f64_within_the_robust_bounds() {
        let single = run(&RobustScenario::<f32>::paper_case1()).unwrap();
        let double = run(&RobustScenario::<f64>::paper_case1()).unwrap();
        let dev = f32_vs_f64_of(&ROBUST_FIELD_NAMES, &single.values(), &double.values(), &ROBUST_F32_VS_F64);
        for d in &dev {
            assert!(d.ok(), "{d:?}");
        }
        assert!(dev.iter().any(|d| d.abs > 0.0));
        assert!(single.position_error_m < 0.02, "{}", single.position_error_m);
    }

    #[test]
    fn a_wrong_computation_fails_the_robust_bounds() {
        let mut scenario = RobustScenario::<f32>::paper_case1();
        scenario.control_steps -= 1;
        let short = run(&scenario).unwrap();
        let double = run(&RobustScenario::<f64>::paper_case1()).unwrap();
        let dev = f32_vs_f64_of(&ROBUST_FIELD_NAMES, &short.values(), &double.values(), &ROBUST_F32_VS_F64);
        let failing: Vec<_> = dev.iter().filter(|d| !d.ok()).map(|d| d.field).collect();
        println!("one sample short, over the bounds: {failing:?}");
        assert!(failing.len() >= 10, "{failing:?}");
    }

    #[test]
    fn robust_runs_are_deterministic_and_round_trip() {
        let scenario = RobustScenario::<f32>::paper_case1();
        let (a, b) = (run(&scenario).unwrap(), run(&scenario).unwrap());
        assert_eq!(a.values().map(f32::to_bits), b.values().map(f32::to_bits));
        assert_eq!(RobustFinal::from_values(a.steps, &a.values()), a);
    }

    #[test]
    fn a_one_ulp_perturbation_is_caught_in_every_robust_field() {
        let state = run(&RobustScenario::<f32>::paper_case1()).unwrap();
        for i in 0..ROBUST_FIELD_COUNT {
            let mut values = state.values();
            values[i] = f32::from_bits(values[i].to_bits() ^ 1);
            let perturbed = RobustFinal::from_values(state.steps, &values);
            let read = parse_robust::<f32>(&RobustLine(&perturbed).to_string()).unwrap();
            let found: Vec<_> = mismatches_of(ROBUST_FIELD_NAMES, read.values(), state.values()).collect();
            assert_eq!(found.len(), 1, "field {}", ROBUST_FIELD_NAMES[i]);
            assert_eq!((found[0].field, found[0].ulps), (ROBUST_FIELD_NAMES[i], 1));
        }
    }

    #[test]
    fn the_two_loops_lines_do_not_mix() {
        // One report with both loops' lines (and the readable ones): each parser finds its own.
        let robust = run(&RobustScenario::<f32>::paper_case1()).unwrap();
        let ideal = run(&IdealLoopScenario::<f32>::paper_ideal()).unwrap();
        let text = format!(
            "{}\n{}\n{}\n{}\n",
            crate::report::Readable(&ideal),
            StateLine(&ideal),
            robust,
            RobustLine(&robust)
        );
        assert_eq!(parse_robust::<f32>(&text).unwrap(), robust);
        assert_eq!(parse_state::<f32>(&text).unwrap(), ideal);
        assert!(parse_robust::<f64>(&text).is_err());
    }

    #[test]
    fn setup_errors_are_reported_as_such() {
        let mut scenario = RobustScenario::<f32>::paper_case1();
        scenario.substeps = 0;
        assert_refused(&scenario, "substeps");
        scenario = RobustScenario::paper_case1();
        scenario.plant_step_s = 0.0;
        assert_refused(&scenario, "plant_step_s");
        scenario = RobustScenario::paper_case1();
        scenario.tau_max_nm = f32::NAN;
        assert_refused(&scenario, "tau_max_nm");
    }
}

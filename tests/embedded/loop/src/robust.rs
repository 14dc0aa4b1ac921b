//! The second loop: the `robust` controller ([`ttwr_core::robust`]) on the scenario
//! "paper-case1", sampled at the camera's Ts = 33 ms, as ttwr-sim runs it
//! (`ttwr-sim run paper-case1 --controller robust --mode sampled`).
//!
//! - **Plant.** The ν-form of the reduced dynamics ([`ReducedNu`]), integrated by classical RK4
//!   at 1 ms, 33 steps per sample, with the controller's torque held, clamped per wheel to
//!   |τ| ≤ 1 N·m, and the torque-level disturbance D(t) = 0.65·[sin(t/5), sin(t/15)] N·m from
//!   25 s: ν̇ = M̄1ν⁻¹(B̄ν(τ − D) − M̄2ν·ν − C̄ν) ([`ReducedNu::nu_dot_disturbed`]). The masses
//!   m0 and m1 are multiplied by 1.5 from 40 s (inertias unchanged). The controller's model
//!   stays the nominal one (Table I).
//! - **Switches** follow ttwr-sim's rule (`crates/ttwr-sim/src/plant.rs`): a switch takes effect
//!   from the first 1 ms step that starts at or after its time, so the right-hand side is smooth
//!   inside each RK4 step. The scenario holds the switches as step indices (25,000 and 40,000),
//!   so that f32 and f64 switch at the same step; [`first_step_at_or_after`] is the rule.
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
use ttwr_core::case_studies::initial_configuration_69;
use ttwr_core::closed_loop::hold_step;
use ttwr_core::flat::{PaperPath, Trajectory};
use ttwr_core::integrate::StepTimes;
use ttwr_core::kinematic_law::tracking_error;
use ttwr_core::kinematics::Trig;
use ttwr_core::math::lit;
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::plant::{Plant, PlantRates, PlantState, rates_nu};
use ttwr_core::reference::Reference;
use ttwr_core::robust::{RobustConfig, RobustController, RobustOutput, RobustState};
use ttwr_core::{Configuration, Error, Torque};

use crate::ReportReal;
use crate::sampled::{LoopScenario, Measurement, SampledLoop, position_error_m};

/// The torque-level disturbance D(t) = amplitude·[sin(ω_a·t), sin(ω_b·t)] [N·m per wheel],
/// on from the plant step `onset_step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance<T> {
    /// Amplitude [N·m] (0.65).
    pub amplitude_nm: T,
    /// (ω_a, ω_b) [rad/s] (1/5, 1/15).
    pub rates_radps: [T; 2],
    /// The first plant step that feels it (25,000: the step starting at 25 s).
    pub onset_step: u32,
}

/// A jump of the plant's masses: m0 → factor·m0, m1 → factor·m1 from the plant step `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassJump<T> {
    /// The first plant step with the new masses (40,000: the step starting at 40 s).
    pub step: u32,
    /// Factor on m0 (1.5).
    pub m0_factor: T,
    /// Factor on m1 (1.5).
    pub m1_factor: T,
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
    pub disturbance: Option<Disturbance<T>>,
    /// The plant's mass jump (none if `None`).
    pub mass_jump: Option<MassJump<T>>,
    /// The plant's per-wheel saturation |τ| ≤ τ_max [N·m].
    pub tau_max_nm: T,
}

/// The smallest plant step j ≥ 0 whose start j·dt is at or after `t_s`, with ttwr-sim's
/// tolerance of a nanosecond (`Plant::context`: a switch at t is in force for a step starting
/// at t_step if t ≤ t_step + 10⁻⁹).
pub fn first_step_at_or_after(t_s: f64, dt_s: f64) -> u32 {
    let mut j = 0_u32;
    // Two hops: a coarse one to the neighbourhood, then the exact rule (no float ceil needed).
    if t_s > 0.0 && dt_s > 0.0 {
        let estimate = t_s / dt_s;
        if estimate < f64::from(u32::MAX - 2) {
            j = (estimate as u32).saturating_sub(1);
        }
    }
    while t_s > f64::from(j) * dt_s + 1e-9 {
        j += 1;
    }
    j
}

impl<T: ReportReal> RobustScenario<T> {
    /// paper-case1 (Sec. VII.B.1 as ttwr-sim builds it) sampled at Ts = 33 ms for 1,515
    /// samples (49.995 s).
    pub fn paper_case1() -> Self {
        let dt = 0.001;
        Self {
            q0: initial_configuration_69(),
            nu0: Vector2::zeros(),
            plant_step_s: lit(dt),
            substeps: 33,
            control_steps: 1515,
            disturbance: Some(Disturbance {
                amplitude_nm: lit(0.65),
                rates_radps: [lit(0.2), lit(1.0 / 15.0)],
                onset_step: first_step_at_or_after(25.0, dt),
            }),
            mass_jump: Some(MassJump {
                step: first_step_at_or_after(40.0, dt),
                m0_factor: lit(1.5),
                m1_factor: lit(1.5),
            }),
            tau_max_nm: lit(1.0),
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
    nominal: Model<T>,
    jumped: Model<T>,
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

/// The plant of paper-case1 during one plant step: the model in force at that step (the
/// masses jump at a step index, so that f32 and f64 switch at the same step) and the
/// disturbance from its onset step.
struct CaseOneStep<'a, T> {
    model: &'a Model<T>,
    step: u32,
    disturbance: Option<Disturbance<T>>,
}

impl<T: ReportReal> Plant<T> for CaseOneStep<'_, T> {
    type Context<'b>
        = &'b Model<T>
    where
        Self: 'b;

    fn context(&self, _t_s: T) -> &Model<T> {
        self.model
    }

    fn model<'c>(&self, ctx: &'c &Model<T>) -> &'c Model<T> {
        ctx
    }

    fn saturate(&self, tau_cmd: &Torque<T>) -> (Torque<T>, [bool; 2]) {
        (*tau_cmd, [false, false])
    }

    fn rates(
        &self,
        ctx: &&Model<T>,
        t_s: T,
        state: &PlantState<T>,
        trig: &Trig<T>,
        tau_applied: &Torque<T>,
    ) -> Result<PlantRates<T>, Error> {
        let d = match self.disturbance {
            Some(d) if self.step >= d.onset_step => {
                let a = (d.rates_radps[0] * t_s).sin_cos_fast().0;
                let b = (d.rates_radps[1] * t_s).sin_cos_fast().0;
                Torque::new(a, b) * d.amplitude_nm
            }
            _ => Torque::zeros(),
        };
        rates_nu(ctx, trig, state, tau_applied, &d)
    }
}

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
        let nominal_params = VehicleParams::<T>::paper();
        let jumped_params = match scenario.mass_jump {
            Some(j) => VehicleParams {
                m0_kg: nominal_params.m0_kg * j.m0_factor,
                m1_kg: nominal_params.m1_kg * j.m1_factor,
                ..nominal_params
            },
            None => nominal_params,
        };
        Ok(Self {
            controller,
            state,
            nominal: Model::new(nominal_params)?,
            jumped: Model::new(jumped_params)?,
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
        let max = self.scenario.tau_max_nm;
        self.tau = out.tau.map(|v| v.clamp(-max, max));
        self.limited += u32::from(out.limited);
        self.recovering += u32::from(out.mode.code() != 0);
    }

    /// The scenario's RK4 steps, each with the model and disturbance in force at its step.
    fn advance(&mut self) -> Result<(), Error> {
        let dt = self.scenario.plant_step_s;
        let mut x = PlantState { q: self.q, nu: self.nu };
        for _ in 0..self.scenario.substeps {
            let j = self.plant_step;
            let model = match self.scenario.mass_jump {
                Some(jump) if j >= jump.step => &self.jumped,
                _ => &self.nominal,
            };
            let plant = CaseOneStep { model, step: j, disturbance: self.scenario.disturbance };
            let t = self.plant_time(j);
            x = hold_step(&plant, &model, &StepTimes::new(t, dt), dt, &x, &self.tau)?;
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

    #[test]
    fn switches_follow_the_simulators_rule() {
        // First 1 ms step starting at or after the switch (ttwr-sim's 1 ns tolerance).
        assert_eq!(first_step_at_or_after(25.0, 0.001), 25_000);
        assert_eq!(first_step_at_or_after(40.0, 0.001), 40_000);
        assert_eq!(first_step_at_or_after(0.0, 0.001), 0);
        assert_eq!(first_step_at_or_after(0.0105, 0.001), 11);
        assert_eq!(first_step_at_or_after(0.010_000_000_5, 0.001), 10);
        let s = RobustScenario::<f32>::paper_case1();
        assert_eq!(s.disturbance.map(|d| d.onset_step), Some(25_000));
        assert_eq!(s.mass_jump.map(|j| j.step), Some(40_000));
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

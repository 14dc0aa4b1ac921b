//! The plant of the paper's case studies (Sec. VII.B): the reduced ν-dynamics of a model that
//! changes in phases (the masses × 1.5 from 40 s), a sinusoidal disturbance
//! D(t) = A·[sin(ω_a·t), sin(ω_b·t)] from an onset, felt at torque level (the printed (33)) or
//! at acceleration level (docs/errata.md, E9), and a per-wheel torque saturation |τ| ≤ τ_max.
//!
//! One implementation for every layer: ttwr-sim builds it from a scenario (its phases in a
//! `Vec`), the firmware's loop from constants (its phases in an array); neither restates the
//! switching rule or the disturbance.
//!
//! **Switches** (a phase's start, the disturbance's onset) take effect from the first step that
//! starts at or after their time, compared with a tolerance of 10⁻⁹ s so that a switch at t lands
//! on the step whose start is t whatever the round-off of k·dt. The right-hand side is then
//! smooth inside every RK4 step. A caller that needs f32 and f64 to switch at the same step gives
//! switch times computed as its step times are (`dt·j`, the same product), which the rule then
//! meets exactly.

use nalgebra::Vector2;

use super::{Plant, PlantRates, PlantState, rates_nu};
use crate::dynamics::torque_equivalent_of_acceleration;
use crate::error::Error;
use crate::kinematics::{Trig, nu_from_u, u_from_nu_matrix};
use crate::math::{Real, lit};
use crate::model::Model;
use crate::{Configuration, Torque, Velocity};

/// How the plant feels the disturbance D.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisturbanceLevel {
    /// At torque level as printed in (33): the wheels feel τ − D [N·m].
    Torque,
    /// At acceleration level: u̇ = … − D [m/s², rad/s²], applied as its torque equivalent
    /// τ_D = M1†(q)·D ([`torque_equivalent_of_acceleration`]; docs/errata.md, E9).
    Acceleration,
}

/// D(t) = amplitude·[sin(ω_a·t), sin(ω_b·t)] from `onset_s` on (Sec. VII.B.1: 0.65, (1/5, 1/15)
/// rad/s, from 25 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineDisturbance<T> {
    /// Amplitude A (N·m per wheel at torque level; m/s², rad/s² at acceleration level).
    pub amplitude: T,
    /// (ω_a, ω_b) [rad/s].
    pub rates_radps: [T; 2],
    /// The time from which it acts \[s\] (the switching rule of the module).
    pub onset_s: T,
    /// Torque or acceleration level.
    pub level: DisturbanceLevel,
}

/// A model in force from `start_s` on (until the next phase starts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase<T> {
    /// The first time at which it holds \[s\] (the switching rule of the module).
    pub start_s: T,
    /// The plant's model in this phase.
    pub model: Model<T>,
}

/// What holds during one step of a [`ScheduledPlant`].
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a, T> {
    /// The model in force.
    pub model: &'a Model<T>,
    /// Whether the disturbance acts.
    pub disturbance_on: bool,
}

/// A plant whose model follows phases, with an optional disturbance and saturation (module
/// docs). `P` holds the phases after the initial model, in order of start: a `Vec` in the
/// simulator, an array on a microcontroller (the core allocates nothing).
#[derive(Debug, Clone, Copy)]
pub struct ScheduledPlant<T, P> {
    initial: Model<T>,
    phases: P,
    disturbance: Option<SineDisturbance<T>>,
    tau_max_nm: Option<T>,
}

impl<T: Real, P: AsRef<[Phase<T>]>> ScheduledPlant<T, P> {
    /// The plant that starts as `initial`, switches to each of `phases` at its start, feels
    /// `disturbance` and saturates each wheel at ±`tau_max_nm`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `phases` (a start not finite, or before the previous
    /// one), `disturbance` (a non-finite amplitude, rate or onset) or `tau_max_nm` (not a
    /// positive finite torque).
    pub fn new(
        initial: Model<T>,
        phases: P,
        disturbance: Option<SineDisturbance<T>>,
        tau_max_nm: Option<T>,
    ) -> Result<Self, Error> {
        let starts_ordered = phases.as_ref().windows(2).all(|w| w[0].start_s <= w[1].start_s);
        if !(starts_ordered && phases.as_ref().iter().all(|p| p.start_s.is_finite())) {
            return Err(Error::InvalidParameter { name: "phases" });
        }
        if let Some(d) = disturbance {
            let values = [d.amplitude, d.rates_radps[0], d.rates_radps[1], d.onset_s];
            if !values.iter().all(|v| v.is_finite()) {
                return Err(Error::InvalidParameter { name: "disturbance" });
            }
        }
        if tau_max_nm.is_some_and(|m| !(m.is_finite() && m > T::zero())) {
            return Err(Error::InvalidParameter { name: "tau_max_nm" });
        }
        Ok(Self { initial, phases, disturbance, tau_max_nm })
    }

    /// The model at t = 0 and before the first phase.
    pub fn initial_model(&self) -> &Model<T> {
        &self.initial
    }

    /// The disturbance, if any.
    pub fn disturbance_spec(&self) -> Option<&SineDisturbance<T>> {
        self.disturbance.as_ref()
    }

    /// The saturation torque τ_max [N·m], if any.
    pub fn tau_max_nm(&self) -> Option<T> {
        self.tau_max_nm
    }

    /// The raw D(t) of the disturbance (before its level is applied), zero when it is off in
    /// `ctx` or there is none.
    // Inlined: the plant evaluates it at every RK4 stage, and without a disturbance a call
    // returned a zero vector through memory.
    #[inline(always)]
    pub fn disturbance(&self, ctx: &StepContext<'_, T>, t_s: T) -> Vector2<T> {
        match (&self.disturbance, ctx.disturbance_on) {
            (Some(d), true) => {
                Vector2::new((d.rates_radps[0] * t_s).sin(), (d.rates_radps[1] * t_s).sin()) * d.amplitude
            }
            _ => Vector2::zeros(),
        }
    }

    /// The state (q, ν) of an initial configuration moving at u(0), with the initial model.
    ///
    /// # Errors
    /// [`Error::Singular`] at |ψ(0)| = π/2 with u(0) ≠ 0 (u does not determine ν there).
    pub fn initial_state(&self, q: Configuration<T>, u: Velocity<T>) -> Result<PlantState<T>, Error> {
        let nu = if u == Velocity::zeros() { Vector2::zeros() } else { nu_from_u(&self.initial, &q, &u)? };
        Ok(PlantState { q, nu })
    }
}

impl<T: Real, P: AsRef<[Phase<T>]>> Plant<T> for ScheduledPlant<T, P> {
    type Context<'a>
        = StepContext<'a, T>
    where
        Self: 'a;

    /// The model and effects in force for the step starting at `t_s` (module docs).
    fn context(&self, t_s: T) -> StepContext<'_, T> {
        let reached = t_s + lit::<T>(1e-9);
        let model = self
            .phases
            .as_ref()
            .iter()
            .rev()
            .find(|p| p.start_s <= reached)
            .map_or(&self.initial, |p| &p.model);
        let disturbance_on = self.disturbance.is_some_and(|d| d.onset_s <= reached);
        StepContext { model, disturbance_on }
    }

    fn model<'c>(&self, ctx: &'c StepContext<'_, T>) -> &'c Model<T> {
        ctx.model
    }

    /// τ_applied = clamp(τ, −τ_max, τ_max) per wheel, and which wheels saturated.
    #[inline(always)]
    fn saturate(&self, tau: &Torque<T>) -> (Torque<T>, [bool; 2]) {
        match self.tau_max_nm {
            None => (*tau, [false, false]),
            Some(max) => {
                // f64::clamp's semantics for every T (a NaN stays NaN: the loop reports it).
                let clamp = |v: T| {
                    if v < -max {
                        -max
                    } else if v > max {
                        max
                    } else {
                        v
                    }
                };
                (Torque::new(clamp(tau[0]), clamp(tau[1])), [tau[0].abs() > max, tau[1].abs() > max])
            }
        }
    }

    /// The rates with the disturbance: D(t) at torque level as it is, at acceleration level as
    /// its torque equivalent.
    ///
    /// # Errors
    /// [`Error::Singular`] for a singular M̄1ν; for an acceleration-level disturbance, the
    /// errors of [`torque_equivalent_of_acceleration`] at the u-coordinates' singularity.
    #[inline(always)]
    fn rates(
        &self,
        ctx: &StepContext<'_, T>,
        t_s: T,
        state: &PlantState<T>,
        trig: &Trig<T>,
        tau_applied: &Torque<T>,
    ) -> Result<PlantRates<T>, Error> {
        let d = self.disturbance(ctx, t_s);
        let disturbance_torque = match self.disturbance.map(|d| d.level) {
            Some(DisturbanceLevel::Acceleration) if ctx.disturbance_on => {
                let u = u_from_nu_matrix(ctx.model, trig) * state.nu;
                torque_equivalent_of_acceleration(ctx.model, trig, &u, &d)?
            }
            _ => d,
        };
        rates_nu(ctx.model, trig, state, tau_applied, &disturbance_torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    fn models() -> (Model<f64>, Model<f64>) {
        let p = VehicleParams::<f64>::paper();
        let heavy = VehicleParams { m0_kg: p.m0_kg * 1.5, m1_kg: p.m1_kg * 1.5, ..p };
        (Model::new(p).unwrap(), Model::new(heavy).unwrap())
    }

    fn case1(dt: f64) -> ScheduledPlant<f64, [Phase<f64>; 1]> {
        let (nominal, heavy) = models();
        let d = SineDisturbance {
            amplitude: 0.65,
            rates_radps: [0.2, 1.0 / 15.0],
            onset_s: 25_000.0 * dt,
            level: DisturbanceLevel::Torque,
        };
        ScheduledPlant::new(nominal, [Phase { start_s: 40.0, model: heavy }], Some(d), Some(1.0)).unwrap()
    }

    #[test]
    fn switches_take_effect_at_the_step_starting_at_their_time() {
        let dt = 0.001;
        let plant = case1(dt);
        let (nominal, heavy) = models();
        assert!(!plant.context(24_999.0 * dt).disturbance_on);
        assert!(plant.context(25_000.0 * dt).disturbance_on);
        assert_eq!(*plant.context(39_999.0 * dt).model, nominal);
        // 40 000·0.001 rounds below 40 in f64; the nanosecond tolerance still puts the jump here.
        assert_eq!(*plant.context(40_000.0 * dt).model, heavy);
        assert_eq!(*plant.context(1e9).model, heavy);
    }

    #[test]
    fn f32_switches_at_the_same_step_as_f64_with_switch_times_computed_as_step_times() {
        let (dt32, j_switch) = (0.001_f32, 25_000_u32);
        let p = VehicleParams::<f32>::paper();
        let m = Model::new(p).unwrap();
        let d = SineDisturbance {
            amplitude: 0.65_f32,
            rates_radps: [0.2, 1.0 / 15.0],
            onset_s: dt32 * j_switch as f32,
            level: DisturbanceLevel::Torque,
        };
        let plant =
            ScheduledPlant::new(m, [Phase { start_s: dt32 * 40_000.0, model: m }], Some(d), None).unwrap();
        let on = |j: u32| plant.context(dt32 * j as f32).disturbance_on;
        assert!((0..j_switch).step_by(7).all(|j| !on(j)) && !on(j_switch - 1));
        assert!(on(j_switch) && on(j_switch + 1));
    }

    #[test]
    fn the_disturbance_is_the_printed_sine_and_zero_before_its_onset() {
        let plant = case1(0.001);
        let on = plant.context(30.0);
        let d = plant.disturbance(&on, 30.0);
        assert_eq!(d, Vector2::new((0.2_f64 * 30.0).sin(), (30.0_f64 / 15.0).sin()) * 0.65);
        assert_eq!(plant.disturbance(&plant.context(10.0), 10.0), Vector2::zeros());
    }

    #[test]
    fn saturation_clamps_each_wheel_and_says_which() {
        let plant = case1(0.001);
        let (applied, flags) = plant.saturate(&Torque::new(1.5, -0.3));
        assert_eq!((applied, flags), (Torque::new(1.0, -0.3), [true, false]));
        let (applied, flags) = plant.saturate(&Torque::new(-2.0, 1.0));
        assert_eq!((applied, flags), (Torque::new(-1.0, 1.0), [true, false]));
    }

    #[test]
    fn a_torque_level_disturbance_enters_as_a_torque_subtracted_from_tau() {
        let plant = case1(0.001);
        let ctx = plant.context(30.0);
        let state = PlantState { q: Configuration::new(0.3, -0.2, 0.7, 1.1), nu: Vector2::new(0.05, 0.2) };
        let trig = Trig::new(&state.q);
        let tau = Torque::new(0.3, -0.1);
        let with = plant.rates(&ctx, 30.0, &state, &trig, &tau).unwrap();
        let d = plant.disturbance(&ctx, 30.0);
        let by_hand = rates_nu(ctx.model, &trig, &state, &tau, &d).unwrap();
        assert_eq!(with, by_hand);
        assert_eq!(with.disturbance_torque, d);
    }

    #[test]
    fn an_acceleration_level_disturbance_is_felt_as_that_acceleration_of_u() {
        let (nominal, _) = models();
        let d = SineDisturbance {
            amplitude: 0.4,
            rates_radps: [0.3, 0.1],
            onset_s: 0.0,
            level: DisturbanceLevel::Acceleration,
        };
        let plant = ScheduledPlant::new(nominal, [], Some(d), None).unwrap();
        let ctx = plant.context(2.0);
        let state = PlantState { q: Configuration::new(0.3, -0.2, 0.7, 1.1), nu: Vector2::new(0.05, 0.2) };
        let trig = Trig::new(&state.q);
        let tau = Torque::new(0.3, -0.1);
        let with = plant.rates(&ctx, 2.0, &state, &trig, &tau).unwrap();
        let without = rates_nu(ctx.model, &trig, &state, &tau, &Torque::zeros()).unwrap();
        // u = J(ψ)ν; at fixed q the difference of u̇ is J·(ν̇_with − ν̇_without) = −D.
        let j = u_from_nu_matrix(ctx.model, &trig);
        let du_dot = j * (with.nu_dot - without.nu_dot);
        let expected = -plant.disturbance(&ctx, 2.0);
        assert!((du_dot - expected).norm() < 1e-12, "{du_dot} vs {expected}");
    }

    #[test]
    fn bad_schedules_are_errors_naming_the_field() {
        let (nominal, heavy) = models();
        let out_of_order = [Phase { start_s: 40.0, model: heavy }, Phase { start_s: 30.0, model: nominal }];
        let e = ScheduledPlant::new(nominal, out_of_order, None, None).unwrap_err();
        assert_eq!(e, Error::InvalidParameter { name: "phases" });
        let nan = [Phase { start_s: f64::NAN, model: heavy }];
        assert_eq!(
            ScheduledPlant::new(nominal, nan, None, None).unwrap_err(),
            Error::InvalidParameter { name: "phases" }
        );
        let d = SineDisturbance {
            amplitude: f64::INFINITY,
            rates_radps: [0.2, 0.1],
            onset_s: 0.0,
            level: DisturbanceLevel::Torque,
        };
        let e = ScheduledPlant::new(nominal, [], Some(d), None).unwrap_err();
        assert_eq!(e, Error::InvalidParameter { name: "disturbance" });
        for bad in [0.0, -1.0, f64::NAN] {
            let e = ScheduledPlant::new(nominal, [], None, Some(bad)).unwrap_err();
            assert_eq!(e, Error::InvalidParameter { name: "tau_max_nm" });
        }
    }
}

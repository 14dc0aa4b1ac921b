//! The true plant: the reduced dynamics in tractor velocities ν = (v0, ω0), regular at every
//! hitch angle (ERRATA), with its own parameters, parameter jumps, disturbance and saturation.

use nalgebra::Vector2;
use ttwr_core::dynamics::torque_equivalent_of_acceleration;
use ttwr_core::kinematics::{Trig, nu_from_u, u_from_nu_matrix};
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::plant::{Plant as CorePlant, rates_nu};
use ttwr_core::{Configuration, Torque, Velocity};

use crate::error::SimError;
use crate::scenario::{DisturbanceLevel, DisturbanceSpec, Scenario};

/// The plant's state (q, ν), in f64.
pub type PlantState = ttwr_core::plant::PlantState<f64>;

/// Which plant parameters and effects hold during one RK4 step. A switch (parameter jump,
/// disturbance onset) takes effect from the first step that starts at or after its time, so the
/// right-hand side is smooth inside every step.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// The plant model in force.
    pub model: &'a Model<f64>,
    /// Whether the disturbance is on.
    pub disturbance_on: bool,
}

/// The plant's rates and the disturbance actually felt, in f64.
pub type PlantRates = ttwr_core::plant::PlantRates<f64>;

/// The true plant of a scenario.
#[derive(Debug, Clone)]
pub struct Plant {
    /// (start time, model) in time order; the first starts at −∞.
    phases: Vec<(f64, Model<f64>)>,
    disturbance: Option<DisturbanceSpec>,
    tau_max_nm: Option<f64>,
}

impl Plant {
    /// Builds the plant of `scenario` (assumed validated).
    ///
    /// # Errors
    /// [`SimError::Core`] if a parameter set is invalid.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let mut params: VehicleParams<f64> = scenario.plant;
        let mut phases = vec![(f64::NEG_INFINITY, Model::new(params)?)];
        let mut jumps = scenario.parameter_jumps.clone();
        jumps.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        for j in jumps {
            params = j.apply(&params);
            phases.push((j.t_s, Model::new(params)?));
        }
        Ok(Self { phases, disturbance: scenario.disturbance, tau_max_nm: scenario.tau_max_nm })
    }

    /// The parameters and effects in force for a step starting at `t_s`.
    pub fn context(&self, t_s: f64) -> StepContext<'_> {
        // Compare with a tolerance of a nanosecond so that a switch at t lands on the step whose
        // start time is t, whatever the round-off of k·dt.
        let eps = 1e-9;
        let model =
            self.phases.iter().rev().find(|(t0, _)| *t0 <= t_s + eps).map_or(&self.phases[0].1, |(_, m)| m);
        let disturbance_on = self.disturbance.is_some_and(|d| d.onset_s <= t_s + eps);
        StepContext { model, disturbance_on }
    }

    /// The per-wheel saturation: τ_applied = clamp(τ, −τmax, τmax), and which wheels saturated.
    #[inline(always)]
    pub fn saturate(&self, tau: &Torque<f64>) -> (Torque<f64>, [bool; 2]) {
        match self.tau_max_nm {
            None => (*tau, [false, false]),
            Some(max) => {
                let clamp = |v: f64| v.clamp(-max, max);
                (Torque::new(clamp(tau[0]), clamp(tau[1])), [tau[0].abs() > max, tau[1].abs() > max])
            }
        }
    }

    /// Raw D(t) (before the level is applied), zero when off.
    // Inlined: the plant evaluates it at every RK4 stage, and without a disturbance the call
    // returned a zero vector through memory.
    #[inline(always)]
    pub fn disturbance(&self, ctx: &StepContext<'_>, t_s: f64) -> Vector2<f64> {
        match (&self.disturbance, ctx.disturbance_on) {
            (Some(d), true) => {
                Vector2::new((d.rates_radps[0] * t_s).sin(), (d.rates_radps[1] * t_s).sin()) * d.amplitude
            }
            _ => Vector2::zeros(),
        }
    }

    /// What the controller measures as u: the physical speed of P1 and yaw rate of the tractor,
    /// u = J(ψ)·ν with the plant's true hitch offset.
    pub fn measured_u(&self, ctx: &StepContext<'_>, state: &PlantState) -> Velocity<f64> {
        CorePlant::measured_u(self, ctx, state, &Trig::new(&state.q))
    }

    /// Converts an initial u(0) into ν(0).
    ///
    /// # Errors
    /// [`ttwr_core::Error::Singular`] at |ψ(0)| = π/2 with u(0) ≠ 0 (u does not determine ν
    /// there).
    pub fn initial_state(
        &self,
        q: Configuration<f64>,
        u: Velocity<f64>,
    ) -> Result<PlantState, ttwr_core::Error> {
        let model = &self.phases[0].1;
        let nu = if u == Velocity::zeros() { Vector2::zeros() } else { nu_from_u(model, &q, &u)? };
        Ok(PlantState { q, nu })
    }

    /// The plant's right-hand side at time `t_s` for the applied (saturated) wheel torques.
    ///
    /// # Errors
    /// [`ttwr_core::Error`] on non-finite input, or for an acceleration-level disturbance at the
    /// u-coordinates' singularity |ψ| = π/2.
    pub fn rates(
        &self,
        ctx: &StepContext<'_>,
        t_s: f64,
        state: &PlantState,
        tau_applied: &Torque<f64>,
    ) -> Result<PlantRates, ttwr_core::Error> {
        CorePlant::rates(self, ctx, t_s, state, &Trig::new(&state.q), tau_applied)
    }
}

/// The scenario's plant as the core's closed loops see it.
impl CorePlant<f64> for Plant {
    type Context<'a> = StepContext<'a>;

    fn context(&self, t_s: f64) -> StepContext<'_> {
        Plant::context(self, t_s)
    }

    fn model<'c>(&self, ctx: &'c StepContext<'_>) -> &'c Model<f64> {
        ctx.model
    }

    #[inline(always)]
    fn saturate(&self, tau_cmd: &Torque<f64>) -> (Torque<f64>, [bool; 2]) {
        Plant::saturate(self, tau_cmd)
    }

    /// The rates with the scenario's disturbance: D(t) at torque level as it is, or at
    /// acceleration level as its torque equivalent.
    #[inline(always)]
    fn rates(
        &self,
        ctx: &StepContext<'_>,
        t_s: f64,
        state: &PlantState,
        trig: &Trig<f64>,
        tau_applied: &Torque<f64>,
    ) -> Result<PlantRates, ttwr_core::Error> {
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

//! The true plant of a scenario: the core's [`ScheduledPlant`] (the reduced dynamics in tractor
//! velocities ν = (v0, ω0), regular at every hitch angle, with parameter phases, a disturbance
//! and saturation) built from the scenario's plant parameters, jumps, disturbance and τ_max.

use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::plant::schedule::{self, Phase, ScheduledPlant, SineDisturbance};

use crate::error::SimError;
use crate::scenario::{DisturbanceLevel, Scenario};

/// The plant's state (q, ν), in f64.
pub type PlantState = ttwr_core::plant::PlantState<f64>;

/// The plant's rates and the disturbance actually felt, in f64.
pub type PlantRates = ttwr_core::plant::PlantRates<f64>;

/// Which plant parameters and effects hold during one RK4 step (the core's rule: a switch takes
/// effect from the first step that starts at or after its time).
pub type StepContext<'a> = schedule::StepContext<'a, f64>;

/// The true plant of a scenario: its phases in a `Vec` (a scenario may have any number of
/// parameter jumps).
pub type ScenarioPlant = ScheduledPlant<f64, Vec<Phase<f64>>>;

/// Builds the plant of `scenario` (assumed validated): its parameters, then each parameter jump
/// in time order (each multiplies the values in force before it), its disturbance and τ_max.
///
/// # Errors
/// [`SimError::Core`] if a parameter set or the schedule is invalid.
pub fn plant_of(scenario: &Scenario) -> Result<ScenarioPlant, SimError> {
    let mut params: VehicleParams<f64> = scenario.plant;
    let initial = Model::new(params)?;
    let mut jumps = scenario.parameter_jumps.clone();
    jumps.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let mut phases = Vec::with_capacity(jumps.len());
    for j in jumps {
        params = j.apply(&params);
        phases.push(Phase { start_s: j.t_s, model: Model::new(params)? });
    }
    let disturbance = scenario.disturbance.map(|d| SineDisturbance {
        amplitude: d.amplitude,
        rates_radps: d.rates_radps,
        onset_s: d.onset_s,
        level: match d.level {
            DisturbanceLevel::Torque => schedule::DisturbanceLevel::Torque,
            DisturbanceLevel::Acceleration => schedule::DisturbanceLevel::Acceleration,
        },
    });
    Ok(ScheduledPlant::new(initial, phases, disturbance, scenario.tau_max_nm)?)
}

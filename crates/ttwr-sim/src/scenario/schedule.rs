//! The plant's schedule in a scenario: the disturbance (its level, amplitude and onset) and the
//! jumps of the plant's parameters, as the TOML tables `[disturbance]` and `[[parameter_jumps]]`
//! write them.

use serde::{Deserialize, Serialize};
use ttwr_core::params::VehicleParams;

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
        // Case 1's disturbance (Sec. VII.B.1), as the core has it.
        let d = ttwr_core::case_studies::case1_disturbance::<f64>();
        Self {
            amplitude: d.amplitude,
            rates_radps: d.rates_radps,
            onset_s: d.onset_s,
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
        Self {
            t_s: ttwr_core::case_studies::CASE1_MASS_JUMP_S,
            m0_factor: 1.0,
            m1_factor: 1.0,
            i0_factor: 1.0,
            i1_factor: 1.0,
        }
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

//! The constants of the paper's case studies (Sec. VII) that belong to no model or law: the
//! initial conditions (69)–(70) and the effects of case 1 (Sec. VII.B.1: the disturbance, the
//! mass jump, the saturation). Every layer (the simulator's scenarios, the firmware's loops,
//! Python) takes them from here.

use crate::Configuration;
use crate::math::{Real, lit};
use crate::params::VehicleParams;
use crate::plant::schedule::{DisturbanceLevel, SineDisturbance};

/// Case 1's disturbance as printed: D(t) = 0.65·[sin(t/5), sin(t/15)] N·m at torque level, from
/// 25 s (Sec. VII.B.1).
pub fn case1_disturbance<T: Real>() -> SineDisturbance<T> {
    SineDisturbance {
        amplitude: lit(0.65),
        rates_radps: [lit(0.2), lit(1.0 / 15.0)],
        onset_s: lit(25.0),
        level: DisturbanceLevel::Torque,
    }
}

/// When case 1's masses jump \[s\] (Sec. VII.B.1: from 40 s).
pub const CASE1_MASS_JUMP_S: f64 = 40.0;

/// The factor on m0 and m1 at case 1's mass jump (inertias unchanged).
pub const CASE1_MASS_FACTOR: f64 = 1.5;

/// Case 1's actuator limit |τ| ≤ 1 N·m per wheel.
pub const CASE1_TAU_MAX_NM: f64 = 1.0;

/// `params` with case 1's mass jump applied: m0 and m1 × [`CASE1_MASS_FACTOR`], the rest as is.
pub fn case1_jumped_params<T: Real>(params: &VehicleParams<T>) -> VehicleParams<T> {
    let factor: T = lit(CASE1_MASS_FACTOR);
    VehicleParams { m0_kg: params.m0_kg * factor, m1_kg: params.m1_kg * factor, ..*params }
}

/// The initial condition (69) of cases 1 and 3 and of the ideal run:
/// q(0) = (0.35 m, −0.58 m, 0.4π, 0.4π), the robot at rest off the reference's start.
pub fn initial_configuration_69<T: Real>() -> Configuration<T> {
    let heading: T = lit(0.4 * core::f64::consts::PI);
    Configuration::new(lit(0.35), lit(-0.58), heading, heading)
}

/// The initial condition (70) of case 2: (69) with the trailer turned to θ1(0) = −π, where the
/// trailer heading error is |e_θ1| = π/2, the kinematic law's singularity (the printed laws
/// refuse to start there).
pub fn initial_configuration_70<T: Real>() -> Configuration<T> {
    let mut q = initial_configuration_69::<T>();
    q[2] = lit(-core::f64::consts::PI);
    q
}

//! The constants of the paper's case studies (Sec. VII) that belong to no model or law: the
//! initial conditions. Every layer (the simulator's scenarios, the firmware's loops, Python)
//! takes them from here.

use crate::Configuration;
use crate::math::{Real, lit};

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

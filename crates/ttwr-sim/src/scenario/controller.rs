//! The core controllers' configurations of a scenario's controller settings.

use ttwr_core::dynamic_control::ControllerConfig;
use ttwr_core::kinematic_law::DomainLimits;
use ttwr_core::robust::RobustConfig;

use crate::scenario::ControllerSpec;
use crate::scenario::choice::ControllerChoice;

/// The core controller configuration of a scenario's controller settings for a choice of law.
pub fn controller_config(spec: &ControllerSpec, choice: ControllerChoice) -> ControllerConfig<f64> {
    ControllerConfig {
        params: spec.params,
        kinematic_gains: spec.k_kinematic,
        limits: DomainLimits {
            max_abs_e_theta1_rad: spec.max_abs_e_theta1_rad,
            max_abs_psi_rad: spec.max_abs_psi_rad,
        },
        k_dynamic: spec.k_dynamic,
        kind: choice.kind(spec),
        min_ref_speed_mps: spec.min_ref_speed_mps,
    }
}

/// The `robust` controller's configuration of a scenario's controller settings at sample
/// period `period_s` (the plant step in continuous mode, the sample period in sampled mode).
pub fn robust_config(spec: &ControllerSpec, period_s: f64) -> RobustConfig<f64> {
    let c = controller_config(spec, ControllerChoice::Robust);
    RobustConfig {
        params: c.params,
        kinematic_gains: c.kinematic_gains,
        limits: c.limits,
        min_ref_speed_mps: c.min_ref_speed_mps,
        k_velocity_per_s: c.k_dynamic,
        period_s,
        settings: spec.robust,
    }
}

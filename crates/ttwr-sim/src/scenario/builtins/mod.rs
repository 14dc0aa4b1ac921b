//! The built-in scenarios: the paper's case studies (Sec. VII.B) as printed, and named variants.

pub(crate) mod ntrailer;
pub(crate) mod plan;
pub(crate) mod reverse;
pub(crate) mod spline;

pub use ntrailer::{
    NTRAILER_NAMES, REVERSE_PARK_BAY, goal_lemniscate, lemniscate_scenario, ntrailer_builtin, reverse_park_s,
};
pub use plan::{PLAN_NAMES, plan_builtin, resolve_plan};
pub use reverse::{
    FORWARD_REVERSE_DURATION_S, REVERSE_NAMES, REVERSE_PARK_DURATION_S, builtin_reverse,
    forward_reverse_path, require_reverse, reverse_park_bay, reverse_park_path,
};
pub use spline::{SPLINE_NAMES, STOP_AND_GO_M, STOP_AND_GO_STOPS, paper_path_samples, spline_builtin};

use ttwr_core::case_studies::{
    CASE1_MASS_FACTOR, CASE1_MASS_JUMP_S, CASE1_TAU_MAX_NM, initial_configuration_70,
};

use crate::error::SimError;
use crate::scenario::{DisturbanceLevel, DisturbanceSpec, Initial, ParameterJump, Scenario};

/// Every built-in scenario name, in report order.
pub const NAMES: [&str; 6] = [
    "paper-ideal",
    "paper-case1",
    "paper-case2",
    "paper-case3",
    "paper-case3-offaxle-only",
    "paper-case1-accel",
];

/// The case-1 effects of Sec. VII.B.1 on top of `s`: D from 25 s (torque level), masses × 1.5
/// from 40 s (inertias unchanged), ±1 N·m saturation.
fn with_case1_effects(mut s: Scenario) -> Scenario {
    s.disturbance = Some(DisturbanceSpec::default());
    s.parameter_jumps = vec![ParameterJump {
        t_s: CASE1_MASS_JUMP_S,
        m0_factor: CASE1_MASS_FACTOR,
        m1_factor: CASE1_MASS_FACTOR,
        ..ParameterJump::default()
    }];
    s.tau_max_nm = Some(CASE1_TAU_MAX_NM);
    s
}

/// A built-in scenario by name.
///
/// # Errors
/// [`SimError::UnknownScenario`].
pub fn builtin(name: &str) -> Result<Scenario, SimError> {
    let base = Scenario { name: name.to_owned(), ..Scenario::default() };
    let s = match name {
        "paper-ideal" => Scenario {
            description:
                "Initial condition (69), nominal plant = controller model, no disturbance, no saturation."
                    .into(),
            ..base
        },
        "paper-case1" => with_case1_effects(Scenario {
            description:
                "Sec. VII.B.1 as printed: D = 0.65[sin(t/5), sin(t/15)] N.m from 25 s at torque level, \
                          m0, m1 x 1.5 from 40 s, |tau| <= 1 N.m."
                    .into(),
            ..base
        }),
        "paper-case2" => with_case1_effects(Scenario {
            description:
                "Sec. VII.B.2 as printed: initial condition (70) (theta1 = -pi, theta0 = 0.4 pi) with the \
                          case-1 effects. (70) lies on the kinematic law's singularity (ERRATA)."
                    .into(),
            initial: Initial { q: initial_configuration_70().into(), u: [0.0, 0.0] },
            ..base
        }),
        "paper-case3" => {
            let mut s = with_case1_effects(Scenario {
                description:
                    "Sec. VII.B.3: off-axle hitch d0 = 4 cm in the plant only, with the case-1 effects."
                        .into(),
                ..base
            });
            s.plant.d0_m = 0.04;
            s
        }
        "paper-case3-offaxle-only" => {
            let mut s = Scenario {
                description: "Off-axle hitch d0 = 4 cm in the plant only, no other uncertainty.".into(),
                ..base
            };
            s.plant.d0_m = 0.04;
            s
        }
        "paper-case1-accel" => {
            let mut s = with_case1_effects(Scenario {
                description:
                    "Case 1 with D read at acceleration level (m/s^2, rad/s^2 on u-dot), ERRATA's reading."
                        .into(),
                ..base
            });
            if let Some(d) = s.disturbance.as_mut() {
                d.level = DisturbanceLevel::Acceleration;
            }
            s
        }
        _ => {
            if let Some(s) = crate::scenario::builtins::spline::spline_builtin(name) {
                return Ok(s);
            }
            return crate::scenario::builtins::reverse::require_reverse(name);
        }
    };
    Ok(s)
}

/// Every built-in single-trailer scenario, in the order `ttwr-sim scenarios` lists them: the
/// paper's ([`NAMES`]), then the splines, then reverse motion (the N-trailer ones are
/// [`NTRAILER_NAMES`]). The one registry every list of built-ins reads.
pub fn names() -> impl Iterator<Item = &'static str> + Clone {
    NAMES
        .iter()
        .chain(&crate::scenario::builtins::spline::SPLINE_NAMES)
        .chain(&crate::scenario::builtins::reverse::REVERSE_NAMES)
        .copied()
}

/// A built-in name or a path to a TOML file.
///
/// # Errors
/// [`SimError::UnknownScenario`] for a name that is neither; the TOML and validation errors.
pub fn resolve(name_or_path: &str) -> Result<Scenario, SimError> {
    if names().any(|n| n == name_or_path) {
        return builtin(name_or_path);
    }
    let path = std::path::Path::new(name_or_path);
    if path.extension().is_some_and(|e| e == "toml") || path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::file(path, e))?;
        return Scenario::from_toml(&text).map_err(|e| SimError::in_file(path, e));
    }
    Err(SimError::UnknownScenario(name_or_path.to_owned()))
}

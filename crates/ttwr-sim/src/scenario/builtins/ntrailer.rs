//! The built-in N-trailer scenarios (`ttwr_core::ntrailer`), kept apart from the paper's
//! case studies ([`crate::scenario::builtins::NTRAILER_NAMES`]): the last trailer of a chain of
//! N = 1…5 copies of the paper's trailer tracks a lemniscate forward.

use ttwr_core::flat::Lemniscate;
use ttwr_core::ntrailer::flat::ChainPath;

use crate::error::SimError;
use crate::scenario::chain::ChainScenario;

/// Every built-in N-trailer scenario, in report order.
pub const NTRAILER_NAMES: [&str; 5] = [
    "ntrailer-1-lemniscate",
    "ntrailer-2-lemniscate",
    "ntrailer-3-lemniscate",
    "ntrailer-4-lemniscate",
    "ntrailer-5-lemniscate",
];

/// The lemniscate of the goal: half-width 1 m, a lap per 60 s (0.07–0.15 m/s; curvature up to
/// 4.8 /m near the tops of the lobes, where the hitch angles reach about 0.7 rad).
pub fn goal_lemniscate() -> ChainPath<f64> {
    ChainPath::Lemniscate(Lemniscate {
        cx_m: 0.0,
        cy_m: 0.0,
        half_width_m: 1.0,
        rate_radps: 2.0 * core::f64::consts::PI / 60.0,
    })
}

/// An N-trailer lemniscate run of `duration_s`: from 5.8 cm and 0.3 rad off the reference,
/// |τ| ≤ 1 N·m, 1 ms RK4 steps, 33 ms sampling in sampled mode.
pub fn lemniscate_scenario(trailers: usize, duration_s: f64) -> ChainScenario {
    ChainScenario {
        name: format!("ntrailer-{trailers}-lemniscate"),
        description: format!(
            "{trailers} trailer(s) behind the paper's tractor; the last trailer tracks a 1 m lemniscate forward \
             (60 s a lap) from 5.8 cm / 0.3 rad off, |tau| <= 1 N.m."
        ),
        trailers,
        trajectory: goal_lemniscate(),
        duration_s,
        dt_s: 0.001,
        sample_period_s: 0.033,
        tau_max_nm: Some(1.0),
        initial_offset: [0.05, -0.03, 0.3, -0.2],
        plant_mass_factor: 1.0,
        viz_period_s: 0.02,
    }
}

/// A built-in N-trailer scenario by name.
///
/// # Errors
/// [`SimError::UnknownScenario`].
pub fn ntrailer_builtin(name: &str) -> Result<ChainScenario, SimError> {
    match NTRAILER_NAMES.iter().position(|n| *n == name) {
        Some(i) => Ok(lemniscate_scenario(i + 1, 120.0)),
        None => Err(SimError::UnknownScenario(name.to_owned())),
    }
}

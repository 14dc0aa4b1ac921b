//! The built-in N-trailer scenarios (`ttwr_core::ntrailer`), kept apart from the paper's
//! case studies ([`crate::scenario::builtins::NTRAILER_NAMES`]): the last trailer of a chain of
//! N = 1…5 copies of the paper's trailer tracks a lemniscate forward, or two and three trailers
//! back around a circle and into a bay (the LQ law, docs/ntrailer.md, "Reversing").

use ttwr_core::flat::{Circle, Lemniscate};
use ttwr_core::ntrailer::flat::ChainPath;
use ttwr_core::ntrailer::timed_path::RestToRest;
use ttwr_core::reference::Direction;
use ttwr_core::s_curve::SCurve;

use crate::error::SimError;
use crate::scenario::{ChainLawKind, ChainScenario, ChainTrack};

/// Every built-in N-trailer scenario, in report order.
pub const NTRAILER_NAMES: [&str; 8] = [
    "ntrailer-1-lemniscate",
    "ntrailer-2-lemniscate",
    "ntrailer-3-lemniscate",
    "ntrailer-4-lemniscate",
    "ntrailer-5-lemniscate",
    "ntrailer-2-reverse-circle",
    "ntrailer-3-reverse-circle",
    "ntrailer-2-reverse-park",
];

/// The bay of `ntrailer-2-reverse-park`: the last trailer's pose (x, y, θ_N) [m, m, rad] where
/// the reference stops, P_N at (−1.75, −0.6) facing +x.
pub const REVERSE_PARK_BAY: [f64; 3] = [-1.75, -0.6, 0.0];

/// `ntrailer-2-reverse-park`'s S in the longitudinal distance: from the origin backing along
/// −x, 0.25 m straight, 0.6 m to −y over 1.2 m, then 0.3 m straight into the bay.
pub fn reverse_park_s() -> SCurve<f64> {
    SCurve {
        x0_m: 0.0,
        y0_m: 0.0,
        heading_rad: core::f64::consts::PI,
        speed_mps: 1.0,
        lead_in_s: 0.25,
        length_m: 1.2,
        offset_m: 0.6,
    }
}

/// A chain backing around a circle of R = 1.5 m at 0.1 m/s for 60 s, from 5.8 cm and 0.1 rad
/// off, |τ| ≤ 1 N·m, scored over the last 10 s.
fn reverse_circle(trailers: usize) -> ChainScenario {
    ChainScenario {
        name: format!("ntrailer-{trailers}-reverse-circle"),
        description: format!(
            "{trailers} trailers behind the paper's tractor, the last one backing around a circle of R = 1.5 m \
             at 0.1 m/s from 5.8 cm / 0.1 rad off (LQ law), |tau| <= 1 N.m."
        ),
        trailers,
        track: ChainTrack::Path {
            path: ChainPath::Circle(Circle {
                cx_m: 0.0,
                cy_m: 0.0,
                radius_m: 1.5,
                rate_radps: 0.1 / 1.5,
                phase_rad: 0.0,
            }),
            direction: Direction::Reverse,
        },
        controller: ChainLawKind::ChainLq,
        duration_s: 60.0,
        dt_s: 0.001,
        sample_period_s: 0.033,
        tau_max_nm: Some(1.0),
        initial_offset: [0.05, -0.03, 0.1, 0.05],
        plant_mass_factor: 1.0,
        viz_period_s: 0.02,
        tail_s: 10.0,
    }
}

/// Two trailers backing into a bay 0.6 m to the side: 1.75 m at 5 cm/s from rest to rest
/// (4 s ramps), stopping at [`REVERSE_PARK_BAY`] at 39 s; 45 s in all.
fn reverse_park() -> ChainScenario {
    ChainScenario {
        name: "ntrailer-2-reverse-park".to_owned(),
        description: "2 trailers behind the paper's tractor backing 1.75 m into a bay 0.6 m to the side at \
                      5 cm/s, from rest to rest, stopping at (-1.75, -0.6) facing +x (LQ law), |tau| <= 1 N.m."
            .to_owned(),
        trailers: 2,
        track: ChainTrack::RestToRest {
            path: reverse_park_s(),
            time_law: RestToRest { start_s: 0.0, length: 1.75, rate_per_s: 0.05, ramp_s: 4.0 },
            direction: Direction::Reverse,
        },
        controller: ChainLawKind::ChainLq,
        duration_s: 45.0,
        dt_s: 0.001,
        sample_period_s: 0.033,
        tau_max_nm: Some(1.0),
        initial_offset: [0.03, 0.02, 0.05, 0.05],
        plant_mass_factor: 1.0,
        viz_period_s: 0.02,
        tail_s: 10.0,
    }
}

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
        track: ChainTrack::Path { path: goal_lemniscate(), direction: Direction::Forward },
        controller: ChainLawKind::ChainCascade,
        duration_s,
        dt_s: 0.001,
        sample_period_s: 0.033,
        tau_max_nm: Some(1.0),
        initial_offset: [0.05, -0.03, 0.3, -0.2],
        plant_mass_factor: 1.0,
        viz_period_s: 0.02,
        tail_s: 0.5 * duration_s,
    }
}

/// A built-in N-trailer scenario by name.
///
/// # Errors
/// [`SimError::UnknownScenario`].
pub fn ntrailer_builtin(name: &str) -> Result<ChainScenario, SimError> {
    match name {
        "ntrailer-2-reverse-circle" => Ok(reverse_circle(2)),
        "ntrailer-3-reverse-circle" => Ok(reverse_circle(3)),
        "ntrailer-2-reverse-park" => Ok(reverse_park()),
        _ => match NTRAILER_NAMES[..5].iter().position(|n| *n == name) {
            Some(i) => Ok(lemniscate_scenario(i + 1, 120.0)),
            None => Err(SimError::UnknownScenario(name.to_owned())),
        },
    }
}

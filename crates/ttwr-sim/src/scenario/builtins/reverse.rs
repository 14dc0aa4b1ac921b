//! The reverse-motion built-in scenarios (docs/reverse.md, §4): backing around a circle and an
//! S-shaped backing manoeuvre into a bay. They are not the paper's case studies, so they are not
//! in [`crate::scenario::builtins::NAMES`] (which `ttwr-sim paper` and the golden tests iterate over).

use ttwr_core::flat::{Circle, Trajectory};
use ttwr_core::forward_reverse::ForwardReverse;
use ttwr_core::jackknife::JackknifeGuard;
use ttwr_core::reference::Direction;
use ttwr_core::s_curve::SCurve;

use crate::error::SimError;
use crate::scenario::{Initial, Scenario};

/// The reverse-motion scenario names, in report order.
pub const REVERSE_NAMES: [&str; 3] = ["reverse-circle", "reverse-park", "forward-reverse"];

/// The actuator limit of both scenarios [N·m] (the paper's case-1 saturation).
const TAU_MAX_NM: f64 = 1.0;

/// `reverse-park`'s S-curve: P1 backs from the origin along −x at 5 cm/s, after a 5 s lead-in
/// shifts 0.6 m to −y over 1.2 m, then backs straight into the bay.
pub fn reverse_park_path() -> SCurve<f64> {
    SCurve {
        x0_m: 0.0,
        y0_m: 0.0,
        heading_rad: core::f64::consts::PI,
        speed_mps: 0.05,
        lead_in_s: 5.0,
        length_m: 1.2,
        offset_m: 0.6,
    }
}

/// `reverse-park`'s duration: the S ends at 29 s, the last 6 s back straight into the bay \[s\].
pub const REVERSE_PARK_DURATION_S: f64 = 35.0;

/// The bay of `reverse-park`: the trailer pose (x, y, θ1) [m, m, rad] that the reference
/// reaches at the end of the run, P1 at (−1.75, −0.6) with the trailer facing +x.
pub fn reverse_park_bay() -> [f64; 3] {
    let p = reverse_park_path();
    let along = p.speed_mps * REVERSE_PARK_DURATION_S;
    [p.x0_m - along, p.y0_m - p.offset_m, 0.0]
}

/// `forward-reverse`'s manoeuvre: 10 s forward along +x at 8 cm/s, 5 s braking to rest at
/// x = 1.0 m, 2 s at rest, 5 s accelerating backwards, then backing along an S 0.4 m to +y over
/// 1 m; the reference holds the stop's pose below 5 mm/s.
pub fn forward_reverse_path() -> ForwardReverse<f64> {
    ForwardReverse {
        x0_m: 0.0,
        y0_m: 0.0,
        heading_rad: 0.0,
        speed_mps: 0.08,
        cruise_s: 10.0,
        brake_s: 5.0,
        dwell_s: 2.0,
        accel_s: 5.0,
        s_length_m: 1.0,
        s_offset_m: 0.4,
        hold_speed_mps: 0.005,
    }
}

/// `forward-reverse`'s duration \[s\]: the S ends at 34.5 s, then 10.5 s of straight backing.
pub const FORWARD_REVERSE_DURATION_S: f64 = 45.0;

/// A reverse-motion built-in by name; `None` for a name that is not one.
pub fn builtin_reverse(name: &str) -> Option<Scenario> {
    let mut base = Scenario {
        name: name.to_owned(),
        direction: Direction::Reverse,
        tau_max_nm: Some(TAU_MAX_NM),
        ..Scenario::default()
    };
    // Jackknife protection on: |ψ| is kept below 0.9 rad (inactive below 0.6 rad).
    base.controller.jackknife = Some(JackknifeGuard::default());
    let s = match name {
        "reverse-circle" => Scenario {
            description: "Backing around a circle of R = 1 m at 0.1 m/s (u1r < 0), from 5 cm outside \
                          it, |tau| <= 1 N.m."
                .into(),
            duration_s: 60.0,
            trajectory: Trajectory::Circle(Circle {
                cx_m: 0.0,
                cy_m: 0.0,
                radius_m: 1.0,
                rate_radps: 0.1,
                phase_rad: 0.0,
            })
            .into(),
            initial: Initial {
                q: [1.05, 0.0, -core::f64::consts::FRAC_PI_2, -core::f64::consts::FRAC_PI_2],
                u: [0.0, 0.0],
            },
            windows: vec![[0.0, 60.0], [50.0, 60.0]],
            ..base
        },
        "reverse-park" => Scenario {
            description: "S-shaped backing manoeuvre into a bay: 0.6 m to the side over 1.2 m at 5 cm/s, \
                          ending in the bay at (-1.75, -0.6) facing +x, |tau| <= 1 N.m."
                .into(),
            duration_s: REVERSE_PARK_DURATION_S,
            trajectory: Trajectory::SCurve(reverse_park_path()).into(),
            initial: Initial { q: [0.03, 0.02, 0.05, 0.05], u: [0.0, 0.0] },
            windows: vec![[0.0, REVERSE_PARK_DURATION_S], [30.0, REVERSE_PARK_DURATION_S]],
            ..base
        },
        "forward-reverse" => Scenario {
            description: "Forward 1 m along +x, stop (u1r = 0: the reference holds the stop's pose below \
                          5 mm/s), then back out along an S 0.4 m to the side, |tau| <= 1 N.m."
                .into(),
            direction: Direction::Forward,
            duration_s: FORWARD_REVERSE_DURATION_S,
            trajectory: Trajectory::ForwardReverse(forward_reverse_path()).into(),
            initial: Initial { q: [-0.02, 0.02, 0.0, 0.0], u: [0.0, 0.0] },
            windows: vec![[0.0, FORWARD_REVERSE_DURATION_S], [35.0, FORWARD_REVERSE_DURATION_S]],
            ..base
        },
        _ => return None,
    };
    Some(s)
}

/// As [`builtin_reverse`], an unknown name being an error.
///
/// # Errors
/// [`SimError::UnknownScenario`].
pub fn require_reverse(name: &str) -> Result<Scenario, SimError> {
    builtin_reverse(name).ok_or_else(|| SimError::UnknownScenario(name.to_owned()))
}

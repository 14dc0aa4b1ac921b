//! Built-in scenarios tracking splines through waypoints (`kind = "spline"`), kept apart from
//! the paper's case studies ([`crate::scenario::builtins::NAMES`]) so that `ttwr-sim paper` and the golden
//! summaries stay the paper's.

use ttwr_core::flat::{FlatOutput, PaperPath};
use ttwr_core::jackknife::JackknifeGuard;
use ttwr_core::reference::{Reference, ReferenceConfig};

use crate::scenario::trajectory::SplineSpec;
use crate::scenario::{Initial, Scenario, TrajectorySpec};

/// The longest duration within `spline` that is a whole number of `base`'s plant steps, and the
/// reference at t = 0 (for the scenario's initial state), with `base`'s controller settings.
fn span_and_start(spline: &SplineSpec, base: &Scenario) -> Option<(f64, Reference<f64>)> {
    let built = spline.build(&base.controller).ok()?;
    let duration_s = (built.end_s() / base.dt_s).floor() * base.dt_s;
    let mut cfg = ReferenceConfig::new(base.controller.params.d1_m);
    cfg.min_speed_mps = base.controller.min_ref_speed_mps;
    Some((duration_s, Reference::at(&built, 0.0, &cfg).ok()?))
}

/// The spline scenarios' names, in report order.
pub const SPLINE_NAMES: [&str; 3] = ["spline-paper", "spline-s-curve", "spline-stop-and-go"];

/// The paper path's own samples every `every_s` over `duration_s`: position, heading and speed
/// at each, and the sample times as knot times.
pub fn paper_path_samples(every_s: f64, duration_s: f64) -> SplineSpec {
    let path = PaperPath::<f64>::default();
    let count = (duration_s / every_s).round() as usize;
    let times: Vec<f64> = (0..=count).map(|k| k as f64 * every_s).collect();
    let waypoints = times
        .iter()
        .map(|&t| {
            let s = path.sample(t);
            vec![s.x[0], s.y[0], s.y[1].atan2(s.x[1]), s.x[1].hypot(s.y[1])]
        })
        .collect();
    SplineSpec {
        waypoints,
        times_s: Some(times),
        max_speed_mps: 0.06,
        max_accel_mps2: 0.05,
        ..SplineSpec::default()
    }
}

/// The waypoints of `spline-s-curve`: an S through positions only [m], times from the profile.
const S_CURVE_M: [[f64; 2]; 9] = [
    [0.0, 0.0],
    [0.4, 0.0],
    [0.8, 0.1],
    [1.1, 0.35],
    [1.3, 0.7],
    [1.5, 1.05],
    [1.8, 1.3],
    [2.2, 1.4],
    [2.6, 1.4],
];

/// The waypoints of `spline-stop-and-go` [m, m, rad]: forward along +x with a stop on the way
/// (waypoint 3, it goes on forward), to a cusp (waypoint 6, facing +x), then backing along −x and
/// 0.3 m to the left. Each stop has three collinear waypoints on either side (the knot jets reach
/// two knots out), so that the path is straight around it: the hitch angle held at rest is then the path's (0), not d·κ of a curve
/// crawling at the hold speed (docs/spline.md §8).
pub const STOP_AND_GO_M: [&[f64]; 15] = [
    &[0.0, 0.0, 0.0],
    &[0.3, 0.0],
    &[0.6, 0.0],
    &[0.9, 0.0],
    &[1.2, 0.0],
    &[1.5, 0.0],
    &[1.8, 0.0],
    &[1.5, 0.0],
    &[1.2, 0.0],
    &[0.9, 0.0],
    &[0.6, 0.1],
    &[0.3, 0.25],
    &[0.0, 0.3],
    &[-0.3, 0.3],
    &[-0.6, 0.3],
];

/// The stops of `spline-stop-and-go`: waypoint 3 (on the way), waypoint 6 (the cusp).
pub const STOP_AND_GO_STOPS: [usize; 2] = [3, 6];

/// A spline built-in scenario by name, `None` for another name.
pub fn spline_builtin(name: &str) -> Option<Scenario> {
    let base = Scenario { name: name.to_owned(), ..Scenario::default() };
    match name {
        "spline-paper" => Some(Scenario {
            description: "paper-ideal tracking a spline through the paper path's own samples every 2 s \
                          (position, heading, speed, time) instead of the analytic path."
                .into(),
            trajectory: TrajectorySpec::Spline(paper_path_samples(2.0, 50.0)),
            ..base
        }),
        "spline-s-curve" => {
            let spline = SplineSpec {
                waypoints: S_CURVE_M.iter().map(|p| p.to_vec()).collect(),
                max_speed_mps: 0.05,
                max_accel_mps2: 0.02,
                ..SplineSpec::default()
            };
            let (duration_s, start) = span_and_start(&spline, &base)?;
            Some(Scenario {
                description: "An S-curve through nine (x, y) waypoints, times from the speed profile \
                              (0.05 m/s, 0.02 m/s^2), starting on the reference at its speed."
                    .into(),
                duration_s,
                initial: Initial { q: start.q().into(), u: start.u().into() },
                trajectory: TrajectorySpec::Spline(spline),
                windows: vec![[0.0, duration_s], [duration_s / 2.0, duration_s]],
                ..base
            })
        }
        "spline-stop-and-go" => {
            let spline = SplineSpec {
                waypoints: STOP_AND_GO_M.iter().map(|p| p.to_vec()).collect(),
                stops: STOP_AND_GO_STOPS.to_vec(),
                max_speed_mps: 0.05,
                max_accel_mps2: 0.02,
                ..SplineSpec::default()
            };
            let (duration_s, start) = span_and_start(&spline, &base)?;
            let mut controller = base.controller.clone();
            // Backing after the cusp: the jackknife guard on, as in the reverse scenarios.
            controller.jackknife = Some(JackknifeGuard::default());
            Some(Scenario {
                description: "A spline through fifteen waypoints with a stop on the way (waypoint 3, then \
                              forward again) and a cusp (waypoint 6, then backing along -x), each held \
                              at rest below 5 mm/s, |tau| <= 1 N.m."
                    .into(),
                duration_s,
                tau_max_nm: Some(1.0),
                // On the reference's pose but at rest (it starts at cruise speed): the errors the
                // run tracks out are the start's and the stop hand-overs'.
                initial: Initial { q: start.q().into(), u: [0.0, 0.0] },
                trajectory: TrajectorySpec::Spline(spline),
                windows: vec![[0.0, duration_s]],
                controller,
                ..base
            })
        }
        _ => None,
    }
}

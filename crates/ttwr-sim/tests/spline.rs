//! Splines in scenarios: the goal (a spline through the paper path's own samples every 2 s is
//! tracked like the analytic path), the TOML spelling, and refusals naming the field.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_sim::record::{SampleRecord, Sink};
use ttwr_sim::scenario::TrajectorySpec;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Scenario, SimError, Simulation};

/// The trailer position (x, y) and the lateral error of every plant sample.
#[derive(Default)]
struct Track(Vec<(f64, f64, f64)>);

impl Sink for Track {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.push((r.q[0], r.q[1], r.e[1]));
        Ok(())
    }
}

fn track(scenario: &Scenario) -> Track {
    track_in(scenario, Mode::Continuous)
}

fn track_in(scenario: &Scenario, mode: Mode) -> Track {
    let sim = Simulation::new(scenario, ControllerChoice::Fldc, mode).unwrap();
    let mut t = Track::default();
    let summary = sim.run(&mut t).unwrap();
    assert!(summary.survived, "{}: {:?}", scenario.name, summary.failure);
    t
}

#[test]
fn tracking_the_spline_through_the_paper_samples_matches_the_analytic_path_within_1_mm() {
    for mode in [Mode::Continuous, Mode::Sampled] {
        let analytic = track_in(&builtin("paper-ideal").unwrap(), mode);
        let spline = track_in(&builtin("spline-paper").unwrap(), mode);
        assert_eq!(analytic.0.len(), spline.0.len());
        let n = analytic.0.len() as f64;
        let (mut sq_pos, mut sq_lat) = (0.0, 0.0);
        for (a, s) in analytic.0.iter().zip(&spline.0) {
            sq_pos += (a.0 - s.0).powi(2) + (a.1 - s.1).powi(2);
            sq_lat += (a.2 - s.2).powi(2);
        }
        let (rms_pos, rms_lat) = ((sq_pos / n).sqrt(), (sq_lat / n).sqrt());
        println!(
            "FLDC {mode}, paper-ideal, 0-50 s: RMS trailer-position difference spline vs analytic = \
             {rms_pos:.3e} m, RMS lateral-error difference = {rms_lat:.3e} m"
        );
        assert!(rms_pos <= 1e-3, "{mode}: {rms_pos}");
        assert!(rms_lat <= 1e-3, "{mode}: {rms_lat}");
    }
}

#[test]
fn the_s_curve_from_positions_only_is_tracked() {
    let s = builtin("spline-s-curve").unwrap();
    let t = track(&s);
    let half = &t.0[t.0.len() / 2..];
    let rms = (half.iter().map(|r| r.2 * r.2).sum::<f64>() / half.len() as f64).sqrt();
    println!(
        "spline-s-curve, FLDC: {:.1} s, RMS lateral error over the second half = {rms:.3e} m",
        s.duration_s
    );
    // Started on the reference on the exact plant: only the integration's error remains.
    let worst = t.0.iter().map(|r| r.2.abs()).fold(0.0, f64::max);
    println!("  largest |lateral error| over the run = {worst:.3e} m");
    assert!(rms < 1e-4 && worst < 1e-4, "{rms} {worst}");
}

const SPLINE_TOML: &str = r#"
duration_s = 19.0
initial = { q = [0.0, 0.0, 0.0, 0.0] }
[trajectory]
kind = "spline"
waypoints = [[0.0, 0.0, 0.0], [0.5, 0.0], [1.0, 0.2], [1.4, 0.5]]
max_speed_mps = 0.08
max_accel_mps2 = 0.05
"#;

#[test]
fn a_spline_table_parses_round_trips_and_runs() {
    let s = Scenario::from_toml(SPLINE_TOML).unwrap();
    let TrajectorySpec::Spline(spec) = &s.trajectory else { panic!("{:?}", s.trajectory) };
    assert_eq!(spec.waypoints.len(), 4);
    let back = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
    assert_eq!(back, s);
    let json: Scenario = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(json, s);
    track(&s);
    // The built-ins round-trip too.
    for name in ttwr_sim::scenario::builtins::SPLINE_NAMES {
        let b = builtin(name).unwrap();
        assert_eq!(Scenario::from_toml(&b.to_toml().unwrap()).unwrap(), b, "{name}");
        assert!(!ttwr_sim::scenario::builtins::NAMES.contains(&name));
        assert_eq!(ttwr_sim::scenario::builtins::resolve(name).unwrap(), b);
    }
}

fn refusal(toml: &str) -> String {
    Scenario::from_toml(toml).unwrap_err().to_string()
}

#[test]
fn bad_spline_tables_are_refused_naming_the_field() {
    let cases = [
        (SPLINE_TOML.replace("max_accel_mps2", "max_jerk_mps3"), "max_jerk_mps3"),
        (SPLINE_TOML.replace("[0.5, 0.0]", "[0.5]"), "trajectory.waypoints[1]"),
        (SPLINE_TOML.replace("[0.5, 0.0]", "[0.0, 0.0]"), "segment 0: waypoints 0 and 1 coincide"),
        (SPLINE_TOML.replace("max_speed_mps = 0.08", "max_speed_mps = -1.0"), "trajectory.max_speed_mps"),
        (format!("{SPLINE_TOML}stops = [7]\n"), "trajectory.stops"),
        (format!("{SPLINE_TOML}times_s = [0.0, 1.0]\n"), "trajectory.times_s"),
        (format!("{SPLINE_TOML}max_curvature_1pm = 0.5\n"), "exceeds the 0.5000 1/m"),
        (SPLINE_TOML.replace("duration_s = 19.0", "duration_s = 200.0"), "duration_s"),
        (SPLINE_TOML.replace("[1.4, 0.5]", "[1.4, nan]"), "waypoint 3: `y_m` must be finite"),
    ];
    for (toml, expected) in cases {
        let e = refusal(&toml);
        assert!(e.contains(expected), "expected {expected:?} in: {e}");
        assert_eq!(e.lines().count(), 1, "one line: {e}");
    }
    // The curvature refusal names the segment.
    let e = refusal(&format!("{SPLINE_TOML}max_curvature_1pm = 0.5\n"));
    assert!(e.contains("invalid scenario field `trajectory.waypoints`: segment "), "{e}");
}

#[test]
fn the_cli_lists_and_shows_the_spline_scenarios() {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_ttwr-sim")).args(args).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let listing = run(&["scenarios"]);
    for name in ttwr_sim::scenario::builtins::SPLINE_NAMES {
        assert!(listing.contains(name), "{name} missing from `scenarios`");
        let shown = run(&["show", name]);
        assert!(shown.contains("kind = \"spline\""), "{shown}");
        assert_eq!(Scenario::from_toml(&shown).unwrap(), builtin(name).unwrap());
    }
}

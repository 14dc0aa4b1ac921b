//! A spline with declared stops driven by the stop-and-go controller (docs/spline.md, §8):
//! `spline-stop-and-go` runs through a stop on the way and a cusp, continuous and sampled at
//! 33 ms, resting inside each stop window and tracking the last segment within 5 mm RMS; TOML
//! spelling of `hold_speed_mps` round-trips and bad values are refused naming the field.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::reference::Direction;
use ttwr_sim::record::{SampleRecord, Sink};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::scenario::{Scenario, TrajectorySpec};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// Keeps (t, u1, lateral error) of every plant sample.
#[derive(Default)]
struct Samples(Vec<(f64, f64, f64)>);

impl Sink for Samples {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.push((r.t_s, r.u[0], r.e[1]));
        Ok(())
    }
}

fn scenario() -> Scenario {
    builtin("spline-stop-and-go").unwrap()
}

fn spec(s: &Scenario) -> &ttwr_sim::scenario::SplineSpec {
    match &s.trajectory {
        TrajectorySpec::Spline(spec) => spec,
        TrajectorySpec::Builtin(_) => panic!("not a spline"),
    }
}

fn stops(s: &Scenario) -> Vec<ttwr_core::stop_and_go::Stop<f64>> {
    let spline = spec(s).build(&s.controller).unwrap();
    spec(s).stops_of(&spline, &s.controller, Direction::Forward).unwrap()
}

#[test]
fn the_stops_are_one_on_the_way_and_one_cusp() {
    let s = scenario();
    let stops = stops(&s);
    assert_eq!(stops.len(), 2);
    assert_eq!(stops[0].after, Direction::Forward);
    assert_eq!(stops[1].after, Direction::Reverse);
    for st in &stops {
        eprintln!(
            "stop window {:.3}..{:.3} s at ({:.3}, {:.3})",
            st.window.start_s, st.window.end_s, st.window.x_m, st.window.y_m
        );
    }
}

#[test]
fn runs_through_both_stops_at_rest_and_tracks_the_last_segment() {
    let s = scenario();
    let stops = stops(&s);
    for (choice, mode) in [
        (ControllerChoice::Fldc, Mode::Continuous),
        (ControllerChoice::Fldc, Mode::Sampled),
        (ControllerChoice::RafldcSat, Mode::Continuous),
    ] {
        let mut samples = Samples::default();
        let summary = Simulation::new(&s, choice, mode).unwrap().run(&mut samples).unwrap();
        assert!(summary.survived, "{choice:?} {mode:?}: {:?}", summary.failure);
        assert!((summary.t_end - s.duration_s).abs() < 1e-9);
        for (k, st) in stops.iter().enumerate() {
            let w = &st.window;
            let mid = 0.5 * (w.start_s + w.end_s);
            // At rest in the middle of the window (the brake settles within the first half).
            let at_rest = samples.0.iter().filter(|(t, ..)| (*t - mid).abs() <= 0.1).map(|(_, u, _)| u.abs());
            let u_max = at_rest.fold(0.0, f64::max);
            eprintln!("{choice:?} {mode:?}: stop {k}: max |u1| around mid-window = {:.2e} m/s", u_max);
            assert!(u_max <= 1e-3, "stop {k}: |u1| = {u_max}");
        }
        let last_start = stops.last().unwrap().window.end_s;
        let last: Vec<f64> = samples.0.iter().filter(|(t, ..)| *t >= last_start).map(|(.., e)| *e).collect();
        let rms = (last.iter().map(|e| e * e).sum::<f64>() / last.len() as f64).sqrt();
        eprintln!("{choice:?} {mode:?}: RMS lateral error of the last segment = {:.3} um", rms * 1e6);
        assert!(rms <= 5e-3, "RMS lateral error {rms}");
    }
}

#[test]
fn the_stepper_refuses_a_spline_with_stops_naming_the_field_and_robust_runs_it() {
    let s = scenario();
    // `robust` drives it (tests/robust_stops.rs).
    Simulation::new(&s, ControllerChoice::Robust, Mode::Sampled).unwrap();
    let e = ttwr_sim::sim::Stepper::new(&s, ControllerChoice::Fldc).unwrap_err();
    assert!(e.to_string().contains("trajectory.stops"), "{e}");
}

#[test]
fn hold_speed_round_trips_in_toml_and_bad_values_are_refused() {
    let mut s = scenario();
    if let TrajectorySpec::Spline(spec) = &mut s.trajectory {
        spec.hold_speed_mps = Some(0.004);
    }
    let text = s.to_toml().unwrap();
    assert!(text.contains("hold_speed_mps = 0.004"), "{text}");
    let back = Scenario::from_toml(&text).unwrap();
    assert_eq!(back, s);
    Simulation::new(&back, ControllerChoice::Fldc, Mode::Sampled).unwrap();
    // Absent: not written, the default 5 mm/s.
    let plain = scenario().to_toml().unwrap();
    assert!(!plain.contains("hold_speed_mps"), "{plain}");
    for bad in [0.0, -0.01, 0.0005, 0.06, f64::NAN] {
        let mut b = s.clone();
        if let TrajectorySpec::Spline(spec) = &mut b.trajectory {
            spec.hold_speed_mps = Some(bad);
        }
        let e = Scenario::from_toml(&b.to_toml().unwrap()).unwrap_err().to_string();
        assert!(e.contains("trajectory.hold_speed_mps"), "{bad}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    let wrong = text.replace("hold_speed_mps = 0.004", "hold_speed_mps = \"slow\"");
    // A wrong type is refused by the parser at the `[trajectory]` table's line (its tagged form does not
    // carry the field's name through serde).
    let e = Scenario::from_toml(&wrong).unwrap_err().to_string();
    assert!(e.contains("expected f64") && e.contains("line 14"), "{e}");
}

//! The reverse-motion goals (docs/reverse.md, §5): `reverse-circle` tracks with an RMS lateral
//! error ≤ 5 mm over its last 10 s and |ψ| never beyond the jackknife limit; `reverse-park` ends
//! within 1 cm and 1° of its bay; both with |τ| ≤ 1 N·m, continuous and sampled at 33 ms.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::flat::Trajectory;
use ttwr_core::math::wrap_angle;
use ttwr_core::reference::Direction;
use ttwr_sim::record::{SampleRecord, Sink};
use ttwr_sim::scenario::TrajectorySpec;
use ttwr_sim::scenario::builtins::{NAMES, builtin, resolve};
use ttwr_sim::scenario::builtins::{REVERSE_NAMES, reverse_park_bay};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// Keeps (t, q, e) of every plant sample.
#[derive(Default)]
struct Samples(Vec<(f64, [f64; 4], [f64; 4])>);

impl Sink for Samples {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.push((r.t_s, r.q.into(), r.e.into()));
        Ok(())
    }
}

fn run(name: &str, choice: ControllerChoice, mode: Mode) -> Samples {
    let scenario = builtin(name).unwrap();
    let mut samples = Samples::default();
    let summary = Simulation::new(&scenario, choice, mode).unwrap().run(&mut samples).unwrap();
    assert!(summary.survived, "{name} {choice:?} {mode:?}: {:?}", summary.failure);
    samples
}

fn max_abs_psi(s: &Samples) -> f64 {
    s.0.iter().map(|(_, q, _)| wrap_angle(q[3] - q[2]).abs()).fold(0.0, f64::max)
}

const MODES: [Mode; 2] = [Mode::Continuous, Mode::Sampled];

#[test]
fn reverse_circle_tracks_within_5_mm_rms_and_never_jackknifes() {
    let scenario = builtin("reverse-circle").unwrap();
    assert_eq!(scenario.tau_max_nm, Some(1.0));
    let limit = scenario.controller.jackknife.unwrap().limit_psi_rad;
    for choice in [ControllerChoice::Fldc, ControllerChoice::Robust] {
        for mode in MODES {
            let s = run("reverse-circle", choice, mode);
            let last: Vec<f64> =
                s.0.iter().filter(|(t, ..)| *t >= scenario.duration_s - 10.0).map(|(.., e)| e[1]).collect();
            let rms = (last.iter().map(|e| e * e).sum::<f64>() / last.len() as f64).sqrt();
            let psi = max_abs_psi(&s);
            eprintln!(
                "reverse-circle {choice:?} {mode:?}: RMS lateral error, last 10 s = {:.3} mm; max |psi| = {psi:.3} rad (limit {limit})",
                rms * 1e3
            );
            assert!(rms <= 5e-3, "RMS lateral error {rms}");
            assert!(psi < limit);
        }
    }
}

/// V1 (19) of every controller evaluation.
#[derive(Default)]
struct LyapunovHistory(Vec<(f64, f64)>);

impl Sink for LyapunovHistory {
    fn on_loop(&mut self, r: &ttwr_sim::record::LoopRecord<'_>) -> Result<(), SimError> {
        self.0.push((r.t_s, r.out.kinematic.v1));
        Ok(())
    }
}

#[test]
fn reverse_circle_v1_falls_through_the_dynamics_continuous_and_sampled() {
    // The kinematic tests check (R5) on q̇ = S(q)·u_c; here the whole loop (FLDC, plant, 1 N·m
    // saturation) in reverse, at every RK4 step and at every 33 ms sample: V1 falls over every
    // 5 s and ends far below its start.
    let scenario = builtin("reverse-circle").unwrap();
    for mode in MODES {
        let mut h = LyapunovHistory::default();
        let summary = Simulation::new(&scenario, ControllerChoice::Fldc, mode).unwrap().run(&mut h).unwrap();
        assert!(summary.survived);
        // The last sample of the sampled mode is at 59.994 s (a multiple of 33 ms).
        let at = |t: f64| h.0.iter().find(|(s, _)| *s >= t - 1e-9).or(h.0.last()).unwrap().1;
        let marks: Vec<f64> = (0..=12).map(|k| at(5.0 * f64::from(k))).collect();
        let shown: Vec<String> = marks.iter().map(|v| format!("{v:.2e}")).collect();
        eprintln!("reverse-circle FLDC {mode:?}: V1 every 5 s {}", shown.join(" "));
        assert!(marks.windows(2).all(|p| p[1] < p[0]), "V1 rose over a 5 s span");
        assert!(marks[12] < 1e-2 * marks[0]);
    }
}

#[test]
fn reverse_park_ends_within_1_cm_and_1_degree_of_the_bay() {
    let [xb, yb, thb] = reverse_park_bay();
    let limit = builtin("reverse-park").unwrap().controller.jackknife.unwrap().limit_psi_rad;
    for choice in [ControllerChoice::Fldc, ControllerChoice::Robust] {
        for mode in MODES {
            let s = run("reverse-park", choice, mode);
            let (t, q, _) = *s.0.last().unwrap();
            let dist = (q[0] - xb).hypot(q[1] - yb);
            let heading = wrap_angle(q[2] - thb).abs();
            let psi = max_abs_psi(&s);
            eprintln!(
                "reverse-park {choice:?} {mode:?}: at t = {t} s P1 is {:.2} mm from the bay, trailer heading off by {:.3} deg; max |psi| = {psi:.3} rad",
                dist * 1e3,
                heading.to_degrees()
            );
            assert!(dist <= 0.01 && heading <= 1f64.to_radians());
            assert!(psi < limit);
        }
    }
}

#[test]
fn forward_reverse_stops_at_the_cusp_and_backs_out_on_track() {
    let scenario = builtin("forward-reverse").unwrap();
    let TrajectorySpec::Builtin(Trajectory::ForwardReverse(path)) = scenario.trajectory else {
        panic!("not a forward-reverse")
    };
    let w = path.stop_window();
    let limit = scenario.controller.jackknife.unwrap().limit_psi_rad;
    for choice in [ControllerChoice::Fldc, ControllerChoice::RafldcSat] {
        for mode in MODES {
            let mut samples = Records::default();
            let summary = Simulation::new(&scenario, choice, mode).unwrap().run(&mut samples).unwrap();
            assert!(summary.survived, "{choice:?} {mode:?}: {:?}", summary.failure);
            // At rest during the dwell, close to the cusp.
            let dwell: Vec<&Record> =
                samples.0.iter().filter(|r| r.t > path.stop_s() && r.t < path.restart_s()).collect();
            let max_speed = dwell.iter().map(|r| r.u[0].abs()).fold(0.0, f64::max);
            let max_gap = dwell.iter().map(|r| (r.q[0] - w.x_m).hypot(r.q[1] - w.y_m)).fold(0.0, f64::max);
            // The tracking error when the stop's pose took over: the vehicle stops that far
            // from the cusp and does not drift.
            let hand_over = samples.0.iter().find(|r| r.t >= w.start_s).unwrap();
            let error_at_hand_over = hand_over.e[0].hypot(hand_over.e[1]);
            // The segments' directions: forward before the window, reverse after it.
            let fwd = samples.0.iter().filter(|r| r.t > 1.0 && r.t < w.start_s).all(|r| r.u_c[0] > 0.0);
            let rev = samples.0.iter().filter(|r| r.t > w.end_s + 1.0).all(|r| r.u_c[0] < 0.0);
            let last: Vec<f64> =
                samples.0.iter().filter(|r| r.t >= scenario.duration_s - 10.0).map(|r| r.e[1]).collect();
            let rms = (last.iter().map(|e| e * e).sum::<f64>() / last.len() as f64).sqrt();
            let psi = samples.0.iter().map(|r| wrap_angle(r.q[3] - r.q[2]).abs()).fold(0.0, f64::max);
            let end = samples.0.last().unwrap();
            let end_gap = (end.q[0] - end.q_ref[0]).hypot(end.q[1] - end.q_ref[1]);
            eprintln!(
                "forward-reverse {choice:?} {mode:?}: dwell |u1| <= {:.2} mm/s, P1 within {:.2} mm of the cusp \
                 (error at the hand-over {:.2} mm); \
                 RMS lateral error last 10 s {:.3} mm; end {:.2} mm from the reference; max |psi| {psi:.3}",
                max_speed * 1e3,
                max_gap * 1e3,
                error_at_hand_over * 1e3,
                rms * 1e3,
                end_gap * 1e3
            );
            assert!(fwd && rev, "the command's direction does not follow the segments");
            assert!(max_speed < 2e-3 && max_gap < error_at_hand_over + 2e-3);
            assert!(rms <= 5e-3 && end_gap <= 0.01 && psi < limit);
        }
    }
    // `robust` runs it too (tests/robust_stops.rs); the stepper does not, and says so.
    Simulation::new(&scenario, ControllerChoice::Robust, Mode::Continuous).unwrap();
    let e = ttwr_sim::sim::Stepper::new(&scenario, ControllerChoice::Robust).unwrap_err();
    assert!(e.to_string().contains("trajectory"), "{e}");
}

/// What the forward-reverse test reads of a plant sample.
struct Record {
    t: f64,
    q: [f64; 4],
    q_ref: [f64; 4],
    u: [f64; 2],
    u_c: [f64; 2],
    e: [f64; 4],
}

#[derive(Default)]
struct Records(Vec<Record>);

impl Sink for Records {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        let (q, q_ref, u, u_c, e) = (r.q.into(), r.q_ref.into(), r.u.into(), r.u_c.into(), r.e.into());
        self.0.push(Record { t: r.t_s, q, q_ref, u, u_c, e });
        Ok(())
    }
}

#[test]
fn reverse_names_resolve_and_stay_out_of_the_paper_list() {
    for name in REVERSE_NAMES {
        assert!(!NAMES.contains(&name));
        let s = resolve(name).unwrap();
        assert_eq!(s.name, name);
        // They write out and read back (the direction and the guard are in the TOML).
        let toml = s.to_toml().unwrap();
        assert!(toml.contains("[controller.jackknife]"));
        assert_eq!(toml.contains("direction = \"reverse\""), s.direction == Direction::Reverse);
        assert_eq!(ttwr_sim::Scenario::from_toml(&toml).unwrap(), s);
    }
    // The paper's scenarios do not mention either field.
    assert!(!builtin("paper-ideal").unwrap().to_toml().unwrap().contains("direction"));
}

#[test]
fn bad_direction_and_guard_fields_are_errors_naming_them() {
    let e = ttwr_sim::Scenario::from_toml("direction = \"sideways\"\n").unwrap_err().to_string();
    assert!(e.contains("direction must be `forward` or `reverse`, not `sideways`"), "{e}");
    let e = ttwr_sim::Scenario::from_toml("direction = 3\n").unwrap_err().to_string();
    assert!(e.contains("a direction, `forward` or `reverse`"), "{e}");
    let e = ttwr_sim::Scenario::from_toml("[controller.jackknife]\nlimit_psi_rad = 0.3\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.jackknife.limit_psi_rad"), "{e}");
    let e =
        ttwr_sim::Scenario::from_toml("[controller.jackknife]\nlimit_rad = 0.3\n").unwrap_err().to_string();
    assert!(e.contains("limit_rad"), "{e}");
}

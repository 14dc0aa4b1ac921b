//! `robust` through stops and cusps (docs/robust.md, §9): `forward-reverse` and
//! `spline-stop-and-go`, continuous (h = 1 ms) and sampled (33 ms), against FLDC on the same
//! runs; at rest the command is exactly zero; the disturbance observer keeps its estimate across
//! the cusp (case 1's torque disturbance from t = 0 on `forward-reverse`); the segment after a
//! cusp backs; a timed spline with a cusp (the parking planner's format) runs.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::math::wrap_angle;
use ttwr_core::reference::Direction;
use ttwr_core::stop_and_go::Stop;
use ttwr_sim::record::{LoopRecord, SampleRecord, Sink};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::scenario::{DisturbanceSpec, Scenario, SplineSpec, TrajectorySpec};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// What the tests read of a plant sample.
struct Sample {
    t: f64,
    q: [f64; 4],
    u: [f64; 2],
    u_c: [f64; 2],
    e: [f64; 4],
}

/// What the tests read of a controller evaluation.
struct Update {
    t: f64,
    u_c: [f64; 2],
    du_c: [f64; 2],
    tau: [f64; 2],
    compensation: [f64; 2],
    disturbance: [f64; 2],
}

#[derive(Default)]
struct Records {
    samples: Vec<Sample>,
    updates: Vec<Update>,
}

impl Sink for Records {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        let (q, u, u_c, e) = (r.q.into(), r.u.into(), r.u_c.into(), r.e.into());
        self.samples.push(Sample { t: r.t_s, q, u, u_c, e });
        Ok(())
    }

    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        self.updates.push(Update {
            t: r.t_s,
            u_c: r.out.kinematic.u_c.into(),
            du_c: r.out.kinematic.du_c.into(),
            tau: r.out.tau.into(),
            compensation: r.out.tau_robust.into(),
            disturbance: r.disturbance_torque.into(),
        });
        Ok(())
    }
}

const MODES: [Mode; 2] = [Mode::Continuous, Mode::Sampled];

/// The stops of a scenario with a segmented reference.
fn stops_of(s: &Scenario) -> Vec<Stop<f64>> {
    match &s.trajectory {
        TrajectorySpec::Builtin(ttwr_core::flat::Trajectory::ForwardReverse(fr)) => {
            vec![Stop { window: fr.stop_window(), after: Direction::Reverse }]
        }
        TrajectorySpec::Spline(spec) => {
            let spline = spec.build(&s.controller).unwrap();
            spec.stops_of(&spline, &s.controller, s.direction).unwrap()
        }
        TrajectorySpec::Builtin(_) => panic!("no stops"),
    }
}

fn run(s: &Scenario, choice: ControllerChoice, mode: Mode) -> Records {
    let mut records = Records::default();
    let summary = Simulation::new(s, choice, mode).unwrap().run(&mut records).unwrap();
    assert!(summary.survived, "{} {choice:?} {mode:?}: {:?}", s.name, summary.failure);
    assert!((summary.t_end - s.duration_s).abs() < 1e-9);
    records
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

/// Per segment (between windows) RMS of e_x and e_y [m]; per stop the distance of P1 from the
/// stop and |θ1 − θ1,stop| at the window's end (when the next segment takes over) [m, rad]; the
/// largest |u1| over the second half of each window [m/s]; the largest |ψ| [rad].
struct Metrics {
    segments: Vec<(f64, f64)>,
    stops: Vec<(f64, f64)>,
    dwell_speed: Vec<f64>,
    max_psi: f64,
    /// RMS e_y over the last 10 s [m].
    last_10_s: f64,
}

fn metrics(r: &Records, stops: &[Stop<f64>], end_s: f64) -> Metrics {
    let mut bounds = vec![0.0];
    for s in stops {
        bounds.push(s.window.start_s);
        bounds.push(s.window.end_s);
    }
    bounds.push(end_s + 1.0);
    let segments = bounds
        .chunks(2)
        .map(|b| {
            let inside = || r.samples.iter().filter(|s| s.t >= b[0] && s.t < b[1]);
            (rms(inside().map(|s| s.e[0])), rms(inside().map(|s| s.e[1])))
        })
        .collect();
    let stop_errors = stops
        .iter()
        .map(|st| {
            let w = &st.window;
            let s = r.samples.iter().rfind(|s| s.t <= w.end_s).unwrap();
            ((s.q[0] - w.x_m).hypot(s.q[1] - w.y_m), wrap_angle(s.q[2] - w.th1_rad).abs())
        })
        .collect();
    let dwell_speed = stops
        .iter()
        .map(|st| {
            let mid = 0.5 * (st.window.start_s + st.window.end_s);
            let late = r.samples.iter().filter(|s| s.t >= mid && s.t <= st.window.end_s);
            late.map(|s| s.u[0].abs()).fold(0.0, f64::max)
        })
        .collect();
    let max_psi = r.samples.iter().map(|s| wrap_angle(s.q[3] - s.q[2]).abs()).fold(0.0, f64::max);
    let last_10_s = rms(r.samples.iter().filter(|s| s.t >= end_s - 10.0).map(|s| s.e[1]));
    Metrics { segments, stops: stop_errors, dwell_speed, max_psi, last_10_s }
}

fn report(name: &str, choice: ControllerChoice, mode: Mode, m: &Metrics) {
    let segments: Vec<String> =
        m.segments.iter().map(|(x, y)| format!("{:.2}/{:.2}", x * 1e3, y * 1e3)).collect();
    let stops: Vec<String> =
        m.stops.iter().map(|(d, th)| format!("{:.2} mm {:.3} deg", d * 1e3, th.to_degrees())).collect();
    let dwell: Vec<String> = m.dwell_speed.iter().map(|v| format!("{:.1e}", v)).collect();
    eprintln!(
        "{name} {choice:?} {mode:?}: RMS e_x/e_y per segment [mm] {}; at each stop's end {}; \
         dwell |u1| [m/s] {}; max |psi| {:.3} rad; RMS e_y last 10 s {:.2} mm",
        segments.join(", "),
        stops.join(", "),
        dwell.join(", "),
        m.max_psi,
        m.last_10_s * 1e3
    );
}

/// Runs `robust` and FLDC on `s` in both modes and checks robust's goals: it survives, is at rest
/// in the second half of each window, stops as close to each stop as FLDC (within 2 mm), tracks
/// each segment as well as FLDC (RMS e_x and e_y within 20 % + 1 mm of FLDC's) and the last
/// 10 s within `last_10_s_m` RMS lateral error (5 mm: FLDC's goal on `forward-reverse`); with
/// `signs`, the commanded speed's sign is the segment's direction.
fn robust_against_fldc(s: &Scenario, last_10_s_m: f64, signs: bool) {
    let stops = stops_of(s);
    for mode in MODES {
        let fldc = metrics(&run(s, ControllerChoice::Fldc, mode), &stops, s.duration_s);
        report(&s.name, ControllerChoice::Fldc, mode, &fldc);
        let r = run(s, ControllerChoice::Robust, mode);
        let m = metrics(&r, &stops, s.duration_s);
        report(&s.name, ControllerChoice::Robust, mode, &m);
        assert!(m.dwell_speed.iter().all(|v| *v < 1e-3), "{mode:?}: not at rest {:?}", m.dwell_speed);
        for (k, (a, b)) in m.stops.iter().zip(&fldc.stops).enumerate() {
            assert!(a.0 <= b.0 + 2e-3, "{mode:?}: stop {k}: {} m vs FLDC {} m", a.0, b.0);
        }
        for (k, (a, b)) in m.segments.iter().zip(&fldc.segments).enumerate() {
            let close = |x: f64, y: f64| x <= 1.2 * y + 1e-3;
            assert!(close(a.0, b.0) && close(a.1, b.1), "{mode:?}: segment {k}: {a:?} vs FLDC {b:?}");
        }
        assert!(m.last_10_s <= last_10_s_m, "{mode:?}: last 10 s {}", m.last_10_s);
        let limit = s.controller.jackknife.map_or(1.2, |j| j.limit_psi_rad);
        assert!(m.max_psi < limit, "{mode:?}: |psi| {}", m.max_psi);
        // At rest the law commands exactly zero and the torque is finite; the commands' signs
        // follow the segments' directions (one second clear of each window; the first 5 s of
        // the last segment).
        let mut direction = s.direction;
        let mut from = 1.0;
        for st in &stops {
            let w = &st.window;
            let moving = r.samples.iter().filter(|x| x.t > from && x.t < w.start_s - 1.0);
            let sign = if direction == Direction::Forward { 1.0 } else { -1.0 };
            assert!(
                !signs || moving.clone().all(|x| x.u_c[0] * sign > 0.0),
                "{mode:?}: before {}",
                w.start_s
            );
            let rest = r.updates.iter().filter(|u| u.t >= w.start_s && u.t <= w.end_s);
            assert!(rest.clone().count() > 10);
            for u in rest {
                assert_eq!((u.u_c, u.du_c), ([0.0; 2], [0.0; 2]), "{mode:?}: at rest t = {}", u.t);
                assert!(u.tau.iter().all(|v| v.is_finite()));
            }
            direction = st.after;
            from = w.end_s + 1.0;
        }
        let sign = if direction == Direction::Forward { 1.0 } else { -1.0 };
        let next = r.samples.iter().filter(|x| x.t > from && x.t < from + 5.0);
        assert!(next.clone().count() > 0);
        assert!(!signs || next.clone().all(|x| x.u_c[0] * sign > 0.0), "{mode:?}: after the last stop");
    }
}

#[test]
fn robust_drives_forward_reverse_through_the_cusp_and_backs_out_on_track() {
    let s = builtin("forward-reverse").unwrap();
    robust_against_fldc(&s, 5e-3, true);
}

#[test]
fn robust_drives_the_spline_through_a_stop_and_a_cusp() {
    let s = builtin("spline-stop-and-go").unwrap();
    robust_against_fldc(&s, 5e-3, true);
}

#[test]
fn the_observer_keeps_the_disturbance_estimate_across_the_cusp() {
    // Case 1's torque disturbance D = 0.65·(sin(t/5), sin(t/15)) N·m, from t = 0.
    let mut s = builtin("forward-reverse").unwrap();
    s.disturbance = Some(DisturbanceSpec { onset_s: 0.0, ..DisturbanceSpec::default() });
    let w = stops_of(&s)[0].window;
    for mode in MODES {
        let r = run(&s, ControllerChoice::Robust, mode);
        let m = metrics(&r, &stops_of(&s), s.duration_s);
        report("forward-reverse + case-1 disturbance", ControllerChoice::Robust, mode, &m);
        // The estimate against the disturbance, over the dwell and the first second after it.
        let near = |a: f64, b: f64| r.updates.iter().filter(move |u| u.t >= a && u.t <= b);
        let error =
            |u: &Update| (u.compensation[0] - u.disturbance[0]).hypot(u.compensation[1] - u.disturbance[1]);
        let dwell = near(w.start_s + 0.5, w.end_s).map(error).fold(0.0, f64::max);
        let after = near(w.end_s, w.end_s + 1.0).map(error).fold(0.0, f64::max);
        // The last update at rest and the first one backing: no reset, no jump.
        let last_rest = r.updates.iter().rfind(|u| u.t <= w.end_s).unwrap();
        let first_back = r.updates.iter().find(|u| u.t > w.end_s).unwrap();
        let jump = (first_back.compensation[0] - last_rest.compensation[0])
            .hypot(first_back.compensation[1] - last_rest.compensation[1]);
        let size = last_rest.disturbance[0].hypot(last_rest.disturbance[1]);
        let change = (first_back.disturbance[0] - last_rest.disturbance[0])
            .hypot(first_back.disturbance[1] - last_rest.disturbance[1]);
        eprintln!(
            "{mode:?}: |delta_hat - D| <= {:.2} mN.m at rest, <= {:.2} mN.m over the first second \
             backing; |D| = {:.0} mN.m at the cusp; across it the compensation changes by {:.3} mN.m, \
             D by {:.3} mN.m",
            dwell * 1e3,
            after * 1e3,
            size * 1e3,
            jump * 1e3,
            change * 1e3
        );
        assert!(size > 0.3, "the disturbance is not small at the cusp");
        assert!(dwell < 0.01 * size && after < 0.01 * size, "{mode:?}: {dwell} {after}");
        assert!(jump <= 1.5 * change + 5e-4, "{mode:?}: the estimate jumped by {jump}");
        // robust's goals under case 1 (docs/robust.md §8): 10 mm continuous, 20 mm sampled.
        let goal = if mode == Mode::Continuous { 10e-3 } else { 20e-3 };
        assert!(m.last_10_s <= goal, "{mode:?}: last 10 s {}", m.last_10_s);
    }
}

/// A manoeuvre as the parking planner writes it: a timed spline (`times_s`), waypoints
/// [x, y, heading of the motion, speed] and a cusp at a stop (no speed there: it is 0). Here
/// `spline-stop-and-go`'s waypoints written out that way, with its own knot times, headings and
/// speeds: a stop on the way, then a cusp.
fn timed_cusp() -> Scenario {
    use ttwr_core::flat::FlatOutput;
    let mut s = builtin("spline-stop-and-go").unwrap();
    let TrajectorySpec::Spline(untimed) = s.trajectory.clone() else { panic!("not a spline") };
    let spline = untimed.build(&s.controller).unwrap();
    let (mut waypoints, mut times) = (Vec::new(), Vec::new());
    for (k, p) in untimed.waypoints.iter().enumerate() {
        let t = spline.knot_time_s(k).unwrap();
        let f = spline.sample(t);
        let (speed, heading) = (f.x[1].hypot(f.y[1]), f.y[1].atan2(f.x[1]));
        times.push(t);
        waypoints.push(if untimed.stops.contains(&k) {
            // At a stop: the line the path arrives along.
            let q = &untimed.waypoints[k - 1];
            vec![p[0], p[1], (p[1] - q[1]).atan2(p[0] - q[0])]
        } else {
            vec![p[0], p[1], heading, speed]
        });
    }
    s.name = "timed-cusp".into();
    s.trajectory = TrajectorySpec::Spline(SplineSpec {
        waypoints,
        times_s: Some(times),
        max_speed_mps: 0.06,
        max_accel_mps2: 0.05,
        ..untimed
    });
    s
}

#[test]
fn a_timed_spline_with_a_cusp_runs_with_robust() {
    let s = timed_cusp();
    let stops = stops_of(&s);
    assert_eq!(stops.len(), 2);
    assert_eq!((stops[0].after, stops[1].after), (Direction::Forward, Direction::Reverse));
    // The timed jets differ from the time law's: after the cusp both controllers converge from
    // the same ≈ 3 cm excursion (FLDC 23 mm RMS over the last 10 s, robust the same), the law's
    // feedback briefly commanding forward while the reference backs slowly.
    robust_against_fldc(&s, 30e-3, false);
}

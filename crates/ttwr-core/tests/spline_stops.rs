//! The stop windows of a spline with declared stops and the stop-and-go controller over several
//! stops (docs/spline.md, §8): the windows are exactly where the speed is below the hold speed
//! (checked by sampling), a stop on the way keeps the direction and a cusp flips it, the held pose
//! is the stop's, f32 follows f64, and the controller's list of stops is validated.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use ttwr_core::dynamic_control::{Controller, ControllerConfig, ControllerKind};
use ttwr_core::flat::FlatOutput;
use ttwr_core::forward_reverse::StopWindow;
use ttwr_core::math::Real;
use ttwr_core::reference::{Direction, ReferenceConfig};
use ttwr_core::spline::{ArraySpline, Piece, SpeedProfile, Spline, SplineError, Waypoint};
use ttwr_core::stop_and_go::{Stop, StopAndGo};
use ttwr_core::{Error, math::lit};

/// Forward along +x with a stop on the way (waypoint 3), a cusp at waypoint 6, then backing along
/// −x and to the side (the built-in `spline-stop-and-go`'s path).
const WAYPOINTS_M: [[f64; 2]; 15] = [
    [0.0, 0.0],
    [0.3, 0.0],
    [0.6, 0.0],
    [0.9, 0.0],
    [1.2, 0.0],
    [1.5, 0.0],
    [1.8, 0.0],
    [1.5, 0.0],
    [1.2, 0.0],
    [0.9, 0.0],
    [0.6, 0.1],
    [0.3, 0.25],
    [0.0, 0.3],
    [-0.3, 0.3],
    [-0.6, 0.3],
];
const STOPS: [usize; 2] = [3, 6];
const HOLD_MPS: f64 = 0.005;
const D1_M: f64 = 0.3;

fn spline<T: Real>(stops: &[usize]) -> ArraySpline<T, 14> {
    let mut w = [Waypoint::at(T::zero(), T::zero()); 15];
    for (i, p) in WAYPOINTS_M.iter().enumerate() {
        w[i] = Waypoint::at(lit(p[0]), lit(p[1]));
        w[i].stop = stops.contains(&i);
    }
    w[0].heading_rad = Some(T::zero());
    let profile = SpeedProfile {
        max_speed_mps: lit(0.05),
        max_accel_mps2: lit(0.02),
        max_curvature_1pm: lit(3.0),
        min_speed_mps: lit(1e-3),
    };
    let mut scratch = [T::zero(); 30];
    Spline::new(&w, None, &profile, [Piece::default(); 14], &mut scratch).unwrap()
}

fn cfg<T: Real>() -> ReferenceConfig<T> {
    ReferenceConfig::new(lit(D1_M))
}

fn windows<T: Real>(s: &ArraySpline<T, 14>, hold: T) -> ([Stop<T>; 4], usize) {
    let rest = Stop {
        window: StopWindow {
            start_s: T::zero(),
            end_s: T::zero(),
            x_m: T::zero(),
            y_m: T::zero(),
            th1_rad: T::zero(),
            psi_rad: T::zero(),
        },
        after: Direction::Forward,
    };
    let mut out = [rest; 4];
    let n = s.stop_windows(hold, &cfg(), &mut out).unwrap();
    (out, n)
}

fn speed(s: &ArraySpline<f64, 14>, t: f64) -> f64 {
    let f = s.sample(t);
    f.x[1].hypot(f.y[1])
}

#[test]
fn the_windows_are_where_the_speed_is_below_the_hold_speed() {
    let s = spline::<f64>(&STOPS);
    let (stops, n) = windows(&s, HOLD_MPS);
    assert_eq!(n, 2);
    for (st, &i) in stops[..n].iter().zip(&STOPS) {
        let w = &st.window;
        let t_stop = s.knot_time_s(i).unwrap();
        assert!(w.start_s < t_stop && t_stop < w.end_s, "{w:?}");
        // At the hand-overs the speed is the hold speed (the bisection's bracket is ~1e-15 s).
        assert!((speed(&s, w.start_s) - HOLD_MPS).abs() < 1e-9, "{}", speed(&s, w.start_s));
        assert!((speed(&s, w.end_s) - HOLD_MPS).abs() < 1e-9, "{}", speed(&s, w.end_s));
        eprintln!("stop at waypoint {i}: window {:.4}..{:.4} s (knot {t_stop:.4} s)", w.start_s, w.end_s);
    }
    // Every 1 ms over the whole spline: below the hold speed exactly inside a window.
    let steps = (s.end_s() / 1e-3) as usize;
    for k in 0..=steps {
        let t = k as f64 * 1e-3;
        let inside = stops[..n].iter().any(|st| st.window.start_s < t && t < st.window.end_s);
        assert_eq!(speed(&s, t) < HOLD_MPS, inside, "t = {t}: speed {}", speed(&s, t));
    }
}

#[test]
fn a_stop_on_the_way_keeps_the_direction_and_a_cusp_flips_it() {
    let s = spline::<f64>(&STOPS);
    let (stops, n) = windows(&s, HOLD_MPS);
    assert_eq!((stops[0].after, stops[1].after), (Direction::Forward, Direction::Reverse));
    // The pose held: the stop's position, facing +x (the way it came), the hitch straight.
    for (st, &i) in stops[..n].iter().zip(&STOPS) {
        let w = &st.window;
        assert_eq!((w.x_m, w.y_m), (WAYPOINTS_M[i][0], WAYPOINTS_M[i][1]));
        assert!(w.th1_rad.abs() < 1e-9 && w.psi_rad.abs() < 1e-9, "{w:?}");
    }
    // Started in reverse, the directions are the opposite ones.
    let reverse = ReferenceConfig { direction: Direction::Reverse, ..cfg() };
    let mut out = stops;
    s.stop_windows(HOLD_MPS, &reverse, &mut out).unwrap();
    assert_eq!((out[0].after, out[1].after), (Direction::Reverse, Direction::Forward));
    // Without the cusp as a stop the path doubles back through zero speed undeclared: refused.
    let mut w = [Waypoint::at(0.0, 0.0); 15];
    for (i, p) in WAYPOINTS_M.iter().enumerate() {
        w[i] = Waypoint::at(p[0], p[1]);
    }
    w[3].stop = true;
    let profile = SpeedProfile {
        max_speed_mps: 0.05,
        max_accel_mps2: 0.02,
        max_curvature_1pm: 3.0,
        min_speed_mps: 1e-3,
    };
    let mut scratch = [0.0; 30];
    assert!(Spline::new(&w, None, &profile, [Piece::default(); 14], &mut scratch).is_err());
}

#[test]
fn the_controller_follows_the_segments_and_holds_each_stop() {
    let s = spline::<f64>(&STOPS);
    let (stops, n) = windows(&s, HOLD_MPS);
    let c = Controller::new(ControllerConfig::paper(ControllerKind::Fldc), s).unwrap();
    let sg: StopAndGo<f64, _, 4> = StopAndGo::with_stops(c, Direction::Forward, &stops[..n], 0.033).unwrap();
    let (a, b) = (&stops[0].window, &stops[1].window);
    for (t, direction) in [
        (a.start_s - 0.01, Some(Direction::Forward)),
        (0.5 * (a.start_s + a.end_s), None),
        (a.end_s + 0.01, Some(Direction::Forward)),
        (0.5 * (b.start_s + b.end_s), None),
        (b.end_s + 0.01, Some(Direction::Reverse)),
    ] {
        assert_eq!(sg.direction_at(t), direction, "t = {t}");
        let r = sg.reference(t).unwrap();
        match direction {
            Some(Direction::Forward) => assert!(r.u1r >= HOLD_MPS * (1.0 - 1e-6), "{}", r.u1r),
            Some(Direction::Reverse) => assert!(r.u1r <= -HOLD_MPS * (1.0 - 1e-6), "{}", r.u1r),
            None => assert!(r.is_standstill()),
        }
    }
    let held = sg.reference(0.5 * (b.start_s + b.end_s)).unwrap();
    assert_eq!((held.xr, held.yr), (b.x_m, b.y_m));
}

#[test]
fn the_list_of_stops_is_validated() {
    let s = spline::<f64>(&STOPS);
    let (stops, n) = windows(&s, HOLD_MPS);
    let c = || Controller::new(ControllerConfig::paper(ControllerKind::Fldc), s.clone()).unwrap();
    let new = |list: &[Stop<f64>]| StopAndGo::<f64, _, 2>::with_stops(c(), Direction::Forward, list, 0.033);
    assert_eq!(new(&[]).unwrap_err(), Error::InvalidParameter { name: "stops" });
    assert_eq!(new(&[stops[0], stops[1], stops[1]]).unwrap_err(), Error::InvalidParameter { name: "stops" });
    assert_eq!(new(&[stops[1], stops[0]]).unwrap_err(), Error::InvalidParameter { name: "stop_window" });
    let mut overlapping = stops[1];
    overlapping.window.start_s = stops[0].window.end_s;
    assert_eq!(new(&[stops[0], overlapping]).unwrap_err(), Error::InvalidParameter { name: "stop_window" });
    assert!(new(&stops[..n]).is_ok());
    // Too small an output slice, a hold speed at or below the minimum reference speed.
    let mut one = [stops[0]];
    assert_eq!(
        s.stop_windows(HOLD_MPS, &cfg(), &mut one).unwrap_err(),
        SplineError::Capacity { needed: 2, capacity: 1 }
    );
    let mut out = stops;
    for bad in [0.0, 1e-3, f64::NAN, -1.0] {
        assert_eq!(
            s.stop_windows(bad, &cfg(), &mut out).unwrap_err(),
            SplineError::InvalidHoldSpeed,
            "{bad}"
        );
    }
}

#[test]
fn f32_windows_follow_f64() {
    let (s64, s32) = (spline::<f64>(&STOPS), spline::<f32>(&STOPS));
    let ((w64, n64), (w32, n32)) = (windows(&s64, HOLD_MPS), windows(&s32, HOLD_MPS as f32));
    assert_eq!(n64, n32);
    for (a, b) in w64[..n64].iter().zip(&w32[..n32]) {
        assert_eq!(a.after, b.after);
        let (da, db) = (
            (a.window.start_s - f64::from(b.window.start_s)).abs(),
            (a.window.end_s - f64::from(b.window.end_s)).abs(),
        );
        eprintln!("f32 vs f64 window ends: {da:.2e} s, {db:.2e} s");
        assert!(da < 1e-2 && db < 1e-2, "{a:?} {b:?}");
        assert!((a.window.x_m - f64::from(b.window.x_m)).abs() < 1e-5);
    }
    let c = Controller::new(ControllerConfig::<f32>::paper(ControllerKind::Fldc), s32).unwrap();
    let sg: StopAndGo<f32, _, 4> = StopAndGo::with_stops(c, Direction::Forward, &w32[..n32], 0.033).unwrap();
    assert!(sg.reference(0.5 * (w32[1].window.start_s + w32[1].window.end_s)).unwrap().is_standstill());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5709), failure_persistence: None, ..ProptestConfig::default() })]

    /// For any hold speed in (min, max/2) and any time, the reference is at rest exactly inside a
    /// window, and moves at least at the hold speed outside them, in the segment's direction.
    #[test]
    fn at_rest_exactly_inside_the_windows(hold in 0.0015f64..0.025, u in 0.0f64..1.0) {
        let s = spline::<f64>(&STOPS);
        let (stops, n) = windows(&s, hold);
        let t = u * s.end_s();
        let inside = stops[..n].iter().any(|st| st.window.start_s <= t && t <= st.window.end_s);
        let c = Controller::new(ControllerConfig::paper(ControllerKind::Fldc), s.clone()).unwrap();
        let sg: StopAndGo<f64, _, 4> = StopAndGo::with_stops(c, Direction::Forward, &stops[..n], 0.033).unwrap();
        let r = sg.reference(t).unwrap();
        prop_assert_eq!(r.is_standstill(), inside);
        if !inside {
            let sign = if t > stops[1].window.end_s { -1.0 } else { 1.0 };
            prop_assert!(sign * r.u1r >= hold * (1.0 - 1e-6), "t {} u1r {}", t, r.u1r);
        }
    }
}

#[test]
fn a_stop_at_the_last_waypoint_has_its_window() {
    // The spline's last knot is its last piece's end, where the polynomial's velocity is zero
    // only to round-off: the stop must still be found, with a window that ends with the spline.
    let mut w = [Waypoint::at(0.0, 0.0); 5];
    for (i, p) in w.iter_mut().enumerate() {
        *p = Waypoint::at(0.3 * i as f64, 0.0);
    }
    w[0].heading_rad = Some(0.0);
    w[4].stop = true;
    let profile = SpeedProfile {
        max_speed_mps: 0.05,
        max_accel_mps2: 0.02,
        max_curvature_1pm: 3.0,
        min_speed_mps: 1e-3,
    };
    let mut scratch = [0.0; 10];
    let s: ArraySpline<f64, 4> =
        Spline::new(&w, None, &profile, [Piece::default(); 4], &mut scratch).unwrap();
    let rest = Stop {
        window: StopWindow { start_s: 0.0, end_s: 0.0, x_m: 0.0, y_m: 0.0, th1_rad: 0.0, psi_rad: 0.0 },
        after: Direction::Forward,
    };
    let mut out = [rest; 2];
    assert_eq!(s.stop_windows(HOLD_MPS, &cfg(), &mut out).unwrap(), 1);
    let last = out[0].window;
    assert_eq!(last.end_s, s.end_s());
    let f = s.sample(last.start_s);
    assert!(last.start_s < last.end_s && (f.x[1].hypot(f.y[1]) - HOLD_MPS).abs() < 1e-9);
    assert!((last.x_m - 1.2).abs() < 1e-12 && last.y_m.abs() < 1e-12);
    assert_eq!(out[0].after, Direction::Forward);
}

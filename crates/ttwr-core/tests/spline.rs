//! The spline flat output: accuracy against the paper's path, C⁴ continuity at the knots,
//! derivatives against finite differences, f32 against f64, refusals naming the segment, and
//! random waypoint sets.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::needless_range_loop)]

use proptest::prelude::*;
use ttwr_core::flat::{FlatOutput, PaperPath};
use ttwr_core::reference::{Reference, ReferenceConfig};
use ttwr_core::spline::{Piece, SpeedProfile, Spline, SplineError, Waypoint};

type VecSpline<T> = Spline<T, Vec<Piece<T>>>;

fn profile() -> SpeedProfile<f64> {
    SpeedProfile {
        max_speed_mps: 0.1,
        max_accel_mps2: 0.05,
        max_curvature_1pm: SpeedProfile::hitch_curvature_limit(0.25, 1.5),
        min_speed_mps: 1e-3,
    }
}

fn spline<T: ttwr_core::math::Real>(
    w: &[Waypoint<T>],
    times: Option<&[T]>,
    p: &SpeedProfile<T>,
) -> Result<VecSpline<T>, SplineError> {
    let n = w.len();
    Spline::new(w, times, p, vec![Piece::default(); n.saturating_sub(1)], &mut vec![T::zero(); 2 * n])
}

/// The paper's path sampled every 2 s over its 50 s run: position, heading and speed.
fn paper_waypoints() -> (Vec<Waypoint<f64>>, Vec<f64>) {
    let path = PaperPath::<f64>::default();
    let times: Vec<f64> = (0..=25).map(|k| 2.0 * k as f64).collect();
    let w = times
        .iter()
        .map(|&t| {
            let s = path.sample(t);
            Waypoint {
                x_m: s.x[0],
                y_m: s.y[0],
                heading_rad: Some(s.y[1].atan2(s.x[1])),
                speed_mps: Some(s.x[1].hypot(s.y[1])),
                stop: false,
            }
        })
        .collect();
    (w, times)
}

#[test]
fn the_paper_path_from_its_samples_every_2_s_is_within_1_mm() {
    let (w, times) = paper_waypoints();
    let s = spline(&w, Some(&times), &profile()).unwrap();
    let path = PaperPath::<f64>::default();
    let cfg = ReferenceConfig::new(0.25);
    let (mut worst_pos, mut worst_th0) = (0.0f64, 0.0f64);
    for k in 0..=50_000 {
        let t = k as f64 * 1e-3;
        let (a, b) = (s.sample(t), path.sample(t));
        worst_pos = worst_pos.max((a.x[0] - b.x[0]).hypot(a.y[0] - b.y[0]));
        let (ra, rb) = (Reference::at(&s, t, &cfg).unwrap(), Reference::at(&path, t, &cfg).unwrap());
        worst_th0 = worst_th0.max(ttwr_core::math::wrap_angle(ra.th0r - rb.th0r).abs());
    }
    println!(
        "spline vs paper path: max |P1 difference| = {:.3e} m, max |th0r difference| = {worst_th0:.3e} rad",
        worst_pos
    );
    assert!(worst_pos < 1e-3, "{worst_pos}");
    assert!(worst_th0 < 5e-3, "{worst_th0}");
}

/// A curvy untimed set with a stop in the middle.
fn curvy(stop: Option<usize>) -> Vec<Waypoint<f64>> {
    let mut w: Vec<Waypoint<f64>> = (0..9)
        .map(|i| {
            let x = 0.5 * i as f64;
            Waypoint::at(x, 0.3 * (0.8 * x).sin())
        })
        .collect();
    if let Some(i) = stop {
        w[i].stop = true;
    }
    w[0].heading_rad = Some(0.2);
    w
}

#[test]
fn c4_at_every_knot_and_derivatives_match_finite_differences() {
    for s in
        [spline(&curvy(None), None, &profile()).unwrap(), spline(&curvy(Some(4)), None, &profile()).unwrap()]
    {
        let pieces = s.pieces();
        let mut worst = [0.0f64; 5];
        for pair in pieces.windows(2) {
            let t = pair[1].t0_s;
            let (xl, yl) = pair[0].eval(t);
            let (xr, yr) = pair[1].eval(t);
            for k in 0..5 {
                let scale = 1.0 + xl[k].abs().max(yl[k].abs());
                worst[k] = worst[k].max((xl[k] - xr[k]).abs().max((yl[k] - yr[k]).abs()) / scale);
            }
        }
        println!("largest relative jump of derivatives 0..=4 at the knots: {worst:?}");
        assert!(worst.iter().all(|&j| j < 1e-9), "{worst:?}");
        // One-sided differences across each knot agree with the sample there too (order 1..=4).
        let h = 1e-4;
        for (k, p) in pieces.iter().enumerate().skip(1) {
            let t = p.t0_s;
            for order in 0..4 {
                let left = (s.sample(t).x[order] - s.sample(t - h).x[order]) / h;
                let right = (s.sample(t + h).x[order] - s.sample(t).x[order]) / h;
                let exact = s.sample(t).x[order + 1];
                let tol = 1e-3 * (1.0 + exact.abs() + s.sample(t).x[(order + 2).min(4)].abs());
                assert!((left - exact).abs() < tol && (right - exact).abs() < tol, "knot {k} order {order}");
            }
        }
        // Central differences inside the pieces and past the ends (the Taylor continuation).
        let (t0, t1) = (s.start_s(), s.end_s());
        for i in 0..=200 {
            let t = t0 - 1.0 + (t1 - t0 + 2.0) * i as f64 / 200.0;
            let c = s.sample(t);
            for order in 0..4 {
                let fx = (s.sample(t + h).x[order] - s.sample(t - h).x[order]) / (2.0 * h);
                let fy = (s.sample(t + h).y[order] - s.sample(t - h).y[order]) / (2.0 * h);
                let scale = 1.0 + c.x[order + 1].abs().max(c.y[order + 1].abs());
                assert!((fx - c.x[order + 1]).abs() < 1e-5 * scale, "x^({}) at {t}", order + 1);
                assert!((fy - c.y[order + 1]).abs() < 1e-5 * scale, "y^({}) at {t}", order + 1);
            }
        }
    }
}

#[test]
fn the_time_law_keeps_the_profile_and_stops_where_declared() {
    let p = profile();
    let s = spline(&curvy(Some(4)), None, &p).unwrap();
    let t_stop = s.knot_time_s(4).unwrap();
    let stop = s.sample(t_stop);
    assert!(stop.x[1].hypot(stop.y[1]) < 1e-12, "the stop moves");
    let (mut v_max, mut v_min_away) = (0.0f64, f64::INFINITY);
    let n = 20_000;
    for i in 0..=n {
        let t = s.start_s() + (s.end_s() - s.start_s()) * i as f64 / n as f64;
        let c = s.sample(t);
        let v = c.x[1].hypot(c.y[1]);
        v_max = v_max.max(v);
        if (t - t_stop).abs() > s.knot_time_s(4).unwrap() - s.knot_time_s(3).unwrap() {
            v_min_away = v_min_away.min(v);
        }
    }
    println!(
        "untimed spline with a stop: {:.2} s, max speed {v_max:.4} m/s, min speed away from the stop {v_min_away:.4} m/s",
        s.end_s()
    );
    assert!(v_max <= p.max_speed_mps * 1.001 && v_min_away >= p.min_speed_mps);
    // Cruising at the maximum speed somewhere, far from the stop.
    assert!(v_max > 0.9 * p.max_speed_mps);
}

#[test]
fn f32_follows_f64() {
    let w64 = curvy(None);
    let w32: Vec<Waypoint<f32>> = w64
        .iter()
        .map(|w| Waypoint {
            x_m: w.x_m as f32,
            y_m: w.y_m as f32,
            heading_rad: w.heading_rad.map(|h| h as f32),
            speed_mps: None,
            stop: false,
        })
        .collect();
    let p = profile();
    let p32 = SpeedProfile {
        max_speed_mps: p.max_speed_mps as f32,
        max_accel_mps2: p.max_accel_mps2 as f32,
        max_curvature_1pm: p.max_curvature_1pm as f32,
        min_speed_mps: p.min_speed_mps as f32,
    };
    let s64 = spline(&w64, None, &p).unwrap();
    let s32 = spline(&w32, None, &p32).unwrap();
    let mut worst = [0.0f64; 5];
    for i in 0..=500 {
        let t = s64.end_s() * i as f64 / 500.0;
        let (a, b) = (s64.sample(t), s32.sample(t as f32));
        for k in 0..5 {
            let scale = 1.0 + a.x[k].abs().max(a.y[k].abs());
            worst[k] =
                worst[k].max((a.x[k] - b.x[k] as f64).abs().max((a.y[k] - b.y[k] as f64).abs()) / scale);
        }
    }
    println!("f32 vs f64, relative, derivatives 0..=4: {worst:?}");
    assert!(worst.iter().all(|&e| e < 2e-3), "{worst:?}");
    // Timed waypoints (the 7-knot fit) in f32 too: the paper path's samples.
    let (w, times) = paper_waypoints();
    let w32: Vec<Waypoint<f32>> = w
        .iter()
        .map(|w| Waypoint {
            x_m: w.x_m as f32,
            y_m: w.y_m as f32,
            heading_rad: w.heading_rad.map(|h| h as f32),
            speed_mps: w.speed_mps.map(|v| v as f32),
            stop: false,
        })
        .collect();
    let t32: Vec<f32> = times.iter().map(|&t| t as f32).collect();
    let s64 = spline(&w, Some(&times), &p).unwrap();
    let s32 = spline(&w32, Some(&t32), &p32).unwrap();
    let mut worst = [0.0f64; 5];
    for i in 0..=1000 {
        let t = 50.0 * i as f64 / 1000.0;
        let (a, b) = (s64.sample(t), s32.sample(t as f32));
        for k in 0..5 {
            let scale = a.x[k].abs().max(a.y[k].abs()).max(1e-3);
            worst[k] =
                worst[k].max((a.x[k] - b.x[k] as f64).abs().max((a.y[k] - b.y[k] as f64).abs()) / scale);
        }
    }
    println!("f32 vs f64, timed paper samples, relative to each derivative's size: {worst:?}");
    assert!(worst.iter().all(|&e| e < 1e-2), "{worst:?}");
}

#[test]
fn infeasible_requests_name_the_segment_or_waypoint() {
    let p = profile();
    let one = [Waypoint::at(0.0, 0.0)];
    assert_eq!(spline(&one, None, &p).unwrap_err(), SplineError::TooFewWaypoints { count: 1 });
    let mut w = curvy(None);
    w[3] = w[2];
    assert_eq!(spline(&w, None, &p).unwrap_err(), SplineError::RepeatedWaypoint { segment: 2 });
    let mut w = curvy(None);
    w[5].y_m = f64::NAN;
    let e = spline(&w, None, &p).unwrap_err();
    assert_eq!(e, SplineError::InvalidWaypoint { waypoint: 5, field: "y_m", expected: "must be finite" });
    assert!(e.to_string().starts_with("waypoint 5: `y_m`"), "{e}");
    // A hairpin: 0.2 m across, far tighter than 1/kappa_max of a 0.25 m trailer at psi <= 0.5 rad.
    let hairpin =
        [Waypoint::at(0.0, 0.0), Waypoint::at(1.0, 0.0), Waypoint::at(1.0, 0.2), Waypoint::at(0.0, 0.2)];
    let tight = SpeedProfile { max_curvature_1pm: SpeedProfile::hitch_curvature_limit(0.25, 0.5), ..p };
    let e = spline(&hairpin, None, &tight).unwrap_err();
    let SplineError::CurvatureTooHigh { segment, .. } = e else { panic!("{e}") };
    assert!(segment <= 2 && e.to_string().contains(&format!("segment {segment}")), "{e}");
    let mut w = curvy(Some(4));
    w[5].stop = true;
    assert_eq!(spline(&w, None, &p).unwrap_err(), SplineError::ConsecutiveStops { segment: 4 });
    let times = [0.0, 1.0, 1.0, 3.0];
    let e = spline(&hairpin, Some(&times), &p).unwrap_err();
    assert_eq!(e, SplineError::TimesNotIncreasing { segment: 1 });
    let e = spline(&hairpin, Some(&times[..3]), &p).unwrap_err();
    assert_eq!(e, SplineError::TimesLength { times: 3, waypoints: 4 });
    let slow = SpeedProfile { min_speed_mps: 0.2, ..p };
    assert_eq!(
        spline(&hairpin, None, &slow).unwrap_err(),
        SplineError::InvalidProfile { field: "min_speed_mps" }
    );
    let mut fast = curvy(None);
    fast[2].speed_mps = Some(1.0);
    let e = spline(&fast, None, &p).unwrap_err();
    assert!(matches!(e, SplineError::InvalidWaypoint { waypoint: 2, field: "speed_mps", .. }), "{e}");
    // Timed waypoints that ask for more speed than the profile allows.
    let quick = [0.0, 1.0, 2.0, 3.0];
    let e = spline(&hairpin, Some(&quick), &SpeedProfile { max_curvature_1pm: 100.0, ..p }).unwrap_err();
    assert!(matches!(e, SplineError::SpeedTooHigh { segment: 0, .. }), "{e}");
    let storage = vec![Piece::default(); 2];
    let e = Spline::new(&hairpin, None, &p, storage, &mut [0.0; 8]).unwrap_err();
    assert_eq!(e, SplineError::Capacity { needed: 3, capacity: 2 });
    // The array form, without allocation.
    let s: Spline<f64, [Piece<f64>; 8]> =
        Spline::new(&curvy(None), None, &p, [Piece::default(); 8], &mut [0.0; 18]).unwrap();
    assert_eq!(s.pieces().len(), 8);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random waypoints progressing along a random direction with bounded turning: the spline
    /// is built, every sample is finite and the speed never falls below the minimum.
    #[test]
    fn random_progressing_waypoints_give_finite_samples_above_the_minimum_speed(
        heading in -3.0f64..3.0,
        turns in proptest::collection::vec(-0.35f64..0.35, 3..12),
        steps in proptest::collection::vec(0.3f64..1.0, 12),
    ) {
        let mut w = vec![Waypoint::at(0.0, 0.0)];
        let mut h = heading;
        for (i, turn) in turns.iter().enumerate() {
            h += turn;
            let last = w[w.len() - 1];
            w.push(Waypoint::at(last.x_m + steps[i] * h.cos(), last.y_m + steps[i] * h.sin()));
        }
        let p = profile();
        let s = spline(&w, None, &p).unwrap();
        let n = 40 * w.len();
        for i in 0..=n {
            let t = s.end_s() * i as f64 / n as f64;
            let c = s.sample(t);
            prop_assert!(c.x.iter().chain(c.y.iter()).all(|v| v.is_finite()));
            let v = c.x[1].hypot(c.y[1]);
            prop_assert!(v >= p.min_speed_mps, "speed {} at {}", v, t);
            prop_assert!(v <= p.max_speed_mps * 1.001, "speed {} at {}", v, t);
        }
    }
}

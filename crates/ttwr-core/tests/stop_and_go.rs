//! The stop-and-go reference (docs/reverse.md, §4): the forward-reverse flat output's
//! derivatives (finite differences, across every phase joint), its stop window at the hold
//! speed, the law at rest (finite, zero command), and the segments' directions.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use nalgebra::Vector4;
use proptest::prelude::*;
use ttwr_core::dynamic_control::{Controller, ControllerConfig, ControllerKind};
use ttwr_core::flat::{FlatOutput, Trajectory};
use ttwr_core::forward_reverse::ForwardReverse;
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};
use ttwr_core::stop_and_go::StopAndGo;
use ttwr_core::{Configuration, Error, Velocity};

fn path() -> ForwardReverse<f64> {
    ForwardReverse {
        x0_m: 0.2,
        y0_m: -0.1,
        heading_rad: 0.7,
        speed_mps: 0.08,
        cruise_s: 4.0,
        brake_s: 3.0,
        dwell_s: 1.5,
        accel_s: 2.5,
        s_length_m: 0.8,
        s_offset_m: -0.3,
        hold_speed_mps: 0.005,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, rng_seed: proptest::test_runner::RngSeed::Fixed(0x57_0b_60), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_derivative_is_the_rate_of_the_one_below(t in 0.0..30.0f64) {
        let p = path();
        let s = p.sample(t);
        for k in 0..4 {
            let fx = support::richardson(|h| p.sample(t + h).x[k], 1e-3);
            let fy = support::richardson(|h| p.sample(t + h).y[k], 1e-3);
            let tol = 1e-6 * (1.0 + s.x[k + 1].abs() + s.y[k + 1].abs());
            prop_assert!((fx - s.x[k + 1]).abs() < tol && (fy - s.y[k + 1]).abs() < tol, "order {} at t = {}", k, t);
        }
    }
}

#[test]
fn the_flat_output_is_c4_across_every_phase_joint() {
    let p = path();
    let s_start = p.restart_s() + p.accel_s; // the S begins as the acceleration ends
    for joint in [p.cruise_s, p.stop_s(), p.restart_s(), s_start, s_start + p.s_length_m / p.speed_mps] {
        let (a, b) = (p.sample(joint - 1e-9), p.sample(joint + 1e-9));
        for k in 0..5 {
            assert!(
                (a.x[k] - b.x[k]).abs() < 1e-6 && (a.y[k] - b.y[k]).abs() < 1e-6,
                "order {k} jumps at {joint}"
            );
        }
    }
    // At rest during the dwell, at the cusp, forward_length_m along the heading.
    let w = p.stop_window();
    let mid = p.sample(0.5 * (p.stop_s() + p.restart_s()));
    assert!(mid.x[1] == 0.0 && mid.y[1] == 0.0);
    assert!((mid.x[0] - w.x_m).abs() < 1e-12 && (mid.y[0] - w.y_m).abs() < 1e-12);
    assert!((w.x_m - p.x0_m - p.forward_length_m() * p.heading_rad.cos()).abs() < 1e-12);
}

#[test]
fn the_stop_window_opens_and_closes_at_the_hold_speed() {
    let p = path();
    let w = p.stop_window();
    let speed = |t: f64| {
        let s = p.sample(t);
        s.x[1].hypot(s.y[1])
    };
    assert!((speed(w.start_s) - p.hold_speed_mps).abs() < 1e-9);
    assert!((speed(w.end_s) - p.hold_speed_mps).abs() < 1e-9);
    assert!(w.start_s > p.cruise_s && w.start_s < p.stop_s() && w.end_s > p.restart_s());
    // Outside the window the flatness map works in the segment's direction.
    let cfg = |direction| ReferenceConfig { direction, ..ReferenceConfig::new(0.17) };
    let before = Reference::at(&p, w.start_s - 1e-3, &cfg(Direction::Forward)).unwrap();
    let after = Reference::at(&p, w.end_s + 1e-3, &cfg(Direction::Reverse)).unwrap();
    assert!(before.u1r > 0.0 && after.u1r < 0.0);
    // Both face the heading: the vehicle does not turn at the cusp.
    assert!((before.th1r - p.heading_rad).abs() < 1e-9 && (after.th1r - p.heading_rad).abs() < 1e-9);
}

#[test]
fn the_law_at_rest_is_finite_and_commands_zero() {
    let law = KinematicLaw::<f64>::new(KinematicGains::default(), DomainLimits::default(), 0.17).unwrap();
    let r = Reference::<f64>::standstill(3.0, 1.0, 2.0, 0.4, 0.1);
    assert!(r.is_standstill());
    for q in [Configuration::new(1.01, 1.98, 0.45, 0.5), Configuration::new(0.9, 2.1, 0.1, 0.6)] {
        for u in [Velocity::zeros(), Velocity::new(0.02, -0.1)] {
            let out = law.evaluate(&r, &q, &u).unwrap();
            assert_eq!(out.u_c, Velocity::zeros());
            assert_eq!(out.du_c, Velocity::zeros());
            assert!(out.v1.is_finite() && out.v1 > 0.0 && out.z.iter().all(|v| v.is_finite()));
        }
    }
    // A zero speed whose rates are not zero is still refused.
    let mut moving = r;
    moving.omega1r = 0.1;
    let q = Configuration::new(1.0, 2.0, 0.4, 0.5);
    assert_eq!(law.evaluate(&moving, &q, &Velocity::zeros()).unwrap_err(), Error::ReferenceSpeedTooLow);
}

#[test]
fn stop_and_go_switches_direction_at_the_window_and_brakes_inside_it() {
    let p = path();
    let w = p.stop_window();
    let c = Controller::new(ControllerConfig::paper(ControllerKind::Fldc), Trajectory::ForwardReverse(p))
        .unwrap();
    let sg = StopAndGo::new(c, w, 0.033).unwrap();
    assert!(sg.reference(w.start_s - 0.01).unwrap().u1r > 0.0);
    assert!(sg.reference(w.end_s + 0.01).unwrap().u1r < 0.0);
    let inside = sg.reference(0.5 * (w.start_s + w.end_s)).unwrap();
    assert!(inside.is_standstill() && inside.xr == w.x_m && inside.yr == w.y_m);
    // Moving forward inside the window, the torque opposes the motion (ε = 0 − u).
    let q = Configuration::new(w.x_m, w.y_m, w.th1_rad, w.th1_rad);
    let out =
        sg.update(0.5 * (w.start_s + w.end_s), &q, &Velocity::new(0.05, 0.0), &Vector4::zeros()).unwrap();
    assert_eq!(out.kinematic.u_c, Velocity::zeros());
    assert!(out.eps[0] < 0.0 && out.tau.sum() < 0.0, "tau {}", out.tau);
    let bad = ttwr_core::forward_reverse::StopWindow { end_s: w.start_s, ..w };
    let c = Controller::new(ControllerConfig::paper(ControllerKind::Fldc), Trajectory::ForwardReverse(p))
        .unwrap();
    assert_eq!(StopAndGo::new(c, bad, 0.033).unwrap_err(), Error::InvalidParameter { name: "stop_window" });
}

#[test]
fn invalid_manoeuvres_are_refused_naming_the_field() {
    let ok = path();
    let cases = [
        (ForwardReverse { speed_mps: 0.0, ..ok }, "speed_mps"),
        (ForwardReverse { brake_s: -1.0, ..ok }, "brake_s"),
        (ForwardReverse { dwell_s: f64::NAN, ..ok }, "dwell_s"),
        (ForwardReverse { hold_speed_mps: 0.08, ..ok }, "hold_speed_mps"),
        (ForwardReverse { s_offset_m: f64::INFINITY, ..ok }, "s_offset_m"),
    ];
    for (p, name) in cases {
        assert_eq!(p.validate(), Err(Error::InvalidParameter { name }));
    }
    assert_eq!(ok.validate(), Ok(()));
}

#[test]
fn f32_agrees_with_f64_on_the_manoeuvre_and_its_stop_window() {
    let p = path();
    let p32 = ForwardReverse {
        x0_m: 0.2f32,
        y0_m: -0.1,
        heading_rad: 0.7,
        speed_mps: 0.08,
        cruise_s: 4.0,
        brake_s: 3.0,
        dwell_s: 1.5,
        accel_s: 2.5,
        s_length_m: 0.8,
        s_offset_m: -0.3,
        hold_speed_mps: 0.005,
    };
    for t in [1.0, 5.0, 6.9, 8.0, 9.5, 11.0, 14.0, 20.0] {
        let (a, b) = (p.sample(t), p32.sample(t as f32));
        for k in 0..5 {
            let tol = 1e-5 * (1.0 + a.x[k].abs() + a.y[k].abs());
            assert!(
                (f64::from(b.x[k]) - a.x[k]).abs() < tol && (f64::from(b.y[k]) - a.y[k]).abs() < tol,
                "order {k} at {t}"
            );
        }
    }
    let (w, w32) = (p.stop_window(), p32.stop_window());
    assert!(
        (f64::from(w32.start_s) - w.start_s).abs() < 1e-4 && (f64::from(w32.end_s) - w.end_s).abs() < 1e-4
    );
}

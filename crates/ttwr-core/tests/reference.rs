//! The flatness map against finite differences, for every built-in flat output.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::Error;
use ttwr_core::flat::{Circle, FlatOutput, FlatSample, FnFlat, Lemniscate, Line, PaperPath, Trajectory};
use ttwr_core::math::wrap_angle;
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};

fn flats() -> Vec<(&'static str, Trajectory<f64>)> {
    vec![
        ("paper", Trajectory::Paper(PaperPath::default())),
        (
            "circle",
            Trajectory::Circle(Circle {
                cx_m: 0.1,
                cy_m: -0.2,
                radius_m: 0.5,
                rate_radps: 0.2,
                phase_rad: 0.3,
            }),
        ),
        ("line", Trajectory::Line(Line { x0_m: 0.0, y0_m: 1.0, vx_mps: 0.03, vy_mps: -0.04 })),
        (
            "lemniscate",
            Trajectory::Lemniscate(Lemniscate { cx_m: 0.0, cy_m: 0.0, half_width_m: 0.6, rate_radps: 0.15 }),
        ),
    ]
}

const H: f64 = 1e-4;

fn central(f: impl Fn(f64) -> f64, t: f64) -> f64 {
    (f(t + H) - f(t - H)) / (2.0 * H)
}

/// Central difference of an angle, unwrapped across ±π.
fn central_angle(f: impl Fn(f64) -> f64, t: f64) -> f64 {
    wrap_angle(f(t + H) - f(t - H)) / (2.0 * H)
}

#[test]
fn flat_derivatives_match_finite_differences() {
    for (name, flat) in flats() {
        for k in 0..=40 {
            let t = k as f64 * 1.37;
            let s = flat.sample(t);
            for order in 0..4 {
                let fx = central(|t| flat.sample(t).x[order], t);
                let fy = central(|t| flat.sample(t).y[order], t);
                let scale = 1.0 + s.x[order + 1].abs().max(s.y[order + 1].abs());
                assert!((fx - s.x[order + 1]).abs() < 1e-6 * scale, "{name} x^({}) at t={t}", order + 1);
                assert!((fy - s.y[order + 1]).abs() < 1e-6 * scale, "{name} y^({}) at t={t}", order + 1);
            }
        }
    }
}

#[test]
fn reference_derivatives_match_finite_differences() {
    for direction in [Direction::Forward, Direction::Reverse] {
        let mut cfg = ReferenceConfig::new(0.17);
        cfg.direction = direction;
        for (name, flat) in flats() {
            let r = |t: f64| Reference::at(&flat, t, &cfg).unwrap();
            let mut worst = 0.0f64;
            for k in 0..=60 {
                let t = 0.2 + k as f64 * 0.83;
                let now = r(t);
                let checks = [
                    ("th1r'", central_angle(|t| r(t).th1r, t), now.omega1r),
                    ("th0r'", central_angle(|t| r(t).th0r, t), now.u2r),
                    ("u1r'", central(|t| r(t).u1r, t), now.du1r),
                    ("omega1r'", central(|t| r(t).omega1r, t), now.domega1r),
                    ("u2r'", central(|t| r(t).u2r, t), now.du2r),
                    ("tanpsi'", central(|t| r(t).tan_psi_r, t), now.dtan_psi_r),
                    ("tanpsi''", central(|t| r(t).dtan_psi_r, t), now.ddtan_psi_r),
                ];
                for (what, fd, analytic) in checks {
                    let err = (fd - analytic).abs() / (1e-3 + analytic.abs());
                    worst = worst.max(err);
                    assert!(err < 1e-5, "{name} {direction:?} {what} at t={t}: fd {fd} vs {analytic}");
                }
                // (8): tan(θ0r − θ1r) = d·ω1r/u1r and the position is the flat output.
                assert!((wrap_angle(now.th0r - now.th1r).tan() - now.tan_psi_r).abs() < 1e-12);
                let s = flat.sample(t);
                assert_eq!((now.xr, now.yr), (s.x[0], s.y[0]));
            }
            eprintln!("{name} {direction:?}: worst relative FD error {worst:.2e}");
        }
    }
}

#[test]
fn u2r_matches_the_errata_closed_form() {
    // ERRATA 2: u2r = ω1r + d·u1r·[(ẋy⃛ − ẏx⃛)u1r² − 3(ẋÿ − ẏẍ)(ẋẍ + ẏÿ)] / [u1r⁶ + d²(ẋÿ − ẏẍ)²].
    let d = 0.17;
    let flat = PaperPath::default();
    for k in 0..50 {
        let t = k as f64;
        let s = flat.sample(t);
        let [_, x1, x2, x3, _] = s.x;
        let [_, y1, y2, y3, _] = s.y;
        let v = (x1 * x1 + y1 * y1).sqrt();
        let c = x1 * y2 - y1 * x2;
        let w = c / (v * v);
        let closed = w + d * v * ((x1 * y3 - y1 * x3) * v * v - 3.0 * c * (x1 * x2 + y1 * y2))
            / (v.powi(6) + d * d * c * c);
        let r = Reference::at(&flat, t, &ReferenceConfig::new(d)).unwrap();
        assert!((r.u2r - closed).abs() < 1e-12, "t={t}: {} vs {closed}", r.u2r);
    }
}

#[test]
fn the_paper_reference_starts_as_the_errata_says() {
    let r: Reference<f64> = Reference::at(&PaperPath::default(), 0.0, &ReferenceConfig::new(0.17)).unwrap();
    assert!((r.xr - 0.42).abs() < 1e-15 && r.yr.abs() < 1e-15);
    assert!((r.th1r - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((r.u1r - 0.02 * 21.0 * 6.0 / 50.0).abs() < 1e-12);
}

#[test]
fn a_stopped_reference_is_an_error_not_a_nan() {
    let still = Line { x0_m: 1.0, y0_m: 2.0, vx_mps: 0.0, vy_mps: 0.0 };
    let cfg = ReferenceConfig::new(0.17);
    assert_eq!(Reference::at(&still, 0.0, &cfg).unwrap_err(), Error::ReferenceSpeedTooLow);
    let slow = Line { x0_m: 1.0, y0_m: 2.0, vx_mps: 1e-4, vy_mps: 0.0 };
    assert_eq!(Reference::at(&slow, 3.0, &cfg).unwrap_err(), Error::ReferenceSpeedTooLow);
    // A user output that stops halfway: x = sin t has ẋ = 0 at t = π/2.
    let stops =
        FnFlat(|t: f64| FlatSample { x: [t.sin(), t.cos(), -t.sin(), -t.cos(), t.sin()], y: [0.0; 5] });
    assert!(Reference::at(&stops, 0.1, &cfg).is_ok());
    assert_eq!(
        Reference::at(&stops, std::f64::consts::FRAC_PI_2, &cfg).unwrap_err(),
        Error::ReferenceSpeedTooLow
    );
    let nan = FnFlat(|_t: f64| FlatSample { x: [f64::NAN; 5], y: [0.0; 5] });
    assert_eq!(Reference::at(&nan, 0.0, &cfg).unwrap_err(), Error::NonFinite { what: "flat-output sample" });
    assert!(Reference::at(&PaperPath::default(), f64::NAN, &cfg).is_err());
    let mut bad = cfg;
    bad.d_m = -1.0;
    assert_eq!(bad.validate().unwrap_err(), Error::InvalidParameter { name: "d_m" });
}

/// Calls `check(name, flat, direction, cfg, t)` at 2,000 times of every flat output of
/// [`flats`], in both directions.
fn at_sample_times(mut check: impl FnMut(&str, &Trajectory<f64>, Direction, &ReferenceConfig<f64>, f64)) {
    for (name, flat) in flats() {
        for direction in [Direction::Forward, Direction::Reverse] {
            let mut cfg = ReferenceConfig::new(0.17);
            cfg.direction = direction;
            for i in 0..2000 {
                check(name, &flat, direction, &cfg, i as f64 * 0.0377);
            }
        }
    }
}

#[test]
fn the_pose_alone_is_the_pose_of_the_full_reference_to_the_bit() {
    // The sampled loop records the pose at every plant step without the rates: the same bits.
    at_sample_times(|name, flat, direction, cfg, t| {
        match (Reference::at(flat, t, cfg), Reference::pose_at(flat, t, cfg)) {
            (Ok(r), Ok(p)) => {
                let (a, b) = (r.pose(), p);
                for (x, y) in [
                    (a.xr, b.xr),
                    (a.yr, b.yr),
                    (a.th1r, b.th1r),
                    (a.sin_th1r, b.sin_th1r),
                    (a.cos_th1r, b.cos_th1r),
                    (a.th0r, b.th0r),
                ] {
                    assert_eq!(x.to_bits(), y.to_bits(), "{name} {direction:?} t = {t}");
                }
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "{name} t = {t}"),
            (a, b) => panic!("{name} t = {t}: {a:?} vs {b:?}"),
        }
    });
    // And its errors are the full reference's.
    let still = Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 0.0, vy_mps: 0.0 };
    let cfg = ReferenceConfig::new(0.17);
    assert_eq!(Reference::pose_at(&still, 1.0, &cfg).err(), Reference::at(&still, 1.0, &cfg).err());
    assert_eq!(
        Reference::pose_at(&still, f64::NAN, &cfg).err(),
        Some(Error::NonFinite { what: "reference time" })
    );
}

#[test]
fn a_reference_without_angles_is_the_full_reference_less_its_angles_to_the_bit() {
    // The midpoint stages of an RK4 step use it (`Controller::stage_reference`).
    at_sample_times(|name, flat, direction, cfg, t| {
        match (Reference::at(flat, t, cfg), Reference::at_without_angles(flat, t, cfg)) {
            (Ok(a), Ok(b)) => {
                assert!(b.th1r.is_nan() && b.th0r.is_nan(), "{name} t = {t}");
                let mut angled = b;
                (angled.th1r, angled.th0r) = (a.th1r, a.th0r);
                assert_eq!(format!("{a:?}"), format!("{angled:?}"), "{name} {direction:?} t = {t}");
                assert_eq!(a, angled, "{name} {direction:?} t = {t}");
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "{name} t = {t}"),
            (a, b) => panic!("{name} t = {t}: {a:?} vs {b:?}"),
        }
    });
    let still = Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 0.0, vy_mps: 0.0 };
    let cfg = ReferenceConfig::new(0.17);
    assert_eq!(Reference::at_without_angles(&still, 1.0, &cfg).err(), Reference::at(&still, 1.0, &cfg).err());
}

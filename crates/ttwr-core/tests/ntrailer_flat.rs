//! The chain's flat outputs and flatness map: the jets against the single-trailer samples and
//! finite differences, N = 1 against `reference`, the reference's rates by finite differences,
//! its constraints, and the kinematic model driven open-loop by ν_r reproducing it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use nalgebra::{SVector, Vector2};
use proptest::prelude::*;
use ttwr_core::Error;
use ttwr_core::flat::{Circle, FlatOutput, Lemniscate, Line, PaperPath};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::math::wrap_angle;
use ttwr_core::ntrailer::NTrailerModel;
use ttwr_core::ntrailer::flat::ChainPath;
use ttwr_core::ntrailer::flat::{ChainReference, ChainReferenceConfig, FlatJet};
use ttwr_core::ntrailer::jet::{JET_LEN, Jet};
use ttwr_core::ntrailer::kinematics::ChainTrig;
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};

fn shapes() -> [ChainPath<f64>; 4] {
    [
        ChainPath::Paper(PaperPath::default()),
        ChainPath::Circle(Circle { cx_m: 0.2, cy_m: -0.1, radius_m: 0.8, rate_radps: 0.15, phase_rad: 0.3 }),
        ChainPath::Line(Line { x0_m: 0.1, y0_m: 0.2, vx_mps: 0.05, vy_mps: -0.03 }),
        ChainPath::Lemniscate(Lemniscate { cx_m: 0.0, cy_m: 0.5, half_width_m: 1.0, rate_radps: 0.1 }),
    ]
}

#[test]
fn jets_match_the_four_derivative_samples_and_finite_differences() {
    for shape in shapes() {
        for t in [0.0, 3.7, 41.2] {
            let (x, y) = shape.jet(t, JET_LEN);
            let s = shape.sample(t);
            for k in 0..5 {
                let scale = 1.0 + s.x[k].abs() + s.y[k].abs();
                assert!((x.derivative(k) - s.x[k]).abs() < 1e-12 * scale, "{shape:?} x^({k})");
                assert!((y.derivative(k) - s.y[k]).abs() < 1e-12 * scale, "{shape:?} y^({k})");
            }
            // Every higher order by a central difference of the order below.
            let h = 1e-4;
            let (xp, yp) = shape.jet(t + h, JET_LEN);
            let (xm, ym) = shape.jet(t - h, JET_LEN);
            for k in 4..JET_LEN - 1 {
                let fx = (xp.derivative(k) - xm.derivative(k)) / (2.0 * h);
                let fy = (yp.derivative(k) - ym.derivative(k)) / (2.0 * h);
                let scale = 1.0 + x.derivative(k + 1).abs() + y.derivative(k + 1).abs();
                assert!((fx - x.derivative(k + 1)).abs() < 1e-6 * scale, "{shape:?} x^({})", k + 1);
                assert!((fy - y.derivative(k + 1)).abs() < 1e-6 * scale, "{shape:?} y^({})", k + 1);
            }
        }
    }
}

#[test]
fn jet_arithmetic_is_the_calculus_of_derivatives() {
    // f = e^{2t}, g = 1 + t² at t = 0.5: f·g, f/g and √g against closed-form derivatives.
    let t: f64 = 0.5;
    let f: Vec<f64> = (0..JET_LEN).map(|k| 2f64.powi(k as i32) * (2.0 * t).exp()).collect();
    let g = [1.0 + t * t, 2.0 * t, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (jf, jg) = (Jet::from_derivatives(&f), Jet::from_derivatives(&g));
    let h = 1e-3;
    let value =
        |s: f64| ((2.0 * s).exp() * (1.0 + s * s), (2.0 * s).exp() / (1.0 + s * s), (1.0 + s * s).sqrt());
    // Second derivatives by a central difference.
    let d2 = |i: usize| {
        let pick = |v: (f64, f64, f64)| [v.0, v.1, v.2][i];
        (pick(value(t + h)) - 2.0 * pick(value(t)) + pick(value(t - h))) / (h * h)
    };
    assert!((jf.mul(&jg).derivative(2) - d2(0)).abs() < 1e-4);
    assert!((jf.div(&jg).derivative(2) - d2(1)).abs() < 1e-4);
    assert!((jg.sqrt().derivative(2) - d2(2)).abs() < 1e-5);
    assert!((jf.mul(&jg).value() - value(t).0).abs() < 1e-12);
    assert_eq!(jf.dt().len, JET_LEN - 1);
    assert!((jf.dt().derivative(3) - f[4]).abs() < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// N = 1: the chain's flatness map is the single-trailer map (7)–(10), forward and reverse.
    #[test]
    fn one_trailer_reference_is_the_paper_reference(t in 0.0..200.0f64, shape in 0usize..4, reverse in any::<bool>()) {
        let flat = shapes()[shape];
        let model = NTrailerModel::<f64, 1, 4>::paper_chain();
        let direction = if reverse { Direction::Reverse } else { Direction::Forward };
        let cfg = ChainReferenceConfig { min_speed_mps: 1e-3, direction };
        let chain = ChainReference::at(&model, &flat, t, &cfg).unwrap();
        let single = Reference::at(&flat, t, &ReferenceConfig { direction, ..ReferenceConfig::new(0.17) }).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()));
        prop_assert!(close(chain.q[0], single.xr) && close(chain.q[1], single.yr));
        prop_assert!(close(wrap_angle(chain.q[2] - single.th1r), 0.0));
        prop_assert!(close(wrap_angle(chain.q[3] - single.th0r), 0.0));
        prop_assert!(close(chain.u1r, single.u1r));
        prop_assert!(close(chain.q_dot[2], single.omega1r));
        prop_assert!(close(chain.omega0r, single.u2r), "omega0r {} u2r {}", chain.omega0r, single.u2r);
        prop_assert!(close(chain.domega0r, single.du2r), "domega0r {} du2r {}", chain.domega0r, single.du2r);
        // u1 = v0·cos ψ on-axle.
        prop_assert!(close(chain.v0r / (1.0 + single.tan_psi_r * single.tan_psi_r).sqrt(), single.u1r));
    }
}

fn check_reference<const N: usize, const D: usize>(flat: &ChainPath<f64>, t: f64) {
    let model = NTrailerModel::<f64, N, D>::paper_chain();
    let cfg = ChainReferenceConfig::default();
    let r = ChainReference::at(&model, flat, t, &cfg).unwrap();
    let h = 1e-5;
    let (rp, rm) = (
        ChainReference::at(&model, flat, t + h, &cfg).unwrap(),
        ChainReference::at(&model, flat, t - h, &cfg).unwrap(),
    );
    for k in 0..D {
        let fd = wrap_angle(rp.q[k] - rm.q[k]) / (2.0 * h);
        let fd = if k < 2 { (rp.q[k] - rm.q[k]) / (2.0 * h) } else { fd };
        assert!(
            (fd - r.q_dot[k]).abs() < 1e-6 * (1.0 + r.q_dot[k].abs()),
            "N={N} q_dot[{k}] {} vs {fd}",
            r.q_dot[k]
        );
    }
    assert!(((rp.v0r - rm.v0r) / (2.0 * h) - r.dv0r).abs() < 1e-6, "N={N} dv0r");
    assert!(
        ((rp.omega0r - rm.omega0r) / (2.0 * h) - r.domega0r).abs() < 1e-5 * (1.0 + r.domega0r.abs()),
        "N={N} domega0r"
    );
    let t_now = ChainTrig::new(&r.q);
    // The reference moves as the chain's kinematics say with ν_r = (v0r, ω0r), satisfies every
    // constraint, and its tractor pose is the chain's.
    let q_dot = model.s_nu(&t_now) * Vector2::new(r.v0r, r.omega0r);
    assert!((q_dot - r.q_dot).norm() < 1e-10 * (1.0 + q_dot.norm()), "N={N} q_dot {q_dot} vs {}", r.q_dot);
    for body in 0..=N {
        assert!(model.constraint_row(&r.q, body).unwrap().dot(&r.q_dot).abs() < 1e-12);
    }
    let [x0, y0, th0] = model.tractor_pose(&r.q, &t_now);
    assert!((x0 - r.p0[0]).abs() < 1e-12 && (y0 - r.p0[1]).abs() < 1e-12);
    assert!((th0.sin() - r.sin_cos_th0r.0).abs() < 1e-12 && (th0.cos() - r.sin_cos_th0r.1).abs() < 1e-12);
}

#[test]
fn reference_rates_constraints_and_tractor_pose_hold_for_every_n() {
    for flat in shapes() {
        for t in [1.0, 17.3, 55.0] {
            check_reference::<1, 4>(&flat, t);
            check_reference::<2, 5>(&flat, t);
            check_reference::<3, 6>(&flat, t);
            check_reference::<4, 7>(&flat, t);
            check_reference::<5, 8>(&flat, t);
        }
    }
}

/// The kinematic chain driven open-loop by ν_r(t) from q_r(0) stays on q_r(t).
fn open_loop<const N: usize, const D: usize>(flat: &ChainPath<f64>) -> f64 {
    let model = NTrailerModel::<f64, N, D>::paper_chain();
    let cfg = ChainReferenceConfig::default();
    let reference = |t: f64| ChainReference::<f64, D>::at(&model, flat, t, &cfg).unwrap();
    let rate = |t: f64, q: &SVector<f64, D>| -> Result<SVector<f64, D>, Error> {
        let r = reference(t);
        Ok(model.s_nu(&ChainTrig::new(q)) * Vector2::new(r.v0r, r.omega0r))
    };
    let h = 0.01;
    let mut q = reference(0.0).q;
    let mut worst: f64 = 0.0;
    for k in 0..3000u32 {
        let times = StepTimes::new(f64::from(k) * h, h);
        let k1 = rate(times.start_s, &q).unwrap();
        q = rk4_step(&q, &k1, h, &times, rate).unwrap();
        let r = reference(times.end_s);
        worst = worst.max((q[0] - r.q[0]).hypot(q[1] - r.q[1]));
        for j in 2..D {
            worst = worst.max(wrap_angle(q[j] - r.q[j]).abs());
        }
    }
    worst
}

#[test]
fn open_loop_reference_inputs_reproduce_the_reference() {
    for flat in shapes() {
        for worst in [open_loop::<1, 4>(&flat), open_loop::<3, 6>(&flat), open_loop::<5, 8>(&flat)] {
            assert!(worst < 1e-7, "{flat:?}: open-loop drift {worst}");
        }
    }
}

#[test]
fn a_standing_reference_is_refused() {
    let model = NTrailerModel::<f64, 2, 5>::paper_chain();
    let still = Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 0.0, vy_mps: 0.0 };
    let cfg = ChainReferenceConfig::default();
    assert_eq!(
        ChainReference::<f64, 5>::at(&model, &still, 1.0, &cfg).unwrap_err(),
        Error::ReferenceSpeedTooLow
    );
    let line = Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 0.1, vy_mps: 0.0 };
    assert_eq!(
        ChainReference::<f64, 5>::at(&model, &line, f64::NAN, &cfg).unwrap_err(),
        Error::NonFinite { what: "reference time" }
    );
}

//! FLDC and RAFLDC on the exact nominal model: the closed-loop error dynamics they promise.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Vector2, Vector4};
use proptest::prelude::*;
use ttwr_core::dynamic_control::{
    Controller, ControllerConfig, ControllerKind, RobustTerm, SampledController,
};
use ttwr_core::dynamics::Reduced;
use ttwr_core::flat::{PaperPath, Trajectory};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::plant::PlantState;
use ttwr_core::{Configuration, Error, Velocity};

fn controller(kind: ControllerKind<f64>) -> Controller<f64, Trajectory<f64>> {
    Controller::new(ControllerConfig::paper(kind), Trajectory::Paper(PaperPath::default())).unwrap()
}

/// A state near the reference at t.
fn state(
    c: &Controller<f64, Trajectory<f64>>,
    t: f64,
    dx: f64,
    dy: f64,
    de1: f64,
    dpsi: f64,
) -> Configuration<f64> {
    let r = c.reference(t).unwrap();
    let th1 = r.th1r + de1;
    Configuration::new(r.xr + dx, r.yr + dy, th1, th1 + (r.th0r - r.th1r + dpsi).clamp(-1.2, 1.2))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_77a1), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn fldc_on_the_nominal_plant_gives_eps_dot_equal_minus_k_eps(
        t in 0.0..50.0f64, dx in -0.2..0.2f64, dy in -0.2..0.2f64, de1 in -0.8..0.8f64, dpsi in -0.6..0.6f64,
        u1 in -0.2..0.3f64, u2 in -1.5..1.5f64,
    ) {
        let c = controller(ControllerKind::Fldc);
        let q = state(&c, t, dx, dy, de1, dpsi);
        let u = Velocity::new(u1, u2);
        let out = c.update(t, &q, &u, &Vector4::zeros()).unwrap();
        let plant = Reduced::new(c.model(), &q, &u).unwrap();
        let u_dot = plant.u_dot(&u, &out.tau).unwrap();
        // ε̇ = u̇_c − u̇ with u̇_c by finite differences of u_c along the true motion.
        let qd = plant.s * u;
        let h = 1e-4 / (1.0 + qd.abs().max());
        let uc = |s: f64| c.update(t + s, &(q + qd * s), &(u + u_dot * s), &Vector4::zeros()).unwrap().kinematic.u_c;
        let d = |h: f64| (uc(h) - uc(-h)) / (2.0 * h);
        let uc_dot = (d(h / 2.0) * 4.0 - d(h)) / 3.0;
        let eps_dot = uc_dot - u_dot;
        let expected = -Vector2::new(20.0 * out.eps[0], 20.0 * out.eps[1]);
        let scale = 1.0 + expected.abs().max() + uc_dot.abs().max();
        prop_assert!((eps_dot - expected).abs().max() < 1e-5 * scale, "eps_dot {eps_dot} vs -K eps {expected}");
        // and FLDC has no robust part
        prop_assert_eq!(out.tau_robust, Vector2::zeros());
        prop_assert_eq!(out.tau, out.tau_feedforward + out.tau_feedback);
    }

    #[test]
    fn rafldc_adds_exactly_the_robust_acceleration(
        t in 0.0..50.0f64, de1 in -0.8..0.8f64, u1 in -0.2..0.3f64, u2 in -1.5..1.5f64,
        g in proptest::array::uniform4(0.0..2.0f64), sign in any::<bool>(),
    ) {
        // On the nominal plant (57) gives u̇ = u̇_c + Kε + dir(ε)·ρ̂, so the torque difference to
        // FLDC, mapped through the plant, is the acceleration dir(ε)·ρ̂.
        let robust = if sign { RobustTerm::Sign } else { RobustTerm::BoundaryLayer { phi: 0.05 } };
        let ra = controller(ControllerKind::Rafldc { beta: ControllerKind::paper_beta(), robust });
        let fl = controller(ControllerKind::Fldc);
        let q = state(&ra, t, 0.05, -0.03, de1, 0.1);
        let u = Velocity::new(u1, u2);
        let gamma = Vector4::from(g);
        let o_ra = ra.update(t, &q, &u, &gamma).unwrap();
        let o_fl = fl.update(t, &q, &u, &gamma).unwrap();
        let plant = Reduced::new(ra.model(), &q, &u).unwrap();
        let accel_ra = plant.u_dot(&u, &o_ra.tau).unwrap();
        let accel_fl = plant.u_dot(&u, &o_fl.tau).unwrap();
        let dir = o_ra.eps.map(|e| if sign { e.signum() * (e != 0.0) as i32 as f64 } else { (e / 0.05).clamp(-1.0, 1.0) });
        let rho = gamma.dot(&o_ra.regressor);
        prop_assert!((o_ra.rho - rho).abs() < 1e-12);
        prop_assert!((accel_ra - accel_fl - dir * rho).abs().max() < 1e-9 * (1.0 + rho));
        // (58): γ̂̇ = β ⊙ (1, ‖q‖, ‖u‖², ‖Ṡ‖‖u‖)·‖ε‖, never negative
        let beta = Vector4::from(ControllerKind::<f64>::paper_beta());
        let expected = beta.component_mul(&o_ra.regressor) * o_ra.eps.norm();
        prop_assert!((o_ra.gamma_dot - expected).abs().max() < 1e-12 * (1.0 + expected.abs().max()));
        prop_assert!(o_ra.gamma_dot.iter().all(|g| *g >= 0.0));
        // ‖q‖ uses wrapped angles
        let qw = Configuration::new(q[0], q[1], ttwr_core::math::wrap_angle(q[2]), ttwr_core::math::wrap_angle(q[3]));
        prop_assert!((o_ra.regressor[1] - qw.norm()).abs() < 1e-12);
    }
}

#[test]
fn lyapunov_v2_decreases_under_fldc_on_the_nominal_plant() {
    // Integrate the reduced u-dynamics with RK4 from ε(0) ≠ 0: V2 = ½εᵀε (53) must decay like e^{−2kt}.
    let c = controller(ControllerKind::Fldc);
    let m = *c.model();
    let mut q = state(&c, 3.0, 0.02, -0.02, 0.1, 0.05);
    let mut u = Velocity::new(0.0, 0.0);
    let mut t = 3.0;
    let dt = 1e-3;
    // (q, u) carried in a PlantState, its `nu` holding u: the one RK4 needs only + and ·h.
    let f = |t: f64, x: &PlantState<f64>| {
        let (q, u) = (&x.q, &x.nu);
        let out = c.update(t, q, u, &Vector4::zeros())?;
        let plant = Reduced::new(&m, q, u)?;
        Ok::<_, Error>(PlantState { q: plant.s * u, nu: plant.u_dot(u, &out.tau)? })
    };
    let v2 = |t: f64, q: &Configuration<f64>, u: &Velocity<f64>| {
        0.5 * c.update(t, q, u, &Vector4::zeros()).unwrap().eps.norm_squared()
    };
    let v2_0 = v2(t, &q, &u);
    for _ in 0..500 {
        let x = PlantState { q, nu: u };
        let next = rk4_step(&x, &f(t, &x).unwrap(), dt, &StepTimes::new(t, dt), f).unwrap();
        (q, u) = (next.q, next.nu);
        t += dt;
    }
    let ratio = v2(t, &q, &u) / v2_0;
    let expected = (-2.0 * 20.0 * 0.5f64).exp();
    assert!((ratio / expected - 1.0).abs() < 1e-4, "V2 ratio {ratio} vs e^(-2kt) {expected}");
}

#[test]
fn sampled_controller_advances_gamma_by_euler() {
    let c = controller(ControllerKind::rafldc_sat());
    let mut s = SampledController::new(c, 0.033, Vector4::zeros()).unwrap();
    let q = state(&c, 1.0, 0.1, 0.1, 0.2, 0.0);
    let u = Velocity::new(0.01, 0.0);
    let out = s.step(1.0, &q, &u).unwrap();
    assert!((s.gamma_hat() - out.gamma_dot * 0.033).abs().max() < 1e-15);
    assert!(out.gamma_dot.iter().all(|g| *g > 0.0));
    // a failing update leaves γ̂ alone
    let before = *s.gamma_hat();
    assert!(s.step(1.0, &Configuration::new(f64::NAN, 0.0, 0.0, 0.0), &u).is_err());
    assert_eq!(*s.gamma_hat(), before);
    assert_eq!(
        SampledController::new(c, 0.0, Vector4::zeros()).unwrap_err(),
        Error::InvalidParameter { name: "period_s" }
    );
}

#[test]
fn invalid_controller_configurations_are_named() {
    let flat = Trajectory::Paper(PaperPath::default());
    let mut cfg = ControllerConfig::paper(ControllerKind::rafldc_sat());
    cfg.params.d0_m = 0.04;
    assert_eq!(Controller::new(cfg, flat).unwrap_err(), Error::OffAxleModel);
    let mut cfg = ControllerConfig::paper(ControllerKind::Rafldc {
        beta: [1.0, -1.0, 0.0, 0.0],
        robust: RobustTerm::Sign,
    });
    assert_eq!(Controller::new(cfg, flat).unwrap_err(), Error::InvalidParameter { name: "beta[1]" });
    cfg.kind = ControllerKind::Rafldc { beta: [1.0; 4], robust: RobustTerm::BoundaryLayer { phi: 0.0 } };
    assert_eq!(Controller::new(cfg, flat).unwrap_err(), Error::InvalidParameter { name: "phi" });
    cfg.kind = ControllerKind::Fldc;
    cfg.k_dynamic = [20.0, f64::NAN];
    assert_eq!(Controller::new(cfg, flat).unwrap_err(), Error::InvalidParameter { name: "k_dynamic[1]" });
    cfg.k_dynamic = [20.0, 20.0];
    cfg.params.m1_kg = 0.0;
    assert_eq!(Controller::new(cfg, flat).unwrap_err(), Error::InvalidParameter { name: "m1_kg" });
    let c = controller(ControllerKind::rafldc_sign());
    let q = state(&c, 0.0, 0.0, 0.0, 0.0, 0.0);
    let nan_gamma = Vector4::new(0.0, f64::NAN, 0.0, 0.0);
    assert_eq!(
        c.update(0.0, &q, &Velocity::zeros(), &nan_gamma).unwrap_err(),
        Error::NonFinite { what: "gamma_hat" }
    );
}

#[test]
fn controller_f32_agrees_with_f64() {
    let c64 = controller(ControllerKind::rafldc_sat());
    let cfg32 = ControllerConfig::<f32>::paper(ControllerKind::rafldc_sat());
    let c32 = Controller::new(cfg32, Trajectory::Paper(PaperPath::<f32>::default())).unwrap();
    let mut worst = 0.0f64;
    for k in 0..200 {
        let t = k as f64 * 0.25;
        let s = (k as f64 * 0.7).sin();
        let q = state(&c64, t, 0.1 * s, -0.05 * s, 0.4 * s, 0.3 * s);
        let u = Velocity::new(0.05 + 0.02 * s, 0.3 * s);
        let g = Vector4::new(0.1, 0.2, 0.3, 0.4) * (1.0 + s);
        let o64 = c64.update(t, &q, &u, &g).unwrap();
        let o32 = c32.update(t as f32, &q.cast(), &u.cast(), &g.cast()).unwrap();
        for (a, b) in
            o64.tau.iter().chain(o64.gamma_dot.iter()).zip(o32.tau.iter().chain(o32.gamma_dot.iter()))
        {
            worst = worst.max((a - *b as f64).abs() / (1.0 + a.abs()));
        }
    }
    eprintln!("controller f32 vs f64 worst relative difference of tau, gamma_dot: {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
}

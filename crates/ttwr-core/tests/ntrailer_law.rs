//! The chain's cascade law: the tractor law's Lyapunov rate, the exact ν̇_c, the computed
//! torque, convergence from perturbed states, boundedness, its domain, and the goal:
//! N = 2 and N = 3 trailers track a lemniscate forward with an RMS lateral error of the last
//! trailer ≤ 10 mm over the last half (continuous and sampled at 33 ms, |τ| ≤ 1 N·m).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use nalgebra::{SVector, Vector2};
use ttwr_core::Error;
use ttwr_core::closed_loop::{FailureCause, RunFailure, Timing};
use ttwr_core::flat::{Circle, Lemniscate};
use ttwr_core::ntrailer::NTrailerModel;
use ttwr_core::ntrailer::dynamics::ChainReducedNu;
use ttwr_core::ntrailer::kinematics::ChainTrig;
use ttwr_core::ntrailer::law::{ChainController, ChainControllerConfig};
use ttwr_core::ntrailer::simulate::{ChainLoop, ChainMode, ChainState};
use ttwr_core::plant::{Divergence, DivergenceLimits};

/// The goal's figure-eight: half-width 1 m, one lap per 60 s (0.07–0.15 m/s, curvature up to 4.8 /m).
fn lemniscate() -> Lemniscate<f64> {
    Lemniscate { cx_m: 0.0, cy_m: 0.0, half_width_m: 1.0, rate_radps: 2.0 * core::f64::consts::PI / 60.0 }
}

fn controller<const N: usize, const D: usize>() -> ChainController<f64, N, D, Lemniscate<f64>> {
    ChainController::new(ChainControllerConfig::paper_chain(), lemniscate()).unwrap()
}

/// The reference's configuration at t = 0, displaced by (dx, dy), the tractor turned by dth0
/// and the last trailer by dth_n.
fn perturbed<const N: usize, const D: usize>(
    c: &ChainController<f64, N, D, Lemniscate<f64>>,
    [dx, dy, dth0, dth_n]: [f64; 4],
) -> ChainState<f64, D> {
    let mut q: SVector<f64, D> = c.reference(0.0).unwrap().q;
    q[0] += dx;
    q[1] += dy;
    q[D - 1] += dth0;
    q[2] += dth_n;
    ChainState { q, nu: Vector2::zeros() }
}

struct RunStats {
    rms_last_half_m: f64,
    final_lateral_m: f64,
    max_tau_nm: f64,
    max_hitch_rad: f64,
    failure: Option<RunFailure<f64>>,
}

fn run<const N: usize, const D: usize>(
    plant: &NTrailerModel<f64, N, D>,
    mode: ChainMode<f64>,
    x0: ChainState<f64, D>,
    duration_s: f64,
) -> RunStats {
    let c = controller::<N, D>();
    let lp =
        ChainLoop { plant, controller: &c, mode, tau_max_nm: Some(1.0), limits: DivergenceLimits::default() };
    let dt_s = 1e-3;
    let timing = Timing { dt_s, steps: (duration_s / dt_s).round() as u64 };
    let (mut sum, mut n, mut last) = (0.0, 0u64, 0.0);
    let (mut max_tau, mut max_hitch) = (0.0f64, 0.0f64);
    let end = lp
        .run(x0, timing, |s| -> Result<(), ()> {
            if s.t_s >= duration_s / 2.0 {
                sum += s.control.lateral_error_m.powi(2);
                n += 1;
            }
            last = s.control.lateral_error_m;
            max_tau = max_tau.max(s.control.tau.abs().max());
            let t = ChainTrig::new(&s.state.q);
            for k in 2..D - 1 {
                max_hitch = max_hitch.max(t.sp[k].atan2(t.cp[k]).abs());
            }
            Ok(())
        })
        .unwrap();
    RunStats {
        rms_last_half_m: (sum / n.max(1) as f64).sqrt(),
        final_lateral_m: last,
        max_tau_nm: max_tau,
        max_hitch_rad: max_hitch,
        failure: end.failure,
    }
}

fn goal<const N: usize, const D: usize>() {
    let c = controller::<N, D>();
    let x0 = perturbed(&c, [0.05, -0.03, 0.3, -0.2]);
    let nominal = NTrailerModel::<f64, N, D>::paper_chain();
    let mut heavy_params = *nominal.params();
    heavy_params.tractor.m_kg *= 1.5;
    for t in heavy_params.trailers.iter_mut() {
        t.m_kg *= 1.5;
    }
    let heavy = NTrailerModel::new(heavy_params).unwrap();
    for (label, plant) in [("nominal", &nominal), ("masses x1.5", &heavy)] {
        for mode in [ChainMode::Continuous, ChainMode::Sampled { period_s: 0.033 }] {
            let s = run(plant, mode, x0, 120.0);
            println!(
                "N = {N}, {label}, {mode:?}: RMS lateral error of the last trailer over 60-120 s = {:.3e} m, \
                 max |tau| = {:.3} N.m, max |psi| = {:.3} rad",
                s.rms_last_half_m, s.max_tau_nm, s.max_hitch_rad
            );
            assert_eq!(s.failure, None);
            assert!(s.rms_last_half_m <= 0.010, "N = {N} {label} {mode:?}: {} m", s.rms_last_half_m);
            assert!(s.max_hitch_rad < 1.5);
        }
    }
}

#[test]
fn two_trailers_track_a_lemniscate_within_10_mm() {
    goal::<2, 5>();
}

#[test]
fn three_trailers_track_a_lemniscate_within_10_mm() {
    goal::<3, 6>();
}

#[test]
fn every_chain_converges_from_perturbed_states_with_bounded_torque() {
    fn one<const N: usize, const D: usize>() {
        let c = controller::<N, D>();
        for p in [[0.1, 0.1, -0.5, 0.3], [-0.08, 0.05, 0.6, -0.4], [0.0, -0.12, 0.0, 0.5]] {
            let s = run(
                &NTrailerModel::<f64, N, D>::paper_chain(),
                ChainMode::Continuous,
                perturbed(&c, p),
                90.0,
            );
            assert_eq!(s.failure, None, "N = {N} from {p:?}");
            assert!(
                s.final_lateral_m.abs() < 1e-5,
                "N = {N} from {p:?}: final lateral error {}",
                s.final_lateral_m
            );
            assert!(s.max_tau_nm.is_finite() && s.max_hitch_rad < 1.5, "N = {N} from {p:?}");
        }
    }
    one::<1, 4>();
    one::<4, 7>();
    one::<5, 8>();
}

/// At a state driven by its own command (ν = ν_c), V̇ = −k_x e_x² − v_r k_θ sin²e_θ / k_y ≤ 0.
#[test]
fn the_tractor_law_decreases_its_lyapunov_function() {
    let c = controller::<3, 6>();
    let gains = ChainControllerConfig::<f64, 3>::paper_chain().gains;
    let h = 1e-6;
    for (t, p) in
        [(3.0, [0.1, -0.05, 0.4, 0.2]), (21.0, [-0.2, 0.1, -0.9, 0.0]), (40.0, [0.0, 0.3, 1.2, -0.3])]
    {
        let x = perturbed(&c, p);
        let out = c.update(t, &x.q, &x.nu).unwrap();
        let q_dot = c.model().s_nu(&ChainTrig::new(&x.q)) * out.nu_c;
        let v = |dt: f64| c.update(t + dt, &(x.q + q_dot * dt), &out.nu_c).unwrap().lyapunov;
        let v_dot_fd = (v(h) - v(-h)) / (2.0 * h);
        let (ex, et) = (out.e[0], out.e[2]);
        let expected = -gains.k_x_per_s * ex * ex
            - out.reference.v0r * gains.k_theta_per_m * et.sin().powi(2) / gains.k_y_per_m2;
        assert!((v_dot_fd - expected).abs() < 1e-6 * (1.0 + expected.abs()), "V' {v_dot_fd} vs {expected}");
        assert!(expected < 0.0);
    }
}

/// ν̇_c is the exact derivative of ν_c(t, q) along the actual motion q̇ = S_ν·ν (any ν), and the
/// computed torque makes the nominal chain accelerate at ν̇_c + K·ε.
#[test]
fn the_command_rate_is_exact_and_the_torque_realises_it() {
    let c = controller::<2, 5>();
    let h = 1e-6;
    for (t, p, nu) in [
        (5.0, [0.05, -0.02, 0.3, 0.1], Vector2::new(0.05, 0.4)),
        (33.0, [-0.1, 0.0, -0.2, 0.2], Vector2::new(0.2, -0.7)),
    ] {
        let x = perturbed(&c, p);
        let out = c.update(t, &x.q, &nu).unwrap();
        let q_dot = c.model().s_nu(&ChainTrig::new(&x.q)) * nu;
        let nu_c = |dt: f64| c.update(t + dt, &(x.q + q_dot * dt), &nu).unwrap().nu_c;
        let fd = (nu_c(h) - nu_c(-h)) / (2.0 * h);
        assert!((fd - out.dnu_c).norm() < 1e-6 * (1.0 + fd.norm()), "{fd} vs {}", out.dnu_c);
        let reduced = ChainReducedNu::new(c.model(), &ChainTrig::new(&x.q), &nu);
        let accel = reduced.nu_dot(&nu, &out.tau).unwrap();
        let wanted = out.dnu_c + out.eps * 20.0;
        assert!((accel - wanted).norm() < 1e-9 * (1.0 + wanted.norm()));
    }
}

#[test]
fn the_law_refuses_a_jackknife_and_bad_gains() {
    let c = controller::<2, 5>();
    let mut x = perturbed(&c, [0.0; 4]);
    x.q[3] = x.q[4] + 1.55; // trailer 1 at 1.55 rad to the tractor
    assert_eq!(c.update(1.0, &x.q, &x.nu).unwrap_err(), Error::HitchAngleLimit);
    x.q[0] = f64::NAN;
    assert_eq!(c.update(1.0, &x.q, &x.nu).unwrap_err(), Error::NonFinite { what: "chain state (q, nu)" });
    let mut cfg = ChainControllerConfig::<f64, 2>::paper_chain();
    cfg.gains.k_y_per_m2 = 0.0;
    let circle = Circle { cx_m: 0.0, cy_m: 0.0, radius_m: 1.0, rate_radps: 0.1, phase_rad: 0.0 };
    let err = ChainController::<f64, 2, 5, _>::new(cfg, circle).unwrap_err();
    assert_eq!(err, Error::InvalidParameter { name: "gains.k_y_per_m2" });
    let mut cfg = ChainControllerConfig::<f64, 2>::paper_chain();
    cfg.max_abs_hitch_rad = 2.0;
    let err = ChainController::<f64, 2, 5, _>::new(cfg, circle).unwrap_err();
    assert_eq!(err, Error::InvalidParameter { name: "max_abs_hitch_rad" });
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Over random times, perturbations and velocities: ν̇_c matches finite differences along
    /// q̇ = S_ν·ν, and with ν = ν_c the Lyapunov rate is the formula's (and ≤ 0).
    #[test]
    fn the_law_claims_hold_at_random_states(
        t in 0.0..120.0f64,
        dx in -0.2..0.2f64, dy in -0.2..0.2f64, dth0 in -1.0..1.0f64, dth_n in -0.5..0.5f64,
        v0 in -0.3..0.3f64, omega0 in -1.5..1.5f64,
    ) {
        let c = controller::<3, 6>();
        let gains = ChainControllerConfig::<f64, 3>::paper_chain().gains;
        let x = perturbed(&c, [dx, dy, dth0, dth_n]);
        let nu = Vector2::new(v0, omega0);
        let h = 1e-6;
        let out = c.update(t, &x.q, &nu).unwrap();
        let q_dot = c.model().s_nu(&ChainTrig::new(&x.q)) * nu;
        let nu_c = |dt: f64| c.update(t + dt, &(x.q + q_dot * dt), &nu).unwrap().nu_c;
        let fd = (nu_c(h) - nu_c(-h)) / (2.0 * h);
        proptest::prop_assert!((fd - out.dnu_c).norm() < 1e-5 * (1.0 + fd.norm()), "{} vs {}", fd, out.dnu_c);
        let q_dot_c = c.model().s_nu(&ChainTrig::new(&x.q)) * out.nu_c;
        let v = |dt: f64| c.update(t + dt, &(x.q + q_dot_c * dt), &out.nu_c).unwrap().lyapunov;
        let v_dot = (v(h) - v(-h)) / (2.0 * h);
        let (ex, et) = (out.e[0], out.e[2]);
        let expected =
            -gains.k_x_per_s * ex * ex - out.reference.v0r * gains.k_theta_per_m * et.sin().powi(2) / gains.k_y_per_m2;
        proptest::prop_assert!((v_dot - expected).abs() < 1e-6 * (1.0 + expected.abs()), "{} vs {}", v_dot, expected);
        proptest::prop_assert!(expected <= 0.0);
    }
}

/// The law in f32 (the embedded float) gives the f64 torque to single precision.
#[test]
fn f32_law_agrees_with_f64() {
    let c64 = controller::<2, 5>();
    let lem32 = Lemniscate {
        cx_m: 0.0f32,
        cy_m: 0.0,
        half_width_m: 1.0,
        rate_radps: 2.0 * core::f32::consts::PI / 60.0,
    };
    let c32: ChainController<f32, 2, 5, _> =
        ChainController::new(ChainControllerConfig::paper_chain(), lem32).unwrap();
    for (t, p) in [(2.0, [0.05, -0.03, 0.3, -0.2]), (47.0, [-0.1, 0.02, -0.4, 0.1])] {
        let x = perturbed(&c64, p);
        let nu = Vector2::new(0.08, 0.3);
        let tau64 = c64.update(t, &x.q, &nu).unwrap().tau;
        let tau32 = c32.update(t as f32, &x.q.map(|v| v as f32), &nu.map(|v| v as f32)).unwrap().tau;
        for k in 0..2 {
            assert!(
                (tau64[k] - f64::from(tau32[k])).abs() < 1e-4 * (1.0 + tau64[k].abs()),
                "{tau64} vs {tau32}"
            );
        }
    }
}

/// A chain that leaves the limits ends as the single trailer's runs do: a `Diverged` failure at
/// the end of the step that left them, with that step counted, and nothing after it observed.
#[test]
fn a_chain_beyond_its_limits_ends_as_diverged_at_the_step_that_left_them() {
    let plant = NTrailerModel::<f64, 2, 5>::paper_chain();
    let c = controller::<2, 5>();
    let mut x0 = perturbed(&c, [0.0; 4]);
    x0.q[0] = 0.5;
    let limits = DivergenceLimits { max_abs_position_m: 0.25, ..DivergenceLimits::default() };
    for mode in [ChainMode::Continuous, ChainMode::Sampled { period_s: 0.033 }] {
        let lp = ChainLoop { plant: &plant, controller: &c, mode, tau_max_nm: Some(1.0), limits };
        let timing = Timing { dt_s: 1e-3, steps: 100 };
        let mut observed = Vec::new();
        let end = lp.run(x0, timing, |s| -> Result<(), ()> {
            observed.push(s.t_s);
            Ok(())
        });
        let end = end.unwrap();
        let failure = end.failure.expect("the box of 0.25 m is left at once");
        assert_eq!(failure.t_s, timing.time_s(1), "{mode:?}");
        assert!(matches!(failure.cause, FailureCause::Diverged(Divergence::Position(_))), "{failure}");
        assert!(failure.to_string().starts_with("t = 0.001 s: diverged"), "{failure}");
        assert_eq!(end.steps_done, 1);
        assert_eq!(observed, [0.0], "only the start was observed");
    }
    // Within the default limits the same start runs to the end.
    let lp = ChainLoop {
        plant: &plant,
        controller: &c,
        mode: ChainMode::Continuous,
        tau_max_nm: Some(1.0),
        limits: DivergenceLimits::default(),
    };
    let end = lp.run(x0, Timing { dt_s: 1e-3, steps: 100 }, |_| -> Result<(), ()> { Ok(()) }).unwrap();
    assert_eq!((end.failure, end.steps_done), (None, 100));
}

//! The model against first principles: constraints, kinetic energy, virtual work, Lagrange's
//! equations and the energy balance, each computed independently and compared numerically.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Matrix4, Vector2, Vector4};
use proptest::prelude::*;
use ttwr_core::dynamics::{Reduced, ReducedNu, coriolis, input_matrix, mass_matrix, u_dot_from_nu};
use ttwr_core::kinematics::{
    Trig, constraint_matrix, nu_from_u, q_dot, s_dot, s_matrix, u_from_nu, u_from_wheel_rates,
    wheel_rates_from_u,
};
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::{Configuration, Velocity};

fn model_with_d0(d0: f64) -> Model<f64> {
    let mut p = VehicleParams::paper();
    p.d0_m = d0;
    p.a1_m = 0.03; // exercise the a1 terms too
    Model::new(p).unwrap()
}

fn e(th: f64) -> Vector2<f64> {
    Vector2::new(th.cos(), th.sin())
}

/// Centroids C0, C1 and axle midpoints P0, P1 from the geometry of ERRATA.
fn points(m: &Model<f64>, q: &Configuration<f64>) -> [Vector2<f64>; 4] {
    let p = m.params();
    let p1 = Vector2::new(q[0], q[1]);
    let h = p1 + e(q[2]) * p.d1_m;
    let p0 = h + e(q[3]) * p.d0_m;
    let c0 = p0 + e(q[3]) * p.a0_m;
    let c1 = p1 + e(q[2]) * p.a1_m;
    [c0, c1, p0, p1]
}

fn kinetic_energy(m: &Model<f64>, q: &Configuration<f64>, qd: &Configuration<f64>) -> f64 {
    let h = 1e-6;
    let [c0p, c1p, ..] = points(m, &(q + qd * h));
    let [c0m, c1m, ..] = points(m, &(q - qd * h));
    let v0 = (c0p - c0m) / (2.0 * h);
    let v1 = (c1p - c1m) / (2.0 * h);
    let p = m.params();
    0.5 * p.m0_kg * v0.norm_squared()
        + 0.5 * p.m1_kg * v1.norm_squared()
        + 0.5 * p.i0_kgm2 * qd[3] * qd[3]
        + 0.5 * p.i1_kgm2 * qd[2] * qd[2]
}

fn state() -> impl Strategy<Value = (Configuration<f64>, Velocity<f64>, f64)> {
    (
        -2.0..2.0f64,
        -2.0..2.0f64,
        -4.0..4.0f64,
        -1.3..1.3f64,
        -0.5..0.5f64,
        -3.0..3.0f64,
        prop_oneof![Just(0.0), 0.0..0.06f64],
    )
        .prop_map(|(x, y, th1, psi, u1, u2, d0)| {
            (Configuration::new(x, y, th1, th1 + psi), Velocity::new(u1, u2), d0)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_77a1), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn s_is_the_null_space_of_a((q, _, d0) in state()) {
        let m = model_with_d0(d0);
        let sa = s_matrix(&m, &q).unwrap().transpose() * constraint_matrix(&m, &q).transpose();
        prop_assert!(sa.abs().max() < 1e-12, "S^T A^T = {sa}");
    }

    #[test]
    fn kinematics_satisfy_no_side_slip_of_both_axles((q, u, d0) in state()) {
        // Independent of A: the velocities of P0 and P1 (by finite differences of the geometry)
        // must be along the tractor and trailer headings, and u1 the speed of P1.
        let m = model_with_d0(d0);
        let qd = q_dot(&m, &q, &u).unwrap();
        let h = 1e-6;
        let [_, _, p0p, p1p] = points(&m, &(q + qd * h));
        let [_, _, p0m, p1m] = points(&m, &(q - qd * h));
        let v0 = (p0p - p0m) / (2.0 * h);
        let v1 = (p1p - p1m) / (2.0 * h);
        let n = |th: f64| Vector2::new(-th.sin(), th.cos());
        prop_assert!(v0.dot(&n(q[3])).abs() < 1e-7);
        prop_assert!(v1.dot(&n(q[2])).abs() < 1e-7);
        prop_assert!((v1.dot(&e(q[2])) - u[0]).abs() < 1e-7);
    }

    #[test]
    fn mass_matrix_is_the_kinetic_energy((q, u, d0) in state(), w in -2.0..2.0f64) {
        let m = model_with_d0(d0);
        let qd = Configuration::new(u[0], -u[1], w, u[1]); // any q̇, constrained or not
        let mm = mass_matrix(&m, &q);
        let t_matrix = 0.5 * (qd.transpose() * mm * qd)[(0, 0)];
        prop_assert!((t_matrix - kinetic_energy(&m, &q, &qd)).abs() < 1e-8);
        prop_assert!((mm - mm.transpose()).abs().max() == 0.0);
        prop_assert!(mm.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn coriolis_follows_from_lagrange((q, u, d0) in state(), w in -2.0..2.0f64) {
        // C = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, with both derivatives by central differences.
        let m = model_with_d0(d0);
        let qd = Configuration::new(u[0], -u[1], w, u[1]);
        let h = 1e-6;
        let m_dot = (mass_matrix(&m, &(q + qd * h)) - mass_matrix(&m, &(q - qd * h))) / (2.0 * h);
        let mut grad = Vector4::zeros();
        for k in 0..4 {
            let mut dq = Configuration::zeros();
            dq[k] = h;
            let tp = (qd.transpose() * mass_matrix(&m, &(q + dq)) * qd)[(0, 0)];
            let tm = (qd.transpose() * mass_matrix(&m, &(q - dq)) * qd)[(0, 0)];
            grad[k] = 0.5 * (tp - tm) / (2.0 * h);
        }
        let expected = m_dot * qd - grad;
        let c = coriolis(&m, &q, &qd);
        prop_assert!((c - expected).abs().max() < 1e-7, "C = {c}, Lagrange = {expected}");
    }

    #[test]
    fn input_matrix_is_virtual_work_of_the_wheels((q, _, d0) in state()) {
        // Traction τ/r along e(θ0) at the contacts P0 ± b·n(θ0) (right wheel at −b·n).
        let m = model_with_d0(d0);
        let p = *m.params();
        let contacts = |q: &Configuration<f64>| {
            let [_, _, p0, _] = points(&m, q);
            let n = Vector2::new(-q[3].sin(), q[3].cos());
            [p0 - n * p.b_m, p0 + n * p.b_m]
        };
        let b = input_matrix(&m, &q);
        let h = 1e-6;
        for k in 0..4 {
            let mut dq = Configuration::zeros();
            dq[k] = h;
            let (cp, cm) = (contacts(&(q + dq)), contacts(&(q - dq)));
            for wheel in 0..2 {
                let jac = (cp[wheel] - cm[wheel]) / (2.0 * h);
                let expected = jac.dot(&e(q[3])) / p.r_m;
                prop_assert!((b[(k, wheel)] - expected).abs() < 1e-7, "B[{k},{wheel}]");
            }
        }
    }

    #[test]
    fn s_dot_is_the_derivative_of_s((q, u, d0) in state()) {
        let m = model_with_d0(d0);
        let qd = q_dot(&m, &q, &u).unwrap();
        let h = 1e-6;
        let fd = (s_matrix(&m, &(q + qd * h)).unwrap() - s_matrix(&m, &(q - qd * h)).unwrap()) / (2.0 * h);
        let analytic = s_dot(&m, &q, &u).unwrap();
        prop_assert!((analytic - fd).abs().max() < 1e-6 * (1.0 + analytic.abs().max()), "{analytic} vs {fd}");
    }

    #[test]
    fn energy_balance_along_reduced_dynamics((q, u, d0) in state(), tr in -1.0..1.0f64, tl in -1.0..1.0f64) {
        // d/dt(½ uᵀ M̄1 u) = uᵀ B̄ τ: checks M̄2 and C̄ against M̄1 (ERRATA facts).
        let m = model_with_d0(d0);
        let tau = Vector2::new(tr, tl);
        let energy = |q: &Configuration<f64>, u: &Velocity<f64>| {
            let r = Reduced::new(&m, q, u).unwrap();
            0.5 * (u.transpose() * r.m1bar * u)[(0, 0)]
        };
        let r = Reduced::new(&m, &q, &u).unwrap();
        let ud = r.u_dot(&u, &tau).unwrap();
        let qd = r.s * u;
        let h = 1e-6;
        let de = (energy(&(q + qd * h), &(u + ud * h)) - energy(&(q - qd * h), &(u - ud * h))) / (2.0 * h);
        let power = (u.transpose() * r.bbar * tau)[(0, 0)];
        prop_assert!((de - power).abs() < 1e-6 * (1.0 + power.abs()), "dE/dt = {de}, power = {power}");
    }

    #[test]
    fn nu_form_agrees_with_u_form((q, u, d0) in state(), tr in -1.0..1.0f64, tl in -1.0..1.0f64) {
        let m = model_with_d0(d0);
        let tau = Vector2::new(tr, tl);
        let nu = nu_from_u(&m, &q, &u).unwrap();
        prop_assert!((u_from_nu(&m, &q, &nu) - u).abs().max() < 1e-14);
        let t = Trig::new(&q);
        let rn = ReducedNu::from_trig(&m, &t, &nu);
        prop_assert!((rn.s_nu * nu - q_dot(&m, &q, &u).unwrap()).abs().max() < 1e-12);
        let nud = rn.nu_dot(&nu, &tau).unwrap();
        let ud = Reduced::new(&m, &q, &u).unwrap().u_dot(&u, &tau).unwrap();
        let ud_from_nu = u_dot_from_nu(&m, &t, &nu, &nud);
        prop_assert!((ud - ud_from_nu).abs().max() < 1e-9 * (1.0 + ud.abs().max()), "{ud} vs {ud_from_nu}");
    }

    #[test]
    fn inverse_dynamics_inverts_forward((q, u, d0) in state(), a1 in -1.0..1.0f64, a2 in -5.0..5.0f64) {
        let m = model_with_d0(d0);
        let r = Reduced::new(&m, &q, &u).unwrap();
        let ud = Vector2::new(a1, a2);
        let tau = r.torque(&u, &ud);
        prop_assert!((r.u_dot(&u, &tau).unwrap() - ud).abs().max() < 1e-9);
        let d = r.dagger();
        let tau30 = d.m1dag * ud + d.m2dag * u + d.cdag;
        prop_assert!((tau30 - tau).abs().max() < 1e-12);
        // (33): with a disturbance D the same acceleration needs τ + D
        let dist = Vector2::new(0.3 * a1, -0.2 * a2);
        prop_assert!((r.u_dot_disturbed(&u, &(tau + dist), &dist).unwrap() - ud).abs().max() < 1e-9);
    }

    #[test]
    fn wheel_rates_round_trip((q, u, d0) in state()) {
        let m = model_with_d0(d0);
        let wr = wheel_rates_from_u(&m, &q, &u).unwrap();
        prop_assert!((u_from_wheel_rates(&m, &q, &wr) - u).abs().max() < 1e-12);
    }
}

#[test]
fn reduced_model_has_the_errata_closed_form_on_axle() {
    // With d0 = 0: M̄1 = diag(m0 + m1 + I_θ1 tan²ψ / d², I_θ0), B̄ = (1/r)[[sec ψ, sec ψ], [b, −b]].
    let m = Model::<f64>::paper();
    let p = *m.params();
    for &(th1, psi) in &[(0.3, 0.0), (-2.0, 0.7), (1.1, -1.2), (3.0, 0.25)] {
        let q = Configuration::new(0.1, -0.2, th1, th1 + psi);
        let r = Reduced::new(&m, &q, &Velocity::new(0.05, 0.3)).unwrap();
        let tp = f64::tan(psi);
        let expected_m1 = nalgebra::Matrix2::new(
            p.m0_kg + p.m1_kg + m.inertia_theta1() * tp * tp / (p.d1_m * p.d1_m),
            0.0,
            0.0,
            m.inertia_theta0(),
        );
        assert!((r.m1bar - expected_m1).abs().max() < 1e-12, "{}", r.m1bar);
        let sec = 1.0 / psi.cos();
        let expected_b = nalgebra::Matrix2::new(sec, sec, p.b_m, -p.b_m) / p.r_m;
        assert!((r.bbar - expected_b).abs().max() < 1e-12);
    }
    // And the paper's printed inertia constants of (26).
    assert!((m.inertia_theta1() - (0.9 * 0.17 * 0.17 + 0.00078)).abs() < 1e-15);
    assert!((m.inertia_theta0() - (0.9 * 0.029 * 0.029 + 0.0035)).abs() < 1e-15);
    let mm: Matrix4<f64> = mass_matrix(&m, &Configuration::new(0.0, 0.0, 0.0, 0.0));
    assert!((mm[(0, 2)]).abs() < 1e-15 && (mm[(1, 2)] - 0.9 * 0.17).abs() < 1e-15);
}

#[test]
fn u_coordinates_report_the_jackknife_singularity() {
    let m = Model::<f64>::paper();
    let q = Configuration::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    assert_eq!(s_matrix(&m, &q).unwrap_err(), ttwr_core::Error::HitchAngleLimit);
    assert!(Reduced::new(&m, &q, &Velocity::new(0.1, 0.0)).is_err());
    // while the ν-form stays regular there
    let rn = ReducedNu::new(&m, &q, &Vector2::new(0.1, 0.2));
    let nud = rn.nu_dot(&Vector2::new(0.1, 0.2), &Vector2::new(0.1, -0.1)).unwrap();
    assert!(nud.iter().all(|v| v.is_finite()));
}

//! The chain model against first principles and against the single-trailer model: the
//! constraints (SᵀAᵀ = 0), M as the Hessian of the bodies' kinetic energy, C from Lagrange's
//! equations, B from the wheels' virtual power, Ṡ by finite differences, the energy balance,
//! f32 against f64, and N = 1 reducing exactly to `dynamics`/`kinematics`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use nalgebra::{SMatrix, SVector, Vector2};
use proptest::prelude::*;
use ttwr_core::closed_loop::Timing;
use ttwr_core::dynamics::{Reduced, ReducedNu, coriolis, input_matrix, mass_matrix};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::kinematics::{Trig, constraint_matrix, s_dot, s_matrix, s_nu_matrix};
use ttwr_core::model::Model;
use ttwr_core::ntrailer::dynamics::{ChainReducedNu, ChainReducedU};
use ttwr_core::ntrailer::kinematics::ChainTrig;
use ttwr_core::ntrailer::simulate::{ChainState, chain_rate};
use ttwr_core::ntrailer::{NTrailerModel, NTrailerParams, TractorBody, TrailerBody, theta_index};
use ttwr_core::params::VehicleParams;
use ttwr_core::{Configuration, Error, Velocity};

/// A chain with every body different (and off-centre centroids), so that no term hides.
fn uneven<const N: usize, const D: usize>() -> NTrailerModel<f64, N, D> {
    let trailers = core::array::from_fn(|i| TrailerBody {
        m_kg: 0.33 + 0.07 * i as f64,
        i_kgm2: 0.00078 + 0.0002 * i as f64,
        length_m: 0.17 + 0.03 * i as f64,
        a_m: 0.02 - 0.015 * i as f64,
    });
    let tractor = TractorBody { m_kg: 0.9, i_kgm2: 0.0035, a_m: 0.029, r_m: 0.026, b_m: 0.0595 };
    NTrailerModel::new(NTrailerParams { tractor, trailers }).unwrap()
}

fn e(th: f64) -> Vector2<f64> {
    Vector2::new(th.cos(), th.sin())
}

/// Every body's centroid from the geometry alone (no model code): P_N = (x, y),
/// P_{i−1} = P_i + L_i e(θ_i), C_i = P_i + a_i e(θ_i). Body 0 first.
fn centroids<const N: usize, const D: usize>(
    m: &NTrailerModel<f64, N, D>,
    q: &SVector<f64, D>,
) -> Vec<Vector2<f64>> {
    let p = m.params();
    let mut axle = vec![Vector2::zeros(); N + 1];
    axle[N] = Vector2::new(q[0], q[1]);
    for i in (1..=N).rev() {
        axle[i - 1] = axle[i] + e(q[theta_index(N, i)]) * p.trailers[i - 1].length_m;
    }
    (0..=N)
        .map(|i| {
            let a = if i == 0 { p.tractor.a_m } else { p.trailers[i - 1].a_m };
            axle[i] + e(q[theta_index(N, i)]) * a
        })
        .collect()
}

/// T = Σ ½ m_i |v_Ci|² + ½ I_i θ̇_i², the velocities by central differences of the positions.
fn kinetic_energy<const N: usize, const D: usize>(
    m: &NTrailerModel<f64, N, D>,
    q: &SVector<f64, D>,
    qd: &SVector<f64, D>,
) -> f64 {
    let h = 1e-6;
    let (cp, cm) = (centroids(m, &(q + qd * h)), centroids(m, &(q - qd * h)));
    let p = m.params();
    (0..=N)
        .map(|i| {
            let (mass, inertia) = if i == 0 {
                (p.tractor.m_kg, p.tractor.i_kgm2)
            } else {
                (p.trailers[i - 1].m_kg, p.trailers[i - 1].i_kgm2)
            };
            let v = (cp[i] - cm[i]) / (2.0 * h);
            let w = qd[theta_index(N, i)];
            0.5 * mass * v.norm_squared() + 0.5 * inertia * w * w
        })
        .sum()
}

fn config<const D: usize>(seed: &[f64]) -> SVector<f64, D> {
    SVector::from_fn(|k, _| seed[k % seed.len()] * (1.0 + 0.1 * k as f64))
}

fn chain_state<const D: usize>(angles: &[f64], hitch: &[f64]) -> SVector<f64, D> {
    // Headings from the tractor back, each hitch angle a small step: a plausible chain.
    let mut q = SVector::<f64, D>::zeros();
    q[0] = angles[0];
    q[1] = angles[1];
    q[D - 1] = angles[2];
    for k in (2..D - 1).rev() {
        q[k] = q[k + 1] - hitch[(D - 1 - k) % hitch.len()];
    }
    q
}

fn check_model<const N: usize, const D: usize>(q: &SVector<f64, D>, nu: &Vector2<f64>) {
    let m = uneven::<N, D>();
    let t = ChainTrig::new(q);
    // SᵀAᵀ = 0 for every body's constraint, in both forms of S.
    let s_nu = m.s_nu(&t);
    let s = m.s_matrix(&t).unwrap();
    for body in 0..=N {
        let a = m.constraint_row(q, body).unwrap();
        let scale = 1.0 + a.norm();
        assert!((s_nu.transpose() * a).norm() < 1e-13 * scale, "N={N} body {body}: S_nu^T a");
        assert!((s.transpose() * a).norm() < 1e-12 * scale * (1.0 + s.norm()), "N={N} body {body}: S^T a");
    }
    assert!(m.constraint_row(q, N + 1).is_none());
    // M is the Hessian of the bodies' kinetic energy in q̇.
    let mass = m.mass_matrix(&t);
    let h = 1e-3;
    let basis = |i: usize| SVector::<f64, D>::from_fn(|k, _| if k == i { 1.0 } else { 0.0 });
    for i in 0..D {
        for j in 0..D {
            let (ei, ej) = (basis(i) * h, basis(j) * h);
            let zero = SVector::<f64, D>::zeros();
            let fd = (kinetic_energy(&m, q, &(ei + ej))
                - kinetic_energy(&m, q, &(ei - ej))
                - kinetic_energy(&m, q, &(ej - ei))
                + kinetic_energy(&m, q, &(zero - ei - ej)))
                / (4.0 * h * h);
            assert!((fd - mass[(i, j)]).abs() < 1e-6, "N={N} M[{i},{j}] = {} vs FD {fd}", mass[(i, j)]);
        }
    }
    // C from Lagrange's equations: C = Ṁ q̇ − ∂T/∂q (by central differences in q).
    let qd = s_nu * nu + SVector::<f64, D>::from_fn(|k, _| 0.3 * ((k as f64) - 1.5));
    let hq = 1e-6;
    let m_dot = (m.mass_matrix(&ChainTrig::new(&(q + qd * hq)))
        - m.mass_matrix(&ChainTrig::new(&(q - qd * hq))))
        / (2.0 * hq);
    let dt_dq = SVector::<f64, D>::from_fn(|k, _| {
        let dk = basis(k) * hq;
        let tp = m.kinetic_energy(&ChainTrig::new(&(q + dk)), &qd);
        let tm = m.kinetic_energy(&ChainTrig::new(&(q - dk)), &qd);
        (tp - tm) / (2.0 * hq)
    });
    let c_fd = m_dot * qd - dt_dq;
    let c = m.coriolis(&t, &qd);
    assert!((c - c_fd).norm() < 1e-7 * (1.0 + c.norm()), "N={N} C {c} vs FD {c_fd}");
    // B from the wheels' virtual power: F = τ/r along e(θ0) at P0 ∓ b n(θ0) (right, left).
    let wheel = |q: &SVector<f64, D>, side: f64| {
        let [x, y, th] = m.body_pose(q, 0).unwrap();
        Vector2::new(x, y) - Vector2::new(-th.sin(), th.cos()) * (side * m.params().tractor.b_m)
    };
    let tau = Vector2::new(0.3, -0.7);
    let th0 = q[D - 1];
    let mut power = 0.0;
    for (side, torque) in [(1.0, tau[0]), (-1.0, tau[1])] {
        let v = (wheel(&(q + qd * hq), side) - wheel(&(q - qd * hq), side)) / (2.0 * hq);
        power += v.dot(&(e(th0) * (torque / m.params().tractor.r_m)));
    }
    let b_power = qd.dot(&(m.input_matrix(&t) * tau));
    assert!((power - b_power).abs() < 1e-8, "N={N} virtual power {power} vs {b_power}");
    // Ṡ_ν and Ṡ by central differences along q̇ = S_ν ν (ν held).
    let q_dot = s_nu * nu;
    let fd_s_nu = (m.s_nu(&ChainTrig::new(&(q + q_dot * hq))) - m.s_nu(&ChainTrig::new(&(q - q_dot * hq))))
        / (2.0 * hq);
    let sd_nu = m.s_nu_dot(&t, &m.rates(&t, nu));
    assert!((fd_s_nu - sd_nu).norm() < 1e-7, "N={N} S_nu dot");
    let u = Vector2::new(m.last_speed_ratio(&t) * nu[0], nu[1]);
    let fd_s = (m.s_matrix(&ChainTrig::new(&(q + q_dot * hq))).unwrap()
        - m.s_matrix(&ChainTrig::new(&(q - q_dot * hq))).unwrap())
        / (2.0 * hq);
    let sd = m.s_dot(&t, &u).unwrap();
    assert!((fd_s - sd).norm() < 1e-6 * (1.0 + sd.norm()), "N={N} S dot");
    // The two forms describe the same motion: S·u = S_ν·ν, and the rates agree with S_ν.
    assert!((s * u - q_dot).norm() < 1e-12 * (1.0 + q_dot.norm()));
    let rates = m.rates(&t, nu);
    for k in 2..D {
        assert!((rates.theta_dot[k] - q_dot[k]).abs() < 1e-13 * (1.0 + q_dot.norm()));
    }
    // M̄1 of both forms is symmetric positive definite; ReducedU is ReducedNu through J.
    let rn = ChainReducedNu::new(&m, &t, nu);
    let ru = ChainReducedU::new(&m, &t, &u).unwrap();
    assert!((rn.m1bar - rn.m1bar.transpose()).norm() < 1e-14 && rn.m1bar.determinant() > 0.0);
    let j = nalgebra::Matrix2::new(m.last_speed_ratio(&t), 0.0, 0.0, 1.0);
    assert!((j.transpose() * ru.m1bar * j - rn.m1bar).norm() < 1e-12);
    assert!((j.transpose() * ru.bbar - rn.bbar).norm() < 1e-12);
}

#[test]
fn every_chain_matches_first_principles() {
    let q_seeds: [&[f64]; 3] = [&[0.3, -0.2, 0.7], &[-1.1, 0.4, 2.9], &[0.05, 1.3, -2.2]];
    let hitches: [&[f64]; 3] = [&[0.3, -0.5, 0.2], &[-0.9, 0.1], &[1.2, -1.0, 0.6, 0.4, -0.3]];
    for (seed, hitch) in q_seeds.iter().zip(hitches) {
        let nu = Vector2::new(0.13, -0.8);
        check_model::<1, 4>(&chain_state(seed, hitch), &nu);
        check_model::<2, 5>(&chain_state(seed, hitch), &nu);
        check_model::<3, 6>(&chain_state(seed, hitch), &nu);
        check_model::<4, 7>(&chain_state(seed, hitch), &nu);
        check_model::<5, 8>(&chain_state(seed, hitch), &nu);
    }
    // An arbitrary (not chain-like) configuration too.
    check_model::<3, 6>(&config(&[0.4, -0.3, 1.9, -0.6]), &Vector2::new(-0.2, 0.5));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// SᵀAᵀ = 0 and a positive-definite M̄1 over random states of every N.
    #[test]
    fn constraints_and_reduced_inertia_hold_everywhere(
        x in -5.0..5.0f64, y in -5.0..5.0f64, th in -4.0..4.0f64,
        h1 in -1.4..1.4f64, h2 in -1.4..1.4f64, h3 in -1.4..1.4f64, h4 in -1.4..1.4f64, h5 in -1.4..1.4f64,
        v0 in -1.0..1.0f64, omega0 in -3.0..3.0f64,
    ) {
        let hitch = [h1, h2, h3, h4, h5];
        fn one<const N: usize, const D: usize>(q: &SVector<f64, D>, nu: &Vector2<f64>) -> Result<(), TestCaseError> {
            let m = uneven::<N, D>();
            let t = ChainTrig::new(q);
            let s_nu = m.s_nu(&t);
            for body in 0..=N {
                let a = m.constraint_row(q, body).unwrap();
                prop_assert!((s_nu.transpose() * a).norm() < 1e-12);
            }
            let rn = ChainReducedNu::new(&m, &t, nu);
            prop_assert!(rn.m1bar[(0, 0)] > 0.0 && rn.m1bar.determinant() > 0.0);
            prop_assert!((rn.m1bar - rn.m1bar.transpose()).norm() < 1e-13);
            Ok(())
        }
        let nu = Vector2::new(v0, omega0);
        one::<1, 4>(&chain_state(&[x, y, th], &hitch), &nu)?;
        one::<3, 6>(&chain_state(&[x, y, th], &hitch), &nu)?;
        one::<5, 8>(&chain_state(&[x, y, th], &hitch), &nu)?;
    }

    /// N = 1 is the single-trailer model of `dynamics` and `kinematics`, to round-off.
    #[test]
    fn one_trailer_is_the_single_trailer_model(
        x in -3.0..3.0f64, y in -3.0..3.0f64, th1 in -4.0..4.0f64, psi in -1.4..1.4f64,
        u1 in -0.5..0.5f64, u2 in -2.0..2.0f64, a1 in -0.05..0.05f64,
    ) {
        let mut p = VehicleParams::paper();
        p.a1_m = a1;
        let single = Model::new(p).unwrap();
        let chain: NTrailerModel<f64, 1, 4> = NTrailerModel::new(NTrailerParams::from_single(&p)).unwrap();
        let q = Configuration::new(x, y, th1, th1 + psi);
        let t = ChainTrig::new(&q);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()));
        let same4 = |a: &SMatrix<f64, 4, 4>, b: &SMatrix<f64, 4, 4>| a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y));
        let same42 = |a: &SMatrix<f64, 4, 2>, b: &SMatrix<f64, 4, 2>| a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y));
        let same22 = |a: &SMatrix<f64, 2, 2>, b: &SMatrix<f64, 2, 2>| a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y));
        let u = Velocity::new(u1, u2);
        let q_dot = s_matrix(&single, &q).unwrap() * u;
        prop_assert!(same4(&chain.mass_matrix(&t), &mass_matrix(&single, &q)));
        let c_chain = chain.coriolis(&t, &q_dot);
        let c_single = coriolis(&single, &q, &q_dot);
        prop_assert!(c_chain.iter().zip(c_single.iter()).all(|(a, b)| close(*a, *b)));
        prop_assert!(same42(&chain.input_matrix(&t), &input_matrix(&single, &q)));
        prop_assert!(same42(&chain.s_matrix(&t).unwrap(), &s_matrix(&single, &q).unwrap()));
        prop_assert!(same42(&chain.s_dot(&t, &u).unwrap(), &s_dot(&single, &q, &u).unwrap()));
        prop_assert!(same42(&chain.s_nu(&t), &s_nu_matrix(&single, &Trig::new(&q))));
        let a = constraint_matrix(&single, &q);
        for body in 0..=1 {
            let row = chain.constraint_row(&q, body).unwrap();
            prop_assert!((0..4).all(|k| close(row[k], a[(body, k)])));
        }
        let ru = ChainReducedU::new(&chain, &t, &u).unwrap();
        let r = Reduced::new(&single, &q, &u).unwrap();
        prop_assert!(same22(&ru.m1bar, &r.m1bar) && same22(&ru.m2bar, &r.m2bar) && same22(&ru.bbar, &r.bbar));
        prop_assert!(close(ru.cbar[0], r.cbar[0]) && close(ru.cbar[1], r.cbar[1]));
        let nu = Vector2::new(u1, u2);
        let rn = ChainReducedNu::new(&chain, &t, &nu);
        let rs = ReducedNu::new(&single, &q, &nu);
        prop_assert!(same22(&rn.m1bar, &rs.m1bar) && same22(&rn.m2bar, &rs.m2bar) && same22(&rn.bbar, &rs.bbar));
        prop_assert!(close(rn.cbar[0], rs.cbar[0]) && close(rn.cbar[1], rs.cbar[1]));
    }
}

/// dE/dt = q̇ᵀBτ: the kinetic energy gained over a forced run equals the work of the wheel
/// torques (constraint forces do no work); unforced, the energy is constant.
fn energy_balance<const N: usize, const D: usize>() {
    let m = uneven::<N, D>();
    let h = 1e-4;
    let steps = 20_000u64;
    let timing = Timing { dt_s: h, steps };
    let torque = |t: f64| Vector2::new(0.02 * (1.3 * t).sin() + 0.01, 0.015 * (0.7 * t).cos() - 0.005);
    let energy = |x: &ChainState<f64, D>| {
        m.kinetic_energy(&ChainTrig::new(&x.q), &(m.s_nu(&ChainTrig::new(&x.q)) * x.nu))
    };
    let power = |t: f64, x: &ChainState<f64, D>| {
        let tr = ChainTrig::new(&x.q);
        (m.s_nu(&tr) * x.nu).dot(&(m.input_matrix(&tr) * torque(t)))
    };
    for forced in [false, true] {
        let mut x =
            ChainState { q: chain_state(&[0.1, -0.2, 0.4], &[0.3, -0.2]), nu: Vector2::new(0.1, 0.4) };
        let e0 = energy(&x);
        let mut work = 0.0;
        let tau_at = |t: f64| if forced { torque(t) } else { Vector2::zeros() };
        for k in 0..steps {
            let times = StepTimes::new(timing.time_s(k), h);
            let rate = |t: f64, s: &ChainState<f64, D>| chain_rate(&m, s, &ChainTrig::new(&s.q), &tau_at(t));
            let k1 = rate(times.start_s, &x).unwrap();
            // Simpson's rule for the work over the step, on the RK4 stages' states.
            let p0 = if forced { power(times.start_s, &x) } else { 0.0 };
            let next = rk4_step(&x, &k1, h, &times, rate).unwrap();
            let mid = ChainState { q: (x.q + next.q) * 0.5, nu: (x.nu + next.nu) * 0.5 };
            let (pm, p1) =
                if forced { (power(times.mid_s, &mid), power(times.end_s, &next)) } else { (0.0, 0.0) };
            work += h / 6.0 * (p0 + 4.0 * pm + p1);
            x = next;
        }
        let gained = energy(&x) - e0;
        let tolerance = 1e-7 * (e0 + work.abs());
        assert!(
            (gained - work).abs() < tolerance.max(1e-10),
            "N={N} forced={forced}: ΔE {gained} vs work {work}"
        );
        if forced {
            assert!(work.abs() > 1e-4, "the forced run must do work ({work})");
        }
    }
}

#[test]
fn energy_balance_holds_for_every_n() {
    energy_balance::<1, 4>();
    energy_balance::<3, 6>();
    energy_balance::<5, 8>();
}

#[test]
fn f32_agrees_with_f64() {
    let q64 = chain_state::<6>(&[0.2, -0.4, 1.1], &[0.3, -0.4, 0.25]);
    let q32: SVector<f32, 6> = q64.map(|v| v as f32);
    let m64 = NTrailerModel::<f64, 3, 6>::paper_chain();
    let m32 = NTrailerModel::<f32, 3, 6>::paper_chain();
    let nu64 = Vector2::new(0.12, -0.4);
    let r64 = ChainReducedNu::new(&m64, &ChainTrig::new(&q64), &nu64);
    let r32 = ChainReducedNu::new(&m32, &ChainTrig::new(&q32), &nu64.map(|v| v as f32));
    let tau = Vector2::new(0.05, 0.02);
    let a64 = r64.nu_dot(&nu64, &tau).unwrap();
    let a32 = r32.nu_dot(&nu64.map(|v| v as f32), &tau.map(|v| v as f32)).unwrap();
    for k in 0..2 {
        assert!((a64[k] - a32[k] as f64).abs() < 1e-4 * (1.0 + a64[k].abs()), "{a64} vs {a32}");
    }
    assert!((r64.m1bar - r32.m1bar.map(|v| v as f64)).norm() < 1e-5);
}

#[test]
fn invalid_parameters_are_named_and_shape_is_checked() {
    let mut p = NTrailerParams::<f64, 3>::paper_chain();
    p.trailers[2].length_m = 0.0;
    assert_eq!(
        NTrailerModel::<f64, 3, 6>::new(p).unwrap_err(),
        Error::InvalidParameter { name: "trailers[2].length_m" }
    );
    let mut p = NTrailerParams::<f64, 2>::paper_chain();
    p.trailers[1].a_m = f64::NAN;
    assert_eq!(
        NTrailerModel::<f64, 2, 5>::new(p).unwrap_err(),
        Error::InvalidParameter { name: "trailers[1].a_m" }
    );
    let mut p = NTrailerParams::<f64, 1>::paper_chain();
    p.tractor.b_m = -1.0;
    assert_eq!(
        NTrailerModel::<f64, 1, 4>::new(p).unwrap_err(),
        Error::InvalidParameter { name: "tractor.b_m" }
    );
    // The u-form refuses a jackknifed trailer; the ν-form stays regular there.
    let m = NTrailerModel::<f64, 2, 5>::paper_chain();
    let mut q = SVector::<f64, 5>::zeros();
    q[3] = core::f64::consts::FRAC_PI_2; // trailer 1 at right angles to trailer 2
    let t = ChainTrig::new(&q);
    assert_eq!(m.s_matrix(&t).unwrap_err(), Error::HitchAngleLimit);
    assert!(m.s_nu(&t).iter().all(|v| v.is_finite()));
}

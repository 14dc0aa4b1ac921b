//! The chain's LQ law (reversing; docs/ntrailer.md, "Reversing"): the Riccati solver, the
//! error linearisation and the exact ż by finite differences, the LQ cost decreasing along the
//! loop, the rest-to-rest time law and the timed reference, the hitch governor, f32 against
//! f64, and the goals: N = 2 and 3 trailers backing around a circle of R = 1.5 m at
//! 0.1 m/s (RMS lateral error of the last trailer over the last 10 s ≤ 10 mm and 20 mm,
//! |ψ| ≤ 0.7 rad, |τ| ≤ 1 N·m, both modes), and N = 2 backing into a bay (≤ 2 cm, 2°).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use nalgebra::{SMatrix, SVector, Vector2};
use proptest::prelude::*;
use ttwr_core::Error;
use ttwr_core::closed_loop::{RunFailure, Timing};
use ttwr_core::flat::Circle;
use ttwr_core::math::care::solve_care;
use ttwr_core::ntrailer::flat::{ChainReference, ChainReferenceConfig};
use ttwr_core::ntrailer::kinematics::ChainTrig;
use ttwr_core::ntrailer::lq_error::{chain_error, chain_error_rate, error_linearisation};
use ttwr_core::ntrailer::lq_law::{ChainLqConfig, ChainLqController};
use ttwr_core::ntrailer::simulate::{ChainLoop, ChainMode, ChainState};
use ttwr_core::ntrailer::source::{ChainReferenceSource, FlatReference};
use ttwr_core::ntrailer::timed_path::{RestToRest, TimedPath};
use ttwr_core::ntrailer::{NTrailerModel, NTrailerParams};
use ttwr_core::plant::DivergenceLimits;
use ttwr_core::reference::Direction;
use ttwr_core::s_curve::SCurve;

const SAMPLED: ChainMode<f64> = ChainMode::Sampled { period_s: 0.033 };

/// The goal's circle: R = 1.5 m at 0.1 m/s, the last trailer backing around it.
fn circle() -> Circle<f64> {
    Circle { cx_m: 0.0, cy_m: 0.0, radius_m: 1.5, rate_radps: 0.1 / 1.5, phase_rad: 0.0 }
}

fn backing(flat: Circle<f64>) -> FlatReference<f64, Circle<f64>> {
    FlatReference {
        flat,
        config: ChainReferenceConfig { min_speed_mps: 1e-3, direction: Direction::Reverse },
    }
}

/// `reverse-park`'s S as a path in the longitudinal distance: 0.25 m straight, 0.6 m to the
/// right (of the direction of travel, −x) over 1.2 m, 0.3 m straight into the bay at
/// (−1.75, −0.6), driven at 5 cm/s with 4 s ramps from rest to rest.
fn park() -> TimedPath<f64, SCurve<f64>> {
    let path = SCurve {
        x0_m: 0.0,
        y0_m: 0.0,
        heading_rad: core::f64::consts::PI,
        speed_mps: 1.0,
        lead_in_s: 0.25,
        length_m: 1.2,
        offset_m: 0.6,
    };
    TimedPath {
        path,
        start: 0.0,
        time_law: RestToRest { start_s: 0.0, length: 1.75, rate_per_s: 0.05, ramp_s: 4.0 },
        direction: Direction::Reverse,
    }
}

fn heavier<const N: usize, const D: usize>(factor: f64) -> NTrailerModel<f64, N, D> {
    let mut p = NTrailerParams::<f64, N>::paper_chain();
    p.tractor.m_kg *= factor;
    p.tractor.i_kgm2 *= factor;
    for t in &mut p.trailers {
        t.m_kg *= factor;
        t.i_kgm2 *= factor;
    }
    NTrailerModel::new(p).unwrap()
}

struct RunStats<const D: usize> {
    rms_tail_m: f64,
    max_hitch_rad: f64,
    max_tau_nm: f64,
    last_q: SVector<f64, D>,
    failure: Option<RunFailure<f64>>,
}

/// Runs from the reference at t = 0 displaced by (dx, dy, dθ0, dθ_N), at rest, |τ| ≤ 1 N·m.
fn run<const N: usize, const D: usize, S: ChainReferenceSource<f64, N, D>>(
    c: &ChainLqController<f64, N, D, S>,
    plant: &NTrailerModel<f64, N, D>,
    mode: ChainMode<f64>,
    [dx, dy, dth0, dth_n]: [f64; 4],
    duration_s: f64,
) -> RunStats<D> {
    let mut q = c.reference(0.0).unwrap().chain.q;
    q[0] += dx;
    q[1] += dy;
    q[D - 1] += dth0;
    q[2] += dth_n;
    let lp =
        ChainLoop { plant, controller: c, mode, tau_max_nm: Some(1.0), limits: DivergenceLimits::default() };
    let dt_s = 1e-3;
    let timing = Timing { dt_s, steps: (duration_s / dt_s).round() as u64 };
    let (mut sum, mut n) = (0.0, 0u64);
    let (mut max_tau, mut max_hitch, mut last_q) = (0.0f64, 0.0f64, q);
    let end = lp
        .run(ChainState { q, nu: Vector2::zeros() }, timing, |s| -> Result<(), ()> {
            if s.t_s >= duration_s - 10.0 {
                sum += s.control.lateral_error_m.powi(2);
                n += 1;
            }
            max_tau = max_tau.max(s.tau_applied.abs().max());
            let t = ChainTrig::new(&s.state.q);
            for k in 2..D - 1 {
                max_hitch = max_hitch.max(t.sp[k].atan2(t.cp[k]).abs());
            }
            last_q = s.state.q;
            Ok(())
        })
        .unwrap();
    RunStats {
        rms_tail_m: (sum / n.max(1) as f64).sqrt(),
        max_hitch_rad: max_hitch,
        max_tau_nm: max_tau,
        last_q,
        failure: end.failure,
    }
}

/// The circle goal for N trailers: both modes, nominal and with every mass and inertia × 1.5.
fn circle_goal<const N: usize, const D: usize>(limit_m: f64) {
    let c = ChainLqController::<f64, N, D, _>::new(ChainLqConfig::paper_chain(), backing(circle())).unwrap();
    for factor in [1.0, 1.5] {
        let plant = heavier::<N, D>(factor);
        for mode in [ChainMode::Continuous, SAMPLED] {
            let s = run(&c, &plant, mode, [0.05, -0.03, 0.1, 0.05], 60.0);
            println!(
                "N = {N}, masses x {factor}, {mode:?}: RMS lateral (50-60 s) {:.2e} m, max |psi| {:.3} rad, max |tau| {:.3} N.m",
                s.rms_tail_m, s.max_hitch_rad, s.max_tau_nm
            );
            assert!(s.failure.is_none(), "{:?}", s.failure);
            assert!(s.rms_tail_m <= limit_m, "RMS {} m", s.rms_tail_m);
            assert!(s.max_hitch_rad <= 0.7, "max |psi| {}", s.max_hitch_rad);
            assert!(s.max_tau_nm <= 1.0);
        }
    }
}

#[test]
fn two_trailers_back_around_a_circle_within_10_mm() {
    circle_goal::<2, 5>(0.010);
}

#[test]
fn three_trailers_back_around_a_circle_within_20_mm() {
    circle_goal::<3, 6>(0.020);
}

#[test]
fn two_trailers_back_into_the_bay_within_2_cm_and_2_degrees() {
    let c = ChainLqController::<f64, 2, 5, _>::new(ChainLqConfig::paper_chain(), park()).unwrap();
    for factor in [1.0, 1.5] {
        let plant = heavier::<2, 5>(factor);
        for mode in [ChainMode::Continuous, SAMPLED] {
            let s = run(&c, &plant, mode, [0.03, 0.02, 0.05, 0.05], 45.0);
            let q = s.last_q;
            let position_m = (q[0] + 1.75).hypot(q[1] + 0.6);
            println!(
                "park, masses x {factor}, {mode:?}: final {position_m:.2e} m, {:.2e} rad; max |psi| {:.3} rad",
                q[2], s.max_hitch_rad
            );
            assert!(s.failure.is_none(), "{:?}", s.failure);
            assert!(position_m <= 0.02 && q[2].abs() <= 2f64.to_radians(), "{position_m} m, {} rad", q[2]);
        }
    }
}

#[test]
fn the_governor_stops_the_chain_before_a_jackknife() {
    // Trailer 2 and the tractor turned against each other: the LQ law alone folds the chain.
    let start = [-0.1, 0.05, -0.3, 0.2];
    let mut bare = ChainLqConfig::<f64, 2>::paper_chain();
    bare.governor = None;
    let without = ChainLqController::<f64, 2, 5, _>::new(bare, backing(circle())).unwrap();
    let plant = NTrailerModel::<f64, 2, 5>::paper_chain();
    let s = run(&without, &plant, ChainMode::Continuous, start, 5.0);
    assert!(matches!(s.failure.and_then(|f| f.error()), Some(Error::HitchAngleLimit)), "{:?}", s.failure);
    let with =
        ChainLqController::<f64, 2, 5, _>::new(ChainLqConfig::paper_chain(), backing(circle())).unwrap();
    let s = run(&with, &plant, ChainMode::Continuous, start, 5.0);
    assert!(s.failure.is_none(), "{:?}", s.failure);
    let limit = ChainLqConfig::<f64, 2>::paper_chain().governor.unwrap().limit_rad;
    assert!(s.max_hitch_rad <= limit + 0.01, "max |psi| {}", s.max_hitch_rad);
}

/// A reference at configuration `q_r` moving with ν_r, its rates q̇_r = S_ν(q_r)·ν_r.
fn reference_at<const N: usize, const D: usize>(
    model: &NTrailerModel<f64, N, D>,
    q_r: SVector<f64, D>,
    nu_r: Vector2<f64>,
) -> ChainReference<f64, D> {
    let t = ChainTrig::new(&q_r);
    let q_dot = model.s_nu(&t) * nu_r;
    let [x0, y0, th0] = model.tractor_pose(&q_r, &t);
    ChainReference {
        t_s: 0.0,
        q: q_r,
        q_dot,
        u1r: model.last_speed_ratio(&t) * nu_r[0],
        p0: [x0, y0],
        sin_cos_th0r: th0.sin_cos(),
        v0r: nu_r[0],
        dv0r: 0.0,
        omega0r: nu_r[1],
        domega0r: 0.0,
    }
}

/// q from the error z about the reference configuration q_r (the inverse of `chain_error`).
fn from_error<const D: usize>(q_r: &SVector<f64, D>, z: &SVector<f64, D>) -> SVector<f64, D> {
    let (s, c) = q_r[2].sin_cos();
    let mut q = *q_r + *z;
    q[0] = q_r[0] + c * z[0] - s * z[1];
    q[1] = q_r[1] + s * z[0] + c * z[1];
    q
}

fn linearisation_matches<const N: usize, const D: usize>(headings: &[f64], omega: f64) {
    let model = NTrailerModel::<f64, N, D>::paper_chain();
    let mut q_r = SVector::<f64, D>::zeros();
    q_r[0] = 0.3;
    q_r[1] = -0.2;
    for k in 2..D {
        q_r[k] = headings[k - 2];
    }
    // Per unit v0: ż = Â·z + B̂·δν at v0r = 1.
    let nu_r = Vector2::new(1.0, omega);
    let r = reference_at(&model, q_r, nu_r);
    let (a, b) = error_linearisation(&model, &ChainTrig::new(&q_r));
    let rate = |z: &SVector<f64, D>, nu: &Vector2<f64>| {
        let q = from_error(&q_r, z);
        chain_error_rate(&model, &chain_error(&q, &r), &ChainTrig::new(&q), nu, &r)
    };
    let h = 1e-6;
    for j in 0..D {
        let mut dz = SVector::<f64, D>::zeros();
        dz[j] = h;
        let fd = (rate(&dz, &nu_r) - rate(&-dz, &nu_r)) / (2.0 * h);
        for i in 0..D {
            assert!((fd[i] - a[(i, j)]).abs() < 1e-7, "A[{i},{j}] = {} against {}", a[(i, j)], fd[i]);
        }
    }
    for j in 0..2 {
        let mut dnu = Vector2::zeros();
        dnu[j] = h;
        let z0 = SVector::<f64, D>::zeros();
        let fd = (rate(&z0, &(nu_r + dnu)) - rate(&z0, &(nu_r - dnu))) / (2.0 * h);
        for i in 0..D {
            assert!((fd[i] - b[(i, j)]).abs() < 1e-7, "B[{i},{j}] = {} against {}", b[(i, j)], fd[i]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Â and B̂ are the Jacobians of the exact ż at z = 0, for N = 1, 2, 3 at random
    /// configurations (hitch angles within ±0.9 rad) and turn rates.
    #[test]
    fn the_linearisation_matches_finite_differences(
        th in -3.0f64..3.0,
        psi in proptest::array::uniform3(-0.9f64..0.9),
        omega in -3.0f64..3.0,
    ) {
        // Headings from the last trailer forward: θ_{k+1} = θ_k + ψ.
        let headings = |n: usize| {
            let mut h = vec![th];
            for p in psi.iter().take(n) {
                h.push(h[h.len() - 1] + p);
            }
            h
        };
        linearisation_matches::<1, 4>(&headings(1), omega);
        linearisation_matches::<2, 5>(&headings(2), omega);
        linearisation_matches::<3, 6>(&headings(3), omega);
    }

    /// ż of `chain_error_rate` is the time derivative of z when q moves with S_ν(q)·ν and the
    /// reference along the circle (central differences along the motion).
    #[test]
    fn the_error_rate_is_exact(
        t in 0.0f64..60.0,
        dz in proptest::array::uniform5(-0.1f64..0.1),
        v0 in -0.2f64..0.2,
        omega0 in -1.0f64..1.0,
    ) {
        let model = NTrailerModel::<f64, 2, 5>::paper_chain();
        let source = backing(circle());
        let r_at = |t_s: f64| source.chain_reference(&model, t_s).unwrap().0;
        let r = r_at(t);
        let q = from_error(&r.q, &SVector::from(dz));
        let nu = Vector2::new(v0, omega0);
        let q_dot = model.s_nu(&ChainTrig::new(&q)) * nu;
        let h = 1e-5;
        let z_plus = chain_error(&(q + q_dot * h), &r_at(t + h));
        let z_minus = chain_error(&(q - q_dot * h), &r_at(t - h));
        let fd = (z_plus - z_minus) / (2.0 * h);
        let exact = chain_error_rate(&model, &chain_error(&q, &r), &ChainTrig::new(&q), &nu, &r);
        prop_assert!((fd - exact).amax() < 1e-8, "{fd} against {exact}");
    }

    /// The Riccati solution solves AᵀX + XA − XGX + Q = 0 and stabilises A − GX, for random
    /// systems of the chain's size; an uncontrollable unstable pair is refused.
    #[test]
    fn the_riccati_solution_solves_and_stabilises(
        a in proptest::array::uniform32(-3.0f64..3.0),
        b in proptest::array::uniform12(-1.0f64..1.0),
        q in proptest::array::uniform6(0.1f64..10.0),
    ) {
        let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| a[(6 * i + j) % 32] * if i == j { 1.0 } else { 0.5 });
        let b = SMatrix::<f64, 6, 2>::from_fn(|i, j| b[2 * i + j]);
        let weight = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from(q));
        let g = b * b.transpose();
        // A random pair is controllable with probability one; skip the rare near-degenerate one.
        let x = match solve_care(&a, &g, &weight, 60) {
            Ok(x) => x,
            Err(_) => return Ok(()),
        };
        let residual = a.transpose() * x + x * a - x * g * x + weight;
        prop_assert!(residual.amax() <= 1e-8 * x.amax().max(1.0), "residual {}", residual.amax());
        let closed = a - g * x;
        for ev in closed.complex_eigenvalues().iter() {
            prop_assert!(ev.re < 0.0, "eigenvalue {ev}");
        }
    }
}

#[test]
fn an_unstabilisable_pair_is_refused() {
    // The first state is unstable (+1) and no input reaches it.
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, -1.0);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let err = solve_care(&a, &(b * b.transpose()), &SMatrix::identity(), 60).unwrap_err();
    assert!(matches!(err, Error::Singular { .. }), "{err:?}");
    let bad = SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 1.0);
    assert!(matches!(
        solve_care(&bad, &SMatrix::identity(), &SMatrix::identity(), 60),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn the_lq_cost_decreases_along_the_loop() {
    // With the velocity loop ideal (ν = ν_c), dV/dt = 2zᵀXż ≈ −|v0r|·zᵀ(Q + KᵀRK)z < 0 near the
    // reference: checked at small errors along the circle, N = 2 and 3.
    fn check<const N: usize, const D: usize>() {
        let c =
            ChainLqController::<f64, N, D, _>::new(ChainLqConfig::paper_chain(), backing(circle())).unwrap();
        for (i, t) in [0.0, 7.0, 33.0].iter().enumerate() {
            let r = c.reference(*t).unwrap();
            let mut z = SVector::<f64, D>::zeros();
            for k in 0..D {
                z[k] = 1e-4 * (((k + i) % 3) as f64 - 1.0 + 0.3 * k as f64);
            }
            let q = from_error(&r.chain.q, &z);
            let trig = ChainTrig::new(&q);
            let out = c.update_with(&r, &q, &trig, &Vector2::new(r.chain.v0r, r.chain.omega0r)).unwrap();
            let z_dot = chain_error_rate(c.model(), &z, &trig, &out.nu_c, &r.chain);
            let v_dot = 2.0 * (z.transpose() * r.cost * z_dot)[(0, 0)];
            assert!(v_dot < 0.0, "N = {N}, t = {t}: dV/dt = {v_dot}");
            assert!((out.lyapunov - (z.transpose() * r.cost * z)[(0, 0)]).abs() < 1e-15);
        }
    }
    check::<2, 5>();
    check::<3, 6>();
}

#[test]
fn the_time_law_goes_from_rest_to_rest() {
    for law in [
        RestToRest::<f64> { start_s: 2.0, length: 1.75, rate_per_s: 0.05, ramp_s: 4.0 },
        // Too short for two full ramps: they are shortened and still stop at the end.
        RestToRest { start_s: 0.0, length: 0.1, rate_per_s: 0.05, ramp_s: 4.0 },
    ] {
        let end = law.end_s();
        assert_eq!(law.at(law.start_s - 1.0), (0.0, 0.0, 0.0));
        assert_eq!(law.at(end + 1.0), (law.length, 0.0, 0.0));
        let h = 1e-6;
        let mut t = law.start_s + 0.013;
        while t < end {
            let (l_minus, r_minus, _) = law.at(t - h);
            let (l_plus, r_plus, _) = law.at(t + h);
            let (_, rate, acc) = law.at(t);
            assert!(((l_plus - l_minus) / (2.0 * h) - rate).abs() < 1e-7, "rate at {t}");
            assert!(((r_plus - r_minus) / (2.0 * h) - acc).abs() < 1e-6, "acceleration at {t}");
            assert!(rate >= 0.0 && rate <= law.rate_per_s + 1e-12);
            t += 0.171;
        }
        let (l_end, _, _) = law.at(end - 1e-9);
        assert!((l_end - law.length).abs() < 1e-9);
    }
}

#[test]
fn the_timed_reference_is_the_map_in_time_at_cruise() {
    // During the cruise λ = λ_ramp + V·(t − T): the same S driven in time at V must give the same
    // reference, rates included.
    let model = NTrailerModel::<f64, 2, 5>::paper_chain();
    let timed = park();
    let law = timed.time_law;
    let mut in_time = timed.path;
    in_time.speed_mps = law.rate_per_s;
    in_time.lead_in_s = timed.path.lead_in_s / law.rate_per_s;
    let cfg = ChainReferenceConfig { min_speed_mps: 1e-3, direction: Direction::Reverse };
    for t in [6.0, 12.5, 20.0, 31.0] {
        let (lambda, _, _) = law.at(t);
        let (r, direction) = timed.chain_reference(&model, t).unwrap();
        let m = ChainReference::at(&model, &in_time, lambda / law.rate_per_s, &cfg).unwrap();
        assert_eq!(direction, Direction::Reverse);
        assert!((r.q - m.q).amax() < 1e-12 && (r.q_dot - m.q_dot).amax() < 1e-12);
        for (a, b) in [(r.v0r, m.v0r), (r.omega0r, m.omega0r), (r.dv0r, m.dv0r), (r.domega0r, m.domega0r)] {
            assert!((a - b).abs() < 1e-10, "{a} against {b} at {t}");
        }
    }
    // At rest the reference is defined and still.
    let (r, _) = timed.chain_reference(&model, 0.0).unwrap();
    assert_eq!((r.v0r, r.omega0r), (0.0, 0.0));
}

#[test]
fn f32_law_agrees_with_f64() {
    let c64 =
        ChainLqController::<f64, 2, 5, _>::new(ChainLqConfig::paper_chain(), backing(circle())).unwrap();
    let c32 = ChainLqController::<f32, 2, 5, _>::new(
        ChainLqConfig::paper_chain(),
        FlatReference {
            flat: Circle { cx_m: 0.0f32, cy_m: 0.0, radius_m: 1.5, rate_radps: 0.1 / 1.5, phase_rad: 0.0 },
            config: ChainReferenceConfig { min_speed_mps: 1e-3, direction: Direction::Reverse },
        },
    )
    .unwrap();
    let r64 = c64.reference(3.0).unwrap();
    let r32 = c32.reference(3.0).unwrap();
    assert!((r64.gain - r32.gain.cast::<f64>()).amax() < 1e-3 * r64.gain.amax());
    let mut q = r64.chain.q;
    q[0] += 0.02;
    q[3] += 0.05;
    let nu = Vector2::new(-0.08, 0.02);
    let o64 = c64.update_with(&r64, &q, &ChainTrig::new(&q), &nu).unwrap();
    let q32 = q.cast::<f32>();
    let o32 = c32.update_with(&r32, &q32, &ChainTrig::new(&q32), &nu.cast::<f32>()).unwrap();
    assert!(
        (o64.tau - o32.tau.cast::<f64>()).amax() < 1e-3 * o64.tau.amax().max(1e-3),
        "{} {}",
        o64.tau,
        o32.tau
    );
}

#[test]
fn bad_configurations_are_refused() {
    let mut cfg = ChainLqConfig::<f64, 2>::paper_chain();
    cfg.weights.lateral_m = 0.0;
    let err = ChainLqController::<f64, 2, 5, _>::new(cfg, backing(circle())).unwrap_err();
    assert_eq!(err, Error::InvalidParameter { name: "weights.lateral_m" });
    let mut cfg = ChainLqConfig::<f64, 2>::paper_chain();
    cfg.governor.as_mut().unwrap().limit_rad = 1.6;
    let err = ChainLqController::<f64, 2, 5, _>::new(cfg, backing(circle())).unwrap_err();
    assert_eq!(err, Error::InvalidParameter { name: "governor" });
    let mut bad = park();
    bad.time_law.rate_per_s = f64::NAN;
    assert_eq!(bad.validate(), Err(Error::InvalidParameter { name: "time_law.rate_per_s" }));
}

#[test]
fn two_trailers_drive_forward_and_back_through_a_cusp() {
    use ttwr_core::flat::Line;
    use ttwr_core::ntrailer::segments::Segments;
    // Forward 0.5 m along +x, 2 s at rest, then back the same 0.5 m to the start.
    let forward = TimedPath {
        path: Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 1.0, vy_mps: 0.0 },
        start: 0.0,
        time_law: RestToRest { start_s: 0.0, length: 0.5, rate_per_s: 0.05, ramp_s: 3.0 },
        direction: Direction::Forward,
    };
    let back = TimedPath {
        path: Line { x0_m: 0.5, y0_m: 0.0, vx_mps: -1.0, vy_mps: 0.0 },
        start: 0.0,
        time_law: RestToRest { start_s: 15.0, length: 0.5, rate_per_s: 0.05, ramp_s: 3.0 },
        direction: Direction::Reverse,
    };
    let list = [forward, back];
    let segments = Segments { segments: &list };
    segments.validate().unwrap();
    let model = NTrailerModel::<f64, 2, 5>::paper_chain();
    // At the cusp the pose is the stop's and the direction the next motion's.
    let (r, direction) = segments.chain_reference(&model, 14.0).unwrap();
    assert!((r.q[0] - 0.5).abs() < 1e-12 && r.v0r == 0.0 && direction == Direction::Reverse);
    let c = ChainLqController::<f64, 2, 5, _>::new(ChainLqConfig::paper_chain(), segments).unwrap();
    for mode in [ChainMode::Continuous, SAMPLED] {
        let s = run(&c, &model, mode, [0.0, 0.02, 0.0, 0.0], 32.0);
        let q = s.last_q;
        println!(
            "cusp {mode:?}: final ({:.2e}, {:.2e}) m, {:.2e} rad, max |psi| {:.3}",
            q[0], q[1], q[2], s.max_hitch_rad
        );
        assert!(s.failure.is_none(), "{:?}", s.failure);
        // The 2 cm lateral start error is still being corrected after 1 m of travel: the bay goal.
        assert!(q[0].hypot(q[1]) <= 0.02 && q[2].abs() <= 2f64.to_radians(), "{q}");
    }
    let overlapping = [forward, TimedPath { time_law: RestToRest { start_s: 5.0, ..back.time_law }, ..back }];
    assert_eq!(
        Segments { segments: &overlapping }.validate(),
        Err(Error::InvalidParameter { name: "segments" })
    );
}

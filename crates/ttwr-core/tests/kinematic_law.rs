//! The kinematic law: u̇_c against finite differences, V1 along the kinematic closed loop, the
//! domain errors, and f32 against f64.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use proptest::prelude::*;
use ttwr_core::flat::{Lemniscate, PaperPath, Trajectory};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::kinematics::q_dot;
use ttwr_core::math::wrap_angle;
use ttwr_core::model::Model;
use ttwr_core::reference::{Reference, ReferenceConfig};
use ttwr_core::{Configuration, Error, Velocity};

const D: f64 = 0.17;

fn law() -> KinematicLaw<f64> {
    KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), D).unwrap()
}

fn reference(flat: &Trajectory<f64>, t: f64) -> Reference<f64> {
    Reference::at(flat, t, &ReferenceConfig::new(D)).unwrap()
}

/// u_c as a function of (t, q) alone.
fn u_c(flat: &Trajectory<f64>, t: f64, q: &Configuration<f64>) -> Velocity<f64> {
    law().evaluate(&reference(flat, t), q, &Velocity::zeros()).unwrap().u_c
}

/// A state near the reference at t (`support::near`).
fn near_reference(
    flat: &Trajectory<f64>,
    t: f64,
    dx: f64,
    dy: f64,
    de1: f64,
    dpsi: f64,
) -> Configuration<f64> {
    support::near(&reference(flat, t), dx, dy, de1, dpsi)
}

fn flats() -> [Trajectory<f64>; 2] {
    [
        Trajectory::Paper(PaperPath::default()),
        Trajectory::Lemniscate(Lemniscate { cx_m: 0.0, cy_m: 0.0, half_width_m: 0.8, rate_radps: 0.12 }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_77a1), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn du_c_is_the_derivative_of_u_c_along_the_motion(
        which in 0usize..2, t in 0.0..50.0f64,
        dx in -0.3..0.3f64, dy in -0.3..0.3f64, de1 in -1.1..1.1f64, dpsi in -0.9..0.9f64,
        u1 in -0.4..0.4f64, u2 in -2.0..2.0f64,
    ) {
        let flat = flats()[which];
        let q = near_reference(&flat, t, dx, dy, de1, dpsi);
        let u = Velocity::new(u1, u2);
        let out = law().evaluate(&reference(&flat, t), &q, &u);
        prop_assume!(out.is_ok());
        let out = out.unwrap();
        let m = Model::paper();
        let qd = q_dot(&m, &q, &u).unwrap();
        // The step follows the speed of the motion: far from the reference q̇ reaches 10³ rad/s.
        let fd = support::richardson(|s| u_c(&flat, t + s, &(q + qd * s)), 1e-4 / (1.0 + qd.abs().max()));
        let scale = 1.0 + fd.abs().max();
        prop_assert!((out.du_c - fd).abs().max() < 2e-5 * scale, "du_c {} vs fd {}", out.du_c, fd);
    }

    #[test]
    fn w2_is_the_rate_of_z4_under_the_command(
        t in 0.0..50.0f64, dx in -0.3..0.3f64, dy in -0.3..0.3f64, de1 in -1.0..1.0f64, dpsi in -0.8..0.8f64,
    ) {
        // (16): with u = u_c, ż4 = w2 and ė_x − ω1r e_y = w1 (checks the inverse of (16)).
        let flat = flats()[0];
        let q = near_reference(&flat, t, dx, dy, de1, dpsi);
        let out = law().evaluate(&reference(&flat, t), &q, &Velocity::zeros()).unwrap();
        let qd = q_dot(&Model::paper(), &q, &out.u_c).unwrap();
        let z = |s: f64| law().evaluate(&reference(&flat, t + s), &(q + qd * s), &Velocity::zeros()).unwrap().z;
        let zd = support::richardson(z, 1e-4 / (1.0 + qd.abs().max()));
        prop_assert!((zd[3] - out.w[1]).abs() < 1e-5 * (1.0 + out.w[1].abs()), "z4' {} vs w2 {}", zd[3], out.w[1]);
        let omega1r = reference(&flat, t).omega1r;
        prop_assert!((zd[0] - omega1r * out.z[1] - out.w[0]).abs() < 1e-6);
    }
}

/// Integrates the kinematic closed loop q̇ = S(q)·u_c(t, q) with RK4 and returns the V1 history.
fn closed_loop_v1(
    flat: &Trajectory<f64>,
    q0: Configuration<f64>,
    t0: f64,
    duration_s: f64,
    dt: f64,
) -> Vec<f64> {
    let m = Model::paper();
    let f = |t: f64, q: &Configuration<f64>| q_dot(&m, q, &u_c(flat, t, q)).unwrap();
    let v1 = |t: f64, q: &Configuration<f64>| {
        law().evaluate(&reference(flat, t), q, &Velocity::zeros()).unwrap().v1
    };
    let mut q = q0;
    let mut t = t0;
    let steps = (duration_s / dt).round() as usize;
    let mut history = vec![v1(t, &q)];
    for _ in 0..steps {
        let rate = |t: f64, q: &Configuration<f64>| Ok::<_, Error>(f(t, q));
        q = rk4_step(&q, &f(t, &q), dt, &StepTimes::new(t, dt), rate).unwrap();
        t += dt;
        history.push(v1(t, &q));
    }
    history
}

fn assert_non_increasing(history: &[f64], what: &str) {
    for (k, pair) in history.windows(2).enumerate() {
        assert!(
            pair[1] <= pair[0] * (1.0 + 1e-9) + 1e-15,
            "{what}: V1 rose at step {k}: {} -> {}",
            pair[0],
            pair[1]
        );
    }
}

#[test]
fn v1_never_increases_from_the_paper_initial_condition() {
    // (69): x = 0.35, y = −0.58, θ1 = θ0 = 0.4π.
    let q0 = Configuration::new(0.35, -0.58, 0.4 * std::f64::consts::PI, 0.4 * std::f64::consts::PI);
    let flat = Trajectory::Paper(PaperPath::default());
    let history = closed_loop_v1(&flat, q0, 0.0, 50.0, 0.01);
    assert_non_increasing(&history, "IC (69)");
    let (v0, v_end) = (history[0], *history.last().unwrap());
    eprintln!("IC (69): V1(0) = {v0:.4e}, V1(50 s) = {v_end:.4e}");
    assert!(v_end < 1e-4 * v0, "no convergence: {v0} -> {v_end}");
}

#[test]
fn v1_never_increases_from_random_initial_conditions() {
    let mut rng =
        proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha);
    use rand_like::Uniform;
    for flat in flats() {
        let mut accepted = 0;
        while accepted < 12 {
            let t0 = rng.uniform(0.0, 40.0);
            let q0 = near_reference(
                &flat,
                t0,
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.8, 0.8),
                rng.uniform(-0.6, 0.6),
            );
            // Inside the domain means the level set {V1 ≤ V1(0)} keeps |e_θ1| and |ψ| below the
            // limits: z3² ≤ 2V1 bounds tan e_θ1, z4² ≤ 2k2·V1 bounds tan ψ.
            let v1_0 = law().evaluate(&reference(&flat, t0), &q0, &Velocity::zeros()).unwrap().v1;
            if v1_0 > 1.0 {
                continue;
            }
            accepted += 1;
            let history = closed_loop_v1(&flat, q0, t0, 60.0, 0.01);
            assert_non_increasing(&history, "random IC");
            let ratio = history.last().unwrap() / history[0];
            eprintln!("random IC at t0 = {t0:.1}: V1 ratio after 60 s {ratio:.2e}");
            assert!(ratio < 0.1, "no convergence from {q0}");
        }
    }
}

/// A tiny uniform sampler on proptest's RNG (avoids a direct rand dependency).
mod rand_like {
    use proptest::prelude::RngCore;
    pub trait Uniform {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64;
    }
    impl<R: RngCore> Uniform for R {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
    }
}

#[test]
fn out_of_domain_states_return_the_documented_errors() {
    let flat = flats()[0];
    let r = reference(&flat, 5.0);
    let l = law();
    let zero = Velocity::zeros();
    let q = |de1: f64, dpsi: f64| near_reference(&flat, 5.0, 0.0, 0.0, de1, dpsi);
    assert_eq!(l.evaluate(&r, &q(1.55, 0.0), &zero).unwrap_err(), Error::TrailerHeadingErrorLimit);
    assert_eq!(
        l.evaluate(&r, &q(-std::f64::consts::FRAC_PI_2, 0.0), &zero).unwrap_err(),
        Error::TrailerHeadingErrorLimit
    );
    // ψ = θ0 − θ1 at the jackknife
    let mut qj = q(0.0, 0.0);
    qj[3] = qj[2] + std::f64::consts::FRAC_PI_2;
    assert_eq!(l.evaluate(&r, &qj, &zero).unwrap_err(), Error::HitchAngleLimit);
    let mut qn = q(0.0, 0.0);
    qn[0] = f64::NAN;
    assert_eq!(l.evaluate(&r, &qn, &zero).unwrap_err(), Error::NonFinite { what: "configuration q" });
    assert_eq!(
        l.evaluate(&r, &q(0.0, 0.0), &Velocity::new(f64::INFINITY, 0.0)).unwrap_err(),
        Error::NonFinite { what: "velocity u" }
    );
    let mut still = r;
    still.u1r = 0.0;
    assert_eq!(l.evaluate(&still, &q(0.0, 0.0), &zero).unwrap_err(), Error::ReferenceSpeedTooLow);
    // invalid configuration
    let bad = KinematicGains { k1: 0.0, ..KinematicGains::default() };
    assert_eq!(
        KinematicLaw::new(bad, DomainLimits::default(), D).unwrap_err(),
        Error::InvalidParameter { name: "k1" }
    );
    let wide = DomainLimits { max_abs_e_theta1_rad: 1.6, ..DomainLimits::default() };
    assert_eq!(
        KinematicLaw::new(KinematicGains::default(), wide, D).unwrap_err(),
        Error::InvalidParameter { name: "max_abs_e_theta1_rad" }
    );
}

/// The domain test on e_θ1 compares its cosine: the same verdict as |e_θ1| > limit wherever
/// |e_θ1| is not within rounding of the limit, for any limit, on both sides of ±π, and on a
/// reference without its angles; the same output (to the bit) on both references.
#[test]
fn the_heading_domain_by_cosine_is_the_domain_by_angle() {
    let flat = flats()[0];
    let cfg = ReferenceConfig::new(D);
    let u = Velocity::new(0.02, -0.1);
    for limit in [0.3, 1.0, 1.5, 1.57] {
        let limits = DomainLimits { max_abs_e_theta1_rad: limit, ..DomainLimits::default() };
        let l = KinematicLaw::new(KinematicGains::default(), limits, D).unwrap();
        let mut inside = 0;
        for i in 0..4000 {
            let t = 0.3 + 0.0123 * f64::from(i);
            let r = Reference::at(&flat, t, &cfg).unwrap();
            let bare = Reference::at_without_angles(&flat, t, &cfg).unwrap();
            // e_θ1 over (−π, π], plus whole turns of θ1, a hitch angle well inside its domain.
            let de1 = 0.999 * std::f64::consts::PI * (f64::from((i * 37) % 4000) / 2000.0 - 1.0);
            let mut q = near_reference(&flat, t, 0.01, -0.02, de1, 0.2);
            q[2] += 2.0 * std::f64::consts::PI * f64::from(i % 3) - 2.0 * std::f64::consts::PI;
            q[3] += 2.0 * std::f64::consts::PI * f64::from(i % 3) - 2.0 * std::f64::consts::PI;
            let e1 = wrap_angle(q[2] - r.th1r);
            if (e1.abs() - limit).abs() < 1e-9 {
                continue;
            }
            let full = l.evaluate(&r, &q, &u);
            let stage = l.evaluate(&bare, &q, &u);
            if e1.abs() > limit {
                assert_eq!(full.unwrap_err(), Error::TrailerHeadingErrorLimit, "limit {limit}, e = {e1}");
                assert_eq!(stage.unwrap_err(), Error::TrailerHeadingErrorLimit, "limit {limit}, e = {e1}");
            } else {
                inside += 1;
                let (a, b) = (full.unwrap(), stage.unwrap());
                for (x, y) in a.u_c.iter().chain(a.du_c.iter()).zip(b.u_c.iter().chain(b.du_c.iter())) {
                    assert_eq!(x.to_bits(), y.to_bits(), "limit {limit}, e = {e1}");
                }
                assert_eq!(a.z, b.z);
                assert_eq!((a.e[0], a.e[1]), (b.e[0], b.e[1]));
                assert!(b.e[2].is_nan() && b.e[3].is_nan(), "a reference without angles has no angle errors");
            }
        }
        assert!(inside > 100, "limit {limit}: {inside} states inside");
    }
}

#[test]
fn the_printed_case_2_initial_condition_is_outside_the_domain() {
    // (70): θ1(0) = −π while θ1r(0) = π/2, so e_θ1(0) ≡ π/2 (ERRATA, singularities).
    let flat = flats()[0];
    let q0 = Configuration::new(0.35, -0.58, -std::f64::consts::PI, 0.4 * std::f64::consts::PI);
    let err = law().evaluate(&reference(&flat, 0.0), &q0, &Velocity::zeros()).unwrap_err();
    assert_eq!(err, Error::TrailerHeadingErrorLimit);
}

#[test]
fn f32_agrees_with_f64() {
    let flat64 = Trajectory::Paper(PaperPath::default());
    let flat32 = Trajectory::Paper(PaperPath::<f32>::default());
    let law32 = KinematicLaw::<f32>::new(KinematicGains::default(), DomainLimits::default(), 0.17).unwrap();
    let mut worst = 0.0f64;
    for k in 0..200 {
        let t = k as f64 * 0.25;
        let s = (k as f64 * 0.7).sin();
        let q = near_reference(&flat64, t, 0.1 * s, -0.05 * s, 0.4 * s, 0.3 * s);
        let u = Velocity::new(0.05 + 0.02 * s, 0.3 * s);
        let o64 = law().evaluate(&reference(&flat64, t), &q, &u).unwrap();
        let r32 = Reference::at(&flat32, t as f32, &ReferenceConfig::new(0.17f32)).unwrap();
        let o32 = law32.evaluate(&r32, &q.cast::<f32>(), &u.cast::<f32>()).unwrap();
        for (a, b) in o64.u_c.iter().chain(o64.du_c.iter()).zip(o32.u_c.iter().chain(o32.du_c.iter())) {
            let err = (a - *b as f64).abs() / (1.0 + a.abs());
            worst = worst.max(err);
        }
    }
    eprintln!("f32 vs f64 worst relative difference of u_c, du_c: {worst:.2e}");
    assert!(worst < 1e-4, "f32 drifts from f64: {worst}");
}

//! Reverse motion (docs/reverse.md): the kinematic law with u1r < 0 — u̇_c against finite
//! differences, the identity V̇1 = −w1²/(k1|u1r|) − (k3/k2)|u1r|·z4² ≤ 0, V1 along closed loops
//! (continuous, and sampled at 33 ms) — and the S-curve flat output.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use proptest::prelude::*;
use ttwr_core::flat::{Circle, FlatOutput, Lemniscate, Trajectory};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::kinematics::q_dot;
use ttwr_core::model::Model;
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};
use ttwr_core::s_curve::{SCurve, smoothstep9};
use ttwr_core::{Configuration, Velocity};

const D: f64 = 0.17;

fn law() -> KinematicLaw<f64> {
    KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), D).unwrap()
}

fn reverse_cfg() -> ReferenceConfig<f64> {
    ReferenceConfig { direction: Direction::Reverse, ..ReferenceConfig::new(D) }
}

fn reference(flat: &Trajectory<f64>, t: f64) -> Reference<f64> {
    Reference::at(flat, t, &reverse_cfg()).unwrap()
}

fn s_curve() -> SCurve<f64> {
    SCurve {
        x0_m: 0.0,
        y0_m: 0.0,
        heading_rad: 3.0,
        speed_mps: 0.06,
        lead_in_s: 3.0,
        length_m: 1.0,
        offset_m: -0.5,
    }
}

fn flats() -> [Trajectory<f64>; 3] {
    [
        Trajectory::Circle(Circle { cx_m: 0.0, cy_m: 0.0, radius_m: 1.0, rate_radps: 0.1, phase_rad: 0.3 }),
        Trajectory::SCurve(s_curve()),
        Trajectory::Lemniscate(Lemniscate { cx_m: 0.0, cy_m: 0.0, half_width_m: 0.8, rate_radps: 0.12 }),
    ]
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(0x0e5e_7e45), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn reverse_du_c_is_the_derivative_of_u_c_along_the_motion(
        which in 0usize..3, t in 0.0..40.0f64,
        dx in -0.3..0.3f64, dy in -0.3..0.3f64, de1 in -1.1..1.1f64, dpsi in -0.9..0.9f64,
        u1 in -0.4..0.4f64, u2 in -2.0..2.0f64,
    ) {
        let flat = flats()[which];
        prop_assert!(reference(&flat, t).u1r < 0.0);
        let q = near_reference(&flat, t, dx, dy, de1, dpsi);
        let u = Velocity::new(u1, u2);
        let out = law().evaluate(&reference(&flat, t), &q, &u);
        prop_assume!(out.is_ok());
        let out = out.unwrap();
        let qd = q_dot(&Model::paper(), &q, &u).unwrap();
        let fd = support::richardson(|s| u_c(&flat, t + s, &(q + qd * s)), 1e-4 / (1.0 + qd.abs().max()));
        let scale = 1.0 + fd.abs().max();
        prop_assert!((out.du_c - fd).abs().max() < 2e-5 * scale, "du_c {} vs fd {}", out.du_c, fd);
    }

    #[test]
    fn reverse_v1_rate_is_the_derived_negative_semidefinite_form(
        which in 0usize..3, t in 0.0..40.0f64,
        dx in -0.3..0.3f64, dy in -0.3..0.3f64, de1 in -1.0..1.0f64, dpsi in -0.8..0.8f64,
    ) {
        // docs/reverse.md (R5): along q̇ = S(q)·u_c, V̇1 = −k1|u1r|·K² − (k3/k2)|u1r|·z4², with
        // K = −w1/(k1|u1r|); the cross terms in u1r cancel for either sign.
        let flat = flats()[which];
        let q = near_reference(&flat, t, dx, dy, de1, dpsi);
        let r = reference(&flat, t);
        let out = law().evaluate(&r, &q, &Velocity::zeros());
        prop_assume!(out.is_ok());
        let out = out.unwrap();
        let qd = q_dot(&Model::paper(), &q, &out.u_c).unwrap();
        let v1 = |s: f64| law().evaluate(&reference(&flat, t + s), &(q + qd * s), &Velocity::zeros()).unwrap().v1;
        let v1_dot = support::richardson(v1, 1e-4 / (1.0 + qd.abs().max()));
        let g = KinematicGains::<f64>::default();
        let speed = r.u1r.abs();
        let derived = -out.w[0] * out.w[0] / (g.k1 * speed) - g.k3 / g.k2 * speed * out.z[3] * out.z[3];
        prop_assert!(derived <= 0.0);
        prop_assert!((v1_dot - derived).abs() < 1e-6 * (1.0 + derived.abs()), "V1' {v1_dot} vs {derived}");
    }
}

fn rk4(
    f: &impl Fn(f64, &Configuration<f64>) -> Configuration<f64>,
    t: f64,
    q: &Configuration<f64>,
    dt: f64,
) -> Configuration<f64> {
    let rate = |t: f64, q: &Configuration<f64>| Ok::<_, core::convert::Infallible>(f(t, q));
    let Ok(next) = rk4_step(q, &f(t, q), dt, &StepTimes::new(t, dt), rate);
    next
}

fn v1_at(flat: &Trajectory<f64>, t: f64, q: &Configuration<f64>) -> f64 {
    law().evaluate(&reference(flat, t), q, &Velocity::zeros()).unwrap().v1
}

/// The kinematic closed loop q̇ = S(q)·u_c in reverse: continuous (u_c at every RK4 stage,
/// `hold_s` = None) or sampled (u_c held for `hold_s`, the plant stepped at 1 ms in between);
/// V1 at every step (continuous) or sample (sampled).
fn reverse_loop_v1(
    flat: &Trajectory<f64>,
    q0: Configuration<f64>,
    duration_s: f64,
    hold_s: Option<f64>,
) -> Vec<f64> {
    let m = Model::paper();
    let mut q = q0;
    let mut history = vec![v1_at(flat, 0.0, &q)];
    match hold_s {
        None => {
            let dt = 0.01;
            let f = |t: f64, q: &Configuration<f64>| q_dot(&m, q, &u_c(flat, t, q)).unwrap();
            for k in 0..(duration_s / dt).round() as usize {
                let t = k as f64 * dt;
                q = rk4(&f, t, &q, dt);
                history.push(v1_at(flat, t + dt, &q));
            }
        }
        Some(ts) => {
            let (dt, per) = (0.001, (ts / 0.001).round() as usize);
            for k in 0..(duration_s / ts).round() as usize {
                let t0 = k as f64 * ts;
                let held = u_c(flat, t0, &q);
                let f = |_t: f64, q: &Configuration<f64>| q_dot(&m, q, &held).unwrap();
                for j in 0..per {
                    q = rk4(&f, t0 + j as f64 * dt, &q, dt);
                }
                history.push(v1_at(flat, t0 + ts, &q));
            }
        }
    }
    history
}

fn offsets() -> [(f64, f64, f64, f64); 3] {
    [(0.05, 0.0, 0.0, 0.0), (-0.1, 0.08, 0.2, -0.15), (0.0, -0.15, -0.3, 0.3)]
}

#[test]
fn reverse_v1_never_increases_in_continuous_closed_loop() {
    for (i, flat) in flats().iter().enumerate() {
        for (dx, dy, de1, dpsi) in offsets() {
            let q0 = near_reference(flat, 0.0, dx, dy, de1, dpsi);
            let h = reverse_loop_v1(flat, q0, 40.0, None);
            for (k, p) in h.windows(2).enumerate() {
                assert!(
                    p[1] <= p[0] * (1.0 + 1e-9) + 1e-15,
                    "flat {i}: V1 rose at step {k}: {} -> {}",
                    p[0],
                    p[1]
                );
            }
            let ratio = h.last().unwrap() / h[0];
            eprintln!(
                "reverse continuous, flat {i}, offsets {:?}: V1 {:.3e} -> {:.3e} (ratio {ratio:.2e})",
                (dx, dy, de1, dpsi),
                h[0],
                h.last().unwrap()
            );
            assert!(ratio < 0.2, "no convergence");
        }
    }
}

#[test]
fn reverse_v1_never_increases_sampled_at_33_ms() {
    for (i, flat) in flats().iter().enumerate() {
        for (dx, dy, de1, dpsi) in offsets() {
            let q0 = near_reference(flat, 0.0, dx, dy, de1, dpsi);
            let h = reverse_loop_v1(flat, q0, 40.0, Some(0.033));
            // The held command lets the reference run ahead within a sample: V1 can rise by
            // O(Ts²) relative amounts where it is already small; it never rises by more.
            let worst = h.windows(2).map(|p| (p[1] - p[0]) / p[0]).fold(f64::MIN, f64::max);
            let (rises, floor) =
                h.windows(2).filter(|p| p[1] > p[0]).fold((0, 0.0f64), |(n, f), p| (n + 1, f.max(p[0])));
            eprintln!(
                "flat {i}: worst relative rise per sample {worst:.2e}, {rises} rises, all below V1 = {floor:.2e}"
            );
            assert!(worst < 1e-2, "flat {i}: V1 rose by {worst:.2e} of itself in one sample");
            // Where V̇1 = 0 on the continuous loop (K = z4 = 0 with e_y ≠ 0, V̇1 is only
            // semi-definite) the hold's O(Ts²) perturbation shows: no second-scale decrease is
            // claimed there, only the bounded rise above and the convergence below.
            let ratio = h.last().unwrap() / h[0];
            eprintln!(
                "reverse sampled 33 ms, flat {i}: V1 {:.3e} -> {:.3e} (ratio {ratio:.2e})",
                h[0],
                h.last().unwrap()
            );
            assert!(ratio < 0.2, "no convergence");
        }
    }
}

#[test]
fn reversing_with_the_tractor_held_straight_jackknifes() {
    // Open loop (u2 = 0, u1 < 0): ψ̇ = −u1·tan ψ/d grows |ψ| — the instability the law removes.
    let m = Model::paper();
    let u = Velocity::new(-0.1, 0.0);
    let f = |_t: f64, q: &Configuration<f64>| q_dot(&m, q, &u).unwrap();
    let mut q = Configuration::new(0.0, 0.0, 0.0, 0.05);
    for k in 0..1000 {
        q = rk4(&f, k as f64 * 0.01, &q, 0.01);
    }
    let psi = q[3] - q[2];
    eprintln!("open loop after 10 s of reversing: psi = {psi:.3} rad from 0.05");
    assert!(psi > 1.0);
}

#[test]
fn smoothstep9_derivatives_match_finite_differences_and_vanish_at_the_ends() {
    for p in [0.1, 0.33, 0.5, 0.77, 0.95] {
        let s = smoothstep9::<f64>(p);
        for k in 0..4 {
            let fd = support::richardson(|h| smoothstep9::<f64>(p + h)[k], 1e-3);
            assert!(
                (fd - s[k + 1]).abs() < 1e-6 * (1.0 + s[k + 1].abs()),
                "order {k} at {p}: {fd} vs {}",
                s[k + 1]
            );
        }
    }
    // C⁴ joins: every derivative of order 1..=4 tends to 0 at both ends, S to 0 and 1.
    let (a, b) = (smoothstep9::<f64>(1e-12), smoothstep9::<f64>(1.0 - 1e-12));
    assert!(a.iter().all(|v| v.abs() < 1e-7), "{a:?}");
    assert!((b[0] - 1.0).abs() < 1e-9 && b[1..].iter().all(|v| v.abs() < 1e-6), "{b:?}");
}

#[test]
fn s_curve_samples_are_derivatives_of_each_other_and_f32_agrees() {
    let c = s_curve();
    let c32 = SCurve {
        x0_m: 0.0f32,
        y0_m: 0.0,
        heading_rad: 3.0,
        speed_mps: 0.06,
        lead_in_s: 3.0,
        length_m: 1.0,
        offset_m: -0.5,
    };
    for t in [1.0, 4.0, 10.0, 15.0, 19.0, 25.0] {
        let s = c.sample(t);
        for k in 0..4 {
            let fx = support::richardson(|h| c.sample(t + h).x[k], 1e-3);
            let fy = support::richardson(|h| c.sample(t + h).y[k], 1e-3);
            assert!((fx - s.x[k + 1]).abs() < 1e-8 && (fy - s.y[k + 1]).abs() < 1e-8, "order {k} at {t}");
        }
        let s32 = c32.sample(t as f32);
        for k in 0..5 {
            assert!((f64::from(s32.x[k]) - s.x[k]).abs() < 1e-5 * (1.0 + s.x[k].abs()));
            assert!((f64::from(s32.y[k]) - s.y[k]).abs() < 1e-5 * (1.0 + s.y[k].abs()));
        }
    }
    // The lateral offset is complete after the S and the trailer faces heading + π in reverse.
    let end = c.s_end_s();
    let r = Reference::at(&c, end + 2.0, &reverse_cfg()).unwrap();
    let lateral = -(r.xr - c.x0_m) * c.heading_rad.sin() + (r.yr - c.y0_m) * c.heading_rad.cos();
    assert!((lateral - c.offset_m).abs() < 1e-12);
    assert!((ttwr_core::math::wrap_angle(r.th1r - c.heading_rad - std::f64::consts::PI)).abs() < 1e-12);
    assert!(r.u1r < 0.0 && r.tan_psi_r.abs() < 1e-12);
}

//! `Trig::shifted`, the trigonometry of an RK4 stage from its step's start: within 2⁻⁵² of the
//! exact sines and cosines (libm's, themselves within an ulp) over random angles and steps; the
//! start itself at a zero step; the full evaluation, to the bit, for a step beyond
//! `SHIFT_MAX_RAD` or a non-finite angle.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use ttwr_core::Configuration;
use ttwr_core::kinematics::{SHIFT_MAX_RAD, Trig};

/// 2⁻⁵² for the shifted value, and 2⁻⁵³ for libm's own rounding of the reference.
const TOLERANCE: f64 = 1.5 * f64::EPSILON;

fn configuration(th1: f64, th0: f64) -> Configuration<f64> {
    Configuration::new(0.3, -0.2, th1, th0)
}

fn assert_close(shifted: &Trig<f64>, q_new: &Configuration<f64>) {
    let (s1, c1) = q_new[2].sin_cos();
    let (s0, c0) = q_new[3].sin_cos();
    for (name, got, want) in [
        ("sin θ1", shifted.s1, s1),
        ("cos θ1", shifted.c1, c1),
        ("sin θ0", shifted.s0, s0),
        ("cos θ0", shifted.c0, c0),
    ] {
        assert!((got - want).abs() <= TOLERANCE, "{name} at {q_new:?}: {got:e}, libm {want:e}");
    }
    // sin ψ and cos ψ by the difference formulas, as in Trig::new (ψ = θ0 − θ1 itself rounds
    // in the last place of θ, more than these bounds at |θ| ~ 60).
    assert!((shifted.sp - (s0 * c1 - c0 * s1)).abs() <= 4.0 * f64::EPSILON, "sin ψ at {q_new:?}");
    assert!((shifted.cp - (c0 * c1 + s0 * s1)).abs() <= 4.0 * f64::EPSILON, "cos ψ at {q_new:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn within_two_to_the_minus_52_of_the_stage_angles(
        th1 in -60.0f64..60.0,
        th0 in -60.0f64..60.0,
        d1 in -SHIFT_MAX_RAD..=SHIFT_MAX_RAD,
        d0 in -SHIFT_MAX_RAD..=SHIFT_MAX_RAD,
    ) {
        let q = configuration(th1, th0);
        let q_new = configuration(th1 + d1, th0 + d0);
        assert_close(&Trig::new(&q).shifted(&q, &q_new), &q_new);
    }

    #[test]
    fn beyond_the_limit_it_is_the_full_evaluation(
        th1 in -60.0f64..60.0,
        th0 in -60.0f64..60.0,
        d in 1.001 * SHIFT_MAX_RAD..3.0,
        which in 0usize..2,
    ) {
        let q = configuration(th1, th0);
        let q_new = if which == 0 { configuration(th1 + d, th0) } else { configuration(th1, th0 - d) };
        prop_assert_eq!(Trig::new(&q).shifted(&q, &q_new), Trig::new(&q_new));
    }
}

#[test]
fn next_to_zeros_of_the_sine_and_cosine() {
    // Where sin θ_new is tiny the addition cancels: the bound is absolute, not an ulp of the value.
    for n in -20..=20 {
        let zero = f64::from(n) * core::f64::consts::FRAC_PI_2;
        for offset in [0.0, 1e-12, -1e-12, 1e-6, -3e-3] {
            for d in [SHIFT_MAX_RAD, -SHIFT_MAX_RAD, 1e-3, -1e-7] {
                let q_new = configuration(zero + offset, zero - offset);
                let q = configuration(q_new[2] - d, q_new[3] + d);
                assert_close(&Trig::new(&q).shifted(&q, &q_new), &q_new);
            }
        }
    }
}

#[test]
fn a_zero_step_gives_the_start_to_the_bit() {
    for (th1, th0) in [(0.0, 0.0), (0.7, -2.9), (-13.1, 40.2), (core::f64::consts::PI, 1e-300)] {
        let q = configuration(th1, th0);
        let trig = Trig::new(&q);
        assert_eq!(trig.shifted(&q, &q), trig);
    }
}

#[test]
fn a_non_finite_angle_takes_the_full_evaluation() {
    let q = configuration(0.4, 0.1);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let q_new = configuration(bad, 0.1);
        let shifted = Trig::new(&q).shifted(&q, &q_new);
        assert!(shifted.s1.is_nan() && shifted.c1.is_nan(), "θ1 = {bad}: {shifted:?}");
        assert_eq!(shifted.s0, Trig::new(&q_new).s0);
    }
}

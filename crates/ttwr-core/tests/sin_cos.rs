//! The inlined f64 sine–cosine against the platform's libm (glibc rounds sin and cos correctly
//! in nearly every case): within 1 ulp everywhere in its range, the hard cases near multiples of
//! π/2 included, and `None` outside it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use ttwr_core::math::{MEDIUM_RANGE, Real, sin_cos_f64};

fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    // Signed-magnitude bits mapped onto a monotone integer line.
    let key = |v: f64| {
        let bits = v.to_bits() as i64;
        if bits < 0 { i64::MIN - bits } else { bits }
    };
    key(a).abs_diff(key(b))
}

fn check(x: f64) {
    let (s, c) = sin_cos_f64(x).unwrap_or_else(|| panic!("{x} is in range"));
    let (s_ref, c_ref) = x.sin_cos();
    assert!(ulps(s, s_ref) <= 1, "sin({x:e}) = {s:e}, libm {s_ref:e}");
    assert!(ulps(c, c_ref) <= 1, "cos({x:e}) = {c:e}, libm {c_ref:e}");
}

#[test]
fn within_one_ulp_on_a_dense_grid() {
    for i in -400_000..=400_000 {
        check(i as f64 * 2.5e-4); // [−100, 100] rad
    }
    for i in 0..=20_000 {
        let x = i as f64 * 82.0; // up to the end of the range
        check(x);
        check(-x);
    }
}

#[test]
fn within_one_ulp_next_to_multiples_of_half_pi() {
    // Where x − n·π/2 cancels the reduction needs its second and third parts.
    for n in (-2000..=2000i32).filter(|n| *n != 0) {
        let x = f64::from(n) * core::f64::consts::FRAC_PI_2;
        let mut y = x;
        for _ in 0..8 {
            check(y);
            y = f64::from_bits(y.to_bits() + 1);
        }
        let mut y = x;
        for _ in 0..8 {
            check(y);
            y = f64::from_bits(y.to_bits() - 1);
        }
    }
    for x in [1e-300, -1e-300, 1e-20, 5e-324, 0.0, -0.0, core::f64::consts::FRAC_PI_4] {
        check(x);
    }
    assert_eq!(sin_cos_f64(-0.0).unwrap().0.to_bits(), (-0.0f64).to_bits(), "sin(−0) = −0");
}

#[test]
fn out_of_range_and_non_finite_arguments_are_left_to_libm() {
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 2.0 * MEDIUM_RANGE, -1e10] {
        assert!(sin_cos_f64(x).is_none(), "{x}");
        let (s, c) = x.sin_cos_fast();
        let (s_ref, c_ref) = x.sin_cos();
        assert!(s.to_bits() == s_ref.to_bits() || (s.is_nan() && s_ref.is_nan()));
        assert!(c.to_bits() == c_ref.to_bits() || (c.is_nan() && c_ref.is_nan()));
    }
    assert!(sin_cos_f64(MEDIUM_RANGE).is_some());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn within_one_ulp_anywhere_in_range(x in -MEDIUM_RANGE..MEDIUM_RANGE) {
        check(x);
    }

    #[test]
    fn odd_and_even(x in -1000.0..1000.0f64) {
        let (s, c) = sin_cos_f64(x).unwrap();
        let (sn, cn) = sin_cos_f64(-x).unwrap();
        prop_assert_eq!(sn.to_bits(), (-s).to_bits());
        prop_assert_eq!(cn.to_bits(), c.to_bits());
    }
}

//! Small numeric helpers shared by the model and the laws.

use nalgebra::{Matrix4x2, RealField};

/// Converts an `f64` literal into the working float type.
#[inline(always)]
pub fn lit<T: RealField>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle<T: RealField + Copy>(angle_rad: T) -> T {
    let two_pi = T::two_pi();
    angle_rad - two_pi * ((angle_rad - T::pi()) / two_pi).ceil()
}

/// Spectral norm (largest singular value) of a 4×2 matrix, in closed form from the 2×2 Gram
/// matrix MᵀM, so that it needs no iteration and cannot fail.
#[inline]
pub fn spectral_norm_4x2<T: RealField + Copy>(m: &Matrix4x2<T>) -> T {
    let c0 = m.column(0);
    let c1 = m.column(1);
    let a = c0.dot(&c0);
    let d = c1.dot(&c1);
    let b = c0.dot(&c1);
    let half_trace = (a + d) * lit(0.5);
    let half_diff = (a - d) * lit(0.5);
    let radius = (half_diff * half_diff + b * b).sqrt();
    (half_trace + radius).max(T::zero()).sqrt()
}

/// Sign with sgn(0) = 0 (the paper's signum in (57)).
#[inline]
pub fn signum0<T: RealField + Copy>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// Saturation sat(x) = clamp(x, −1, 1), the boundary-layer replacement of sgn.
#[inline]
pub fn sat_unit<T: RealField + Copy>(x: T) -> T {
    x.clamp(-T::one(), T::one())
}

/// Checks that every component is finite.
#[inline]
pub fn all_finite<T: RealField + Copy, I: IntoIterator<Item = T>>(values: I) -> bool {
    values.into_iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn wrap_angle_range_and_identity() {
        for k in -20..=20 {
            let a = k as f64 * 0.37;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!(((a - w) / (2.0 * PI) - ((a - w) / (2.0 * PI)).round()).abs() < 1e-12);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn spectral_norm_matches_svd() {
        let m: Matrix4x2<f64> = Matrix4x2::new(0.3, -1.2, 2.0, 0.5, -0.7, 0.1, 0.0, 1.9);
        let svd = m.svd(false, false);
        let expected = svd.singular_values.max();
        assert!((spectral_norm_4x2(&m) - expected).abs() < 1e-12);
    }

    #[test]
    fn signum_of_zero_is_zero() {
        assert_eq!(signum0(0.0_f64), 0.0);
        assert_eq!(signum0(-2.0_f64), -1.0);
        assert_eq!(sat_unit(0.25_f64), 0.25);
        assert_eq!(sat_unit(-4.0_f64), -1.0);
    }
}

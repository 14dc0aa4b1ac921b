//! Small numeric helpers shared by the model and the laws.

use nalgebra::{ComplexField, Matrix4x2, RealField, SMatrix};

pub mod care;
mod sin_cos_f64;
pub use sin_cos_f64::{MEDIUM_RANGE, sin_cos_f64};

/// The float types of the core: nalgebra's `RealField` plus a sine–cosine that can be made fast
/// per type. `f64` uses fdlibm's algorithm inlined ([`sin_cos_f64`]); `f32` a single-precision Cody–Waite reduction
/// with minimax polynomials, because libm's `sinf`/`cosf` work in f64 internally, which costs
/// ~2,250 instructions on a Cortex-M4F that has only a single-precision FPU.
pub trait Real: RealField + Copy {
    /// (sin x, cos x).
    fn sin_cos_fast(self) -> (Self, Self);
    /// ⌈x⌉, bit for bit as `ceil` (the sign of a zero result included).
    fn ceil_fast(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn sin_cos_fast(self) -> (f64, f64) {
        match sin_cos_f64(self) {
            Some(sc) => sc,
            None => ComplexField::sin_cos(self),
        }
    }

    /// Without SSE4.1 (the baseline x86-64 target) `ceil` is a libm call; below 2⁵² a round
    /// trip through i64 truncates toward zero, one comparison makes it the ceiling.
    #[inline(always)]
    fn ceil_fast(self) -> f64 {
        const TWO_POW_52: f64 = 4_503_599_627_370_496.0;
        // Larger magnitudes are integers already; NaN takes the same path.
        if self.is_nan() || self.abs() >= TWO_POW_52 {
            return ComplexField::ceil(self);
        }
        let truncated = self as i64 as f64;
        let c = if truncated < self { truncated + 1.0 } else { truncated };
        // ceil(−0.3) = −0: a zero result keeps the argument's sign.
        if c == 0.0 { f64::from_bits(self.to_bits() & (1 << 63)) } else { c }
    }
}

impl Real for f32 {
    #[inline]
    fn sin_cos_fast(self) -> (f32, f32) {
        sin_cos_f32(self)
    }

    #[inline]
    fn ceil_fast(self) -> f32 {
        ComplexField::ceil(self)
    }
}

/// sin and cos in f32 to a few ulp for |x| ≤ 8192 (Cody–Waite reduction to [−π/4, π/4] with a
/// three-part π/2, Cephes' minimax polynomials); larger or non-finite x take the libm path.
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    // Below 2^13 the products k·P1 are exact in f32 (P1 has 8 significant bits, k ≤ 2^13).
    if x.is_nan() || x.abs() > 8192.0 {
        return ComplexField::sin_cos(x);
    }
    const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
    const P1: f32 = 1.5703125;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    let k = ComplexField::round(x * FRAC_2_PI);
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The product a·b of two small fixed-size matrices (a matrix–vector product included), always
/// inlined. nalgebra's own `*` is a generic kernel call that the optimizer does not inline into
/// the closed loop's stage, which then spends its time in calls and copies; this sums
/// a_ik·b_kj in ascending k from the first term, the order of nalgebra's kernel, so the result is
/// the same to the bit. `K` ≥ 1.
#[inline(always)]
pub fn mat_mul<T: Real, const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<T, R, K>,
    b: &SMatrix<T, K, C>,
) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|i, j| {
        let mut sum = a[(i, 0)] * b[(0, j)];
        for k in 1..K {
            sum += a[(i, k)] * b[(k, j)];
        }
        sum
    })
}

/// Converts an `f64` literal into the working float type.
#[inline(always)]
pub fn lit<T: RealField>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Wraps an angle to (−π, π].
#[inline(always)]
pub fn wrap_angle<T: Real>(angle_rad: T) -> T {
    // Most angles (errors, hitch angles) are already in range. On (−3, π] the quotient below
    // lies in (−0.98, 0] and its ceiling is ±0, so the formula returns the angle itself, bit
    // for bit (0 excepted: −0 becomes +0): skip its division there.
    if angle_rad > lit(-3.0) && angle_rad <= T::pi() && angle_rad != T::zero() {
        return angle_rad;
    }
    let two_pi = T::two_pi();
    angle_rad - two_pi * ((angle_rad - T::pi()) / two_pi).ceil_fast()
}

/// Spectral norm (largest singular value) of a 4×2 matrix, in closed form from the 2×2 Gram
/// matrix MᵀM, so that it needs no iteration and cannot fail.
#[inline]
pub fn spectral_norm_4x2<T: Real>(m: &Matrix4x2<T>) -> T {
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
pub fn signum0<T: Real>(x: T) -> T {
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
pub fn sat_unit<T: Real>(x: T) -> T {
    x.clamp(-T::one(), T::one())
}

/// Checks that every component is finite.
#[inline]
pub fn all_finite<T: Real, I: IntoIterator<Item = T>>(values: I) -> bool {
    values.into_iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn wrap_angle_is_the_formula_bit_for_bit() {
        let formula = |a: f64| a - 2.0 * PI * ((a - PI) / (2.0 * PI)).ceil();
        let mut xs: Vec<f64> = (-200_000..200_000).map(|i| i as f64 * 1.37e-4).collect();
        xs.extend([0.0, -0.0, PI, -PI, 3.0, -3.0, -2.999_999_999_999_999_6, 1e-300, -1e-300]);
        xs.extend([PI + 1e-15, -PI - 1e-15, 7.0 * PI, -7.0 * PI, 1e6, -1e6]);
        for x in xs {
            assert_eq!(wrap_angle(x).to_bits(), formula(x).to_bits(), "{x:e}");
            let x32 = x as f32;
            let f32_formula = x32
                - 2.0
                    * core::f32::consts::PI
                    * ((x32 - core::f32::consts::PI) / (2.0 * core::f32::consts::PI)).ceil();
            assert_eq!(wrap_angle(x32).to_bits(), f32_formula.to_bits(), "f32 {x32:e}");
        }
    }

    #[test]
    fn ceil_fast_is_ceil_bit_for_bit() {
        let mut xs = vec![0.0, -0.0, 0.3, -0.3, 1.0, -1.0, 1.5, -1.5, 2.0f64.powi(52), -(2.0f64.powi(52))];
        xs.extend([2.0f64.powi(52) - 0.5, -(2.0f64.powi(52)) + 0.5, 1e300, -1e300, 5e-324, -5e-324]);
        xs.extend([f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN]);
        xs.extend((-20_000..20_000).map(|i| i as f64 * 0.137));
        for x in xs {
            assert_eq!(Real::ceil_fast(x).to_bits(), x.ceil().to_bits(), "{x:e}");
        }
        assert!(Real::ceil_fast(f64::NAN).is_nan());
    }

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

    proptest::proptest! {
        /// `mat_mul` is nalgebra's product to the bit, for every shape the model uses (the
        /// closed loop's results must not move when it replaces `*`).
        #[test]
        fn mat_mul_is_nalgebras_product_to_the_bit(v in proptest::collection::vec(-1e3f64..1e3, 48)) {
            use nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
            let m4 = Matrix4::from_iterator(v[0..16].iter().copied());
            let m24 = Matrix2x4::from_iterator(v[16..24].iter().copied());
            let m42 = Matrix4x2::from_iterator(v[24..32].iter().copied());
            let m2 = Matrix2::from_iterator(v[32..36].iter().copied());
            let v2 = Vector2::from_iterator(v[36..38].iter().copied());
            let v4 = Vector4::from_iterator(v[38..42].iter().copied());
            let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<std::vec::Vec<_>>();
            proptest::prop_assert_eq!(bits(mat_mul(&m24, &m4).as_slice()), bits((m24 * m4).as_slice()));
            proptest::prop_assert_eq!(bits(mat_mul(&m24, &m42).as_slice()), bits((m24 * m42).as_slice()));
            proptest::prop_assert_eq!(bits(mat_mul(&m24, &v4).as_slice()), bits((m24 * v4).as_slice()));
            proptest::prop_assert_eq!(bits(mat_mul(&m42, &v2).as_slice()), bits((m42 * v2).as_slice()));
            proptest::prop_assert_eq!(bits(mat_mul(&m2, &m2).as_slice()), bits((m2 * m2).as_slice()));
            proptest::prop_assert_eq!(bits(mat_mul(&m2, &v2).as_slice()), bits((m2 * v2).as_slice()));
        }
    }

    #[test]
    fn fast_f32_sin_cos_is_accurate() {
        let mut worst = 0.0f64;
        for i in -200_000..=200_000 {
            let x = i as f32 * 0.0413;
            let (s, c) = sin_cos_f32(x);
            let xd = x as f64;
            worst = worst.max((s as f64 - xd.sin()).abs()).max((c as f64 - xd.cos()).abs());
        }
        assert!(worst < 3e-7, "worst error {worst}");
        let (s, c) = sin_cos_f32(1.0e6);
        assert!((s as f64 - 1.0e6f64.sin()).abs() < 1e-6 && (c as f64 - 1.0e6f64.cos()).abs() < 1e-6);
        assert!(sin_cos_f32(f32::NAN).0.is_nan());
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
    }

    #[test]
    fn signum_of_zero_is_zero() {
        assert_eq!(signum0(0.0_f64), 0.0);
        assert_eq!(signum0(-2.0_f64), -1.0);
        assert_eq!(sat_unit(0.25_f64), 0.25);
        assert_eq!(sat_unit(-4.0_f64), -1.0);
    }
}

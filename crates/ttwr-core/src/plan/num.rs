//! Scalar helpers in f64 that build with and without std: the inherent float methods exist only
//! with std, so the planner calls the maths through nalgebra's traits (libm without std).

use nalgebra::{ComplexField, RealField};

use crate::math::Real;

/// √x.
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    ComplexField::sqrt(x)
}

/// |x|.
#[inline]
pub(crate) fn abs(x: f64) -> f64 {
    ComplexField::abs(x)
}

/// (sin x, cos x).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    Real::sin_cos_fast(x)
}

/// atan2(y, x).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    RealField::atan2(y, x)
}

/// atan(x).
#[inline]
pub(crate) fn atan(x: f64) -> f64 {
    ComplexField::atan(x)
}

/// tan(x).
#[inline]
pub(crate) fn tan(x: f64) -> f64 {
    ComplexField::tan(x)
}

/// ⌊x⌋.
#[inline]
pub(crate) fn floor(x: f64) -> f64 {
    ComplexField::floor(x)
}

/// ⌈x⌉.
#[inline]
pub(crate) fn ceil(x: f64) -> f64 {
    ComplexField::ceil(x)
}

/// The angle wrapped to (−π, π].
#[inline]
pub(crate) fn wrap(angle_rad: f64) -> f64 {
    crate::math::wrap_angle(angle_rad)
}

/// Nodes and weights of the 8-point Gauss–Legendre rule on [−1, 1] (exact to degree 15).
pub(crate) const GAUSS_8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

//! Vehicle parameters (Table I) and their one-time validation.

use crate::error::Error;
use crate::math::Real;
use crate::math::lit;

/// Physical parameters of a TTWR (Table I), SI units.
///
/// Geometry (ERRATA, general hitch): hitch H = P1 + d1·e(θ1), tractor axle midpoint
/// P0 = H + d0·e(θ0), tractor centroid C0 = P0 + a0·e(θ0), trailer centroid C1 = P1 + a1·e(θ1).
/// The paper's model is d0 = 0, d1 = d.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct VehicleParams<T> {
    /// Tractor mass m0 \[kg\].
    pub m0_kg: T,
    /// Trailer mass m1 \[kg\].
    pub m1_kg: T,
    /// Tractor yaw inertia about its centroid I0 [kg·m²].
    pub i0_kgm2: T,
    /// Trailer yaw inertia about its centroid I1 [kg·m²].
    pub i1_kgm2: T,
    /// Trailer length d1 = |P1 H| \[m\] (the paper's d when d0 = 0).
    pub d1_m: T,
    /// Off-axle hitch offset d0 = |H P0| \[m\]; 0 for the paper's on-axle model (Sec. VII.B.3).
    pub d0_m: T,
    /// Tractor wheel radius r \[m\].
    pub r_m: T,
    /// Half the distance between the tractor's driving wheels, b \[m\] (Table I gives 2b).
    pub b_m: T,
    /// Distance P0 → C0 along the tractor axis, a0 \[m\].
    pub a0_m: T,
    /// Distance P1 → C1 along the trailer axis, a1 \[m\].
    pub a1_m: T,
}

impl<T: Real> VehicleParams<T> {
    /// The nominal values of Table I: m0 = 0.9 kg, m1 = 0.33 kg, I0 = 0.0035 kg·m²,
    /// I1 = 0.00078 kg·m², d = 0.17 m, r = 0.026 m, 2b = 0.119 m, a0 = 0.029 m, a1 = 0, d0 = 0.
    pub fn paper() -> Self {
        Self {
            m0_kg: lit(0.9),
            m1_kg: lit(0.33),
            i0_kgm2: lit(0.0035),
            i1_kgm2: lit(0.00078),
            d1_m: lit(0.17),
            d0_m: T::zero(),
            r_m: lit(0.026),
            b_m: lit(0.119 / 2.0),
            a0_m: lit(0.029),
            a1_m: T::zero(),
        }
    }

    /// Checks every field: all must be finite; masses, inertias, d1, r and b must be positive.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending field.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = [
            ("m0_kg", self.m0_kg),
            ("m1_kg", self.m1_kg),
            ("i0_kgm2", self.i0_kgm2),
            ("i1_kgm2", self.i1_kgm2),
            ("d1_m", self.d1_m),
            ("r_m", self.r_m),
            ("b_m", self.b_m),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > T::zero()) {
                return Err(Error::InvalidParameter { name });
            }
        }
        for (name, value) in [("d0_m", self.d0_m), ("a0_m", self.a0_m), ("a1_m", self.a1_m)] {
            if !value.is_finite() {
                return Err(Error::InvalidParameter { name });
            }
        }
        Ok(())
    }

    /// Converts to another float type (e.g. the f64 defaults to f32 for an embedded target).
    pub fn cast<U: Real>(&self) -> VehicleParams<U>
    where
        T: Into<f64>,
    {
        let f = |x: T| -> U { nalgebra::convert(x.into()) };
        VehicleParams {
            m0_kg: f(self.m0_kg),
            m1_kg: f(self.m1_kg),
            i0_kgm2: f(self.i0_kgm2),
            i1_kgm2: f(self.i1_kgm2),
            d1_m: f(self.d1_m),
            d0_m: f(self.d0_m),
            r_m: f(self.r_m),
            b_m: f(self.b_m),
            a0_m: f(self.a0_m),
            a1_m: f(self.a1_m),
        }
    }
}

impl<T: Real> Default for VehicleParams<T> {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_are_valid() {
        assert_eq!(VehicleParams::<f64>::paper().validate(), Ok(()));
        assert_eq!(VehicleParams::<f32>::paper().validate(), Ok(()));
    }

    #[test]
    fn each_invalid_field_is_named() {
        let base = VehicleParams::<f64>::paper();
        type Spoil = fn(&mut VehicleParams<f64>);
        let cases: [(&str, Spoil); 10] = [
            ("m0_kg", |p| p.m0_kg = 0.0),
            ("m1_kg", |p| p.m1_kg = -1.0),
            ("i0_kgm2", |p| p.i0_kgm2 = f64::NAN),
            ("i1_kgm2", |p| p.i1_kgm2 = 0.0),
            ("d1_m", |p| p.d1_m = -0.17),
            ("r_m", |p| p.r_m = f64::INFINITY),
            ("b_m", |p| p.b_m = 0.0),
            ("d0_m", |p| p.d0_m = f64::NAN),
            ("a0_m", |p| p.a0_m = f64::NEG_INFINITY),
            ("a1_m", |p| p.a1_m = f64::NAN),
        ];
        for (name, spoil) in cases {
            let mut p = base;
            spoil(&mut p);
            assert_eq!(p.validate(), Err(Error::InvalidParameter { name }));
        }
    }

    #[test]
    fn negative_offsets_are_allowed() {
        let mut p = VehicleParams::<f64>::paper();
        p.a0_m = -0.01;
        p.d0_m = 0.04;
        assert_eq!(p.validate(), Ok(()));
    }
}

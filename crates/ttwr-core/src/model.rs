//! A validated vehicle model: the parameters plus the constant groups of (26).

use crate::error::Error;
use crate::math::Real;
use crate::params::VehicleParams;

/// Vehicle parameters that passed [`VehicleParams::validate`], with the lumped constants of (26)
/// precomputed. Build it once with [`Model::new`]; every model function then takes `&Model` and
/// cannot fail on the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model<T> {
    params: VehicleParams<T>,
    /// M = m0 + m1 [kg].
    pub(crate) mass_total: T,
    /// A = a1·m1 + d1·m0 [kg·m].
    pub(crate) mass_moment_trailer: T,
    /// L0 = a0 + d0: the offset H → C0 along e(θ0) [m] (ERRATA: a0 → a0 + d0 off-axle).
    pub(crate) hitch_to_c0_m: T,
    /// m0·L0 [kg·m].
    pub(crate) m0_l0: T,
    /// I_θ1 = m1·a1² + m0·d1² + I1 [kg·m²].
    pub(crate) inertia_theta1: T,
    /// I_θ0 = m0·L0² + I0 [kg·m²].
    pub(crate) inertia_theta0: T,
    /// 1/d1 [1/m]: the kinematics divide by the hitch length at every evaluation.
    pub(crate) inv_d1: T,
    /// 1/r [1/m]: the input matrix divides by the wheel radius.
    pub(crate) inv_r: T,
    /// r/2 [m], a constant of B̄⁻¹ in closed form (`dynamics::closed_form::bbar_inverse_u`).
    pub(crate) half_r: T,
    /// 1/b [1/m], likewise.
    pub(crate) inv_b: T,
    /// d0/b, likewise.
    pub(crate) d0_over_b: T,
}

impl<T: Real> Model<T> {
    /// Validates `params` and precomputes the constants.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn new(params: VehicleParams<T>) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self::from_valid(params))
    }

    fn from_valid(params: VehicleParams<T>) -> Self {
        let p = params;
        let l0 = p.a0_m + p.d0_m;
        Self {
            params,
            mass_total: p.m0_kg + p.m1_kg,
            mass_moment_trailer: p.a1_m * p.m1_kg + p.d1_m * p.m0_kg,
            hitch_to_c0_m: l0,
            m0_l0: p.m0_kg * l0,
            inertia_theta1: p.m1_kg * p.a1_m * p.a1_m + p.m0_kg * p.d1_m * p.d1_m + p.i1_kgm2,
            inertia_theta0: p.m0_kg * l0 * l0 + p.i0_kgm2,
            inv_d1: T::one() / p.d1_m,
            inv_r: T::one() / p.r_m,
            half_r: p.r_m * crate::math::lit(0.5),
            inv_b: T::one() / p.b_m,
            d0_over_b: p.d0_m / p.b_m,
        }
    }

    /// The same model with the hitch offset d0 replaced (finite, any sign: a state estimator
    /// varies it): only the constants that depend on d0 change.
    #[inline]
    pub fn with_hitch_offset(&self, d0_m: T) -> Self {
        Self::from_valid(VehicleParams { d0_m, ..self.params })
    }

    /// The paper's nominal model (Table I, on-axle).
    pub fn paper() -> Self {
        // Table I holds positive, finite constants: nothing to validate.
        Self::from_valid(VehicleParams::paper())
    }

    /// The validated parameters.
    #[inline]
    pub fn params(&self) -> &VehicleParams<T> {
        &self.params
    }

    /// The inertia I_θ1 = m1·a1² + m0·d1² + I1 of (26) [kg·m²].
    #[inline]
    pub fn inertia_theta1(&self) -> T {
        self.inertia_theta1
    }

    /// The inertia I_θ0 = m0·(a0 + d0)² + I0 of (26) [kg·m²].
    #[inline]
    pub fn inertia_theta0(&self) -> T {
        self.inertia_theta0
    }
}

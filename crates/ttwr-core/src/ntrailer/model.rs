//! The parameters of a tractor with N on-axle trailers and the validated model with the
//! constant groups of its mass matrix precomputed.

use nalgebra::SMatrix;

use super::{MAX_TRAILERS, theta_index};
use crate::error::Error;
use crate::math::Real;
use crate::params::VehicleParams;

/// The tractor: a differential drive (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractorBody<T> {
    /// Mass m0 \[kg\].
    pub m_kg: T,
    /// Yaw inertia about the centroid I0 [kg·m²].
    pub i_kgm2: T,
    /// Distance from the axle midpoint P0 to the centroid C0 along the body, a0 \[m\].
    pub a_m: T,
    /// Wheel radius r \[m\].
    pub r_m: T,
    /// Half the track between the driving wheels, b \[m\].
    pub b_m: T,
}

/// One passive trailer hitched on-axle to the body ahead (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrailerBody<T> {
    /// Mass m_i \[kg\].
    pub m_kg: T,
    /// Yaw inertia about the centroid I_i [kg·m²].
    pub i_kgm2: T,
    /// Length L_i from this trailer's axle midpoint P_i to its hitch, the axle midpoint
    /// P_{i−1} of the body ahead \[m\].
    pub length_m: T,
    /// Distance from P_i to the centroid C_i along the trailer, a_i \[m\].
    pub a_m: T,
}

/// A tractor and its N trailers, `trailers[0]` hitched to the tractor, `trailers[N − 1]` last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NTrailerParams<T, const N: usize> {
    /// The tractor.
    pub tractor: TractorBody<T>,
    /// The trailers, front to back.
    pub trailers: [TrailerBody<T>; N],
}

impl<T: Real, const N: usize> NTrailerParams<T, N> {
    /// The paper's robot (Table I) with N copies of its trailer: every trailer has the paper's
    /// m1, I1, d and a1.
    pub fn paper_chain() -> Self {
        Self::from_single(&VehicleParams::paper())
    }

    /// The single-trailer parameters `p` with its trailer repeated N times (d0 is ignored: the
    /// chain is on-axle).
    pub fn from_single(p: &VehicleParams<T>) -> Self {
        Self {
            tractor: TractorBody { m_kg: p.m0_kg, i_kgm2: p.i0_kgm2, a_m: p.a0_m, r_m: p.r_m, b_m: p.b_m },
            trailers: [TrailerBody { m_kg: p.m1_kg, i_kgm2: p.i1_kgm2, length_m: p.d1_m, a_m: p.a1_m }; N],
        }
    }

    /// Checks every field: all finite; masses, inertias, lengths, r and b positive.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending field, e.g. `trailers[1].length_m`.
    pub fn validate(&self) -> Result<(), Error> {
        let t = &self.tractor;
        let positive = |v: T| v.is_finite() && v > T::zero();
        for (name, v) in [
            ("tractor.m_kg", t.m_kg),
            ("tractor.i_kgm2", t.i_kgm2),
            ("tractor.r_m", t.r_m),
            ("tractor.b_m", t.b_m),
        ] {
            if !positive(v) {
                return Err(Error::InvalidParameter { name });
            }
        }
        if !t.a_m.is_finite() {
            return Err(Error::InvalidParameter { name: "tractor.a_m" });
        }
        for (k, trailer) in self.trailers.iter().enumerate() {
            let [m, i, l, a] = TRAILER_FIELD_NAMES[k.min(MAX_TRAILERS - 1)];
            for (name, v) in [(m, trailer.m_kg), (i, trailer.i_kgm2), (l, trailer.length_m)] {
                if !positive(v) {
                    return Err(Error::InvalidParameter { name });
                }
            }
            if !trailer.a_m.is_finite() {
                return Err(Error::InvalidParameter { name: a });
            }
        }
        Ok(())
    }
}

/// The field names of each trailer, for the error of [`NTrailerParams::validate`].
const TRAILER_FIELD_NAMES: [[&str; 4]; MAX_TRAILERS] = [
    ["trailers[0].m_kg", "trailers[0].i_kgm2", "trailers[0].length_m", "trailers[0].a_m"],
    ["trailers[1].m_kg", "trailers[1].i_kgm2", "trailers[1].length_m", "trailers[1].a_m"],
    ["trailers[2].m_kg", "trailers[2].i_kgm2", "trailers[2].length_m", "trailers[2].a_m"],
    ["trailers[3].m_kg", "trailers[3].i_kgm2", "trailers[3].length_m", "trailers[3].a_m"],
    ["trailers[4].m_kg", "trailers[4].i_kgm2", "trailers[4].length_m", "trailers[4].a_m"],
];

/// A validated chain model with the constants of its mass matrix, indexed by configuration
/// coordinate (entries 0 and 1, the position, are unused in the per-heading arrays).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NTrailerModel<T, const N: usize, const D: usize> {
    params: NTrailerParams<T, N>,
    /// Σ m_i over every body \[kg\].
    pub(crate) mass_total: T,
    /// μ_k = Σ_i m_i·ℓ_ik: the first moment of mass that heading k carries [kg·m].
    pub(crate) mass_moment: [T; D],
    /// G_jk = Σ_i m_i·ℓ_ij·ℓ_ik, plus I_k on the diagonal [kg·m²].
    pub(crate) inertia: SMatrix<T, D, D>,
    /// L_k of the trailer whose heading is coordinate k; 0 at the tractor's \[m\].
    pub(crate) length: [T; D],
    /// 1 / L_k, 0 at the tractor's [1/m].
    pub(crate) inv_length: [T; D],
}

impl<T: Real, const N: usize, const D: usize> NTrailerModel<T, N, D> {
    /// D = N + 3 and 1 ≤ N ≤ 5, checked when the type is instantiated.
    const SHAPE_OK: () = assert!(D == N + 3 && N >= 1 && N <= MAX_TRAILERS, "need D = N + 3, 1 <= N <= 5");

    /// Validates `params` and precomputes the constants.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn new(params: NTrailerParams<T, N>) -> Result<Self, Error> {
        let () = Self::SHAPE_OK;
        params.validate()?;
        Ok(Self::from_valid(params))
    }

    /// The paper's robot with N copies of its trailer ([`NTrailerParams::paper_chain`]).
    pub fn paper_chain() -> Self {
        let () = Self::SHAPE_OK;
        Self::from_valid(NTrailerParams::paper_chain())
    }

    fn from_valid(params: NTrailerParams<T, N>) -> Self {
        let mut masses = [T::zero(); D];
        let mut offsets = [T::zero(); D];
        let mut inertias = [T::zero(); D];
        let mut length = [T::zero(); D];
        let mut inv_length = [T::zero(); D];
        let t0 = theta_index(N, 0);
        masses[t0] = params.tractor.m_kg;
        offsets[t0] = params.tractor.a_m;
        inertias[t0] = params.tractor.i_kgm2;
        for (k, trailer) in params.trailers.iter().enumerate() {
            let c = theta_index(N, k + 1);
            masses[c] = trailer.m_kg;
            offsets[c] = trailer.a_m;
            inertias[c] = trailer.i_kgm2;
            length[c] = trailer.length_m;
            inv_length[c] = T::one() / trailer.length_m;
        }
        // ℓ(i, j): how far heading j moves body i's centroid: C_i = P_N + Σ_{j behind i} L_j e(θ_j)
        // + a_i e(θ_i). Headings behind body i have smaller coordinate indices.
        let arm = |i: usize, j: usize| -> T {
            if j < i {
                length[j]
            } else if j == i {
                offsets[i]
            } else {
                T::zero()
            }
        };
        let mut mass_moment = [T::zero(); D];
        let mut inertia = SMatrix::<T, D, D>::zeros();
        // Sums over every body i of m_i times its arms (positions 0, 1 carry no mass).
        let over_bodies = |f: &dyn Fn(usize) -> T| (2..D).fold(T::zero(), |acc, i| acc + masses[i] * f(i));
        for j in 2..D {
            mass_moment[j] = over_bodies(&|i| arm(i, j));
            for k in 2..D {
                inertia[(j, k)] = over_bodies(&|i| arm(i, j) * arm(i, k));
            }
            inertia[(j, j)] += inertias[j];
        }
        let mass_total = masses.iter().fold(T::zero(), |acc, m| acc + *m);
        Self { params, mass_total, mass_moment, inertia, length, inv_length }
    }

    /// The validated parameters.
    #[inline]
    pub fn params(&self) -> &NTrailerParams<T, N> {
        &self.params
    }

    /// The number of trailers N.
    #[inline]
    pub const fn trailers(&self) -> usize {
        N
    }

    /// The total mass Σ m_i \[kg\].
    #[inline]
    pub fn mass_total(&self) -> T {
        self.mass_total
    }

    /// L_k for the heading at coordinate `index` (0 for the tractor's or a position index) \[m\].
    #[inline]
    pub fn length_at(&self, index: usize) -> T {
        self.length.get(index).copied().unwrap_or_else(T::zero)
    }

    /// The wheel radius and half track (r, b) \[m\].
    #[inline]
    pub fn wheel_geometry(&self) -> (T, T) {
        (self.params.tractor.r_m, self.params.tractor.b_m)
    }
}

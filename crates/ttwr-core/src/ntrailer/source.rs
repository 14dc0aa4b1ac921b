//! Where a chain law reads its reference, and the law interface the closed loop drives.
//!
//! A reference source gives the chain's reference at a time together with its direction of
//! motion, which stays defined at rest (at a cusp the reference speed is zero but the next
//! motion's direction is known): [`FlatReference`] is the flatness map on a flat output in
//! time; a path with a time law is the other ([`super::timed_path`]).

use nalgebra::{SVector, Vector2};

use super::flat::{ChainReference, ChainReferenceConfig, FlatJet};
use super::kinematics::ChainTrig;
use super::law::{ChainControlOutput, ChainController};
use super::model::NTrailerModel;
use crate::error::Error;
use crate::math::Real;
use crate::reference::Direction;

/// A chain reference in time, with its direction of motion.
pub trait ChainReferenceSource<T, const N: usize, const D: usize> {
    /// The reference at `t_s` and the direction the chain moves (or is about to move) in.
    ///
    /// # Errors
    /// The source's refusal of `t_s` (a non-finite time, a reference speed below a minimum).
    fn chain_reference(
        &self,
        model: &NTrailerModel<T, N, D>,
        t_s: T,
    ) -> Result<(ChainReference<T, D>, Direction), Error>;
}

/// The flatness map ([`ChainReference::at`]) on a flat output in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatReference<T, F> {
    /// The last trailer's axle midpoint P_N(t).
    pub flat: F,
    /// The minimum speed and the direction.
    pub config: ChainReferenceConfig<T>,
}

impl<T: Real, const N: usize, const D: usize, F: FlatJet<T>> ChainReferenceSource<T, N, D>
    for FlatReference<T, F>
{
    fn chain_reference(
        &self,
        model: &NTrailerModel<T, N, D>,
        t_s: T,
    ) -> Result<(ChainReference<T, D>, Direction), Error> {
        Ok((ChainReference::at(model, &self.flat, t_s, &self.config)?, self.config.direction))
    }
}

/// A chain tracking law as the closed loop ([`super::simulate::ChainLoop`]) drives it: the
/// reference (with whatever the law precomputes from it) once per instant, then one update per
/// RK4 stage or sample.
pub trait ChainLaw<T, const D: usize> {
    /// The reference with the law's per-instant data (e.g. a gain scheduled on it).
    type Reference: Copy;

    /// The reference at `t_s`.
    ///
    /// # Errors
    /// The reference's errors.
    fn law_reference(&self, t_s: T) -> Result<Self::Reference, Error>;

    /// One update on the measured configuration q (with its trigonometry) and velocities ν.
    ///
    /// # Errors
    /// The law's refusals (non-finite state, a hitch angle past the limit, a singular matrix).
    fn law_update(
        &self,
        r: &Self::Reference,
        q: &SVector<T, D>,
        t: &ChainTrig<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error>;
}

/// The cascade ([`ChainController`]) as the loop drives it: the flatness map's reference, one
/// update per stage.
impl<T: Real, const N: usize, const D: usize, F: FlatJet<T>> ChainLaw<T, D> for ChainController<T, N, D, F> {
    type Reference = ChainReference<T, D>;

    fn law_reference(&self, t_s: T) -> Result<ChainReference<T, D>, Error> {
        self.reference(t_s)
    }

    fn law_update(
        &self,
        r: &ChainReference<T, D>,
        q: &SVector<T, D>,
        t: &ChainTrig<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error> {
        self.update_with(r, q, t, nu)
    }
}

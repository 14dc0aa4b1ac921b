//! The flat-output interface: [`FlatSample`] and the [`FlatOutput`] trait (6), (11), with the
//! hook of a tabulated reference. A leaf of its own, so that the flat outputs outside this module
//! ([`crate::s_curve`], [`crate::forward_reverse`]) implement the trait without importing the
//! trajectories of [`crate::flat`], which name them.

use crate::reference::{Reference, ReferenceConfig};

/// A flat-output sample: `x[k]`, `y[k]` are the k-th time derivatives (k = 0..=4) [m/sᵏ].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSample<T> {
    /// x_r and its derivatives 1..=4.
    pub x: [T; 5],
    /// y_r and its derivatives 1..=4.
    pub y: [T; 5],
}

/// A smooth flat output (x_r(t), y_r(t)) with derivatives up to the fourth order.
pub trait FlatOutput<T> {
    /// The output and its derivatives at time `t_s`.
    fn sample(&self, t_s: T) -> FlatSample<T>;

    /// The flatness map at `t_s` for `cfg` where this flat output carries it already evaluated,
    /// `None` (the default) where it does not: [`Reference::at`] (`with_angles`),
    /// [`Reference::at_without_angles`] (not) and [`Reference::pose_at`] ask here first and
    /// evaluate the map on [`FlatOutput::sample`] otherwise. The simulator's sweeps keep one
    /// table of references per trajectory and time grid, shared by the runs of a batch
    /// (docs/sweep-reference-cache.md): the map is the same for every run that tracks the same
    /// trajectory, so it need not be evaluated again in each.
    ///
    /// An implementation returns either `None` or exactly, to the bit, what that evaluation on
    /// its own samples gives at `t_s` for `cfg`; never a reference the evaluation would refuse.
    #[inline(always)]
    fn tabulated_reference(
        &self,
        t_s: T,
        cfg: &ReferenceConfig<T>,
        with_angles: bool,
    ) -> Option<Reference<T>> {
        let _ = (t_s, cfg, with_angles);
        None
    }
}

impl<T, F: FlatOutput<T> + ?Sized> FlatOutput<T> for &F {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        (**self).sample(t_s)
    }

    #[inline(always)]
    fn tabulated_reference(
        &self,
        t_s: T,
        cfg: &ReferenceConfig<T>,
        with_angles: bool,
    ) -> Option<Reference<T>> {
        (**self).tabulated_reference(t_s, cfg, with_angles)
    }
}

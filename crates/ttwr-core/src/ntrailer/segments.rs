//! A manoeuvre in segments joined at stops: each a [`TimedPath`] from rest to rest, the next
//! one starting where the last stopped, in either direction (a cusp where they differ): the
//! shape of a parking plan. No allocation: the segments are the caller's slice.
//!
//! At time t the reference is the segment in motion; between two segments (and before the first,
//! after the last) the chain holds the pose where one stopped, with the direction of the motion
//! to come, so that a law scheduled on the direction (the LQ law) turns its gain at rest.

use super::flat::{ChainReference, FlatJet};
use super::model::NTrailerModel;
use super::source::ChainReferenceSource;
use super::timed_path::TimedPath;
use crate::error::Error;
use crate::math::Real;
use crate::reference::Direction;

/// The segments of a manoeuvre, in time order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segments<'a, T, P> {
    /// Each segment with its own time law; their motions must not overlap in time.
    pub segments: &'a [TimedPath<T, P>],
}

impl<T: Real, P> Segments<'_, T, P> {
    /// Checks every segment and that they follow one another in time.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending field (`segments` for an empty list or
    /// segments whose motions overlap).
    pub fn validate(&self) -> Result<(), Error> {
        if self.segments.is_empty() {
            return Err(Error::InvalidParameter { name: "segments" });
        }
        let mut previous_end: Option<T> = None;
        for s in self.segments {
            s.validate()?;
            if previous_end.is_some_and(|end| s.time_law.start_s < end) {
                return Err(Error::InvalidParameter { name: "segments" });
            }
            previous_end = Some(s.time_law.end_s());
        }
        Ok(())
    }

    /// The segment whose pose the reference takes at `t_s`: the one in motion, the last that
    /// stopped (between two), the first before any moves, the last after all have; `None` only
    /// for no segments.
    pub fn segment_at(&self, t_s: T) -> Option<&TimedPath<T, P>> {
        self.segments.iter().rev().find(|s| s.time_law.start_s <= t_s).or(self.segments.first())
    }

    /// The direction of the motion in progress or to come at `t_s` (`None` after the last stop).
    fn direction_at(&self, t_s: T) -> Option<Direction> {
        self.segments.iter().find(|s| t_s < s.time_law.end_s()).map(|s| s.direction)
    }
}

impl<T: Real, const N: usize, const D: usize, P: FlatJet<T>> ChainReferenceSource<T, N, D>
    for Segments<'_, T, P>
{
    fn chain_reference(
        &self,
        model: &NTrailerModel<T, N, D>,
        t_s: T,
    ) -> Result<(ChainReference<T, D>, Direction), Error> {
        let segment = self.segment_at(t_s).ok_or(Error::InvalidParameter { name: "segments" })?;
        let (r, own) = segment.chain_reference(model, t_s)?;
        // After the last stop: its end pose at rest, in its own direction.
        Ok((r, self.direction_at(t_s).unwrap_or(own)))
    }
}

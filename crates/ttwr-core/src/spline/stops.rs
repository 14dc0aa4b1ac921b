//! The stop windows of a spline with declared stops (docs/spline.md, §8): where the
//! stop-and-go controller ([`crate::stop_and_go`]) holds each stop's pose at rest, and the
//! direction of travel after it, read off the spline's own tangent.

use super::{Piece, Spline, SplineError};
use crate::flat::FlatOutput;
use crate::forward_reverse::StopWindow;
use crate::math::{Real, lit};
use crate::reference::{Direction, Reference, ReferenceConfig};
use crate::stop_and_go::Stop;

/// Speed samples per piece when marching out of a stop to the hold speed; the crossing is then
/// refined by bisection.
const MARCH_PER_PIECE: usize = 256;
/// The most march samples of one crossing (a span of 2²⁰ shortest pieces).
const MAX_MARCH: usize = 1 << 28;
/// Bisection steps of a crossing (the bracket shrinks to 2⁻⁶⁰ of a march step).
const BISECTIONS: usize = 60;

impl<T: Real, S: AsRef<[Piece<T>]>> Spline<T, S> {
    /// The speed |(ẋ, ẏ)| at `t_s` [m/s].
    fn speed_mps(&self, t_s: T) -> T {
        let f = self.sample(t_s);
        f.x[1].hypot(f.y[1])
    }

    /// The knots where the spline stops: its velocity there is exactly zero (the knot jet of a
    /// declared stop; any other knot moves at no less than the minimum speed), at the last knot
    /// below 1e-9 m/s.
    fn is_stop_knot(&self, i: usize) -> bool {
        let pieces = self.pieces();
        match i {
            _ if i < self.count => {
                let (x, y) = pieces[i].eval(pieces[i].t0_s);
                x[1] == T::zero() && y[1] == T::zero()
            }
            // The last knot is the last piece's end, where its polynomial's velocity is zero only
            // to round-off: a stop there is below a nanometre per second.
            _ => {
                let (x, y) = pieces[self.count - 1].eval(self.end_s());
                x[1].hypot(y[1]) <= lit(1e-9)
            }
        }
    }

    /// From the stop at `t_stop_s`, marching toward `bound_s` (earlier or later), the first time
    /// the speed reaches `hold_speed_mps`, or `bound_s` if it never does.
    fn hold_crossing(&self, t_stop_s: T, bound_s: T, hold_speed_mps: T) -> T {
        let pieces = self.pieces();
        let shortest = pieces.iter().fold(pieces[0].h_s, |m, p| m.min(p.h_s));
        let step = shortest / lit(MARCH_PER_PIECE as f64);
        let sign = if bound_s < t_stop_s { -T::one() } else { T::one() };
        let mut inside = t_stop_s;
        // Bounded, so that a non-finite time (it cannot be for a built spline) cannot hang.
        for _ in 0..MAX_MARCH {
            let next = inside + sign * step;
            if (next - bound_s) * sign >= T::zero() {
                if self.speed_mps(bound_s) < hold_speed_mps {
                    return bound_s;
                }
                return self.bisect(inside, bound_s, hold_speed_mps);
            }
            if self.speed_mps(next) >= hold_speed_mps {
                return self.bisect(inside, next, hold_speed_mps);
            }
            inside = next;
        }
        bound_s
    }

    /// The crossing between `inside` (speed below the hold speed) and `outside` (at or above it).
    fn bisect(&self, mut inside: T, mut outside: T, hold_speed_mps: T) -> T {
        let half: T = lit(0.5);
        for _ in 0..BISECTIONS {
            let mid = (inside + outside) * half;
            if self.speed_mps(mid) < hold_speed_mps {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        outside
    }

    /// The stop windows of the spline's declared stops, in time order, written to `out`; returns
    /// how many.
    ///
    /// Each window is the interval around the stop's knot time where the speed stays below
    /// `hold_speed_mps` (found by marching 256 samples per shortest piece, then bisection; clamped
    /// to the spline's time range for a stop at its first or last waypoint). The pose held is the
    /// stop's position with the trailer heading and hitch angle of the reference at the window's
    /// start (at its end for a stop at the first waypoint). The direction of travel starts as
    /// `cfg.direction`; a stop where the spline's tangent flips (its velocities at the two ends
    /// of the window point more than 90° apart: a cusp) reverses it for the segment after, so the
    /// vehicle keeps facing the way it came.
    ///
    /// # Errors
    /// [`SplineError::InvalidHoldSpeed`] unless `cfg.min_speed_mps` < `hold_speed_mps` (finite);
    /// [`SplineError::Capacity`] for more stops than `out` holds;
    /// [`SplineError::HoldSpeedNotReached`] for a stop whose window spans the whole spline (no
    /// moving side to take the pose from).
    pub fn stop_windows(
        &self,
        hold_speed_mps: T,
        cfg: &ReferenceConfig<T>,
        out: &mut [Stop<T>],
    ) -> Result<usize, SplineError> {
        if !(hold_speed_mps.is_finite() && hold_speed_mps > cfg.min_speed_mps) {
            return Err(SplineError::InvalidHoldSpeed);
        }
        let needed = (0..=self.count).filter(|&i| self.is_stop_knot(i)).count();
        if needed > out.len() {
            return Err(SplineError::Capacity { needed, capacity: out.len() });
        }
        let mut direction = cfg.direction;
        let mut written = 0;
        for i in (0..=self.count).filter(|&i| self.is_stop_knot(i)) {
            let Some(t_stop) = self.knot_time_s(i) else { continue };
            let start_s = self.hold_crossing(t_stop, self.start_s(), hold_speed_mps);
            let end_s = self.hold_crossing(t_stop, self.end_s(), hold_speed_mps);
            let (before, after) = (self.sample(start_s), self.sample(end_s));
            let dot = before.x[1] * after.x[1] + before.y[1] * after.y[1];
            let after_direction = match (dot < T::zero(), direction) {
                (false, d) => d,
                (true, Direction::Forward) => Direction::Reverse,
                (true, Direction::Reverse) => Direction::Forward,
            };
            // The pose from the moving side of the window (its start, unless the spline starts at
            // rest here), in that side's direction.
            let (pose_s, pose_direction) =
                if i == 0 { (end_s, after_direction) } else { (start_s, direction) };
            let pose_cfg = ReferenceConfig { direction: pose_direction, ..*cfg };
            let r = Reference::at(self, pose_s, &pose_cfg)
                .map_err(|_| SplineError::HoldSpeedNotReached { waypoint: i })?;
            let (th1_rad, psi_rad) = (r.th1r, r.tan_psi_r.atan());
            let at_stop = self.sample(t_stop);
            let window =
                StopWindow { start_s, end_s, x_m: at_stop.x[0], y_m: at_stop.y[0], th1_rad, psi_rad };
            out[written] = Stop { window, after: after_direction };
            written += 1;
            direction = after_direction;
        }
        Ok(written)
    }
}

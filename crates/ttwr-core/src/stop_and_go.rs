//! The stop-and-go controller: a reference in segments joined at stops, tracked by one FLDC /
//! RAFLDC whose reference switches at each stop (docs/reverse.md, §4).
//!
//! Between stop windows the reference is the flat output's, in the segment's direction (forward,
//! or reverse after a cusp); inside a window it is the stop's pose at rest
//! ([`Reference::standstill`]). At rest the kinematic law's command is exactly zero and its terms
//! are all finite (the gains scale with |u1r|, the feedforward with the reference's rates), so no
//! division by u1r = 0 occurs: the dynamic controller brakes the vehicle to rest and holds it
//! until the next segment starts.
//!
//! The timetable itself — the stops, their windows, the direction of each segment — is a
//! [`StopSchedule`], which `robust`'s stop-and-go form
//! ([`crate::robust::stop_and_go::RobustStopAndGo`]) shares.

use nalgebra::Vector4;

use crate::closed_loop::{ContinuousControl, Measurement, SampledControl};
use crate::dynamic_control::{ControlOutput, Controller, euler_estimates};
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::forward_reverse::StopWindow;
use crate::kinematics::Trig;
use crate::math::Real;
use crate::reference::{Direction, Reference};
use crate::{Configuration, Velocity};

/// A stop of a segmented reference: its window and the direction of travel after it (the
/// direction before it is the previous stop's `after`, or the reference's initial direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop<T> {
    /// Where the reference holds the stop's pose.
    pub window: StopWindow<T>,
    /// Direction of the segment after the stop: the one before it again (a stop on the way) or
    /// the opposite (a cusp).
    pub after: Direction,
}

/// The timetable of a segmented reference: the direction of the first segment and up to `N`
/// stops in time order, each a window at rest and the direction after it. The one
/// implementation of the stop, window and direction logic, shared by FLDC / RAFLDC
/// ([`StopAndGo`]) and `robust` ([`crate::robust::stop_and_go::RobustStopAndGo`]). The stops live
/// in a fixed array: no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopSchedule<T, const N: usize = 1> {
    /// Direction of the segment before the first stop.
    initial: Direction,
    /// The stops in time order; entries from `count` on repeat the first and are unused.
    stops: [Stop<T>; N],
    count: usize,
}

impl<T: Real, const N: usize> StopSchedule<T, N> {
    /// The first segment in `initial` direction, then `stops`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`]: `stops` empty or more than `N` (`"stops"`), a window that does
    /// not run forward in time or starts before the previous one ends (`"stop_window"`).
    pub fn new(initial: Direction, stops: &[Stop<T>]) -> Result<Self, Error> {
        let Some(first) = stops.first() else {
            return Err(Error::InvalidParameter { name: "stops" });
        };
        if stops.len() > N {
            return Err(Error::InvalidParameter { name: "stops" });
        }
        let mut previous_end: Option<T> = None;
        for s in stops {
            let w = &s.window;
            let ordered = previous_end.is_none_or(|end| w.start_s > end);
            if !(w.start_s.is_finite() && w.end_s.is_finite() && w.start_s < w.end_s && ordered) {
                return Err(Error::InvalidParameter { name: "stop_window" });
            }
            previous_end = Some(w.end_s);
        }
        let mut array = [*first; N];
        array[..stops.len()].copy_from_slice(stops);
        Ok(Self { initial, stops: array, count: stops.len() })
    }

    /// Direction of the segment before the first stop.
    pub fn initial(&self) -> Direction {
        self.initial
    }

    /// The stops, in time order.
    pub fn stops(&self) -> &[Stop<T>] {
        &self.stops[..self.count]
    }

    /// The direction of travel at `t_s`: `None` inside a stop window (at rest).
    pub fn direction_at(&self, t_s: T) -> Option<Direction> {
        let mut direction = self.initial;
        for s in self.stops() {
            if t_s < s.window.start_s {
                return Some(direction);
            }
            if t_s <= s.window.end_s {
                return None;
            }
            direction = s.after;
        }
        Some(direction)
    }

    /// The reference at rest at `t_s` inside a window: the pose of the first stop that has not
    /// ended yet (of the first stop, if all have).
    pub fn standstill(&self, t_s: T) -> Reference<T> {
        let s = self.stops().iter().find(|s| t_s <= s.window.end_s).unwrap_or(&self.stops[0]);
        let w = &s.window;
        Reference::standstill(t_s, w.x_m, w.y_m, w.th1_rad, w.psi_rad)
    }
}

/// FLDC / RAFLDC on a reference in segments joined at up to `N` stops (one by default: the
/// forward-reverse manoeuvre), on a [`StopSchedule`].
#[derive(Debug, Clone, Copy)]
pub struct StopAndGo<T, F, const N: usize = 1> {
    forward: Controller<T, F>,
    reverse: Controller<T, F>,
    schedule: StopSchedule<T, N>,
    period_s: T,
}

impl<T: Real, F: FlatOutput<T> + Clone> StopAndGo<T, F> {
    /// Tracks `controller`'s flat output forward before `window`, at rest inside it and in
    /// reverse after it; `period_s` is the sample period of the sampled mode (its Euler step of
    /// γ̂).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a window that does not run forward in time or a
    /// non-positive period.
    pub fn new(controller: Controller<T, F>, window: StopWindow<T>, period_s: T) -> Result<Self, Error> {
        Self::with_stops(
            controller,
            Direction::Forward,
            &[Stop { window, after: Direction::Reverse }],
            period_s,
        )
    }
}

impl<T: Real, F: FlatOutput<T> + Clone, const N: usize> StopAndGo<T, F, N> {
    /// Tracks `controller`'s flat output in `initial` direction before the first of `stops`, at
    /// rest inside each stop's window and in the stop's `after` direction from its end to the
    /// next stop.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`]: as [`StopSchedule::new`]; a non-positive period
    /// (`"period_s"`).
    pub fn with_stops(
        controller: Controller<T, F>,
        initial: Direction,
        stops: &[Stop<T>],
        period_s: T,
    ) -> Result<Self, Error> {
        let schedule = StopSchedule::new(initial, stops)?;
        if !(period_s.is_finite() && period_s > T::zero()) {
            return Err(Error::InvalidParameter { name: "period_s" });
        }
        let forward = controller.clone().with_direction(Direction::Forward);
        let reverse = controller.with_direction(Direction::Reverse);
        Ok(Self { forward, reverse, schedule, period_s })
    }
}

impl<T: Real, F: FlatOutput<T>> StopAndGo<T, F> {
    /// The stop window.
    pub fn window(&self) -> &StopWindow<T> {
        &self.schedule.stops[0].window
    }
}

impl<T: Real, F: FlatOutput<T>, const N: usize> StopAndGo<T, F, N> {
    /// The stops, in time order.
    pub fn stops(&self) -> &[Stop<T>] {
        self.schedule.stops()
    }

    /// The timetable of segments and stops.
    pub fn schedule(&self) -> &StopSchedule<T, N> {
        &self.schedule
    }

    /// The direction of travel at `t_s`: `None` inside a stop window (at rest).
    pub fn direction_at(&self, t_s: T) -> Option<Direction> {
        self.schedule.direction_at(t_s)
    }

    /// The reference at `t_s`: the segment's, or the stop's pose at rest.
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        match self.direction_at(t_s) {
            Some(Direction::Forward) => self.forward.reference(t_s),
            Some(Direction::Reverse) => self.reverse.reference(t_s),
            None => Ok(self.schedule.standstill(t_s)),
        }
    }

    /// One update at `t_s` (as [`Controller::update`]).
    ///
    /// # Errors
    /// As [`Controller::update`].
    pub fn update(
        &self,
        t_s: T,
        q: &Configuration<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let r = self.reference(t_s)?;
        // The law and the dynamics do not depend on the direction: only the reference does.
        self.forward.update_with(&r, q, &Trig::new(q), u, gamma_hat)
    }
}

impl<T: Real, F: FlatOutput<T>, const N: usize> ContinuousControl<T> for StopAndGo<T, F, N> {
    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        StopAndGo::reference(self, t_s)
    }

    fn evaluate(
        &self,
        reference: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        self.forward.update_with(reference, q, trig, u, gamma_hat)
    }
}

/// Sampled as [`crate::dynamic_control::SampledController`]: γ̂ advanced by forward Euler.
impl<T: Real, F: FlatOutput<T>, const N: usize> SampledControl<T> for StopAndGo<T, F, N> {
    type State = Vector4<T>;

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        StopAndGo::reference(self, t_s)
    }

    fn update(
        &self,
        t_s: T,
        m: &Measurement<T>,
        gamma_hat: &mut Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let out = StopAndGo::update(self, t_s, &m.q, &m.u, gamma_hat)?;
        euler_estimates(gamma_hat, &out.gamma_dot, self.period_s);
        Ok(out)
    }

    fn estimates(gamma_hat: &Vector4<T>) -> Vector4<T> {
        *gamma_hat
    }
}

//! A flat output through waypoints: a C⁴ spline of nonic Hermite pieces, time-parametrised
//! directly (the knots carry times), so that x_r(t), y_r(t) and their derivatives up to the fourth
//! are continuous, as the flatness map's u̇2r (10) needs (ERRATA 2). Derivation and limits:
//! `docs/spline.md`.
//!
//! No allocation: the caller provides the storage for the pieces (an array `[Piece<T>; N]` on an
//! embedded target, a `Vec` on a host). Construction validates once and checks the result against
//! the speed profile; [`FlatOutput::sample`] is then a binary search and two polynomial
//! evaluations.

mod error;
mod jet;
mod piece;
mod stops;
mod timing;

pub use error::SplineError;
pub use piece::{KnotJet, Piece};

use crate::flat::{FlatOutput, FlatSample};
use crate::math::{Real, lit};
use timing::{plan_times, validate_waypoints};

/// A waypoint of the trailer point P1: a position, optionally the heading and speed of the
/// trailer there, and whether the reference stops there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint<T> {
    /// x \[m\].
    pub x_m: T,
    /// y \[m\].
    pub y_m: T,
    /// Direction of motion θ1 \[rad\]; estimated from the neighbouring waypoints if absent.
    pub heading_rad: Option<T>,
    /// Speed |u1| [m/s] (positive); from the speed profile (or the knot times) if absent.
    pub speed_mps: Option<T>,
    /// A declared stop: the speed is zero here, and may fall below the minimum on the two
    /// segments that touch it.
    pub stop: bool,
}

impl<T: Real> Waypoint<T> {
    /// A waypoint with position only.
    pub fn at(x_m: T, y_m: T) -> Self {
        Self { x_m, y_m, heading_rad: None, speed_mps: None, stop: false }
    }

    /// A waypoint with position and heading.
    pub fn with_heading(x_m: T, y_m: T, heading_rad: T) -> Self {
        Self { heading_rad: Some(heading_rad), ..Self::at(x_m, y_m) }
    }
}

/// The limits the reference must respect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile<T> {
    /// Cruise and largest speed [m/s].
    pub max_speed_mps: T,
    /// Largest tangential acceleration |dv/dt| [m/s²].
    pub max_accel_mps2: T,
    /// Largest path curvature [1/m]: [`SpeedProfile::hitch_curvature_limit`] for a trailer.
    pub max_curvature_1pm: T,
    /// Smallest speed away from declared stops [m/s] (the flatness map needs u1r ≠ 0).
    pub min_speed_mps: T,
}

impl<T: Real> SpeedProfile<T> {
    /// κmax = tan(ψmax)/d: a steady turn of the trailer point P1 on a circle of radius ρ has
    /// hitch angle ψ = atan(d/ρ) by (8) with ω1 = u1/ρ, so |ψ| ≤ ψmax ⇔ 1/ρ ≤ tan(ψmax)/d.
    pub fn hitch_curvature_limit(d_m: T, max_abs_psi_rad: T) -> T {
        max_abs_psi_rad.tan() / d_m
    }

    fn validate(&self) -> Result<(), SplineError> {
        let fields = [
            ("max_speed_mps", self.max_speed_mps),
            ("max_accel_mps2", self.max_accel_mps2),
            ("max_curvature_1pm", self.max_curvature_1pm),
            ("min_speed_mps", self.min_speed_mps),
        ];
        if let Some((field, _)) = fields.iter().find(|(_, v)| !(v.is_finite() && *v > T::zero())) {
            return Err(SplineError::InvalidProfile { field });
        }
        if self.min_speed_mps >= self.max_speed_mps {
            return Err(SplineError::InvalidProfile { field: "min_speed_mps" });
        }
        Ok(())
    }
}

/// Samples per piece at which the result is checked against the speed profile.
const CHECKS_PER_PIECE: usize = 32;

/// The spline flat output over the storage `S` (`[Piece<T>; N]`, `Vec<Piece<T>>`, `&mut [..]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Spline<T, S> {
    pieces: S,
    count: usize,
    _float: core::marker::PhantomData<T>,
}

/// A spline with its pieces in a fixed array: at most `N` + 1 waypoints.
pub type ArraySpline<T, const N: usize> = Spline<T, [Piece<T>; N]>;

/// The knot data while building: times and, per coordinate, the velocity.
struct Knots<'a, T> {
    waypoints: &'a [Waypoint<T>],
    times: &'a [T],
    /// The time law's knot speeds (untimed waypoints only).
    speeds: &'a [T],
}

impl<T: Real, S: AsRef<[Piece<T>]>> Spline<T, S> {
    /// The pieces in use.
    pub fn pieces(&self) -> &[Piece<T>] {
        &self.pieces.as_ref()[..self.count]
    }

    /// Time of the first waypoint \[s\].
    pub fn start_s(&self) -> T {
        self.pieces()[0].t0_s
    }

    /// Time of the last waypoint \[s\].
    pub fn end_s(&self) -> T {
        self.pieces()[self.count - 1].t1_s()
    }

    /// The time of waypoint `i` \[s\], if it exists.
    pub fn knot_time_s(&self, i: usize) -> Option<T> {
        match i {
            _ if i < self.count => Some(self.pieces()[i].t0_s),
            _ if i == self.count => Some(self.end_s()),
            _ => None,
        }
    }
}

impl<T: Real, S: AsRef<[Piece<T>]> + AsMut<[Piece<T>]>> Spline<T, S> {
    /// Builds the spline through `waypoints` in `storage` (at least waypoints − 1 pieces).
    ///
    /// `times_s`: one time per waypoint (a planner's timed path), or `None` to choose them from
    /// the speed profile (cruise at `max_speed_mps`, accelerating at most `max_accel_mps2` from
    /// and to declared stops). `scratch` holds the knot times and speeds while building (at least
    /// twice as many entries as waypoints; without allocation the caller provides it too).
    ///
    /// # Errors
    /// [`SplineError`] naming the waypoint or segment: too few or repeated waypoints, non-finite
    /// values, knot times not increasing, and a result beyond the profile (curvature above
    /// `max_curvature_1pm`, speed below the minimum away from stops or above the maximum,
    /// acceleration above the maximum) at the checked samples.
    pub fn new(
        waypoints: &[Waypoint<T>],
        times_s: Option<&[T]>,
        profile: &SpeedProfile<T>,
        mut storage: S,
        scratch: &mut [T],
    ) -> Result<Self, SplineError> {
        let n = waypoints.len();
        if n < 2 {
            return Err(SplineError::TooFewWaypoints { count: n });
        }
        let capacity = storage.as_mut().len();
        if capacity < n - 1 {
            return Err(SplineError::Capacity { needed: n - 1, capacity });
        }
        if scratch.len() < 2 * n {
            return Err(SplineError::Capacity { needed: 2 * n, capacity: scratch.len() });
        }
        profile.validate()?;
        validate_waypoints(waypoints, profile)?;
        let (times, rest) = scratch.split_at_mut(n);
        let speeds = &mut rest[..n];
        match times_s {
            Some(given) => {
                if given.len() != n {
                    return Err(SplineError::TimesLength { times: given.len(), waypoints: n });
                }
                times.copy_from_slice(given);
                for k in 0..n - 1 {
                    if !(times[k].is_finite() && times[k + 1].is_finite() && times[k + 1] > times[k]) {
                        return Err(SplineError::TimesNotIncreasing { segment: k });
                    }
                }
            }
            None => plan_times(waypoints, profile, times, speeds, storage.as_mut()),
        }
        let pieces = storage.as_mut();
        build(&Knots { waypoints, times, speeds }, times_s.is_some(), profile, pieces);
        check(pieces, waypoints, profile)?;
        Ok(Self { pieces: storage, count: n - 1, _float: core::marker::PhantomData })
    }
}

/// The velocity at knot `i`: direction from the heading (or the parabola through the
/// neighbouring positions), size from the given speed, a stop (0), the positions' own rate (timed
/// waypoints) or the time law's planned speed (2·L/h averaged over the adjacent segments).
fn knot_velocity<T: Real>(knots: &Knots<'_, T>, i: usize, timed: bool, profile: &SpeedProfile<T>) -> (T, T) {
    let (w, t) = (knots.waypoints, knots.times);
    if w[i].stop {
        // At rest: no direction needed (at a cusp the parabola's own would be degenerate).
        return (T::zero(), T::zero());
    }
    let n = w.len();
    let win = jet::window(i, n, jet::LAGRANGE_WINDOW);
    let mut ts = [T::zero(); 3];
    let mut xs = [T::zero(); 3];
    let mut ys = [T::zero(); 3];
    let m = win.len();
    for (j, k) in win.enumerate() {
        ts[j] = t[k];
        xs[j] = w[k].x_m;
        ys[j] = w[k].y_m;
    }
    let fx = jet::lagrange_velocity(&ts[..m], &xs[..m], t[i]);
    let fy = jet::lagrange_velocity(&ts[..m], &ys[..m], t[i]);
    let (ex, ey) = match w[i].heading_rad {
        Some(h) => {
            let (s, c) = h.sin_cos_fast();
            (c, s)
        }
        None => {
            let norm = fx.hypot(fy);
            (fx / norm, fy / norm)
        }
    };
    let speed = if !timed {
        // The time law's speed: the target (given or cruise) within the acceleration.
        knots.speeds[i]
    } else if let Some(v) = w[i].speed_mps {
        v
    } else {
        // The rate of the positions along the direction of motion.
        (fx * ex + fy * ey).max(profile.min_speed_mps)
    };
    (speed * ex, speed * ey)
}

/// Fills `pieces[..n-1]` with the nonic Hermite pieces through the knots' jets.
fn build<T: Real>(knots: &Knots<'_, T>, timed: bool, profile: &SpeedProfile<T>, pieces: &mut [Piece<T>]) {
    let n = knots.waypoints.len();
    let mut previous = knot_jet(knots, 0, timed, profile);
    for (k, piece) in pieces.iter_mut().enumerate().take(n - 1) {
        let next = knot_jet(knots, k + 1, timed, profile);
        let h = knots.times[k + 1] - knots.times[k];
        *piece = Piece::hermite(knots.times[k], h, &previous.0, &previous.1, &next.0, &next.1);
        previous = next;
    }
}

/// The jets (derivatives 0..=4 of x and y) at knot `i`: position and velocity as given or
/// estimated, acceleration, jerk and snap from the Hermite interpolant through the neighbouring
/// knots (seven for timed waypoints, three for untimed ones). At a stop the higher derivatives are projected on the direction of motion, so that the
/// path is straight to fourth order there and its curvature stays bounded as the speed vanishes.
fn knot_jet<T: Real>(
    knots: &Knots<'_, T>,
    i: usize,
    timed: bool,
    profile: &SpeedProfile<T>,
) -> (KnotJet<T>, KnotJet<T>) {
    let (w, t) = (knots.waypoints, knots.times);
    let win = jet::window(i, w.len(), if timed { jet::HERMITE_WINDOW } else { jet::LAGRANGE_WINDOW });
    let m = win.len();
    let mut ts = [T::zero(); jet::HERMITE_WINDOW];
    let mut xs = [T::zero(); jet::HERMITE_WINDOW];
    let mut ys = [T::zero(); jet::HERMITE_WINDOW];
    let mut vx = [T::zero(); jet::HERMITE_WINDOW];
    let mut vy = [T::zero(); jet::HERMITE_WINDOW];
    for (j, k) in win.enumerate() {
        ts[j] = t[k];
        xs[j] = w[k].x_m;
        ys[j] = w[k].y_m;
        (vx[j], vy[j]) = knot_velocity(knots, k, timed, profile);
    }
    let mut jx = jet::hermite_derivatives(&ts[..m], &xs[..m], &vx[..m], t[i]);
    let mut jy = jet::hermite_derivatives(&ts[..m], &ys[..m], &vy[..m], t[i]);
    // Exact position and velocity at the knot (the fit reproduces them up to rounding).
    jx[0] = w[i].x_m;
    jy[0] = w[i].y_m;
    let (kvx, kvy) = knot_velocity(knots, i, timed, profile);
    jx[1] = kvx;
    jy[1] = kvy;
    if w[i].stop {
        let (ex, ey) = stop_direction(knots, i);
        for k in 2..5 {
            let along = jx[k] * ex + jy[k] * ey;
            jx[k] = along * ex;
            jy[k] = along * ey;
        }
    }
    (jx, jy)
}

/// Direction of motion at a stop: the heading, or the chord from the previous to the next
/// waypoint; at a cusp (the chords in and out of the stop more than 90° apart, docs/spline.md
/// §8) the difference of the two chords, the direction the path arrives in and leaves against.
fn stop_direction<T: Real>(knots: &Knots<'_, T>, i: usize) -> (T, T) {
    let w = knots.waypoints;
    if let Some(h) = w[i].heading_rad {
        let (s, c) = h.sin_cos_fast();
        return (c, s);
    }
    let a = &w[i.saturating_sub(1)];
    let b = &w[(i + 1).min(w.len() - 1)];
    let p = &w[i];
    let (ix, iy) = (p.x_m - a.x_m, p.y_m - a.y_m);
    let (ox, oy) = (b.x_m - p.x_m, b.y_m - p.y_m);
    let (dx, dy) =
        if ix * ox + iy * oy < T::zero() { (ix - ox, iy - oy) } else { (b.x_m - a.x_m, b.y_m - a.y_m) };
    let norm = dx.hypot(dy);
    (dx / norm, dy / norm)
}

/// Checks every piece at `CHECKS_PER_PIECE` + 1 samples against the profile.
fn check<T: Real>(
    pieces: &[Piece<T>],
    waypoints: &[Waypoint<T>],
    profile: &SpeedProfile<T>,
) -> Result<(), SplineError> {
    let to_f64 = |v: T| -> f64 { nalgebra::try_convert(v).unwrap_or(f64::NAN) };
    // A knot at exactly the limit may evaluate above it by the rounding of the pieces'
    // coefficients (which cancel by ~10³): allow √ε relatively (1.5e-8 in f64, 3.5e-4 in f32).
    let rounding = T::one() + T::default_epsilon().sqrt();
    for (k, p) in pieces.iter().enumerate().take(waypoints.len() - 1) {
        let near_stop = waypoints[k].stop || waypoints[k + 1].stop;
        let (mut v_min, mut v_max, mut a_max, mut kappa_max) =
            (T::max_value().unwrap_or(T::one()), T::zero(), T::zero(), T::zero());
        for m in 0..=CHECKS_PER_PIECE {
            let t = p.t0_s + p.h_s * lit::<T>(m as f64 / CHECKS_PER_PIECE as f64);
            let (x, y) = p.eval(t);
            let v = x[1].hypot(y[1]);
            if !v.is_finite() {
                return Err(SplineError::SpeedTooHigh { segment: k, speed_mps: f64::NAN });
            }
            v_max = v_max.max(v);
            if !near_stop {
                v_min = v_min.min(v);
            }
            if v >= profile.min_speed_mps {
                let tangential = (x[1] * x[2] + y[1] * y[2]) / v;
                a_max = a_max.max(tangential.abs());
                let kappa = (x[1] * y[2] - y[1] * x[2]).abs() / (v * v * v);
                kappa_max = kappa_max.max(kappa);
            }
        }
        if kappa_max > profile.max_curvature_1pm {
            return Err(SplineError::CurvatureTooHigh {
                segment: k,
                curvature_1pm: to_f64(kappa_max),
                max_curvature_1pm: to_f64(profile.max_curvature_1pm),
            });
        }
        if !near_stop && v_min < profile.min_speed_mps {
            return Err(SplineError::SpeedTooLow { segment: k, speed_mps: to_f64(v_min) });
        }
        if v_max > profile.max_speed_mps * rounding {
            return Err(SplineError::SpeedTooHigh { segment: k, speed_mps: to_f64(v_max) });
        }
        if a_max > profile.max_accel_mps2 * rounding {
            return Err(SplineError::AccelerationTooHigh { segment: k, accel_mps2: to_f64(a_max) });
        }
    }
    Ok(())
}

/// The quartic Taylor continuation of the jets (`x`, `y`) by `dt` (C⁴ where it meets the curve).
fn taylor<T: Real>(x: &KnotJet<T>, y: &KnotJet<T>, dt: T) -> FlatSample<T> {
    let mut out = FlatSample { x: [T::zero(); 5], y: [T::zero(); 5] };
    for k in 0..5 {
        let (mut sx, mut sy, mut term) = (T::zero(), T::zero(), T::one());
        for j in k..5 {
            sx += x[j] * term;
            sy += y[j] * term;
            term = term * dt / lit((j - k + 1) as f64);
        }
        out.x[k] = sx;
        out.y[k] = sy;
    }
    out
}

impl<T: Real, S: AsRef<[Piece<T>]>> FlatOutput<T> for Spline<T, S> {
    /// The curve at `t_s`; before the first and after the last waypoint the quartic Taylor
    /// continuation of the end (meant for short overruns only).
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let pieces = self.pieces();
        let first = &pieces[0];
        let last = &pieces[self.count - 1];
        if t_s < first.t0_s {
            let (x, y) = first.eval(first.t0_s);
            return taylor(&x, &y, t_s - first.t0_s);
        }
        if t_s > last.t1_s() {
            let (x, y) = last.eval(last.t1_s());
            return taylor(&x, &y, t_s - last.t1_s());
        }
        // The last piece starting at or before t (binary search; pieces are in time order).
        let k = pieces.partition_point(|p| p.t0_s <= t_s).saturating_sub(1);
        let (x, y) = pieces[k].eval(t_s);
        FlatSample { x, y }
    }
}

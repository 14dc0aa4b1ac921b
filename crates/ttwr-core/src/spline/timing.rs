//! The spline's time law (docs/spline.md): the waypoints checked, each segment's target speed,
//! and the knot times planned from the pieces' arc lengths and the speed profile's peaks.

use crate::math::{Real, lit};

use super::{CHECKS_PER_PIECE, Knots, Piece, SpeedProfile, SplineError, Waypoint, build};

/// Refinements of the knot times from the pieces' own arc lengths (no times given).
const TIME_REFINEMENTS: usize = 4;

pub(super) fn validate_waypoints<T: Real>(
    waypoints: &[Waypoint<T>],
    profile: &SpeedProfile<T>,
) -> Result<(), SplineError> {
    for (i, w) in waypoints.iter().enumerate() {
        let bad = |field, expected| SplineError::InvalidWaypoint { waypoint: i, field, expected };
        if !w.x_m.is_finite() {
            return Err(bad("x_m", "must be finite"));
        }
        if !w.y_m.is_finite() {
            return Err(bad("y_m", "must be finite"));
        }
        if w.heading_rad.is_some_and(|h| !h.is_finite()) {
            return Err(bad("heading_rad", "must be finite"));
        }
        if let Some(v) = w.speed_mps {
            if w.stop {
                return Err(bad("speed_mps", "must be absent at a declared stop (its speed is 0)"));
            }
            if !(v.is_finite() && v >= profile.min_speed_mps && v <= profile.max_speed_mps) {
                return Err(bad("speed_mps", "must lie between min_speed_mps and max_speed_mps"));
            }
        }
    }
    for (k, pair) in waypoints.windows(2).enumerate() {
        let chord = (pair[1].x_m - pair[0].x_m).hypot(pair[1].y_m - pair[0].y_m);
        // Relative to the coordinates' size, so that f32 and f64 refuse the same near-repeats.
        let scale = T::one() + pair[0].x_m.abs().max(pair[0].y_m.abs());
        if chord <= lit::<T>(1e-5) * scale {
            return Err(SplineError::RepeatedWaypoint { segment: k });
        }
        if pair[0].stop && pair[1].stop {
            return Err(SplineError::ConsecutiveStops { segment: k });
        }
    }
    Ok(())
}

/// The knot speed the time law aims for at waypoint `i`.
pub(super) fn target_speed<T: Real>(w: &Waypoint<T>, profile: &SpeedProfile<T>) -> T {
    if w.stop { T::zero() } else { w.speed_mps.unwrap_or(profile.max_speed_mps) }
}

/// Knot speeds and times from the speed profile: knot speeds limited forwards and backwards by
/// v_{k+1}² ≤ v_k² + 2·a_max·L_k, each segment taking 2·L_k/(v_k + v_{k+1}) (constant
/// acceleration over its length L_k), L_k first the chord, then the built piece's arc length.
pub(super) fn plan_times<T: Real>(
    waypoints: &[Waypoint<T>],
    profile: &SpeedProfile<T>,
    times: &mut [T],
    speeds: &mut [T],
    pieces: &mut [Piece<T>],
) {
    let n = waypoints.len();
    let two: T = lit(2.0);
    let chord =
        |k: usize| (waypoints[k + 1].x_m - waypoints[k].x_m).hypot(waypoints[k + 1].y_m - waypoints[k].y_m);
    for round in 0..=TIME_REFINEMENTS {
        let length =
            |k: usize, pieces: &[Piece<T>]| if round == 0 { chord(k) } else { arc_length(&pieces[k]) };
        for (v, w) in speeds.iter_mut().zip(waypoints) {
            *v = target_speed(w, profile);
        }
        for k in 0..n - 1 {
            let reachable = (speeds[k] * speeds[k] + two * profile.max_accel_mps2 * length(k, pieces)).sqrt();
            speeds[k + 1] = speeds[k + 1].min(reachable);
        }
        for k in (0..n - 1).rev() {
            let reachable =
                (speeds[k + 1] * speeds[k + 1] + two * profile.max_accel_mps2 * length(k, pieces)).sqrt();
            speeds[k] = speeds[k].min(reachable);
        }
        times[0] = T::zero();
        for k in 0..n - 1 {
            let next = times[k] + two * length(k, pieces) / (speeds[k] + speeds[k + 1]);
            // A non-finite arc length (it cannot be for finite waypoints) keeps the last times.
            if !next.is_finite() {
                return;
            }
            times[k + 1] = next;
        }
        build(&Knots { waypoints, times, speeds }, false, profile, pieces);
    }
    // Between knots the pieces may bulge slightly above the planned speed and acceleration:
    // slowing the whole time law down uniformly (t → f·t) keeps the path and scales speeds by
    // 1/f, accelerations by 1/f², so that one factor meets both limits (with a margin of a few
    // rounding errors, so that f32 passes the check too).
    let (mut v_peak, mut a_peak) = (T::zero(), T::zero());
    for p in &pieces[..n - 1] {
        let (v, a) = peaks(p, profile.min_speed_mps);
        v_peak = v_peak.max(v);
        a_peak = a_peak.max(a);
    }
    let f = (v_peak / profile.max_speed_mps).max((a_peak / profile.max_accel_mps2).sqrt());
    if f > T::one() {
        let f = f * (T::one() + T::default_epsilon() * lit(64.0));
        times.iter_mut().for_each(|t| *t *= f);
        speeds.iter_mut().for_each(|v| *v /= f);
    }
}

/// The largest speed and the largest tangential acceleration (where the speed is at least
/// `min_speed`) of a piece at the checked samples.
pub(super) fn peaks<T: Real>(p: &Piece<T>, min_speed: T) -> (T, T) {
    let (mut v_peak, mut a_peak) = (T::zero(), T::zero());
    for m in 0..=CHECKS_PER_PIECE {
        let (x, y) = p.eval(p.t0_s + p.h_s * lit::<T>(m as f64 / CHECKS_PER_PIECE as f64));
        let v = x[1].hypot(y[1]);
        v_peak = v_peak.max(v);
        if v >= min_speed {
            a_peak = a_peak.max(((x[1] * x[2] + y[1] * y[2]) / v).abs());
        }
    }
    (v_peak, a_peak)
}

/// Arc length of a piece by 5-point Gauss–Legendre quadrature of the speed.
pub(super) fn arc_length<T: Real>(p: &Piece<T>) -> T {
    const NODES: [f64; 5] =
        [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    const WEIGHTS: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let half = p.h_s * lit(0.5);
    NODES.iter().zip(WEIGHTS.iter()).fold(T::zero(), |acc, (x, w)| {
        let (dx, dy) = p.eval(p.t0_s + half * (T::one() + lit(*x)));
        acc + lit::<T>(*w) * half * dx[1].hypot(dy[1])
    })
}

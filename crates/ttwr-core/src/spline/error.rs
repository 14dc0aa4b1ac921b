//! Why a spline request was refused, naming the waypoint or segment (segment k joins waypoints k
//! and k + 1, both counted from 0).

use core::fmt;

/// Every way [`Spline::new`](super::Spline::new) can refuse its input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SplineError {
    /// Fewer than two waypoints.
    TooFewWaypoints {
        /// How many were given.
        count: usize,
    },
    /// The caller's storage holds fewer pieces than there are segments.
    Capacity {
        /// Pieces needed (waypoints − 1).
        needed: usize,
        /// Pieces the storage holds.
        capacity: usize,
    },
    /// A speed-profile field is non-finite or out of range.
    InvalidProfile {
        /// The field's name.
        field: &'static str,
    },
    /// A waypoint field is non-finite or out of range.
    InvalidWaypoint {
        /// The waypoint's index.
        waypoint: usize,
        /// The field's name.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// Two consecutive waypoints coincide.
    RepeatedWaypoint {
        /// The segment's index.
        segment: usize,
    },
    /// Two consecutive waypoints are both declared stops (the segment between would not move).
    ConsecutiveStops {
        /// The segment's index.
        segment: usize,
    },
    /// A hold speed (of the stop windows) that is not finite or not above the reference's
    /// minimum speed.
    InvalidHoldSpeed,
    /// The speed never reaches the hold speed on either side of a stop.
    HoldSpeedNotReached {
        /// The stop's waypoint index.
        waypoint: usize,
    },
    /// The knot times are not as many as the waypoints.
    TimesLength {
        /// How many times were given.
        times: usize,
        /// How many waypoints.
        waypoints: usize,
    },
    /// A knot time is non-finite or not after the previous one.
    TimesNotIncreasing {
        /// The segment's index.
        segment: usize,
    },
    /// The curve bends more sharply than the hitch allows somewhere on the segment.
    CurvatureTooHigh {
        /// The segment's index.
        segment: usize,
        /// The largest curvature found \[1/m\].
        curvature_1pm: f64,
        /// The limit \[1/m\].
        max_curvature_1pm: f64,
    },
    /// The speed falls to the minimum or below on a segment that touches no declared stop.
    SpeedTooLow {
        /// The segment's index.
        segment: usize,
        /// The smallest speed found [m/s].
        speed_mps: f64,
    },
    /// The speed exceeds the maximum somewhere on the segment.
    SpeedTooHigh {
        /// The segment's index.
        segment: usize,
        /// The largest speed found [m/s].
        speed_mps: f64,
    },
    /// The tangential acceleration exceeds the maximum somewhere on the segment.
    AccelerationTooHigh {
        /// The segment's index.
        segment: usize,
        /// The largest |dv/dt| found [m/s²].
        accel_mps2: f64,
    },
}

impl fmt::Display for SplineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SplineError::TooFewWaypoints { count } => {
                write!(f, "a spline needs at least 2 waypoints, got {count}")
            }
            SplineError::Capacity { needed, capacity } => {
                write!(f, "the spline needs storage for {needed} pieces, the storage holds {capacity}")
            }
            SplineError::InvalidProfile { field } => {
                write!(
                    f,
                    "speed profile `{field}` must be finite and positive (min_speed_mps below max_speed_mps)"
                )
            }
            SplineError::InvalidWaypoint { waypoint, field, expected } => {
                write!(f, "waypoint {waypoint}: `{field}` {expected}")
            }
            SplineError::RepeatedWaypoint { segment } => {
                write!(f, "segment {segment}: waypoints {segment} and {} coincide", segment + 1)
            }
            SplineError::ConsecutiveStops { segment } => write!(
                f,
                "segment {segment}: waypoints {segment} and {} are both stops; the segment would not move",
                segment + 1
            ),
            SplineError::InvalidHoldSpeed => {
                write!(f, "`hold_speed_mps` must be finite and above the reference's minimum speed")
            }
            SplineError::HoldSpeedNotReached { waypoint } => {
                write!(f, "waypoint {waypoint}: the speed never reaches `hold_speed_mps` around this stop")
            }
            SplineError::TimesLength { times, waypoints } => {
                write!(f, "{times} knot times for {waypoints} waypoints: give one time per waypoint")
            }
            SplineError::TimesNotIncreasing { segment } => write!(
                f,
                "segment {segment}: the time of waypoint {} must be finite and after that of waypoint {segment}",
                segment + 1
            ),
            SplineError::CurvatureTooHigh { segment, curvature_1pm, max_curvature_1pm } => write!(
                f,
                "segment {segment}: curvature {curvature_1pm:.4} 1/m exceeds the {max_curvature_1pm:.4} 1/m \
                 the hitch-angle limit allows (kappa_max = tan(psi_max)/d)"
            ),
            SplineError::SpeedTooLow { segment, speed_mps } => write!(
                f,
                "segment {segment}: the speed falls to {speed_mps:.6} m/s, at or below the minimum, away from any declared stop"
            ),
            SplineError::SpeedTooHigh { segment, speed_mps } => {
                write!(f, "segment {segment}: the speed reaches {speed_mps:.6} m/s, above the maximum")
            }
            SplineError::AccelerationTooHigh { segment, accel_mps2 } => write!(
                f,
                "segment {segment}: the tangential acceleration reaches {accel_mps2:.6} m/s^2, above the maximum"
            ),
        }
    }
}

impl core::error::Error for SplineError {}

//! Why a plan was refused ([`PlanError`]) and why a plan failed its independent check
//! ([`PlanViolation`]): each a one-line message naming the cause.

use alloc::string::String;
use core::fmt;

/// A body of the chain by name in messages: body 0 is the tractor, body i the i-th trailer.
pub(crate) struct BodyName(pub usize);

impl fmt::Display for BodyName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            0 => write!(f, "body 0 (tractor)"),
            i => write!(f, "body {i} (trailer {i})"),
        }
    }
}

/// Why [`plan`](super::plan) returned no plan.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanError {
    /// A number of the problem is NaN or infinite; `field` names it, e.g. `start.x_m` or
    /// `obstacles[2].vertices[1]`.
    NonFinite {
        /// The field's path in the problem.
        field: String,
    },
    /// The planner handles 1 to 3 trailers.
    TrailerCount {
        /// The number asked for.
        trailers: usize,
    },
    /// A chain parameter is invalid (not finite or not positive).
    InvalidChain {
        /// The field, e.g. `trailers[1].length_m`.
        field: &'static str,
    },
    /// A field of the problem (footprint, limit, search setting) is out of its range.
    InvalidField {
        /// The field's path, e.g. `limits.max_abs_hitch_rad`.
        field: String,
        /// What it must be, e.g. `in (0, 1.4)`.
        expected: &'static str,
    },
    /// An obstacle is not a simple convex polygon with at least 3 distinct vertices.
    InvalidObstacle {
        /// Its index in `obstacles`.
        index: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The start footprint overlaps an obstacle or is closer to it than the clearance.
    StartCollision {
        /// The body (0 the tractor).
        body: usize,
        /// The obstacle's index.
        obstacle: usize,
    },
    /// The goal footprint overlaps an obstacle or is closer to it than the clearance.
    GoalCollision {
        /// The body (0 the tractor).
        body: usize,
        /// The obstacle's index.
        obstacle: usize,
    },
    /// The start's hitch angles are no steady state of a lattice curvature (the chain must start
    /// at rest in the configuration of one of the search's curvatures, e.g. straight).
    StartNotSteady {
        /// The trailer whose hitch angle does not fit.
        trailer: usize,
    },
    /// A start hitch angle is beyond the limit.
    StartHitchLimit {
        /// The trailer (1 the first behind the tractor).
        trailer: usize,
    },
    /// No path: the last axle cannot reach the bay inside the planning region, or every
    /// reachable state was expanded without reaching the goal.
    Unreachable {
        /// States expanded before giving up (0 when the obstacle map alone shows it).
        expansions: usize,
    },
    /// The search expanded `limits.max_expansions` states without reaching the goal.
    SearchBudgetExhausted {
        /// States expanded.
        expansions: usize,
    },
    /// The flatness map refused a sample of a path (a defect of the planner, not of the input).
    Internal {
        /// What failed.
        what: &'static str,
    },
}

impl fmt::Display for PlanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanError::NonFinite { field } => write!(f, "non-finite value in {field}"),
            PlanError::TrailerCount { trailers } if *trailers > 3 => {
                write!(f, "trailers: {trailers} is more than 3 trailers (the planner handles 1 to 3)")
            }
            PlanError::TrailerCount { trailers } => {
                write!(f, "trailers: {trailers}, expected 1 to 3 trailers")
            }
            PlanError::InvalidChain { field } => write!(f, "chain.{field}: expected a finite positive value"),
            PlanError::InvalidField { field, expected } => write!(f, "{field}: expected {expected}"),
            PlanError::InvalidObstacle { index, reason } => {
                write!(f, "obstacles[{index}] is not a simple convex polygon with >= 3 vertices: {reason}")
            }
            PlanError::StartCollision { body, obstacle } => write!(
                f,
                "start footprint of {} overlaps obstacle {obstacle} or is within the clearance of it",
                BodyName(*body)
            ),
            PlanError::GoalCollision { body, obstacle } => write!(
                f,
                "goal inside obstacle {obstacle}: the goal footprint of {} overlaps it or is within the clearance",
                BodyName(*body)
            ),
            PlanError::StartNotSteady { trailer } => write!(
                f,
                "start.hitch_rad[{}]: expected the steady-state hitch angle of a lattice curvature (e.g. 0, straight)",
                trailer - 1
            ),
            PlanError::StartHitchLimit { trailer } => {
                write!(f, "start.hitch_rad[{}]: beyond limits.max_abs_hitch_rad", trailer - 1)
            }
            PlanError::Unreachable { expansions } => {
                write!(
                    f,
                    "goal unreachable: no feasible path into the bay found ({expansions} states expanded)"
                )
            }
            PlanError::SearchBudgetExhausted { expansions } => write!(
                f,
                "search budget exhausted: {expansions} expansions (limits.max_expansions) without reaching the goal"
            ),
            PlanError::Internal { what } => write!(f, "internal planner error: {what}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PlanError {}

/// Why a plan failed [`check`](super::check).
#[derive(Debug, Clone, PartialEq)]
pub enum PlanViolation {
    /// The plan has no segment.
    Empty,
    /// A body's footprint is closer to an obstacle than the clearance (or overlaps it).
    Collision {
        /// The segment.
        segment: usize,
        /// Arc length along the segment \[m\].
        s_m: f64,
        /// The body (0 the tractor).
        body: usize,
        /// The obstacle.
        obstacle: usize,
        /// The distance found \[m\] (0 for an overlap).
        distance_m: f64,
    },
    /// A hitch angle beyond the limit.
    HitchLimit {
        /// The segment.
        segment: usize,
        /// Arc length along the segment \[m\].
        s_m: f64,
        /// The trailer (1 the first behind the tractor).
        trailer: usize,
        /// The hitch angle \[rad\].
        hitch_rad: f64,
    },
    /// A jump of a body between two samples or two segments.
    Discontinuity {
        /// The segment where it was seen.
        segment: usize,
        /// Arc length along the segment \[m\].
        s_m: f64,
        /// The body (0 the tractor).
        body: usize,
        /// The size of the jump (metres, or radians for a heading).
        jump: f64,
    },
    /// The plan does not start at the problem's start configuration.
    StartMismatch {
        /// Position error of the worst body \[m\] or heading error \[rad\].
        error: f64,
    },
    /// The plan does not end at the goal with the chain straight.
    GoalMismatch {
        /// Position error of the last axle \[m\].
        position_m: f64,
        /// Heading error of the last trailer \[rad\].
        heading_rad: f64,
        /// Largest hitch angle at the end \[rad\].
        hitch_rad: f64,
    },
    /// The flatness map refused a sample of the path (too slow, not finite).
    Reference {
        /// The segment.
        segment: usize,
        /// Arc length along the segment \[m\].
        s_m: f64,
    },
    /// The step asked for is not a positive finite length.
    InvalidStep,
}

impl fmt::Display for PlanViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanViolation::Empty => write!(f, "the plan has no segment"),
            PlanViolation::Collision { segment, s_m, body, obstacle, distance_m } => write!(
                f,
                "segment {segment} at s = {s_m:.3} m: {} is {distance_m:.4} m from obstacle {obstacle}, under the clearance",
                BodyName(*body)
            ),
            PlanViolation::HitchLimit { segment, s_m, trailer, hitch_rad } => write!(
                f,
                "segment {segment} at s = {s_m:.3} m: hitch angle of trailer {trailer} is {hitch_rad:.4} rad, beyond the limit"
            ),
            PlanViolation::Discontinuity { segment, s_m, body, jump } => {
                write!(f, "segment {segment} at s = {s_m:.3} m: {} jumps by {jump:.3e}", BodyName(*body))
            }
            PlanViolation::StartMismatch { error } => {
                write!(f, "the plan starts {error:.3e} away from the start configuration")
            }
            PlanViolation::GoalMismatch { position_m, heading_rad, hitch_rad } => write!(
                f,
                "the plan ends {position_m:.3e} m, {heading_rad:.3e} rad from the goal with a hitch angle of {hitch_rad:.3e} rad"
            ),
            PlanViolation::Reference { segment, s_m } => {
                write!(f, "segment {segment} at s = {s_m:.3} m: the flatness map refused the path")
            }
            PlanViolation::InvalidStep => write!(f, "step_m: expected a positive finite length"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PlanViolation {}

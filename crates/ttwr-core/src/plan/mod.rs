//! A kinematically feasible parking planner for a tractor with 1 to 3 on-axle trailers, forward
//! and reverse with cusps, among convex obstacles (design and numbers: `docs/planner.md`).
//!
//! It plans in the flat-output space: the path of the last trailer's axle midpoint P_N in arc
//! length s, built from primitives whose curvature κ_N(s) moves between lattice values by a
//! degree-9 smoothstep, so that every curvature derivative to order 4 vanishes at each junction.
//! There the chain is in the steady state of the junction's curvature, the path is C⁶, and the
//! whole chain's motion along a primitive depends on the primitive alone: each is tabulated
//! once (every body's pose through [`ChainReference::at`](crate::ntrailer::flat::ChainReference::at),
//! the largest hitch angle) and an expansion of the hybrid A* search is a rigid transform and
//! collision checks. An analytic shot (a connector piece fitted by Newton) ends every plan
//! exactly at the bay with the chain straight.
//!
//! ```
//! use ttwr_core::ntrailer::flat::FlatJet;
//! use ttwr_core::plan::{check, plan, scenarios};
//!
//! let problem = scenarios::bay_90(1);
//! let result = plan(&problem)?;
//! // The independent check at 1 cm: clearance, hitch limits, continuity, the goal.
//! let report = check(&problem, &result, 0.01)?;
//! assert!(report.min_clearance_m >= 0.05 && report.max_abs_hitch_rad <= 0.8);
//! assert!(report.goal_position_error_m < 1e-3);
//! // Each segment's path is a flat output in arc length, tracked in the segment's direction.
//! let seg = &result.segments[0];
//! let (x, y) = seg.path().jet(0.5 * seg.length_m, 8);
//! assert!((x.derivative(1).powi(2) + y.derivative(1).powi(2) - 1.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Refusals are [`PlanError`] values with a one-line message naming the cause, in bounded time:
//! the search stops after `limits.max_expansions` expansions.

mod chain;
mod check;
mod curve;
mod error;
mod footprint;
mod geometry;
mod heuristic;
mod num;
mod path;
mod primitive;
mod problem;
pub mod scenarios;
mod search;
mod shot;
mod world;

pub use chain::ChainState;
pub use check::{PlanReport, check};
pub use error::{PlanError, PlanViolation};
pub use footprint::{BodyFootprint, ChainFootprints};
pub use geometry::{
    ConvexPolygon, OrientedRect, Point, Separation, point_segment_distance, rect_polygon_distance,
};
pub use path::{DenseSample, Plan, PlanSegment, Pose, SegmentPath};
pub use problem::{BayPose, ChainPose, PlanLimits, PlanProblem, SearchSettings};
pub use search::plan;

/// Test hooks for the primitive family (not part of the stable API): the primitive of lattice
/// curvatures `kappa_a` → `kappa_b` as a one-piece [`SegmentPath`].
#[doc(hidden)]
pub fn primitive_path(sign: f64, length_m: f64, kappa_a: f64, kappa_b: f64) -> SegmentPath {
    SegmentPath::new(alloc::vec![curve::Piece::new([0.0; 3], sign, length_m, kappa_a, kappa_b, &[0.0; 3])])
}

/// Test hooks: the chain's state along `path` at `s_m` for the first `trailers` trailers of
/// `problem`'s chain, and the steady-state hitch angles of curvature `kappa_per_m`.
#[doc(hidden)]
pub fn chain_state(
    problem: &PlanProblem,
    path: &SegmentPath,
    s_m: f64,
    direction: crate::reference::Direction,
) -> Option<(ChainState, [f64; 3])> {
    let chain = chain::ChainModel::new(&problem.chain, problem.trailers).ok()?;
    let st = chain.state(path, s_m, direction)?;
    Some((st, chain.steady_hitch(path.curvature_per_m(s_m))))
}

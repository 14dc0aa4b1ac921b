//! The goal scenarios, sized for the paper's robot (hitch bars 0.17 m, bodies about 0.10 m long
//! and 0.13 m wide): parallel parking between two parked boxes at a kerb, and backing into a
//! 90° bay in a row of boxes. Both are built for N = 1…3 with the default limits (5 cm
//! clearance, |ψ| ≤ 0.8 rad).

use alloc::vec;

use super::geometry::ConvexPolygon;
use super::problem::{BayPose, ChainPose, PlanProblem};

/// The straight chain's length from the last trailer's rear to the tractor's front with the
/// default footprints \[m\]: 0.01 + 0.17·N + 0.08.
pub fn chain_length_m(trailers: usize) -> f64 {
    0.09 + 0.17 * trailers as f64
}

/// The gap of [`parallel_parking`] \[m\]: the chain, 5 cm clearance at both ends and a margin
/// for the manoeuvre.
pub fn parallel_gap_m(trailers: usize) -> f64 {
    chain_length_m(trailers) + 2.0 * 0.05 + 0.30
}

/// Parallel parking: a kerb along y = 0 (a wall below it), two parked boxes 0.12 m deep and
/// 0.25 m long on it with the gap of [`parallel_gap_m`] between them, from x = 0; the chain
/// starts straight in the lane beside them (P_N 0.36 m out from the bay's line, the tractor
/// level with the front box) heading +x, and parks in the gap heading +x, reversing in.
pub fn parallel_parking(trailers: usize) -> PlanProblem {
    let gap = parallel_gap_m(trailers);
    let bay_y = 0.12;
    let rear_box = ConvexPolygon::rectangle(-0.25, 0.03, 0.0, 0.15);
    let front_box = ConvexPolygon::rectangle(gap, 0.03, gap + 0.25, 0.15);
    let kerb = ConvexPolygon::rectangle(-0.6, -0.08, gap + 0.85, 0.0);
    // The goal centres the straight chain in the gap.
    let goal_x = 0.5 * (gap - chain_length_m(trailers)) + 0.01;
    let start_x = gap + 0.1 - 0.17 * trailers as f64;
    PlanProblem::new(
        trailers,
        ChainPose::straight(start_x, bay_y + 0.36, 0.0),
        BayPose { x_m: goal_x, y_m: bay_y, heading_rad: 0.0 },
        vec![kerb, rear_box, front_box],
    )
}

/// The width of the bay of [`bay_90`] \[m\]: the tractor's width, 5 cm each side and a margin.
pub const BAY_WIDTH_M: f64 = 0.131 + 2.0 * 0.05 + 0.09;
/// The depth of the parked boxes of [`bay_90`] \[m\].
pub const BAY_DEPTH_M: f64 = 0.30;

/// A 90° bay: a row of boxes 0.30 m deep along y ∈ \[0, 0.30\] with a bay of [`BAY_WIDTH_M`]
/// centred on x = 0, a wall behind the row; the chain starts straight in the aisle heading +x
/// with P_N level with the bay and backs in to P_N 0.09 m from the back wall, heading +y (the
/// tractor towards the aisle).
pub fn bay_90(trailers: usize) -> PlanProblem {
    let w = 0.5 * BAY_WIDTH_M;
    let left = ConvexPolygon::rectangle(-w - 0.25, 0.0, -w, BAY_DEPTH_M);
    let right = ConvexPolygon::rectangle(w, 0.0, w + 0.25, BAY_DEPTH_M);
    let wall = ConvexPolygon::rectangle(-w - 0.25, -0.08, w + 0.25, -0.02);
    PlanProblem::new(
        trailers,
        ChainPose::straight(0.05, BAY_DEPTH_M + 0.30, 0.0),
        BayPose { x_m: 0.0, y_m: 0.07, heading_rad: core::f64::consts::FRAC_PI_2 },
        vec![left, right, wall],
    )
}

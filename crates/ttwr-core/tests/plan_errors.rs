//! Bad input: each refusal of the planner is its own `PlanError` with a one-line message that
//! names the cause, returned in bounded time.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::time::{Duration, Instant};

use ttwr_core::plan::{ConvexPolygon, PlanError, PlanProblem, plan, scenarios};

/// Plans `problem`, expects a refusal, checks its message is one non-empty line containing
/// `needle`, and that it came within `within`.
fn refused(problem: &PlanProblem, needle: &str, within: Duration) -> PlanError {
    let t = Instant::now();
    let err = match plan(problem) {
        Ok(_) => panic!("expected a refusal mentioning {needle:?}"),
        Err(e) => e,
    };
    assert!(t.elapsed() < within, "{err} took {:?}", t.elapsed());
    let msg = err.to_string();
    assert!(!msg.is_empty() && !msg.contains('\n'), "{msg:?}");
    assert!(msg.contains(needle), "{msg:?} does not mention {needle:?}");
    err
}

const QUICK: Duration = Duration::from_secs(2);

#[test]
fn non_finite_fields_are_named() {
    let mut p = scenarios::bay_90(1);
    p.start.x_m = f64::NAN;
    assert!(matches!(refused(&p, "start.x_m", QUICK), PlanError::NonFinite { .. }));
    let mut p = scenarios::bay_90(1);
    p.goal.heading_rad = f64::INFINITY;
    refused(&p, "goal.heading_rad", QUICK);
    let mut p = scenarios::bay_90(1);
    p.obstacles[2].vertices[1][0] = f64::NEG_INFINITY;
    refused(&p, "obstacles[2].vertices[1]", QUICK);
    let mut p = scenarios::bay_90(2);
    p.start.hitch_rad[1] = f64::NAN;
    refused(&p, "start.hitch_rad[1]", QUICK);
}

#[test]
fn trailer_count_outside_one_to_three() {
    let mut p = scenarios::bay_90(1);
    p.trailers = 4;
    assert_eq!(refused(&p, "more than 3 trailers", QUICK), PlanError::TrailerCount { trailers: 4 });
    p.trailers = 0;
    refused(&p, "expected 1 to 3 trailers", QUICK);
}

#[test]
fn non_convex_or_degenerate_obstacles() {
    let mut p = scenarios::bay_90(1);
    // An arrow head: one reflex vertex.
    p.obstacles.push(ConvexPolygon::new(vec![[2.0, 2.0], [2.4, 2.0], [2.2, 2.1], [2.4, 2.4], [2.0, 2.4]]));
    let e = refused(&p, "obstacles[3] is not a simple convex polygon", QUICK);
    assert!(matches!(e, PlanError::InvalidObstacle { index: 3, .. }));
    let mut p = scenarios::bay_90(1);
    p.obstacles.push(ConvexPolygon::new(vec![[2.0, 2.0], [2.4, 2.0]]));
    refused(&p, "fewer than 3 vertices", QUICK);
    // A pentagram: every turn the same way, but it winds twice.
    let star: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = k as f64 * 4.0 * std::f64::consts::PI / 5.0;
            [3.0 + 0.2 * a.cos(), 3.0 + 0.2 * a.sin()]
        })
        .collect();
    let mut p = scenarios::bay_90(1);
    p.obstacles.push(ConvexPolygon::new(star));
    refused(&p, "not simple", QUICK);
}

#[test]
fn start_overlapping_an_obstacle() {
    let mut p = scenarios::bay_90(2);
    let (x, y) = (p.start.x_m, p.start.y_m);
    // A box just ahead of the tractor's nose: 2 cm from it, under the 5 cm clearance.
    let nose = x + 2.0 * 0.17 + 0.08;
    p.obstacles.push(ConvexPolygon::rectangle(nose + 0.02, y - 0.05, nose + 0.2, y + 0.05));
    let e = refused(&p, "start footprint of body 0 (tractor) overlaps obstacle 3", QUICK);
    assert_eq!(e, PlanError::StartCollision { body: 0, obstacle: 3 });
}

#[test]
fn goal_inside_an_obstacle() {
    let mut p = scenarios::bay_90(1);
    p.obstacles.insert(1, ConvexPolygon::rectangle(-0.05, 0.1, 0.05, 0.2));
    let e = refused(&p, "goal inside obstacle 1", QUICK);
    assert!(matches!(e, PlanError::GoalCollision { obstacle: 1, .. }));
}

#[test]
fn limits_and_chain_out_of_range() {
    let mut p = scenarios::bay_90(1);
    p.limits.max_abs_hitch_rad = 2.0;
    refused(&p, "limits.max_abs_hitch_rad", QUICK);
    let mut p = scenarios::bay_90(1);
    p.limits.clearance_m = -0.01;
    refused(&p, "limits.clearance_m", QUICK);
    let mut p = scenarios::bay_90(1);
    p.chain.trailers[0].length_m = -0.17;
    assert!(matches!(refused(&p, "chain.trailers[0].length_m", QUICK), PlanError::InvalidChain { .. }));
    let mut p = scenarios::bay_90(1);
    p.footprints.tractor.half_width_m = 0.0;
    refused(&p, "footprints.tractor", QUICK);
}

#[test]
fn start_not_in_a_steady_state_or_beyond_the_hitch_limit() {
    let mut p = scenarios::bay_90(1);
    p.start.hitch_rad[0] = 0.3;
    assert!(matches!(refused(&p, "start.hitch_rad[0]", QUICK), PlanError::StartNotSteady { trailer: 1 }));
    p.start.hitch_rad[0] = 1.0;
    assert!(matches!(
        refused(&p, "start.hitch_rad[0]: beyond", QUICK),
        PlanError::StartHitchLimit { trailer: 1 }
    ));
}

#[test]
fn a_bay_enclosed_by_walls_is_unreachable() {
    let mut p = scenarios::bay_90(1);
    let w = 0.5 * scenarios::BAY_WIDTH_M + 0.25;
    // A lid above the parked chain's nose and side walls down to the back wall.
    p.obstacles.push(ConvexPolygon::rectangle(-w - 0.05, 0.42, w + 0.05, 0.47));
    p.obstacles.push(ConvexPolygon::rectangle(-w - 0.05, -0.08, -w, 0.42));
    p.obstacles.push(ConvexPolygon::rectangle(w, -0.08, w + 0.05, 0.42));
    let e = refused(&p, "goal unreachable", QUICK);
    assert!(matches!(e, PlanError::Unreachable { .. }));
}

#[test]
fn a_tiny_budget_is_exhausted() {
    let mut p = scenarios::parallel_parking(2);
    p.limits.max_expansions = 5;
    let e = refused(&p, "search budget exhausted: 5 expansions", QUICK);
    assert_eq!(e, PlanError::SearchBudgetExhausted { expansions: 5 });
}

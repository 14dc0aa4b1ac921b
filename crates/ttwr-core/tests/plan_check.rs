//! The independent check fails where it should: a plan checked against a problem changed after
//! planning (an obstacle on the path, a tighter hitch limit, another goal, another start) is
//! refused with the matching `PlanViolation`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ttwr_core::plan::{ConvexPolygon, PlanViolation, check, plan, scenarios};

#[test]
fn check_refuses_what_the_plan_no_longer_satisfies() {
    let problem = scenarios::bay_90(2);
    let p = plan(&problem).unwrap();
    let report = check(&problem, &p, 0.01).unwrap();

    // An obstacle dropped on the path halfway along the first segment.
    let mid = p.segments[0].path().pose(0.5 * p.segments[0].length_m);
    let mut blocked = problem.clone();
    blocked.obstacles.push(ConvexPolygon::rectangle(
        mid.x_m - 0.02,
        mid.y_m - 0.02,
        mid.x_m + 0.02,
        mid.y_m + 0.02,
    ));
    let v = check(&blocked, &p, 0.01).unwrap_err();
    assert!(matches!(v, PlanViolation::Collision { obstacle: 3, .. }), "{v}");

    // A hitch limit just under what the plan reaches.
    let mut tight = problem.clone();
    tight.limits.max_abs_hitch_rad = report.max_abs_hitch_rad - 1e-3;
    assert!(matches!(check(&tight, &p, 0.01).unwrap_err(), PlanViolation::HitchLimit { .. }));

    // Another goal, 2 mm away.
    let mut moved = problem.clone();
    moved.goal.x_m += 0.002;
    assert!(matches!(check(&moved, &p, 0.01).unwrap_err(), PlanViolation::GoalMismatch { .. }));

    // Another start, 1 mm away.
    let mut start = problem.clone();
    start.start.y_m += 0.001;
    assert!(matches!(check(&start, &p, 0.01).unwrap_err(), PlanViolation::StartMismatch { .. }));

    // A larger clearance than the plan keeps.
    let mut wide = problem.clone();
    wide.limits.clearance_m = report.min_clearance_m + 1e-3;
    assert!(matches!(check(&wide, &p, 0.01).unwrap_err(), PlanViolation::Collision { .. }));

    // Bad steps.
    assert_eq!(check(&problem, &p, 0.0).unwrap_err(), PlanViolation::InvalidStep);
    assert_eq!(check(&problem, &p, f64::NAN).unwrap_err(), PlanViolation::InvalidStep);
    for v in [PlanViolation::InvalidStep, PlanViolation::Empty] {
        let msg = v.to_string();
        assert!(!msg.is_empty() && !msg.contains('\n'));
    }
}

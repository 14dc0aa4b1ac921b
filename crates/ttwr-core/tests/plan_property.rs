//! Random obstacle fields: every plan the planner returns passes the independent check at a
//! 1 cm step (footprints ≥ the clearance from every obstacle, hitch angles within the limit,
//! continuous, ending at the goal), and every refusal is a one-line message naming its cause.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::cell::Cell;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use ttwr_core::plan::{BayPose, ChainPose, ConvexPolygon, PlanProblem, check, plan};

/// A rectangle of half sizes (a, b) about (cx, cy) turned by `angle`.
fn rotated_box(cx: f64, cy: f64, a: f64, b: f64, angle: f64) -> ConvexPolygon {
    let (s, c) = angle.sin_cos();
    let corner = |u: f64, v: f64| [cx + c * u - s * v, cy + s * u + c * v];
    ConvexPolygon::new(vec![corner(-a, -b), corner(a, -b), corner(a, b), corner(-a, b)])
}

type Field = (usize, f64, f64, f64, Vec<(f64, f64, f64, f64, f64)>);

fn field() -> impl Strategy<Value = Field> {
    (
        1usize..=3,
        0.9f64..1.5,
        -0.3f64..0.6,
        -0.8f64..0.8,
        proptest::collection::vec(
            (-0.4f64..1.9, -0.7f64..1.0, 0.03f64..0.15, 0.03f64..0.15, -1.6f64..1.6),
            1..6,
        ),
    )
}

#[test]
fn every_plan_passes_the_check_and_every_refusal_names_its_cause() {
    let mut runner = TestRunner::new(Config { cases: 64, failure_persistence: None, ..Config::default() });
    let planned = Cell::new(0usize);
    let refused = Cell::new(0usize);
    runner
        .run(&field(), |(n, gx, gy, gh, boxes)| {
            let obstacles = boxes.iter().map(|b| rotated_box(b.0, b.1, b.2, b.3, b.4)).collect();
            let mut problem = PlanProblem::new(
                n,
                ChainPose::straight(0.0, 0.0, 0.0),
                BayPose { x_m: gx, y_m: gy, heading_rad: gh },
                obstacles,
            );
            // A smaller budget keeps each case well under a second.
            problem.limits.max_expansions = 6000;
            match plan(&problem) {
                Ok(p) => {
                    planned.set(planned.get() + 1);
                    let report = check(&problem, &p, 0.01);
                    prop_assert!(report.is_ok(), "plan failed the check: {}", report.unwrap_err());
                    let r = report.unwrap();
                    prop_assert!(r.min_clearance_m >= problem.limits.clearance_m);
                    prop_assert!(r.max_abs_hitch_rad <= problem.limits.max_abs_hitch_rad);
                }
                Err(e) => {
                    refused.set(refused.get() + 1);
                    let msg = e.to_string();
                    prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{:?}", msg);
                }
            }
            Ok(())
        })
        .unwrap();
    println!("{} planned, {} refused", planned.get(), refused.get());
    // The property must not hold vacuously: most random fields leave a way to the goal.
    assert!(planned.get() >= 20, "only {} of 64 fields planned", planned.get());
}

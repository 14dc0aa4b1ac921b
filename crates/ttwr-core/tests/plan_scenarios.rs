//! The goal scenarios: parallel parking and the 90° bay for N = 1, 2 and 3, each found
//! within the default budget and passing the independent check at 1 cm with at least 5 cm of
//! clearance and every hitch angle within 0.8 rad.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::time::Instant;

use ttwr_core::plan::{PlanProblem, check, plan, scenarios};

fn solve(name: &str, problem: &PlanProblem) {
    let t = Instant::now();
    let result = plan(problem);
    let elapsed = t.elapsed().as_secs_f64();
    let p = match result {
        Ok(p) => p,
        Err(e) => panic!("{name}: {e} after {elapsed:.3} s"),
    };
    let report = check(problem, &p, 0.01).unwrap_or_else(|v| panic!("{name}: check failed: {v}"));
    println!(
        "{name}: {:.1} ms, {} expansions, {} shots, {} segments, {:.3} m, min clearance {:.4} m, max |psi| {:.3} rad, goal error {:.2e} m",
        elapsed * 1e3,
        p.expansions,
        p.shots,
        p.segments.len(),
        report.length_m,
        report.min_clearance_m,
        report.max_abs_hitch_rad,
        report.goal_position_error_m
    );
    assert!(report.min_clearance_m >= 0.05);
    // The dense samples start at the start pose and end at the goal.
    let dense = p.dense(0.01);
    let n = problem.trailers;
    let (first, last) = (dense.first().unwrap(), dense.last().unwrap());
    assert!(
        (first.bodies[n][0] - problem.start.x_m).abs() < 1e-9
            && (first.bodies[n][1] - problem.start.y_m).abs() < 1e-9
    );
    assert!((last.q[0] - problem.goal.x_m).abs() < 1e-6 && (last.q[1] - problem.goal.y_m).abs() < 1e-6);
    assert_eq!(last.segment, p.segments.len() - 1);
    assert!(report.max_abs_hitch_rad <= problem.limits.max_abs_hitch_rad);
    assert!(report.goal_position_error_m <= 1e-3 && report.goal_heading_error_rad <= 0.1_f64.to_radians());
}

#[test]
fn parallel_parking_one_trailer() {
    solve("parallel N=1", &scenarios::parallel_parking(1));
}

#[test]
fn parallel_parking_two_trailers() {
    solve("parallel N=2", &scenarios::parallel_parking(2));
}

#[test]
fn bay_90_one_trailer() {
    solve("bay90 N=1", &scenarios::bay_90(1));
}

#[test]
fn bay_90_two_trailers() {
    solve("bay90 N=2", &scenarios::bay_90(2));
}

#[test]
fn parallel_parking_three_trailers() {
    solve("parallel N=3", &scenarios::parallel_parking(3));
}

#[test]
fn bay_90_three_trailers() {
    solve("bay90 N=3", &scenarios::bay_90(3));
}

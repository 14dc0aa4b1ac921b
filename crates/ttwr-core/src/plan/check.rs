//! The independent check of a plan: the chain recomputed from each segment's path by the
//! flatness map every `step_m`, each footprint's exact distance to each obstacle, the hitch
//! limits, continuity within and between segments, the start and the goal. It shares nothing
//! with the search but the flatness map and the rectangle–polygon distance (itself tested
//! against brute force): no tabulated primitive, no grid, no margin.

use super::chain::{ChainModel, ChainState};
use super::error::PlanViolation;
use super::geometry::{Obstacle, rect_polygon_distance};
use super::num::{abs, sqrt, wrap};
use super::path::{Plan, sample_points};
use super::problem::PlanProblem;

/// What the check measured on a plan that passed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanReport {
    /// The smallest distance from any footprint to any obstacle over every sample \[m\]
    /// (∞ without obstacles).
    pub min_clearance_m: f64,
    /// The largest |ψ_i| over every sample \[rad\].
    pub max_abs_hitch_rad: f64,
    /// Samples checked.
    pub samples: usize,
    /// The total length of the last axle's path \[m\].
    pub length_m: f64,
    /// Direction changes.
    pub cusps: usize,
    /// Distance of the last axle's end from the goal \[m\].
    pub goal_position_error_m: f64,
    /// Heading error of the last trailer at the end \[rad\].
    pub goal_heading_error_rad: f64,
}

/// Tolerance of the continuity checks between segments \[m or rad\].
const JOIN_TOL: f64 = 1e-6;
/// The goal tolerances: 1 mm, 0.1°, and the chain straight within 0.1°.
const GOAL_TOL_M: f64 = 1e-3;
const GOAL_TOL_RAD: f64 = 0.1 * core::f64::consts::PI / 180.0;

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]))
}

/// Checks `plan` against `problem` at a step of `step_m` along each segment.
///
/// # Errors
/// The first [`PlanViolation`] found.
pub fn check(problem: &PlanProblem, plan: &Plan, step_m: f64) -> Result<PlanReport, PlanViolation> {
    if !(step_m.is_finite() && step_m > 0.0) {
        return Err(PlanViolation::InvalidStep);
    }
    let n = problem.trailers;
    let chain = ChainModel::new(&problem.chain, n).map_err(|_| PlanViolation::Empty)?;
    if plan.segments.is_empty() || plan.trailers() != n {
        return Err(PlanViolation::Empty);
    }
    let obstacles: alloc::vec::Vec<Obstacle> = problem.obstacles.iter().map(Obstacle::new).collect();
    let limit = problem.limits.max_abs_hitch_rad;
    let mut report = PlanReport {
        min_clearance_m: f64::INFINITY,
        max_abs_hitch_rad: 0.0,
        samples: 0,
        length_m: 0.0,
        cusps: plan.segments.len() - 1,
        goal_position_error_m: 0.0,
        goal_heading_error_rad: 0.0,
    };
    let start = chain.state_at_rest(
        [problem.start.x_m, problem.start.y_m, problem.start.heading_rad],
        &problem.start.hitch_rad,
    );
    let mut previous: Option<ChainState> = Some(start);
    let mut last: Option<ChainState> = None;
    for (k, seg) in plan.segments.iter().enumerate() {
        report.length_m += seg.length_m;
        // Between two samples body i moves at most ds / cos(limit)^(N − i): every axle ahead is
        // faster by 1/cos ψ (|v_{i−1}| = |v_i| / cos ψ_i) and ψ stays within the limit (checked
        // at every sample). A move beyond that bound is a jump of the path.
        let ratio = 1.0 / super::num::sin_cos(limit).1.max(1e-3);
        let mut prev_s = 0.0;
        for (j, s) in sample_points(seg.length_m, step_m).enumerate() {
            let st = chain
                .state(seg.path(), s, seg.direction)
                .ok_or(PlanViolation::Reference { segment: k, s_m: s })?;
            report.samples += 1;
            if let Some(prev) = previous {
                let ds = if j == 0 { 0.0 } else { s - prev_s };
                let mut bound = ds * 1.001 + JOIN_TOL;
                for body in (0..=n).rev() {
                    let jump = dist(prev.bodies[body], st.bodies[body]);
                    let turn = abs(wrap(prev.bodies[body][2] - st.bodies[body][2]));
                    if jump > bound || (j == 0 && turn > JOIN_TOL) {
                        if k == 0 && j == 0 {
                            return Err(PlanViolation::StartMismatch { error: jump.max(turn) });
                        }
                        return Err(PlanViolation::Discontinuity {
                            segment: k,
                            s_m: s,
                            body,
                            jump: jump.max(turn),
                        });
                    }
                    bound *= ratio;
                }
            }
            for (i, h) in st.hitch_rad.iter().enumerate().take(n) {
                report.max_abs_hitch_rad = report.max_abs_hitch_rad.max(abs(*h));
                if abs(*h) > limit {
                    return Err(PlanViolation::HitchLimit {
                        segment: k,
                        s_m: s,
                        trailer: i + 1,
                        hitch_rad: *h,
                    });
                }
            }
            for body in 0..=n {
                let rect = problem.footprints.body(body).at(st.bodies[body]);
                for (o, obs) in obstacles.iter().enumerate() {
                    let sep = rect_polygon_distance(&rect, &obs.vertices);
                    let d = if sep.overlap { 0.0 } else { sep.distance_m };
                    report.min_clearance_m = report.min_clearance_m.min(d);
                    if sep.overlap || d < problem.limits.clearance_m {
                        return Err(PlanViolation::Collision {
                            segment: k,
                            s_m: s,
                            body,
                            obstacle: o,
                            distance_m: d,
                        });
                    }
                }
            }
            previous = Some(st);
            prev_s = s;
            last = Some(st);
        }
    }
    let end = last.ok_or(PlanViolation::Empty)?;
    let goal = [problem.goal.x_m, problem.goal.y_m, problem.goal.heading_rad];
    report.goal_position_error_m = dist(end.bodies[n], goal);
    report.goal_heading_error_rad = abs(wrap(end.bodies[n][2] - goal[2]));
    let straight = end.hitch_rad.iter().take(n).fold(0.0_f64, |m, h| m.max(abs(*h)));
    if report.goal_position_error_m > GOAL_TOL_M
        || report.goal_heading_error_rad > GOAL_TOL_RAD
        || straight > GOAL_TOL_RAD
    {
        return Err(PlanViolation::GoalMismatch {
            position_m: report.goal_position_error_m,
            heading_rad: report.goal_heading_error_rad,
            hitch_rad: straight,
        });
    }
    Ok(report)
}

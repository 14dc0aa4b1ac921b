//! The independent check of a plan: the chain recomputed from each segment's path by the
//! flatness map every `step_m`, each footprint's exact distance to each obstacle, the hitch
//! limits, continuity within and between segments, the start and the goal. It shares nothing
//! with the search but the flatness map and the rectangle–polygon distance (itself tested
//! against brute force): no tabulated primitive, no grid, no margin.

use alloc::vec::Vec;

use super::chain::{ChainModel, ChainState};
use super::error::PlanViolation;
use super::geometry::{Obstacle, rect_polygon_distance};
use super::num::{abs, sqrt, wrap};
use super::path::{Plan, PlanSegment, sample_points};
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

/// The distance between the positions of two poses \[m\].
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
    let mut checker = Checker::new(problem, plan)?;
    for (k, seg) in plan.segments.iter().enumerate() {
        checker.segment(k, seg, step_m)?;
    }
    checker.goal()
}

/// Where a sample lies: its segment and its arc length along it.
#[derive(Debug, Clone, Copy)]
struct At {
    segment: usize,
    s_m: f64,
}

/// One check in progress: the problem's chain and obstacles, the report so far and the last
/// state sampled (the start before the first sample).
struct Checker<'a> {
    problem: &'a PlanProblem,
    chain: ChainModel,
    obstacles: Vec<Obstacle>,
    /// The largest |ψ_i| allowed \[rad\].
    limit: f64,
    /// The continuity bound's growth from body i to body i − 1: 1 / cos(limit), at most 1000.
    ratio: f64,
    /// What was measured so far.
    report: PlanReport,
    /// The state at the last sample checked (the start before the first).
    previous: ChainState,
}

impl<'a> Checker<'a> {
    /// The check of `plan` against `problem`, from the start's steady state.
    fn new(problem: &'a PlanProblem, plan: &Plan) -> Result<Self, PlanViolation> {
        let n = problem.trailers;
        let chain = ChainModel::new(&problem.chain, n).map_err(|_| PlanViolation::Empty)?;
        if plan.segments.is_empty() || plan.trailers() != n {
            return Err(PlanViolation::Empty);
        }
        let obstacles: Vec<Obstacle> = problem.obstacles.iter().map(Obstacle::new).collect();
        let limit = problem.limits.max_abs_hitch_rad;
        let report = PlanReport {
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
        let ratio = 1.0 / super::num::sin_cos(limit).1.max(1e-3);
        Ok(Self { problem, chain, obstacles, limit, ratio, report, previous: start })
    }

    /// Checks segment `k` at every sample point.
    fn segment(&mut self, k: usize, seg: &PlanSegment, step_m: f64) -> Result<(), PlanViolation> {
        self.report.length_m += seg.length_m;
        let mut prev_s = 0.0;
        for (j, s) in sample_points(seg.length_m, step_m).enumerate() {
            let at = At { segment: k, s_m: s };
            let st = self
                .chain
                .state(seg.path(), s, seg.direction)
                .ok_or(PlanViolation::Reference { segment: k, s_m: s })?;
            self.report.samples += 1;
            let ds = if j == 0 { 0.0 } else { s - prev_s };
            self.continuity(&st, at, ds, j == 0)?;
            self.hitch(&st, at)?;
            self.clearance(&st, at)?;
            self.previous = st;
            prev_s = s;
        }
        Ok(())
    }

    /// Checks that no body moved further than `ds` allows since the previous sample, and at a
    /// segment's `first` sample that none turned either (a cusp joins equal states).
    fn continuity(&self, st: &ChainState, at: At, ds: f64, first: bool) -> Result<(), PlanViolation> {
        let prev = &self.previous;
        // Between two samples body i moves at most ds / cos(limit)^(N − i): every axle ahead is
        // faster by 1/cos ψ (|v_{i−1}| = |v_i| / cos ψ_i) and ψ stays within the limit (checked
        // at every sample). A move beyond that bound is a jump of the path.
        let mut bound = ds * 1.001 + JOIN_TOL;
        for body in (0..=self.problem.trailers).rev() {
            let jump = dist(prev.bodies[body], st.bodies[body]);
            let turn = abs(wrap(prev.bodies[body][2] - st.bodies[body][2]));
            if jump > bound || (first && turn > JOIN_TOL) {
                if at.segment == 0 && first {
                    return Err(PlanViolation::StartMismatch { error: jump.max(turn) });
                }
                return Err(PlanViolation::Discontinuity {
                    segment: at.segment,
                    s_m: at.s_m,
                    body,
                    jump: jump.max(turn),
                });
            }
            bound *= self.ratio;
        }
        Ok(())
    }

    /// Checks every hitch angle of `st` against the limit, recording the largest.
    fn hitch(&mut self, st: &ChainState, at: At) -> Result<(), PlanViolation> {
        for (i, h) in st.hitch_rad.iter().enumerate().take(self.problem.trailers) {
            self.report.max_abs_hitch_rad = self.report.max_abs_hitch_rad.max(abs(*h));
            if abs(*h) > self.limit {
                return Err(PlanViolation::HitchLimit {
                    segment: at.segment,
                    s_m: at.s_m,
                    trailer: i + 1,
                    hitch_rad: *h,
                });
            }
        }
        Ok(())
    }

    /// Checks every footprint of `st` against every obstacle at the clearance limit, recording
    /// the smallest distance.
    fn clearance(&mut self, st: &ChainState, at: At) -> Result<(), PlanViolation> {
        for body in 0..=self.problem.trailers {
            let rect = self.problem.footprints.body(body).at(st.bodies[body]);
            for (o, obs) in self.obstacles.iter().enumerate() {
                let sep = rect_polygon_distance(&rect, &obs.vertices);
                let d = if sep.overlap { 0.0 } else { sep.distance_m };
                self.report.min_clearance_m = self.report.min_clearance_m.min(d);
                if sep.overlap || d < self.problem.limits.clearance_m {
                    return Err(PlanViolation::Collision {
                        segment: at.segment,
                        s_m: at.s_m,
                        body,
                        obstacle: o,
                        distance_m: d,
                    });
                }
            }
        }
        Ok(())
    }

    /// The report once the last sample is checked against the goal: the last axle at the bay
    /// with the chain straight.
    fn goal(mut self) -> Result<PlanReport, PlanViolation> {
        if self.report.samples == 0 {
            return Err(PlanViolation::Empty);
        }
        let (n, end) = (self.problem.trailers, self.previous);
        let goal = [self.problem.goal.x_m, self.problem.goal.y_m, self.problem.goal.heading_rad];
        self.report.goal_position_error_m = dist(end.bodies[n], goal);
        self.report.goal_heading_error_rad = abs(wrap(end.bodies[n][2] - goal[2]));
        let straight = end.hitch_rad.iter().take(n).fold(0.0_f64, |m, h| m.max(abs(*h)));
        if self.report.goal_position_error_m > GOAL_TOL_M
            || self.report.goal_heading_error_rad > GOAL_TOL_RAD
            || straight > GOAL_TOL_RAD
        {
            return Err(PlanViolation::GoalMismatch {
                position_m: self.report.goal_position_error_m,
                heading_rad: self.report.goal_heading_error_rad,
                hitch_rad: straight,
            });
        }
        Ok(self.report)
    }
}

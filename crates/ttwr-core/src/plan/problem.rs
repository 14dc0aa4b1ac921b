//! What the planner is asked: the chain, its footprints, the start and the bay, the obstacles,
//! the limits and the search's settings, with the validation that runs before any search.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::chain::{ChainModel, ChainState};
use super::error::PlanError;
use super::footprint::ChainFootprints;
use super::geometry::{ConvexPolygon, Obstacle, rect_polygon_distance};
use super::num::{abs, tan};
use crate::ntrailer::NTrailerParams;

/// The start: the last trailer's axle midpoint P_N and heading θ_N, and the hitch angles
/// ψ_i = θ_{i−1} − θ_i at `hitch_rad[i − 1]` (only the first N used). The chain starts at rest
/// in the steady state of one of the search's curvatures (straight, ψ = 0, is one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainPose {
    /// x of P_N \[m\].
    pub x_m: f64,
    /// y of P_N \[m\].
    pub y_m: f64,
    /// θ_N, the last trailer's heading \[rad\].
    pub heading_rad: f64,
    /// ψ_1, ψ_2, ψ_3 \[rad\].
    pub hitch_rad: [f64; 3],
}

impl ChainPose {
    /// The chain straight (every hitch angle 0) with P_N at (x, y) heading `heading_rad`.
    pub fn straight(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self { x_m, y_m, heading_rad, hitch_rad: [0.0; 3] }
    }
}

/// The goal: P_N and θ_N in the bay, the chain straight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BayPose {
    /// x of P_N \[m\].
    pub x_m: f64,
    /// y of P_N \[m\].
    pub y_m: f64,
    /// θ_N \[rad\] (the direction the chain points in the bay, tractor ahead).
    pub heading_rad: f64,
}

/// The limits every plan keeps, and the search budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanLimits {
    /// The largest |ψ_i| anywhere on the path \[rad\] (in (0, 1.4)).
    pub max_abs_hitch_rad: f64,
    /// The smallest distance from any footprint to any obstacle \[m\] (≥ 0).
    pub clearance_m: f64,
    /// The most states the search expands before it gives up with
    /// [`PlanError::SearchBudgetExhausted`] (deterministic: no clock in `no_std`).
    pub max_expansions: usize,
}

impl Default for PlanLimits {
    fn default() -> Self {
        Self { max_abs_hitch_rad: 0.8, clearance_m: 0.05, max_expansions: 30_000 }
    }
}

/// The search's settings: the curvature lattice, the primitives, the cells, the costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// The largest lattice curvature of the last axle's path |κ_N| \[1/m\].
    pub max_curvature_per_m: f64,
    /// Lattice curvatures on each side of 0: κ_k = k·max/levels, k = −levels..=levels (1..=6).
    pub curvature_levels: usize,
    /// The base length of a primitive \[m\]; every primitive comes in 1× and 2× this length.
    pub step_length_m: f64,
    /// The cell of the closed set in x and y \[m\].
    pub cell_xy_m: f64,
    /// The cell of the closed set in θ_N \[rad\].
    pub cell_heading_rad: f64,
    /// The spacing of the collision and hitch samples along a primitive \[m\].
    pub sample_step_m: f64,
    /// Extra clearance the search keeps beyond `limits.clearance_m`, for the samples it does
    /// not see between its own \[m\].
    pub search_margin_m: f64,
    /// Cost per metre reversing, as a multiple of forward's (≥ 1).
    pub reverse_factor: f64,
    /// Cost of a direction change (cusp), in metres of path.
    pub cusp_cost_m: f64,
    /// Cost of a curvature change, in metres per 1/m of |κ_b − κ_a|.
    pub curvature_change_cost_m2: f64,
    /// Weight of the heuristic (1 keeps it nearly admissible; larger is greedier and faster).
    pub heuristic_weight: f64,
    /// Heading term of the heuristic, metres per radian of heading error to the goal.
    pub heading_weight_m_per_rad: f64,
    /// The nonholonomic part of the heuristic: a state nearly aligned with the goal (within
    /// 45°) but offset sideways by |y| (in its own frame) needs about 2·√(R·|y|) of travel along
    /// its heading to shift over by one S-shaped move; closer than that it must first move away
    /// and come back. This is R \[m\] (0 turns the term off).
    pub lateral_radius_m: f64,
    /// An analytic shot to the goal is tried every this many expansions (≥ 1), and at every
    /// expansion within `shot_radius_m` / 2 of the goal.
    pub shot_every: usize,
    /// Shots are tried only from states within this distance of the goal \[m\].
    pub shot_radius_m: f64,
    /// The planning region: the bounding box of start, goal and obstacles grown by this \[m\].
    pub region_margin_m: f64,
    /// The cell of the heuristic's obstacle grid \[m\].
    pub grid_cell_m: f64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            max_curvature_per_m: 4.0,
            curvature_levels: 2,
            step_length_m: 0.1,
            cell_xy_m: 0.05,
            cell_heading_rad: 5.0_f64.to_radians(),
            sample_step_m: 0.01,
            search_margin_m: 0.003,
            reverse_factor: 1.2,
            cusp_cost_m: 0.2,
            curvature_change_cost_m2: 0.01,
            heuristic_weight: 1.5,
            heading_weight_m_per_rad: 0.05,
            lateral_radius_m: 0.45,
            shot_every: 4,
            shot_radius_m: 1.0,
            region_margin_m: 0.6,
            grid_cell_m: 0.025,
        }
    }
}

/// A planning problem. Build it with [`PlanProblem::new`] (the paper's chain, the 3D scene's
/// footprints, default limits and settings) and change fields as needed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanProblem {
    /// N, 1 to 3.
    pub trailers: usize,
    /// The chain's parameters; the first N trailers are used (only the hitch lengths matter
    /// to the planner).
    pub chain: NTrailerParams<f64, 3>,
    /// The footprints.
    pub footprints: ChainFootprints,
    /// Where the chain starts, at rest.
    pub start: ChainPose,
    /// The bay.
    pub goal: BayPose,
    /// Convex obstacles (split a non-convex one into convex parts).
    pub obstacles: Vec<ConvexPolygon>,
    /// The limits and the budget.
    pub limits: PlanLimits,
    /// The search's settings.
    pub search: SearchSettings,
}

/// What validation hands the search: the model, the prepared obstacles, the start's lattice
/// level and chain state.
#[derive(Debug, Clone)]
pub(crate) struct Validated {
    pub chain: ChainModel,
    pub obstacles: Vec<Obstacle>,
    pub start_level: usize,
    pub start_state: ChainState,
}

impl Default for PlanProblem {
    /// One trailer, straight at the origin heading +x, the bay 1 m ahead, no obstacles.
    fn default() -> Self {
        Self::new(
            1,
            ChainPose::straight(0.0, 0.0, 0.0),
            BayPose { x_m: 1.0, y_m: 0.0, heading_rad: 0.0 },
            Vec::new(),
        )
    }
}

impl PlanProblem {
    /// The paper's chain with `trailers` trailers from `start` to `goal` among `obstacles`,
    /// with the default footprints, limits and settings.
    pub fn new(trailers: usize, start: ChainPose, goal: BayPose, obstacles: Vec<ConvexPolygon>) -> Self {
        Self {
            trailers,
            chain: NTrailerParams::paper_chain(),
            footprints: ChainFootprints::default(),
            start,
            goal,
            obstacles,
            limits: PlanLimits::default(),
            search: SearchSettings::default(),
        }
    }

    /// The lattice curvature of level `k` (0 ..= 2·levels; level `levels` is straight).
    pub fn level_curvature_per_m(&self, level: usize) -> f64 {
        let n = self.search.curvature_levels as f64;
        (level as f64 - n) * self.search.max_curvature_per_m / n
    }

    /// Checks the problem: each defect its own [`PlanError`] naming the field.
    ///
    /// # Errors
    /// The first defect found, in this order: the trailer count, any non-finite number, the
    /// chain, footprints, limits and settings out of range, an obstacle that is not a simple
    /// convex polygon, a start hitch angle beyond the limit or not steady, the start footprint
    /// and then the goal footprint closer than the clearance to an obstacle.
    pub fn validate(&self) -> Result<(), PlanError> {
        self.validated().map(|_| ())
    }

    pub(crate) fn validated(&self) -> Result<Validated, PlanError> {
        let n = self.trailers;
        if !(1..=3).contains(&n) {
            return Err(PlanError::TrailerCount { trailers: n });
        }
        self.check_finite()?;
        let chain = ChainModel::new(&self.chain, n)?;
        self.check_ranges()?;
        for (index, poly) in self.obstacles.iter().enumerate() {
            if let Some(reason) = poly.convexity_defect() {
                return Err(PlanError::InvalidObstacle { index, reason });
            }
        }
        let obstacles: Vec<Obstacle> = self.obstacles.iter().map(Obstacle::new).collect();
        let hitch = self.start.hitch_rad;
        for (i, h) in hitch.iter().enumerate().take(n) {
            if abs(*h) > self.limits.max_abs_hitch_rad {
                return Err(PlanError::StartHitchLimit { trailer: i + 1 });
            }
        }
        let start_level = self.start_level(&chain)?;
        let start_state =
            chain.state_at_rest([self.start.x_m, self.start.y_m, self.start.heading_rad], &hitch);
        let clearance = self.limits.clearance_m;
        if let Some((body, obstacle)) =
            first_collision(&start_state, n, &self.footprints, &obstacles, clearance)
        {
            return Err(PlanError::StartCollision { body, obstacle });
        }
        let goal_state =
            chain.state_at_rest([self.goal.x_m, self.goal.y_m, self.goal.heading_rad], &[0.0; 3]);
        if let Some((body, obstacle)) =
            first_collision(&goal_state, n, &self.footprints, &obstacles, clearance)
        {
            return Err(PlanError::GoalCollision { body, obstacle });
        }
        Ok(Validated { chain, obstacles, start_level, start_state })
    }

    /// The lattice level whose steady state the start is in.
    fn start_level(&self, chain: &ChainModel) -> Result<usize, PlanError> {
        let n = self.trailers;
        let lengths = chain.lengths();
        let kappa = tan(self.start.hitch_rad[n - 1]) / lengths[n - 1];
        let levels = 2 * self.search.curvature_levels;
        let level = (0..=levels)
            .min_by(|a, b| {
                abs(self.level_curvature_per_m(*a) - kappa)
                    .total_cmp(&abs(self.level_curvature_per_m(*b) - kappa))
            })
            .unwrap_or(self.search.curvature_levels);
        let steady = chain.steady_hitch(self.level_curvature_per_m(level));
        for i in (1..=n).rev() {
            if abs(steady[i - 1] - self.start.hitch_rad[i - 1]) > 1e-3 {
                return Err(PlanError::StartNotSteady { trailer: i });
            }
        }
        Ok(level)
    }

    fn check_finite(&self) -> Result<(), PlanError> {
        let nonfinite = |field: String| Err(PlanError::NonFinite { field });
        let s = &self.start;
        for (name, v) in [("start.x_m", s.x_m), ("start.y_m", s.y_m), ("start.heading_rad", s.heading_rad)] {
            if !v.is_finite() {
                return nonfinite(name.into());
            }
        }
        for (i, h) in s.hitch_rad.iter().enumerate() {
            if !h.is_finite() {
                return nonfinite(format!("start.hitch_rad[{i}]"));
            }
        }
        let g = &self.goal;
        for (name, v) in [("goal.x_m", g.x_m), ("goal.y_m", g.y_m), ("goal.heading_rad", g.heading_rad)] {
            if !v.is_finite() {
                return nonfinite(name.into());
            }
        }
        for (i, poly) in self.obstacles.iter().enumerate() {
            for (j, v) in poly.vertices.iter().enumerate() {
                if !(v[0].is_finite() && v[1].is_finite()) {
                    return nonfinite(format!("obstacles[{i}].vertices[{j}]"));
                }
            }
        }
        Ok(())
    }

    fn check_ranges(&self) -> Result<(), PlanError> {
        let bad = |field: String, expected: &'static str| Err(PlanError::InvalidField { field, expected });
        let f = &self.footprints;
        for body in 0..=self.trailers {
            let fp = f.body(body);
            let name = if body == 0 {
                String::from("footprints.tractor")
            } else {
                format!("footprints.trailers[{}]", body - 1)
            };
            for (field, v) in
                [("front_m", fp.front_m), ("rear_m", fp.rear_m), ("half_width_m", fp.half_width_m)]
            {
                if !(v.is_finite() && v > -1.0 && v < 10.0) {
                    return bad(format!("{name}.{field}"), "a finite length in (-1, 10) m");
                }
            }
            if !(fp.front_m + fp.rear_m > 0.0 && fp.half_width_m > 0.0) {
                return bad(name, "a rectangle of positive length and width");
            }
        }
        let l = &self.limits;
        if !(l.max_abs_hitch_rad.is_finite() && l.max_abs_hitch_rad > 0.0 && l.max_abs_hitch_rad < 1.4) {
            return bad("limits.max_abs_hitch_rad".into(), "a value in (0, 1.4) rad");
        }
        if !(l.clearance_m.is_finite() && (0.0..=1.0).contains(&l.clearance_m)) {
            return bad("limits.clearance_m".into(), "a value in [0, 1] m");
        }
        if l.max_expansions == 0 {
            return bad("limits.max_expansions".into(), "at least 1");
        }
        let s = &self.search;
        let positive = [
            ("search.max_curvature_per_m", s.max_curvature_per_m, 100.0),
            ("search.step_length_m", s.step_length_m, 10.0),
            ("search.cell_xy_m", s.cell_xy_m, 10.0),
            ("search.cell_heading_rad", s.cell_heading_rad, 1.0),
            ("search.sample_step_m", s.sample_step_m, 1.0),
            ("search.grid_cell_m", s.grid_cell_m, 10.0),
            ("search.shot_radius_m", s.shot_radius_m, 100.0),
            ("search.heuristic_weight", s.heuristic_weight, 100.0),
        ];
        for (field, v, max) in positive {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return bad(field.into(), "a positive finite value within its range");
            }
        }
        let non_negative = [
            ("search.search_margin_m", s.search_margin_m),
            ("search.cusp_cost_m", s.cusp_cost_m),
            ("search.curvature_change_cost_m2", s.curvature_change_cost_m2),
            ("search.heading_weight_m_per_rad", s.heading_weight_m_per_rad),
            ("search.region_margin_m", s.region_margin_m),
            ("search.lateral_radius_m", s.lateral_radius_m),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && (0.0..=100.0).contains(&v)) {
                return bad(field.into(), "a finite value in [0, 100]");
            }
        }
        if !(s.reverse_factor.is_finite() && (1.0..=100.0).contains(&s.reverse_factor)) {
            return bad("search.reverse_factor".into(), "a value in [1, 100]");
        }
        if !(1..=6).contains(&s.curvature_levels) {
            return bad("search.curvature_levels".into(), "1 to 6");
        }
        if s.shot_every == 0 {
            return bad("search.shot_every".into(), "at least 1");
        }
        // Keep the search's grids to a size that fits in memory and time.
        if s.sample_step_m > s.step_length_m {
            return bad("search.sample_step_m".into(), "at most search.step_length_m");
        }
        Ok(())
    }
}

/// The first (body, obstacle) pair closer than `clearance_m`, bodies from the tractor back.
pub(crate) fn first_collision(
    state: &ChainState,
    trailers: usize,
    footprints: &ChainFootprints,
    obstacles: &[Obstacle],
    clearance_m: f64,
) -> Option<(usize, usize)> {
    for body in 0..=trailers {
        let rect = footprints.body(body).at(state.bodies[body]);
        for (k, obs) in obstacles.iter().enumerate() {
            let sep = rect_polygon_distance(&rect, &obs.vertices);
            if sep.overlap || sep.distance_m < clearance_m {
                return Some((body, k));
            }
        }
    }
    None
}

//! Hybrid A* over the last axle's state (x, y, θ_N, lattice curvature, last direction): each
//! expansion places the precomputed primitives at the node by a rigid transform and checks
//! their tabulated footprints; every few expansions near the bay an analytic shot tries to
//! reach the goal exactly.

use alloc::collections::{BTreeMap, BinaryHeap};
use alloc::vec::Vec;
use core::cmp::Ordering;

use super::chain::ChainModel;
use super::curve::Piece;
use super::error::PlanError;
use super::footprint::ChainFootprints;
use super::geometry::{Obstacle, rect_polygon_distance};
use super::heuristic::{DistanceGrid, euclid};
use super::num::{abs, floor, sin_cos, wrap};
use super::path::{Plan, PlanSegment};
use super::primitive::{Primitive, PrimitiveSet, tabulate};
use super::problem::PlanProblem;
use super::shot::connectors;

/// What the collision checks of the search need.
struct World<'a> {
    obstacles: &'a [Obstacle],
    footprints: &'a ChainFootprints,
    trailers: usize,
    /// The clearance the search keeps: the limit plus its margin \[m\].
    clearance_m: f64,
}

impl World<'_> {
    /// Whether body `body` at `pose` is clear of every obstacle in `candidates`.
    fn body_clear(&self, body: usize, pose: [f64; 3], candidates: &[usize]) -> bool {
        let rect = self.footprints.body(body).at(pose);
        let r = rect.radius_m();
        candidates.iter().all(|k| {
            let o = &self.obstacles[*k];
            let far = r + o.radius_m + self.clearance_m;
            let dx = rect.center[0] - o.center[0];
            let dy = rect.center[1] - o.center[1];
            if dx * dx + dy * dy > far * far {
                return true;
            }
            let sep = rect_polygon_distance(&rect, &o.vertices);
            !sep.overlap && sep.distance_m >= self.clearance_m
        })
    }

    /// The obstacles that may come within the clearance of a circle.
    fn near(&self, center: [f64; 2], radius_m: f64, out: &mut Vec<usize>) {
        out.clear();
        for (k, o) in self.obstacles.iter().enumerate() {
            let far = radius_m + o.radius_m + self.clearance_m;
            let dx = center[0] - o.center[0];
            let dy = center[1] - o.center[1];
            if dx * dx + dy * dy <= far * far {
                out.push(k);
            }
        }
    }

    /// Whether primitive `p` placed at `pose` keeps every footprint clear.
    fn primitive_clear(&self, p: &Primitive, pose: [f64; 3], scratch: &mut Vec<usize>) -> bool {
        let (s, c) = sin_cos(pose[2]);
        let place =
            |l: [f64; 3]| [pose[0] + c * l[0] - s * l[1], pose[1] + s * l[0] + c * l[1], pose[2] + l[2]];
        let center = place([p.sweep_center[0], p.sweep_center[1], 0.0]);
        self.near([center[0], center[1]], p.sweep_radius_m, scratch);
        if scratch.is_empty() {
            return true;
        }
        // Skip the first sample: it is the node itself, checked when it was reached.
        p.samples
            .iter()
            .skip(1)
            .all(|bodies| (0..=self.trailers).all(|b| self.body_clear(b, place(bodies[b]), scratch)))
    }

    /// Whether every sample of a world-frame tabulation is clear.
    fn samples_clear(&self, samples: &[[[f64; 3]; 4]], scratch: &mut Vec<usize>) -> bool {
        scratch.clear();
        scratch.extend(0..self.obstacles.len());
        samples.iter().all(|bodies| (0..=self.trailers).all(|b| self.body_clear(b, bodies[b], scratch)))
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    pose: [f64; 3],
    level: usize,
    /// 0 forward, 1 reverse, 2 none yet (the start).
    dir: usize,
    g: f64,
    parent: usize,
    primitive: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    node: usize,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.total_cmp(&self.f).then(other.node.cmp(&self.node))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Plans a path from the problem's start to its bay.
///
/// # Errors
/// Any [`PlanError`] of [`PlanProblem::validate`]; [`PlanError::Unreachable`] when the last
/// axle cannot reach the bay inside the planning region (seen on the obstacle grid before any
/// search) or when every reachable state was expanded; [`PlanError::SearchBudgetExhausted`]
/// after `limits.max_expansions` expansions.
pub fn plan(problem: &PlanProblem) -> Result<Plan, PlanError> {
    let v = problem.validated()?;
    let n = problem.trailers;
    let set = PrimitiveSet::build(problem, &v.chain);
    let s = &problem.search;
    let goal = [problem.goal.x_m, problem.goal.y_m, problem.goal.heading_rad];
    let start = v.start_state.bodies[n];

    // The region: start, goal and obstacles, grown by the margin and the chain's length.
    let chain_len: f64 = v.chain.lengths().iter().sum();
    let grow = s.region_margin_m + chain_len;
    let (mut lo, mut hi) =
        ([start[0].min(goal[0]), start[1].min(goal[1])], [start[0].max(goal[0]), start[1].max(goal[1])]);
    for o in &v.obstacles {
        for p in &o.vertices {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
    }
    lo = [lo[0] - grow, lo[1] - grow];
    hi = [hi[0] + grow, hi[1] + grow];
    let blocked = problem.footprints.body(n).inner_radius_m() + problem.limits.clearance_m;
    let grid = DistanceGrid::build(&v.obstacles, [goal[0], goal[1]], lo, hi, s.grid_cell_m, blocked);
    if !grid.distance([start[0], start[1]]).is_finite() {
        return Err(PlanError::Unreachable { expansions: 0 });
    }
    let world = World {
        obstacles: &v.obstacles,
        footprints: &problem.footprints,
        trailers: n,
        clearance_m: problem.limits.clearance_m + s.search_margin_m,
    };
    let heuristic = |p: [f64; 3]| {
        let d = grid.distance([p[0], p[1]]).max(lateral_distance(p, goal, s.lateral_radius_m));
        s.heuristic_weight * (d + s.heading_weight_m_per_rad * abs(wrap(p[2] - goal[2])))
    };
    let heading_cells = {
        let c = super::num::ceil(core::f64::consts::TAU / s.cell_heading_rad);
        if c.is_finite() && c >= 1.0 { (c as u64).min(100_000) } else { 1 }
    };
    let levels = (2 * s.curvature_levels + 1) as u64;
    let key = |node: &Node| -> u64 {
        let ix = floor((node.pose[0] - lo[0]) / s.cell_xy_m).max(0.0) as u64;
        let iy = floor((node.pose[1] - lo[1]) / s.cell_xy_m).max(0.0) as u64;
        let ih = (floor(wrap(node.pose[2]) / s.cell_heading_rad + heading_cells as f64 * 0.5) as u64)
            % heading_cells;
        (((ix * 100_000 + iy) * heading_cells + ih) * levels + node.level as u64) * 3 + node.dir as u64
    };

    let mut nodes = alloc::vec![Node {
        pose: start,
        level: v.start_level,
        dir: 2,
        g: 0.0,
        parent: usize::MAX,
        primitive: usize::MAX
    }];
    let mut best: BTreeMap<u64, f64> = BTreeMap::new();
    let mut closed: BTreeMap<u64, ()> = BTreeMap::new();
    let mut open = BinaryHeap::new();
    open.push(Open { f: heuristic(start), node: 0 });
    let mut scratch = Vec::new();
    let mut expansions = 0usize;
    let mut shots = 0usize;
    while let Some(Open { node: idx, .. }) = open.pop() {
        let node = nodes[idx];
        let k = key(&node);
        if closed.insert(k, ()).is_some() {
            continue;
        }
        if expansions >= problem.limits.max_expansions {
            return Err(PlanError::SearchBudgetExhausted { expansions });
        }
        expansions += 1;
        let to_goal = euclid([node.pose[0], node.pose[1]], [goal[0], goal[1]]);
        if to_goal <= s.shot_radius_m
            && (expansions.is_multiple_of(s.shot_every) || 2.0 * to_goal <= s.shot_radius_m)
        {
            shots += 1;
            if let Some(piece) =
                shoot(problem, &v.chain, &world, &node, goal, set.max_curvature_rate, &mut scratch)
            {
                let pieces = backtrack(&nodes, idx, &set, start, piece);
                return Ok(assemble(pieces, expansions, shots, v.chain));
            }
        }
        for dir in 0..2 {
            let cusp = if node.dir != 2 && node.dir != dir { s.cusp_cost_m } else { 0.0 };
            for &pid in set.from(node.level, dir) {
                let p = &set.primitives[pid];
                let (sn, cs) = sin_cos(node.pose[2]);
                let e = p.end;
                let pose = [
                    node.pose[0] + cs * e[0] - sn * e[1],
                    node.pose[1] + sn * e[0] + cs * e[1],
                    wrap(node.pose[2] + e[2]),
                ];
                if !grid.contains([pose[0], pose[1]]) {
                    continue;
                }
                let h = heuristic(pose);
                if !h.is_finite() {
                    continue;
                }
                let child = Node {
                    pose,
                    level: p.to_level,
                    dir,
                    g: node.g + p.cost_m + cusp,
                    parent: idx,
                    primitive: pid,
                };
                let ck = key(&child);
                if closed.contains_key(&ck) || best.get(&ck).is_some_and(|g| *g <= child.g) {
                    continue;
                }
                if !world.primitive_clear(p, node.pose, &mut scratch) {
                    continue;
                }
                best.insert(ck, child.g);
                nodes.push(child);
                open.push(Open { f: child.g + h, node: nodes.len() - 1 });
            }
        }
    }
    Err(PlanError::Unreachable { expansions })
}

/// The distance from `p` to `goal` along a path that can shift sideways: the Euclidean distance,
/// plus, for a state within 45° of the goal's heading, twice the travel it lacks to shift over
/// by one S-shaped move of radius `radius_m` (it must move away and come back).
fn lateral_distance(p: [f64; 3], goal: [f64; 3], radius_m: f64) -> f64 {
    let direct = euclid([p[0], p[1]], [goal[0], goal[1]]);
    if abs(wrap(goal[2] - p[2])) > core::f64::consts::FRAC_PI_4 {
        return direct;
    }
    let (sn, cs) = sin_cos(p[2]);
    let (dx, dy) = (goal[0] - p[0], goal[1] - p[1]);
    let along = abs(cs * dx + sn * dy);
    let across = abs(-sn * dx + cs * dy);
    let needed = 2.0 * super::num::sqrt(radius_m * across);
    direct + 2.0 * (needed - along).max(0.0)
}

/// Tries the analytic shot from `node`: the first connector within the hitch limits, no sharper
/// than the primitives and clear of the obstacles, as a world-frame piece.
fn shoot(
    problem: &PlanProblem,
    chain: &ChainModel,
    world: &World<'_>,
    node: &Node,
    goal: [f64; 3],
    max_curvature_rate: f64,
    scratch: &mut Vec<usize>,
) -> Option<Piece> {
    let (s, c) = sin_cos(node.pose[2]);
    let (dx, dy) = (goal[0] - node.pose[0], goal[1] - node.pose[1]);
    let target = [c * dx + s * dy, -s * dx + c * dy, wrap(goal[2] - node.pose[2])];
    if abs(target[2]) > 1.7 {
        return None;
    }
    let kappa_a = problem.level_curvature_per_m(node.level);
    let n = problem.trailers;
    // tan ψ_N = L_N·κ_N holds everywhere on the path, not only in steady state: a connector
    // whose curvature exceeds this bound anywhere breaks the last hitch's limit.
    let kappa_max = super::num::tan(problem.limits.max_abs_hitch_rad) / chain.lengths()[n - 1];
    for conn in connectors(kappa_a, target) {
        // A connector shorter than a primitive would cram its curvature change into a few
        // centimetres: feasible, but with hitch rates no tracker follows.
        if conn.length_m < problem.search.step_length_m {
            continue;
        }
        let piece = Piece::new(node.pose, conn.sign, conn.length_m, conn.kappa_a, 0.0, &conn.bumps);
        // At most twice as sharp as the sharpest primitive: the tractor's turn rate follows κ's
        // rate, and a connector may not hide a kink the lattice would never make.
        let too_sharp = (0..=32).any(|k| {
            let s = piece.length_m * k as f64 / 32.0;
            abs(piece.curvature(s)) > kappa_max || abs(piece.curvature_rate(s)) > 2.0 * max_curvature_rate
        });
        if too_sharp {
            continue;
        }
        let Some((samples, max_hitch)) = tabulate(chain, &piece, problem.search.sample_step_m) else {
            continue;
        };
        if max_hitch <= problem.limits.max_abs_hitch_rad && world.samples_clear(&samples, scratch) {
            return Some(piece);
        }
    }
    None
}

/// The pieces from the start to `last`, each primitive re-placed at the exact end of the one
/// before (the search's poses are rigid transforms of tabulated ends).
fn backtrack(nodes: &[Node], mut idx: usize, set: &PrimitiveSet, start: [f64; 3], last: Piece) -> Vec<Piece> {
    let mut chain = Vec::new();
    while idx != usize::MAX {
        let node = &nodes[idx];
        if node.primitive != usize::MAX {
            chain.push(node.primitive);
        }
        idx = node.parent;
    }
    chain.reverse();
    let mut pieces = Vec::with_capacity(chain.len() + 1);
    let mut pose = start;
    for pid in chain {
        let piece = set.primitives[pid].piece.moved_to(pose);
        pose = piece.end();
        pieces.push(piece);
    }
    pieces.push(last.moved_to(pose));
    pieces
}

/// Groups consecutive pieces of one direction into segments.
fn assemble(pieces: Vec<Piece>, expansions: usize, shots: usize, chain: ChainModel) -> Plan {
    let mut segments = Vec::new();
    let mut current: Vec<Piece> = Vec::new();
    for p in pieces {
        if current.last().is_some_and(|q| q.sign != p.sign) {
            segments.push(PlanSegment::new(core::mem::take(&mut current)));
        }
        current.push(p);
    }
    if !current.is_empty() {
        segments.push(PlanSegment::new(current));
    }
    let length_m = segments.iter().map(|s| s.length_m).sum();
    Plan { segments, expansions, shots, length_m, chain }
}

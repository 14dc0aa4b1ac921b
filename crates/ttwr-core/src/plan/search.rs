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
use super::geometry::{Obstacle, Point};
use super::heuristic::{DistanceGrid, euclid};
use super::num::{abs, floor, sin_cos, wrap};
use super::path::{Plan, PlanSegment};
use super::primitive::{PrimitiveSet, tabulate};
use super::problem::{PlanProblem, SearchSettings, Validated};
use super::shot::connectors;
use super::world::World;

/// A state the search reached: the last axle's pose, curvature level and direction, its cost
/// from the start, and the parent and primitive that reached it.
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

/// An open-set entry: the heap pops the least estimated total cost `f` first, on a tie the
/// node reached first.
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
    let (lo, hi) = planning_region(start, goal, &v.obstacles, s.region_margin_m + chain_len);
    let blocked = problem.footprints.body(n).inner_radius_m() + problem.limits.clearance_m;
    let grid = DistanceGrid::build(&v.obstacles, [goal[0], goal[1]], lo, hi, s.grid_cell_m, blocked);
    if !grid.distance([start[0], start[1]]).is_finite() {
        return Err(PlanError::Unreachable { expansions: 0 });
    }
    Search::new(problem, &v, &set, &grid, goal, lo).run()
}

/// The box around `start`, `goal` and every obstacle vertex, grown by `grow_m` on each side.
fn planning_region(start: [f64; 3], goal: [f64; 3], obstacles: &[Obstacle], grow_m: f64) -> (Point, Point) {
    let (mut lo, mut hi) =
        ([start[0].min(goal[0]), start[1].min(goal[1])], [start[0].max(goal[0]), start[1].max(goal[1])]);
    for o in obstacles {
        for p in &o.vertices {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
    }
    ([lo[0] - grow_m, lo[1] - grow_m], [hi[0] + grow_m, hi[1] + grow_m])
}

/// The closed set's cells: a node's key from its (x, y) cell counted from the region's lower
/// corner, its heading cell, its curvature level and its direction.
struct CellKey {
    lo: Point,
    cell_xy_m: f64,
    cell_heading_rad: f64,
    heading_cells: u64,
    levels: u64,
}

impl CellKey {
    /// The cells of settings `s` over the region whose lower corner is `lo`.
    fn new(lo: Point, s: &SearchSettings) -> Self {
        let heading_cells = {
            let c = super::num::ceil(core::f64::consts::TAU / s.cell_heading_rad);
            if c.is_finite() && c >= 1.0 { (c as u64).min(100_000) } else { 1 }
        };
        let levels = (2 * s.curvature_levels + 1) as u64;
        Self { lo, cell_xy_m: s.cell_xy_m, cell_heading_rad: s.cell_heading_rad, heading_cells, levels }
    }

    /// The key of `node`'s cell.
    fn of(&self, node: &Node) -> u64 {
        let ix = floor((node.pose[0] - self.lo[0]) / self.cell_xy_m).max(0.0) as u64;
        let iy = floor((node.pose[1] - self.lo[1]) / self.cell_xy_m).max(0.0) as u64;
        let ih = (floor(wrap(node.pose[2]) / self.cell_heading_rad + self.heading_cells as f64 * 0.5) as u64)
            % self.heading_cells;
        (((ix * 100_000 + iy) * self.heading_cells + ih) * self.levels + node.level as u64) * 3
            + node.dir as u64
    }
}

/// One hybrid A* search: what every expansion reads, and the nodes and sets it grows.
struct Search<'a> {
    problem: &'a PlanProblem,
    chain: &'a ChainModel,
    set: &'a PrimitiveSet,
    grid: &'a DistanceGrid,
    world: World<'a>,
    cells: CellKey,
    goal: [f64; 3],
    start: [f64; 3],
    /// Every node reached; the open set and the parents index it.
    nodes: Vec<Node>,
    /// The lowest cost reached so far in each cell.
    best: BTreeMap<u64, f64>,
    /// The cells expanded.
    closed: BTreeMap<u64, ()>,
    open: BinaryHeap<Open>,
    /// The collision checks' list of nearby obstacles, reused to spare an allocation per check.
    scratch: Vec<usize>,
    expansions: usize,
    shots: usize,
}

impl<'a> Search<'a> {
    /// The search from the start state of `v`, with the start alone in the open set.
    fn new(
        problem: &'a PlanProblem,
        v: &'a Validated,
        set: &'a PrimitiveSet,
        grid: &'a DistanceGrid,
        goal: [f64; 3],
        lo: Point,
    ) -> Self {
        let n = problem.trailers;
        let start = v.start_state.bodies[n];
        let world = World {
            obstacles: &v.obstacles,
            footprints: &problem.footprints,
            trailers: n,
            clearance_m: problem.limits.clearance_m + problem.search.search_margin_m,
        };
        let root = Node {
            pose: start,
            level: v.start_level,
            dir: 2,
            g: 0.0,
            parent: usize::MAX,
            primitive: usize::MAX,
        };
        let mut search = Self {
            problem,
            chain: &v.chain,
            set,
            grid,
            world,
            cells: CellKey::new(lo, &problem.search),
            goal,
            start,
            nodes: alloc::vec![root],
            best: BTreeMap::new(),
            closed: BTreeMap::new(),
            open: BinaryHeap::new(),
            scratch: Vec::new(),
            expansions: 0,
            shots: 0,
        };
        let f = search.heuristic(start);
        search.open.push(Open { f, node: 0 });
        search
    }

    /// The weighted cost-to-go of `p`: the larger of the grid's and the sideways-shift
    /// distance, plus the heading error.
    fn heuristic(&self, p: [f64; 3]) -> f64 {
        let s = &self.problem.search;
        let d = self.grid.distance([p[0], p[1]]).max(lateral_distance(p, self.goal, s.lateral_radius_m));
        s.heuristic_weight * (d + s.heading_weight_m_per_rad * abs(wrap(p[2] - self.goal[2])))
    }

    /// Expands the cheapest open node until a shot reaches the goal, the budget is spent or
    /// no open node is left.
    fn run(mut self) -> Result<Plan, PlanError> {
        while let Some(Open { node: idx, .. }) = self.open.pop() {
            let node = self.nodes[idx];
            // A cell is expanded once: later entries for it are stale.
            if self.closed.insert(self.cells.of(&node), ()).is_some() {
                continue;
            }
            if self.expansions >= self.problem.limits.max_expansions {
                return Err(PlanError::SearchBudgetExhausted { expansions: self.expansions });
            }
            self.expansions += 1;
            if let Some(plan) = self.try_shot(idx, &node) {
                return Ok(plan);
            }
            self.expand(idx, &node);
        }
        Err(PlanError::Unreachable { expansions: self.expansions })
    }

    /// Whether a shot is due from `node`: within the shot radius every `shot_every`
    /// expansions, and at every expansion within half of it, where shots start to land.
    fn shot_due(&self, node: &Node) -> bool {
        let s = &self.problem.search;
        let to_goal = euclid([node.pose[0], node.pose[1]], [self.goal[0], self.goal[1]]);
        to_goal <= s.shot_radius_m
            && (self.expansions.is_multiple_of(s.shot_every) || 2.0 * to_goal <= s.shot_radius_m)
    }

    /// The plan ending with a shot from `node` (index `idx`), when one is due and lands.
    fn try_shot(&mut self, idx: usize, node: &Node) -> Option<Plan> {
        if !self.shot_due(node) {
            return None;
        }
        self.shots += 1;
        let rate = self.set.max_curvature_rate;
        let piece = shoot(self.problem, self.chain, &self.world, node, self.goal, rate, &mut self.scratch)?;
        let pieces = backtrack(&self.nodes, idx, self.set, self.start, piece);
        Some(assemble(pieces, self.expansions, self.shots, *self.chain))
    }

    /// Opens the children of `node` (index `idx`) by every primitive from its level, forward
    /// then reverse.
    fn expand(&mut self, idx: usize, node: &Node) {
        let set = self.set;
        for dir in 0..2 {
            let cusp_m = if node.dir != 2 && node.dir != dir { self.problem.search.cusp_cost_m } else { 0.0 };
            for &pid in set.from(node.level, dir) {
                self.open_child(idx, node, dir, cusp_m, pid);
            }
        }
    }

    /// Opens the child of `node` (index `idx`) by primitive `pid` in direction `dir`, costing
    /// `cusp_m` more for a change of direction, unless it leaves the grid, cannot reach the
    /// bay, is no cheaper than its cell's best or collides.
    fn open_child(&mut self, idx: usize, node: &Node, dir: usize, cusp_m: f64, pid: usize) {
        let set = self.set;
        let p = &set.primitives[pid];
        let pose = place_end(node.pose, p.end);
        if !self.grid.contains([pose[0], pose[1]]) {
            return;
        }
        let h = self.heuristic(pose);
        if !h.is_finite() {
            return;
        }
        let child =
            Node { pose, level: p.to_level, dir, g: node.g + p.cost_m + cusp_m, parent: idx, primitive: pid };
        let ck = self.cells.of(&child);
        if self.closed.contains_key(&ck) || self.best.get(&ck).is_some_and(|g| *g <= child.g) {
            return;
        }
        // The collision check last, once the cheaper tests have pruned what they can.
        if !self.world.primitive_clear(p, node.pose, &mut self.scratch) {
            return;
        }
        self.best.insert(ck, child.g);
        self.nodes.push(child);
        self.open.push(Open { f: child.g + h, node: self.nodes.len() - 1 });
    }
}

/// The pose a primitive ending at `end` (in its start's frame) reaches from `pose`, the heading
/// wrapped.
fn place_end(pose: [f64; 3], end: [f64; 3]) -> [f64; 3] {
    let (sn, cs) = sin_cos(pose[2]);
    [pose[0] + cs * end[0] - sn * end[1], pose[1] + sn * end[0] + cs * end[1], wrap(pose[2] + end[2])]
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

//! The search's heuristic: the shortest 8-connected distance of the last axle P_N to the bay
//! on an obstacle grid (Dijkstra from the goal), where a cell is blocked only when no point of
//! it can hold P_N clear of an obstacle, whatever the heading. The grid also bounds the
//! planning region and proves a bay unreachable before any search: when the start's cell is
//! not connected to the goal's, no path of P_N exists inside the region.

use alloc::collections::BinaryHeap;
use alloc::vec::Vec;
use core::cmp::Ordering;

use super::geometry::{Obstacle, Point};
use super::num::{floor, sqrt};

/// The most cells per axis (50 m at 2.5 cm): a far-away obstacle makes the region large, and
/// the grid then covers only this many cells from its lower corner (states beyond are pruned).
const MAX_CELLS: usize = 2000;

/// The distance grid.
#[derive(Debug, Clone)]
pub(crate) struct DistanceGrid {
    origin: Point,
    cell_m: f64,
    nx: usize,
    ny: usize,
    dist: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    d: f64,
    idx: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // A min-heap on the distance.
        other.d.total_cmp(&self.d).then(other.idx.cmp(&self.idx))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl DistanceGrid {
    /// The grid over `[lo, hi]` with cells of `cell_m`; a cell is blocked when its centre is
    /// within `blocked_m` − half its diagonal of an obstacle.
    pub fn build(
        obstacles: &[Obstacle],
        goal: Point,
        lo: Point,
        hi: Point,
        cell_m: f64,
        blocked_m: f64,
    ) -> Self {
        let count = |a: f64, b: f64| {
            let n = super::num::ceil((b - a) / cell_m);
            if n.is_finite() && n >= 1.0 { (n as usize).min(MAX_CELLS) } else { 1 }
        };
        let (nx, ny) = (count(lo[0], hi[0]), count(lo[1], hi[1]));
        let mut grid = Self { origin: lo, cell_m, nx, ny, dist: alloc::vec![f64::INFINITY; nx * ny] };
        let threshold = blocked_m - 0.5 * core::f64::consts::SQRT_2 * cell_m;
        let mut blocked = alloc::vec![false; nx * ny];
        if threshold > 0.0 {
            for iy in 0..ny {
                for ix in 0..nx {
                    let c = grid.center(ix, iy);
                    blocked[iy * nx + ix] = obstacles.iter().any(|o| {
                        let dx = c[0] - o.center[0];
                        let dy = c[1] - o.center[1];
                        let far = o.radius_m + threshold;
                        dx * dx + dy * dy < far * far && o.point_distance(c) < threshold
                    });
                }
            }
        }
        let Some(g) = grid.index(goal) else { return grid };
        let mut heap = BinaryHeap::new();
        grid.dist[g] = 0.0;
        heap.push(Entry { d: 0.0, idx: g });
        let diag = core::f64::consts::SQRT_2 * cell_m;
        while let Some(Entry { d, idx }) = heap.pop() {
            if d > grid.dist[idx] {
                continue;
            }
            let (ix, iy) = ((idx % nx) as isize, (idx / nx) as isize);
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (jx, jy) = (ix + dx, iy + dy);
                if jx < 0 || jy < 0 || jx >= nx as isize || jy >= ny as isize {
                    continue;
                }
                let j = jy as usize * nx + jx as usize;
                if blocked[j] {
                    continue;
                }
                let nd = d + if dx != 0 && dy != 0 { diag } else { cell_m };
                if nd < grid.dist[j] {
                    grid.dist[j] = nd;
                    heap.push(Entry { d: nd, idx: j });
                }
            }
        }
        grid
    }

    fn center(&self, ix: usize, iy: usize) -> Point {
        [self.origin[0] + (ix as f64 + 0.5) * self.cell_m, self.origin[1] + (iy as f64 + 0.5) * self.cell_m]
    }

    fn index(&self, p: Point) -> Option<usize> {
        let fx = floor((p[0] - self.origin[0]) / self.cell_m);
        let fy = floor((p[1] - self.origin[1]) / self.cell_m);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64) {
            return None;
        }
        Some(fy as usize * self.nx + fx as usize)
    }

    /// The grid distance from `p` to the goal (∞ outside the region or where the goal cannot
    /// be reached); within a cell the distance from the cell's centre, less half its diagonal
    /// so that it stays below the Euclidean distance's reach.
    pub fn distance(&self, p: Point) -> f64 {
        match self.index(p) {
            Some(i) => (self.dist[i] - 0.5 * core::f64::consts::SQRT_2 * self.cell_m).max(0.0),
            None => f64::INFINITY,
        }
    }

    /// Whether `p` lies inside the region.
    pub fn contains(&self, p: Point) -> bool {
        self.index(p).is_some()
    }
}

/// The Euclidean distance between two points.
pub(crate) fn euclid(a: Point, b: Point) -> f64 {
    sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]))
}

//! The search's collision checks: a primitive's tabulated footprints placed at a node, or a
//! world-frame tabulation, against the obstacles at the search's clearance. Each obstacle's
//! bounding circle culls it first, so the exact rectangle–polygon distance runs only for the
//! obstacles near enough to matter.

use alloc::vec::Vec;

use super::footprint::ChainFootprints;
use super::geometry::{Obstacle, rect_polygon_distance};
use super::num::sin_cos;
use super::primitive::Primitive;

/// What the collision checks of the search need.
pub(crate) struct World<'a> {
    /// The obstacles, each with its bounding circle.
    pub obstacles: &'a [Obstacle],
    /// The bodies' footprints.
    pub footprints: &'a ChainFootprints,
    /// N: bodies 0 to N are checked.
    pub trailers: usize,
    /// The clearance the search keeps: the limit plus its margin \[m\].
    pub clearance_m: f64,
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
    pub fn primitive_clear(&self, p: &Primitive, pose: [f64; 3], scratch: &mut Vec<usize>) -> bool {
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
    pub fn samples_clear(&self, samples: &[[[f64; 3]; 4]], scratch: &mut Vec<usize>) -> bool {
        scratch.clear();
        scratch.extend(0..self.obstacles.len());
        samples.iter().all(|bodies| (0..=self.trailers).all(|b| self.body_clear(b, bodies[b], scratch)))
    }
}

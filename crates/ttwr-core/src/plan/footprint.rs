//! The bodies' footprints: a rectangle per body given relative to its axle midpoint.

use super::geometry::OrientedRect;
use super::num::sin_cos;

/// A body's footprint: the rectangle from `rear_m` behind to `front_m` ahead of the axle
/// midpoint along the heading, `half_width_m` to each side \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFootprint {
    /// How far the body reaches ahead of its axle midpoint \[m\].
    pub front_m: f64,
    /// How far it reaches behind its axle midpoint \[m\].
    pub rear_m: f64,
    /// Half its width (wheels included) \[m\].
    pub half_width_m: f64,
}

impl BodyFootprint {
    /// The tractor of the 3D scene: x ∈ \[−0.02, 0.08\] m, |y| ≤ 0.0655 m (wheels included).
    pub const TRACTOR: Self = Self { front_m: 0.08, rear_m: 0.02, half_width_m: 0.0655 };
    /// A trailer of the 3D scene: x ∈ \[−0.01, 0.09\] m, |y| ≤ 0.05 m.
    pub const TRAILER: Self = Self { front_m: 0.09, rear_m: 0.01, half_width_m: 0.05 };

    /// The rectangle of this body at pose (x, y, θ) of its axle midpoint.
    pub fn at(&self, pose: [f64; 3]) -> OrientedRect {
        let (s, c) = sin_cos(pose[2]);
        let offset = 0.5 * (self.front_m - self.rear_m);
        OrientedRect {
            center: [pose[0] + offset * c, pose[1] + offset * s],
            axis: [c, s],
            half_length_m: 0.5 * (self.front_m + self.rear_m),
            half_width_m: self.half_width_m,
        }
    }

    /// The radius of the largest disc about the axle midpoint inside the footprint (0 when the
    /// midpoint is outside it): what the obstacle grid of the heuristic may inflate by.
    pub fn inner_radius_m(&self) -> f64 {
        self.front_m.min(self.rear_m).min(self.half_width_m).max(0.0)
    }
}

/// The footprints of the tractor and of each trailer (only the first N trailers are used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainFootprints {
    /// The tractor's.
    pub tractor: BodyFootprint,
    /// The trailers', front to back.
    pub trailers: [BodyFootprint; 3],
}

impl Default for ChainFootprints {
    fn default() -> Self {
        Self { tractor: BodyFootprint::TRACTOR, trailers: [BodyFootprint::TRAILER; 3] }
    }
}

impl ChainFootprints {
    /// Body `body`'s footprint (0 the tractor, i ≥ 1 trailer i).
    pub fn body(&self, body: usize) -> &BodyFootprint {
        match body {
            0 => &self.tractor,
            i => &self.trailers[(i - 1).min(2)],
        }
    }
}

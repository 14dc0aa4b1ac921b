//! A plan: segments of one direction each, joined at cusps; each segment's path of the last
//! axle P_N as a flat output in arc length s (a [`FlatJet`]), and the dense samples of the
//! whole chain along it.

use alloc::vec::Vec;

use super::chain::{ChainModel, ChainState};
use super::curve::{Piece, arc_jet};
use crate::ntrailer::flat::FlatJet;
use crate::ntrailer::jet::Jet;
use crate::reference::Direction;

/// A pose in the plane: a point and a heading (x, y, θ) \[m, m, rad\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x \[m\].
    pub x_m: f64,
    /// y \[m\].
    pub y_m: f64,
    /// Heading \[rad\], in (−π, π].
    pub heading_rad: f64,
}

impl Pose {
    fn from_array(p: [f64; 3]) -> Self {
        Self { x_m: p[0], y_m: p[1], heading_rad: p[2] }
    }
}

/// The path of the last axle P_N along one segment as a flat output whose "time" is the arc
/// length s \[m\] (speed 1): x(s), y(s) with their derivatives of every order for s in
/// \[0, length\] (C⁶ at the junctions of primitives inside, analytic within each). Beyond the
/// ends it continues along the end's circle of constant curvature (the chain's steady state
/// there), so a time law that overshoots a little stays smooth. In reverse the axle moves
/// along increasing s against its heading: track it with `Direction::Reverse`.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentPath {
    pieces: Vec<Piece>,
    /// Arc length at the start of each piece \[m\].
    offsets: Vec<f64>,
    length_m: f64,
    sign: f64,
}

impl SegmentPath {
    pub(crate) fn new(pieces: Vec<Piece>) -> Self {
        let mut offsets = Vec::with_capacity(pieces.len());
        let mut s = 0.0;
        for p in &pieces {
            offsets.push(s);
            s += p.length_m;
        }
        let sign = pieces.first().map_or(1.0, |p| p.sign);
        Self { pieces, offsets, length_m: s, sign }
    }

    /// The segment's length \[m\].
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The piece holding s and s relative to its start.
    fn locate(&self, s_m: f64) -> Option<(&Piece, f64)> {
        let i = self.offsets.partition_point(|o| *o <= s_m).saturating_sub(1);
        let piece = self.pieces.get(i)?;
        Some((piece, s_m - self.offsets[i]))
    }

    /// The pose (x, y, θ_N) of the last axle at s, clamped to \[0, length\].
    pub fn pose(&self, s_m: f64) -> Pose {
        let s = s_m.clamp(0.0, self.length_m);
        match self.locate(s) {
            Some((p, local)) => Pose::from_array(p.pose(local)),
            None => Pose { x_m: 0.0, y_m: 0.0, heading_rad: 0.0 },
        }
    }

    /// The curvature of the last axle's path dθ_N/dσ (σ the distance along the heading) at s,
    /// clamped to \[0, length\] \[1/m\].
    pub fn curvature_per_m(&self, s_m: f64) -> f64 {
        let s = s_m.clamp(0.0, self.length_m);
        self.locate(s).map_or(0.0, |(p, local)| p.curvature(local))
    }
}

impl FlatJet<f64> for SegmentPath {
    fn jet(&self, t_s: f64, len: usize) -> (Jet<f64>, Jet<f64>) {
        let (first, last) = match (self.pieces.first(), self.pieces.last()) {
            (Some(f), Some(l)) => (f, l),
            _ => return arc_jet([0.0; 3], 1.0, 0.0, 0.0, len),
        };
        if !t_s.is_finite() {
            let nan = Jet { coef: [f64::NAN; crate::ntrailer::jet::JET_LEN], len: len.min(9) };
            return (nan, nan);
        }
        if t_s < 0.0 {
            return arc_jet(first.start, self.sign, first.kappa_start, t_s, len);
        }
        if t_s > self.length_m {
            return arc_jet(last.end(), self.sign, last.kappa_end, t_s - self.length_m, len);
        }
        match self.locate(t_s) {
            Some((p, local)) => p.jet(local, len),
            None => arc_jet(first.start, self.sign, first.kappa_start, 0.0, len),
        }
    }
}

/// One segment of a plan: the chain moves in one direction from a steady state to a steady
/// state (a cusp, the start or the goal at its ends).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSegment {
    /// Forward or reverse.
    pub direction: Direction,
    /// Its length along the last axle's path \[m\].
    pub length_m: f64,
    /// How many primitives (and shots) it is made of.
    pub pieces: usize,
    path: SegmentPath,
}

impl PlanSegment {
    pub(crate) fn new(pieces: Vec<Piece>) -> Self {
        let direction = if pieces.first().is_some_and(|p| p.sign < 0.0) {
            Direction::Reverse
        } else {
            Direction::Forward
        };
        let n = pieces.len();
        let path = SegmentPath::new(pieces);
        Self { direction, length_m: path.length_m(), pieces: n, path }
    }

    /// The last axle's path in arc length: a [`FlatJet`] for s in \[0, `length_m`\].
    pub fn path(&self) -> &SegmentPath {
        &self.path
    }

    /// The last axle's pose at the segment's start.
    pub fn start_pose(&self) -> Pose {
        self.path.pose(0.0)
    }

    /// The last axle's pose at the segment's end.
    pub fn end_pose(&self) -> Pose {
        self.path.pose(self.length_m)
    }
}

/// One dense sample of a plan: the whole chain at arc length `s_m` of segment `segment`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseSample {
    /// The segment's index.
    pub segment: usize,
    /// Arc length along the segment \[m\].
    pub s_m: f64,
    /// The segment's direction.
    pub direction: Direction,
    /// q = (x, y, θ_N, …, θ_0), the first N + 3 entries used.
    pub q: [f64; 6],
    /// Each body's axle midpoint and heading, body 0 the tractor (first N + 1 used).
    pub bodies: [[f64; 3]; 4],
    /// ψ_1 … ψ_N \[rad\].
    pub hitch_rad: [f64; 3],
}

/// A plan from the start to the bay.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The segments in order; consecutive ones meet at a cusp.
    pub segments: Vec<PlanSegment>,
    /// States the search expanded.
    pub expansions: usize,
    /// Analytic shots tried.
    pub shots: usize,
    /// The total length of the last axle's path \[m\].
    pub length_m: f64,
    pub(crate) chain: ChainModel,
}

impl Plan {
    /// Samples every segment from s = 0 every `step_m` and at its end, with the chain from the
    /// flatness map of the segment's path (a step below 1 mm is taken as 1 mm).
    pub fn dense(&self, step_m: f64) -> Vec<DenseSample> {
        let step = if step_m.is_finite() { step_m.max(1e-3) } else { 1e-3 };
        let mut out = Vec::new();
        for (k, seg) in self.segments.iter().enumerate() {
            for s in sample_points(seg.length_m, step) {
                if let Some(st) = self.chain.state(seg.path(), s, seg.direction) {
                    out.push(dense_sample(k, s, seg.direction, &st));
                }
            }
        }
        out
    }

    /// The number of direction changes.
    pub fn cusps(&self) -> usize {
        self.segments.len().saturating_sub(1)
    }

    /// N.
    pub fn trailers(&self) -> usize {
        self.chain.trailers()
    }
}

fn dense_sample(segment: usize, s_m: f64, direction: Direction, st: &ChainState) -> DenseSample {
    DenseSample { segment, s_m, direction, q: st.q, bodies: st.bodies, hitch_rad: st.hitch_rad }
}

/// s = 0, step, 2·step, … below `length_m`, then `length_m`.
pub(crate) fn sample_points(length_m: f64, step_m: f64) -> impl Iterator<Item = f64> {
    let n = super::num::ceil(length_m / step_m);
    let n = if n.is_finite() && n >= 1.0 { (n as usize).min(10_000_000) } else { 1 };
    (0..=n).map(move |k| if k == n { length_m } else { k as f64 * step_m })
}

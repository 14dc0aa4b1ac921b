//! The primitive family, computed once per problem: from every lattice curvature κ_a, in
//! either direction, to κ_a and its neighbours κ_b, in one and two base lengths. At both ends
//! of a primitive the curvature's derivatives to order 4 vanish, so the chain is in the steady
//! state of κ_a at the start and of κ_b at the end, and its motion along the primitive, in the
//! primitive's start frame, depends on the primitive only: the dense body poses, the largest
//! hitch angle and the end pose are tabulated here, and an expansion of the search is a rigid
//! transform of them.

use alloc::vec::Vec;

use super::chain::ChainModel;
use super::curve::Piece;
use super::geometry::Point;
use super::num::{abs, sqrt};
use super::path::sample_points;
use super::problem::PlanProblem;
use crate::reference::Direction;

/// One primitive in its start frame (P_N at the origin, θ_N = 0).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Primitive {
    pub piece: Piece,
    pub from_level: usize,
    pub to_level: usize,
    /// 0 forward, 1 reverse.
    pub dir: usize,
    pub end: [f64; 3],
    /// Every body's pose at each sample, body 0 the tractor.
    pub samples: Vec<[[f64; 3]; 4]>,
    pub max_abs_hitch_rad: f64,
    /// A circle holding every footprint along the primitive (centre in the start frame).
    pub sweep_center: Point,
    pub sweep_radius_m: f64,
    pub cost_m: f64,
}

/// The primitives, indexed by (from level, direction).
#[derive(Debug, Clone)]
pub(crate) struct PrimitiveSet {
    pub primitives: Vec<Primitive>,
    by_start: Vec<Vec<usize>>,
    /// The largest |dκ/ds| of any primitive kept \[1/m²\]: the analytic shot may not be sharper.
    pub max_curvature_rate: f64,
}

/// The tabulated chain along `piece` (start frame), with its largest |ψ|; `None` where the
/// flatness map refuses a sample.
pub(crate) fn tabulate(chain: &ChainModel, piece: &Piece, step_m: f64) -> Option<(Vec<[[f64; 3]; 4]>, f64)> {
    let dir = if piece.sign < 0.0 { Direction::Reverse } else { Direction::Forward };
    let n = chain.trailers();
    let mut samples = Vec::new();
    let mut max_hitch: f64 = 0.0;
    for s in sample_points(piece.length_m, step_m) {
        let st = chain.state(piece, s, dir)?;
        for h in st.hitch_rad.iter().take(n) {
            max_hitch = max_hitch.max(abs(*h));
        }
        samples.push(st.bodies);
    }
    Some((samples, max_hitch))
}

impl PrimitiveSet {
    /// Every feasible primitive of `problem`'s lattice (a primitive whose hitch angles leave
    /// the limit anywhere is dropped).
    pub fn build(problem: &PlanProblem, chain: &ChainModel) -> Self {
        let s = &problem.search;
        let levels = 2 * s.curvature_levels + 1;
        let n = chain.trailers();
        let reach = (0..=n)
            .map(|b| {
                let f = problem.footprints.body(b);
                let l = f.front_m.max(f.rear_m);
                sqrt(l * l + f.half_width_m * f.half_width_m)
            })
            .fold(0.0, f64::max);
        let mut primitives = Vec::new();
        let mut by_start = alloc::vec![Vec::new(); levels * 2];
        for from in 0..levels {
            for dir in 0..2 {
                for to in from.saturating_sub(1)..(from + 2).min(levels) {
                    // Arcs in one and two base lengths; transitions in the two shortest of
                    // 1, 2, 3, 4, 6 base lengths that keep the hitch limit (a longer chain needs a
                    // gentler change of curvature: its leading hitch sees κ's derivatives).
                    let mults: &[f64] = if from == to { &[1.0, 2.0] } else { &[1.0, 2.0, 3.0, 4.0, 6.0] };
                    let mut kept = 0;
                    for &mult in mults {
                        if kept == 2 {
                            break;
                        }
                        let length = s.step_length_m * mult;
                        let sign = if dir == 0 { 1.0 } else { -1.0 };
                        let (ka, kb) =
                            (problem.level_curvature_per_m(from), problem.level_curvature_per_m(to));
                        let piece = Piece::new([0.0; 3], sign, length, ka, kb, &[0.0; 3]);
                        let Some((samples, max_hitch)) = tabulate(chain, &piece, s.sample_step_m) else {
                            continue;
                        };
                        if max_hitch > problem.limits.max_abs_hitch_rad {
                            continue;
                        }
                        let end = piece.end();
                        let (sweep_center, sweep_radius_m) = sweep_circle(&samples, n, reach);
                        let factor = if dir == 1 { s.reverse_factor } else { 1.0 };
                        let cost_m = length * factor + s.curvature_change_cost_m2 * abs(kb - ka);
                        kept += 1;
                        by_start[from * 2 + dir].push(primitives.len());
                        primitives.push(Primitive {
                            piece,
                            from_level: from,
                            to_level: to,
                            dir,
                            end,
                            samples,
                            max_abs_hitch_rad: max_hitch,
                            sweep_center,
                            sweep_radius_m,
                            cost_m,
                        });
                    }
                }
            }
        }
        let max_curvature_rate = primitives
            .iter()
            .flat_map(|p| {
                (0..=32).map(move |k| abs(p.piece.curvature_rate(p.piece.length_m * k as f64 / 32.0)))
            })
            .fold(0.0, f64::max);
        Self { primitives, by_start, max_curvature_rate }
    }

    /// The primitives leaving lattice level `level` in direction `dir`.
    pub fn from(&self, level: usize, dir: usize) -> &[usize] {
        self.by_start.get(level * 2 + dir).map_or(&[], |v| v.as_slice())
    }
}

/// A circle around every body sample, each body counted with the radius `reach` of the
/// largest footprint about its axle midpoint.
fn sweep_circle(samples: &[[[f64; 3]; 4]], n: usize, reach: f64) -> (Point, f64) {
    let (mut x0, mut y0, mut x1, mut y1) =
        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for s in samples {
        for b in s.iter().take(n + 1) {
            x0 = x0.min(b[0]);
            y0 = y0.min(b[1]);
            x1 = x1.max(b[0]);
            y1 = y1.max(b[1]);
        }
    }
    let c = [0.5 * (x0 + x1), 0.5 * (y0 + y1)];
    let r = sqrt((x1 - x0) * (x1 - x0) + (y1 - y0) * (y1 - y0)) * 0.5 + reach;
    (c, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ntrailer::Chain2;
    use crate::ntrailer::flat::{ChainReference, ChainReferenceConfig};
    use crate::plan::problem::{BayPose, ChainPose, PlanProblem};

    /// The tabulated body poses of every primitive, moved to an arbitrary pose by the rigid
    /// transform the search uses, equal the flatness map ([`ChainReference::at`] and
    /// `body_pose`) evaluated on the primitive placed at that pose: the chain's motion along a
    /// primitive depends on the primitive only.
    #[test]
    fn tabulated_poses_match_the_flatness_map_after_a_rigid_transform() {
        let problem = PlanProblem::new(
            2,
            ChainPose::straight(0.0, 0.0, 0.0),
            BayPose { x_m: 1.0, y_m: 0.0, heading_rad: 0.0 },
            alloc::vec![],
        );
        let chain = ChainModel::new(&problem.chain, 2).unwrap();
        let model = Chain2::<f64>::paper_chain();
        let set = PrimitiveSet::build(&problem, &chain);
        assert!(set.primitives.len() >= 30, "{} primitives", set.primitives.len());
        let at = [0.4, -0.3, 2.1];
        let (s, c) = crate::plan::num::sin_cos(at[2]);
        for p in &set.primitives {
            let placed = p.piece.moved_to(at);
            let cfg = ChainReferenceConfig {
                min_speed_mps: 1e-6,
                direction: if p.dir == 0 { Direction::Forward } else { Direction::Reverse },
            };
            for (k, sample_s) in sample_points(p.piece.length_m, problem.search.sample_step_m).enumerate() {
                let r = ChainReference::<f64, 5>::at(&model, &placed, sample_s, &cfg).unwrap();
                for body in 0..=2 {
                    let want = model.body_pose(&r.q, body).unwrap();
                    let l = p.samples[k][body];
                    let got = [at[0] + c * l[0] - s * l[1], at[1] + s * l[0] + c * l[1], at[2] + l[2]];
                    assert!(
                        (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
                        "position of body {body}"
                    );
                    assert!(crate::math::wrap_angle(got[2] - want[2]).abs() < 1e-9, "heading of body {body}");
                }
            }
            assert!(p.max_abs_hitch_rad <= problem.limits.max_abs_hitch_rad);
        }
    }
}

#[cfg(test)]
mod family {
    use super::*;
    use crate::plan::problem::{BayPose, ChainPose, PlanProblem};

    /// The default family's size per N (docs/planner.md quotes it): every level has its arcs
    /// both ways in both lengths (20), and transitions where the hitch limit allows them.
    #[test]
    fn family_sizes() {
        let mut sizes = [0; 3];
        for n in 1..=3 {
            let problem = PlanProblem::new(
                n,
                ChainPose::straight(0.0, 0.0, 0.0),
                BayPose { x_m: 1.0, y_m: 0.0, heading_rad: 0.0 },
                alloc::vec![],
            );
            let chain = ChainModel::new(&problem.chain, n).unwrap();
            let set = PrimitiveSet::build(&problem, &chain);
            sizes[n - 1] = set.primitives.len();
            assert_eq!(set.primitives.iter().filter(|p| p.from_level == p.to_level).count(), 20);
            assert!(set.max_curvature_rate > 0.0);
            std::println!(
                "N = {n}: {} primitives, max |dκ/ds| {:.1} 1/m²",
                set.primitives.len(),
                set.max_curvature_rate
            );
        }
        assert_eq!(sizes, [52, 52, 52]);
    }
}

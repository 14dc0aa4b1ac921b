//! The primitive family of the planner: the chain's hitch angles at a primitive's junctions are
//! the steady-circle values, tan ψ_N = L_N·κ_N holds all along, the path's jets match finite
//! differences, its curvature is the designed smoothstep, and its position is the accurate
//! integral of its heading.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::needless_range_loop, missing_docs)]

use ttwr_core::ntrailer::flat::FlatJet;
use ttwr_core::plan::{BayPose, ChainPose, PlanProblem, chain_state, primitive_path};
use ttwr_core::reference::Direction;
use ttwr_core::s_curve::smoothstep9;

const L: f64 = 0.17;

fn problem(n: usize) -> PlanProblem {
    PlanProblem::new(
        n,
        ChainPose::straight(0.0, 0.0, 0.0),
        BayPose { x_m: 1.0, y_m: 0.0, heading_rad: 0.0 },
        vec![],
    )
}

/// The steady hitch angles by geometry: the axles on concentric circles, each hitch bar a
/// tangent of the circle of the axle behind it.
fn steady_by_geometry(n: usize, kappa: f64) -> Vec<f64> {
    let mut out = vec![0.0; n];
    if kappa == 0.0 {
        return out;
    }
    let mut radius = 1.0 / kappa;
    for i in (1..=n).rev() {
        out[i - 1] = (L / radius).atan();
        radius = radius.signum() * (radius * radius + L * L).sqrt();
    }
    out
}

const CASES: [(f64, f64); 6] = [(0.0, 2.0), (2.0, 4.0), (4.0, 2.0), (-2.0, 0.0), (0.0, -2.0), (-4.0, -4.0)];

#[test]
fn hitch_angles_at_junctions_are_the_steady_circle_values() {
    for n in 1..=3 {
        let p = problem(n);
        for (ka, kb) in CASES {
            for (sign, dir) in [(1.0, Direction::Forward), (-1.0, Direction::Reverse)] {
                let path = primitive_path(sign, 0.2, ka, kb);
                for (s, kappa) in [(0.0, ka), (0.2, kb)] {
                    let (st, _) = chain_state(&p, &path, s, dir).unwrap();
                    let want = steady_by_geometry(n, kappa);
                    for i in 0..n {
                        assert!(
                            (st.hitch_rad[i] - want[i]).abs() < 1e-9,
                            "N={n} {ka}->{kb} {dir:?} s={s}: psi_{} = {} vs {}",
                            i + 1,
                            st.hitch_rad[i],
                            want[i]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn last_hitch_follows_the_curvature_everywhere() {
    for n in 1..=3 {
        let p = problem(n);
        for (ka, kb) in CASES {
            for (sign, dir) in [(1.0, Direction::Forward), (-1.0, Direction::Reverse)] {
                let path = primitive_path(sign, 0.2, ka, kb);
                for k in 0..=40 {
                    let s = 0.2 * k as f64 / 40.0;
                    let (st, _) = chain_state(&p, &path, s, dir).unwrap();
                    let kappa = path.curvature_per_m(s);
                    assert!((st.hitch_rad[n - 1].tan() - L * kappa).abs() < 1e-9, "N={n} s={s}");
                }
            }
        }
    }
}

#[test]
fn curvature_is_the_designed_smoothstep_and_the_jets_agree() {
    for (ka, kb) in CASES {
        for sign in [1.0, -1.0] {
            let len = 0.2;
            let path = primitive_path(sign, len, ka, kb);
            for k in 0..=20 {
                let s = len * k as f64 / 20.0;
                let want = ka + (kb - ka) * smoothstep9(s / len)[0];
                assert!((path.curvature_per_m(s) - want).abs() < 1e-9, "kappa at {s}");
                // The path's own curvature from its jets: x'y'' − y'x'' = sign·κ (the tangent is
                // sign·e(θ_N)), with |P'| = 1 (arc length).
                let (x, y) = path.jet(s, 8);
                let speed = (x.derivative(1).powi(2) + y.derivative(1).powi(2)).sqrt();
                assert!((speed - 1.0).abs() < 1e-12);
                let curv = x.derivative(1) * y.derivative(2) - y.derivative(1) * x.derivative(2);
                assert!((curv - sign * want).abs() < 1e-9, "jet curvature at {s}");
            }
        }
    }
}

#[test]
fn jets_match_finite_differences() {
    let path = primitive_path(-1.0, 0.25, 2.0, -4.0);
    let h = 1e-4;
    for s in [0.03, 0.1, 0.17, 0.22] {
        let (x, y) = path.jet(s, 8);
        let (xp, yp) = path.jet(s + h, 8);
        let (xm, ym) = path.jet(s - h, 8);
        for k in 0..7 {
            let dx = (xp.derivative(k) - xm.derivative(k)) / (2.0 * h);
            let dy = (yp.derivative(k) - ym.derivative(k)) / (2.0 * h);
            let scale = 1.0 + x.derivative(k + 1).abs() + y.derivative(k + 1).abs();
            assert!((dx - x.derivative(k + 1)).abs() < 1e-5 * scale, "x order {} at {s}", k + 1);
            assert!((dy - y.derivative(k + 1)).abs() < 1e-5 * scale, "y order {} at {s}", k + 1);
        }
    }
    // Beyond the ends the path continues on the end circle, matching value and slope.
    let len = 0.25;
    let (x_in, y_in) = path.jet(len, 8);
    let (x_out, y_out) = path.jet(len + 1e-9, 8);
    assert!((x_in.value() - x_out.value()).abs() < 1e-8 && (y_in.value() - y_out.value()).abs() < 1e-8);
    assert!((x_in.derivative(2) - x_out.derivative(2)).abs() < 1e-6);
}

#[test]
fn position_is_the_accurate_integral_of_the_heading() {
    let len = 0.3;
    for (ka, kb) in CASES {
        let path = primitive_path(1.0, len, ka, kb);
        // Composite Simpson on 20,000 intervals of the heading, independent of the planner's
        // Gauss–Legendre rule.
        let m = 20_000;
        let h = len / m as f64;
        let (mut sx, mut sy) = (0.0, 0.0);
        for i in 0..=m {
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let th = path.pose(i as f64 * h).heading_rad;
            sx += w * th.cos();
            sy += w * th.sin();
        }
        let end = path.pose(len);
        assert!((end.x_m - sx * h / 3.0).abs() < 1e-9 && (end.y_m - sy * h / 3.0).abs() < 1e-9, "{ka}->{kb}");
    }
}

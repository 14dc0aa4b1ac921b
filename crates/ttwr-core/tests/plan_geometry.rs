//! The rectangle–convex polygon distance against brute force: random rectangles and random
//! convex polygons (hulls of random points), the exact distance against the minimum over dense
//! boundary samples, overlap against point-in-polygon tests on dense interior samples.

#![allow(clippy::unwrap_used, missing_docs)]

use proptest::prelude::*;
use ttwr_core::plan::{OrientedRect, Point, rect_polygon_distance};

/// The convex hull (counter-clockwise, Andrew's monotone chain).
fn hull(mut pts: Vec<Point>) -> Vec<Point> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: Point, a: Point, b: Point| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut lower: Vec<Point> = Vec::new();
    for p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], *p) <= 1e-12 {
            lower.pop();
        }
        lower.push(*p);
    }
    let mut upper: Vec<Point> = Vec::new();
    for p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], *p) <= 1e-12 {
            upper.pop();
        }
        upper.push(*p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

fn boundary(poly: &[Point], per_edge: usize) -> Vec<Point> {
    let n = poly.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        for k in 0..per_edge {
            let t = k as f64 / per_edge as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

fn inside(poly: &[Point], p: Point) -> bool {
    let n = poly.len();
    (0..n).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-12
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn distance_matches_brute_force(
        cx in -0.5f64..0.5, cy in -0.5f64..0.5, heading in -3.2f64..3.2,
        hl in 0.02f64..0.2, hw in 0.02f64..0.2,
        raw in proptest::collection::vec((-0.6f64..0.6, -0.6f64..0.6), 3..9),
        shift in (-0.4f64..0.4, -0.4f64..0.4),
    ) {
        let pts: Vec<Point> = raw.iter().map(|(x, y)| [x * 0.5 + shift.0, y * 0.5 + shift.1]).collect();
        let poly = hull(pts);
        prop_assume!(poly.len() >= 3);
        let rect = OrientedRect { center: [cx, cy], axis: [heading.cos(), heading.sin()], half_length_m: hl, half_width_m: hw };
        let corners = rect.corners().to_vec();
        let sep = rect_polygon_distance(&rect, &poly);
        // Brute force: dense boundary samples of both (the distance of disjoint sets is reached
        // on their boundaries); overlap when a boundary sample of one lies inside the other or
        // the boundaries come within the sampling's resolution.
        let per_edge = 400;
        let a = boundary(&corners, per_edge);
        let b = boundary(&poly, per_edge);
        let mut brute = f64::INFINITY;
        for p in &a {
            for q in &b {
                brute = brute.min(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
            }
        }
        let overlap = a.iter().any(|p| inside(&poly, *p)) || b.iter().any(|q| inside(&corners, *q));
        // The longest edge over the samples bounds the brute force's error.
        let resolution = 1.3 / per_edge as f64;
        if sep.overlap {
            prop_assert!(overlap || brute < resolution, "overlap claimed, brute distance {}", brute);
            prop_assert_eq!(sep.distance_m, 0.0);
        } else {
            prop_assert!(!overlap || brute < resolution, "no overlap claimed but a sample lies inside");
            prop_assert!(sep.distance_m <= brute + 1e-12, "exact {} above brute {}", sep.distance_m, brute);
            prop_assert!(sep.distance_m >= brute - resolution, "exact {} far below brute {}", sep.distance_m, brute);
        }
    }
}

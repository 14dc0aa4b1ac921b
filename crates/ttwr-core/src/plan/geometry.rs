//! Plane geometry of the checks: convex obstacles, oriented rectangles (the bodies'
//! footprints), their exact distance with the separating-axis test for overlap.

use alloc::vec::Vec;

use super::num::{abs, sqrt};

/// A point or vector in the plane (x, y) \[m\].
pub type Point = [f64; 2];

#[inline]
fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline]
fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline]
fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The distance from `p` to the segment \[a, b\].
pub fn point_segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = sub(b, a);
    let ap = sub(p, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 { (dot(ap, ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    sqrt(dot(d, d))
}

/// A convex polygon: an obstacle. Build it with [`ConvexPolygon::new`]; the planner validates
/// it (finite, ≥ 3 distinct vertices, strictly convex turns, one loop) before using it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    /// The vertices in order (either orientation) \[m\].
    pub vertices: Vec<Point>,
}

impl ConvexPolygon {
    /// The polygon through `vertices` in order.
    pub fn new(vertices: Vec<Point>) -> Self {
        Self { vertices }
    }

    /// The axis-aligned rectangle \[x0, x1\] × \[y0, y1\] (a parked box, a wall).
    pub fn rectangle(x0_m: f64, y0_m: f64, x1_m: f64, y1_m: f64) -> Self {
        Self { vertices: alloc::vec![[x0_m, y0_m], [x1_m, y0_m], [x1_m, y1_m], [x0_m, y1_m]] }
    }

    /// `None` when the polygon is a simple convex one, else why not (the vertices are assumed
    /// finite: the problem's validation checks that first).
    pub fn convexity_defect(&self) -> Option<&'static str> {
        let v = &self.vertices;
        let n = v.len();
        if n < 3 {
            return Some("fewer than 3 vertices");
        }
        let mut sign = 0.0;
        let mut turning = 0.0;
        for i in 0..n {
            let a = v[i];
            let b = v[(i + 1) % n];
            let c = v[(i + 2) % n];
            let e1 = sub(b, a);
            let e2 = sub(c, b);
            if dot(e1, e1) <= 1e-18 {
                return Some("two consecutive vertices coincide");
            }
            let z = cross(e1, e2);
            if abs(z) <= 1e-15 * (dot(e1, e1) + dot(e2, e2)) {
                return Some("three consecutive vertices are collinear");
            }
            let turn = if z > 0.0 { 1.0 } else { -1.0 };
            if sign == 0.0 {
                sign = turn;
            } else if turn != sign {
                return Some("not convex (its turns change direction)");
            }
            turning += super::num::atan2(z, dot(e1, e2));
        }
        // A star polygon turns the same way at every vertex but winds twice or more.
        if abs(abs(turning) - core::f64::consts::TAU) > 1e-6 {
            return Some("not simple (its boundary winds more than once)");
        }
        None
    }

    /// The vertices counter-clockwise (a valid polygon given either way).
    pub(crate) fn counter_clockwise(&self) -> Vec<Point> {
        let v = &self.vertices;
        let n = v.len();
        let area2: f64 = (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum();
        let mut out = v.clone();
        if area2 < 0.0 {
            out.reverse();
        }
        out
    }
}

/// A prepared obstacle: counter-clockwise vertices, outward edge normals and a bounding circle
/// for the quick rejections of the search.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Obstacle {
    pub vertices: Vec<Point>,
    pub normals: Vec<Point>,
    pub center: Point,
    pub radius_m: f64,
}

impl Obstacle {
    pub fn new(poly: &ConvexPolygon) -> Self {
        let vertices = poly.counter_clockwise();
        let n = vertices.len();
        let normals = (0..n)
            .map(|i| {
                let e = sub(vertices[(i + 1) % n], vertices[i]);
                let len = sqrt(dot(e, e));
                [e[1] / len, -e[0] / len]
            })
            .collect();
        let inv = 1.0 / n as f64;
        let center = vertices.iter().fold([0.0, 0.0], |acc, p| [acc[0] + p[0] * inv, acc[1] + p[1] * inv]);
        let radius_m =
            vertices.iter().map(|p| sqrt(dot(sub(*p, center), sub(*p, center)))).fold(0.0, f64::max);
        Self { vertices, normals, center, radius_m }
    }

    /// The distance from `p` to the polygon (0 inside).
    pub fn point_distance(&self, p: Point) -> f64 {
        let n = self.vertices.len();
        let inside = (0..n).all(|i| dot(sub(p, self.vertices[i]), self.normals[i]) <= 0.0);
        if inside {
            return 0.0;
        }
        (0..n)
            .map(|i| point_segment_distance(p, self.vertices[i], self.vertices[(i + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }
}

/// An oriented rectangle: a body's footprint placed in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedRect {
    /// Its centre \[m\].
    pub center: Point,
    /// The unit vector of its long axis (the body's heading).
    pub axis: Point,
    /// Half its length along `axis` \[m\].
    pub half_length_m: f64,
    /// Half its width \[m\].
    pub half_width_m: f64,
}

impl OrientedRect {
    /// Its corners, counter-clockwise.
    pub fn corners(&self) -> [Point; 4] {
        let [c, a] = [self.center, self.axis];
        let n = [-a[1], a[0]];
        let (l, w) = (self.half_length_m, self.half_width_m);
        let at =
            |sl: f64, sw: f64| [c[0] + sl * l * a[0] + sw * w * n[0], c[1] + sl * l * a[1] + sw * w * n[1]];
        [at(1.0, -1.0), at(1.0, 1.0), at(-1.0, 1.0), at(-1.0, -1.0)]
    }

    /// The radius of its circumscribed circle \[m\].
    pub fn radius_m(&self) -> f64 {
        sqrt(self.half_length_m * self.half_length_m + self.half_width_m * self.half_width_m)
    }
}

/// The distance between a rectangle and a convex polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// The minimum distance between the two sets \[m\]; 0 when they overlap.
    pub distance_m: f64,
    /// Whether they overlap (share interior or boundary points).
    pub overlap: bool,
}

/// The exact minimum distance between `rect` and the convex polygon `polygon` (vertices in
/// either orientation, at least 3): the separating-axis test on the rectangle's two axes and
/// the polygon's edge normals decides overlap; for disjoint convex sets the minimum is reached
/// at a vertex of one and an edge of the other, so the vertex–edge distances give it.
pub fn rect_polygon_distance(rect: &OrientedRect, polygon: &[Point]) -> Separation {
    let corners = rect.corners();
    let n = polygon.len();
    let separated_on = |axis: Point| -> bool {
        let (mut a0, mut a1) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &corners {
            let p = dot(*c, axis);
            a0 = a0.min(p);
            a1 = a1.max(p);
        }
        let (mut b0, mut b1) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in polygon {
            let p = dot(*v, axis);
            b0 = b0.min(p);
            b1 = b1.max(p);
        }
        a1 < b0 || b1 < a0
    };
    let mut separated = separated_on(rect.axis) || separated_on([-rect.axis[1], rect.axis[0]]);
    if !separated {
        for i in 0..n {
            let e = sub(polygon[(i + 1) % n], polygon[i]);
            if separated_on([-e[1], e[0]]) {
                separated = true;
                break;
            }
        }
    }
    if !separated {
        return Separation { distance_m: 0.0, overlap: true };
    }
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        for c in &corners {
            best = best.min(point_segment_distance(*c, a, b));
        }
    }
    for j in 0..4 {
        let (a, b) = (corners[j], corners[(j + 1) % 4]);
        for v in polygon {
            best = best.min(point_segment_distance(*v, a, b));
        }
    }
    Separation { distance_m: best, overlap: false }
}

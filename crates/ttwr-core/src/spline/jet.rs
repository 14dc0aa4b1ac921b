//! The derivatives a knot carries, estimated from its neighbours: the (confluent) Hermite
//! interpolating polynomial through up to seven consecutive knots, expanded as a Taylor series
//! at the knot. Local, so one far waypoint does not disturb the rest, and exact for polynomials
//! of the interpolant's degree (2m − 1 through m knots' positions and velocities).

use crate::math::Real;

/// Taylor coefficients at `at` (value, 1st, …, 5th divided by k!) of the Newton-form polynomial
/// with nodes `z[..n]` and coefficients `c[..n]`.
fn newton_to_taylor<T: Real>(
    z: &[T; 2 * HERMITE_WINDOW],
    c: &[T; 2 * HERMITE_WINDOW],
    n: usize,
    at: T,
) -> [T; 5] {
    // Only the first five Taylor coefficients are kept: higher ones never feed lower ones.
    let mut q = [T::zero(); 5];
    q[0] = c[n - 1];
    // q ← q·(u + (at − z_k)) + c_k, with u = t − at.
    for k in (0..n - 1).rev() {
        let shift = at - z[k];
        for j in (1..5).rev() {
            q[j] = q[j - 1] + q[j] * shift;
        }
        q[0] = q[0] * shift + c[k];
    }
    q
}

/// Taylor coefficients to k! scaling: derivatives 0..=4.
fn derivatives<T: Real>(q: &[T; 5]) -> [T; 5] {
    let mut d = [T::zero(); 5];
    let mut factorial = T::one();
    for k in 0..5 {
        d[k] = q[k] * factorial;
        factorial *= crate::math::lit::<T>((k + 1) as f64);
    }
    d
}

/// Derivatives 0..=4 at `at` of the polynomial of degree 2m − 1 with values `p[i]` and first
/// derivatives `v[i]` at the m ≤ 7 distinct times `t[i]`.
pub(crate) fn hermite_derivatives<T: Real>(t: &[T], p: &[T], v: &[T], at: T) -> [T; 5] {
    let m = t.len().min(HERMITE_WINDOW);
    let n = 2 * m;
    let mut z = [T::zero(); 2 * HERMITE_WINDOW];
    let mut d = [T::zero(); 2 * HERMITE_WINDOW];
    for i in 0..m {
        z[2 * i] = t[i];
        z[2 * i + 1] = t[i];
        d[2 * i] = p[i];
        d[2 * i + 1] = p[i];
    }
    for level in 1..n {
        for i in (level..n).rev() {
            d[i] =
                if level == 1 && i % 2 == 1 { v[i / 2] } else { (d[i] - d[i - 1]) / (z[i] - z[i - level]) };
        }
    }
    derivatives(&newton_to_taylor(&z, &d, n, at))
}

/// First derivative at `at` of the polynomial through the values `p[i]` at the m ≤ 3 distinct
/// times `t[i]` (a line or a parabola).
pub(crate) fn lagrange_velocity<T: Real>(t: &[T], p: &[T], at: T) -> T {
    let m = t.len().min(LAGRANGE_WINDOW);
    let mut z = [T::zero(); 2 * HERMITE_WINDOW];
    let mut d = [T::zero(); 2 * HERMITE_WINDOW];
    z[..m].copy_from_slice(&t[..m]);
    d[..m].copy_from_slice(&p[..m]);
    for level in 1..m {
        for i in (level..m).rev() {
            d[i] = (d[i] - d[i - 1]) / (z[i] - z[i - level]);
        }
    }
    newton_to_taylor(&z, &d, m, at)[1]
}

/// Knots in the window of the higher derivatives' fit of timed waypoints (positions, velocities
/// and times are data, so a high degree adds accuracy: degree 13).
pub(crate) const HERMITE_WINDOW: usize = 7;
/// Knots in the window of a velocity's fit from positions only (a parabola), and of the higher
/// derivatives' fit of untimed waypoints (their velocities are estimates: degree 5).
pub(crate) const LAGRANGE_WINDOW: usize = 3;

/// The window of up to `size` (odd) consecutive knots centred on knot `i` of `n`, shifted inwards
/// at the ends.
pub(crate) fn window(i: usize, n: usize, size: usize) -> core::ops::Range<usize> {
    if n <= size {
        return 0..n;
    }
    let start = i.saturating_sub(size / 2).min(n - size);
    start..start + size
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    #[test]
    fn a_quintic_is_recovered_exactly() {
        let poly = |t: f64| 1.0 - 2.0 * t + 0.5 * t.powi(3) - 0.1 * t.powi(5);
        let dpoly = |t: f64| -2.0 + 1.5 * t * t - 0.5 * t.powi(4);
        let ts = [0.0, 0.7, 1.9];
        let ps = ts.map(poly);
        let vs = ts.map(dpoly);
        let at = 0.7;
        let d = hermite_derivatives(&ts, &ps, &vs, at);
        let exact = [poly(at), dpoly(at), 3.0 * at - 2.0 * at.powi(3), 3.0 - 6.0 * at * at, -12.0 * at];
        for k in 0..5 {
            assert!((d[k] - exact[k]).abs() < 1e-10, "k={k}: {} vs {}", d[k], exact[k]);
        }
        let par = |t: f64| 0.3 - t + 2.0 * t * t;
        let v = lagrange_velocity(&ts, &ts.map(par), 1.9);
        assert!((v - (-1.0 + 4.0 * 1.9)).abs() < 1e-12);
        assert_eq!(window(0, 5, 3), 0..3);
        assert_eq!(window(4, 5, 3), 2..5);
        assert_eq!(window(2, 5, 3), 1..4);
        assert_eq!(window(1, 9, 5), 0..5);
        assert_eq!(window(4, 9, 5), 2..7);
        assert_eq!(window(8, 9, 5), 4..9);
        // Degree 9 through five knots reproduces a degree-9 polynomial's derivatives.
        let p9 = |t: f64| (0..10).map(|j| (j as f64 - 4.5) * 0.1 * t.powi(j)).sum::<f64>();
        let d9 = |t: f64, k: u32| {
            (k as i32..10)
                .map(|j| {
                    let f: f64 = (0..k as i32).map(|i| (j - i) as f64).product();
                    (j as f64 - 4.5) * 0.1 * f * t.powi(j - k as i32)
                })
                .sum::<f64>()
        };
        let ts = [-0.9, -0.4, 0.1, 0.5, 1.2];
        let at = 0.1;
        let d = hermite_derivatives(&ts, &ts.map(p9), &ts.map(|t| d9(t, 1)), at);
        for k in 0..5 {
            assert!((d[k] - d9(at, k as u32)).abs() < 1e-9, "degree 9, k={k}");
        }
    }
}

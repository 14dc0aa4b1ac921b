//! The analytic shot: from a junction state (steady in κ_a) straight to the bay, by one
//! connector piece whose curvature is κ(u) = κ_a·(1 − S9(u)) + u⁵(1 − u)⁵·(c0 + c1·u + c2·u²),
//! u = s/ℓ. Its curvature derivatives to order 4 vanish at both ends, so it meets the node's
//! steady state and ends with the chain straight at the goal; the three c_j are found by Newton
//! on the end pose (x, y, θ) for a few lengths ℓ, with the exact Jacobian by quadrature.

use super::curve::{THETA_COEFS, curvature_poly, horner, integrate_poly, parts_for};
use super::num::{GAUSS_8, abs, sin_cos, sqrt, wrap};

/// The connector's shape: direction sign, length and bump coefficients, in the node's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Connector {
    pub sign: f64,
    pub length_m: f64,
    pub kappa_a: f64,
    pub bumps: [f64; 3],
}

/// Initial connector lengths as multiples of the chord, tried in turn.
const LENGTH_GUESSES: [f64; 3] = [1.05, 1.3, 1.7];

/// The end pose (x, y, θ) of the connector of length ℓ with θ(u) = `theta` (already scaled by
/// sign·ℓ) and its Jacobian in (c0, c1, ℓ), in the node's frame. θ(u) is linear in ℓ at fixed
/// κ(u), so ∂θ(u)/∂ℓ = θ(u)/ℓ.
fn end_and_jacobian(
    theta: &[f64; THETA_COEFS],
    dtheta: &[[f64; THETA_COEFS]; 2],
    sign: f64,
    length_m: f64,
    coarse: bool,
) -> ([f64; 3], [[f64; 3]; 3]) {
    // The coarse rule (sub-intervals up to 20 cm) while Newton is far from converged; the fine
    // one (5 cm, the pieces' own) for the last iterations, so the connector's end is exact.
    let parts = if coarse { parts_for(0.25 * length_m) } else { parts_for(length_m) };
    let h = 1.0 / parts as f64;
    let mut pos = [0.0; 2];
    let mut jac = [[0.0; 3]; 3];
    for p in 0..parts {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in GAUSS_8 {
            let u = mid + 0.5 * h * x;
            let th = horner(theta, u);
            let (s, c) = sin_cos(th);
            let wu = w * 0.5 * h * sign;
            pos[0] += wu * length_m * c;
            pos[1] += wu * length_m * s;
            for j in 0..2 {
                let d = horner(&dtheta[j], u);
                jac[0][j] -= wu * length_m * s * d;
                jac[1][j] += wu * length_m * c * d;
            }
            jac[0][2] += wu * (c - s * th);
            jac[1][2] += wu * (s + c * th);
        }
    }
    for j in 0..2 {
        jac[2][j] = horner(&dtheta[j], 1.0);
    }
    let th_end = horner(theta, 1.0);
    jac[2][2] = th_end / length_m;
    ([pos[0], pos[1], th_end], jac)
}

/// Solves the 3×3 system a·x = b by Cramer's rule; `None` when it is (nearly) singular.
fn solve3(a: &[[f64; 3]; 3], b: &[f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if !d.is_finite() || abs(d) <= 1e-300 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut m = *a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *o = det(&m) / d;
    }
    Some(out)
}

/// The connectors from a node in steady state κ_a to a goal at `target` = (x, y, θ) in the
/// node's frame: Newton on (c0, c1, ℓ) (c2 = 0) from a few initial lengths, each converged
/// solution once, in the order found.
pub(crate) fn connectors(kappa_a: f64, target: [f64; 3]) -> impl Iterator<Item = Connector> {
    let chord = sqrt(target[0] * target[0] + target[1] * target[1]);
    let sign = if target[0] >= 0.0 { 1.0 } else { -1.0 };
    let theta_target = wrap(target[2]);
    let mut found: [f64; 3] = [f64::NAN; 3];
    let mut count = 0;
    let kappa = curvature_poly(kappa_a, 0.0, &[0.0; 3]);
    let unit_kappa = [curvature_poly(0.0, 0.0, &[1.0, 0.0, 0.0]), curvature_poly(0.0, 0.0, &[0.0, 1.0, 0.0])];
    LENGTH_GUESSES.iter().filter_map(move |ratio| {
        let mut length_m = chord * ratio;
        if length_m.is_nan() || length_m <= 1e-3 {
            return None;
        }
        let mut c = [0.0; 2];
        let mut coarse = true;
        let mut last_norm = f64::INFINITY;
        for iteration in 0..16 {
            let scale = sign * length_m;
            let mut k = kappa;
            for (j, u) in unit_kappa.iter().enumerate() {
                for (kk, uu) in k.iter_mut().zip(u) {
                    *kk += c[j] * uu;
                }
            }
            let theta = integrate_poly(&k, scale);
            let dtheta = [integrate_poly(&unit_kappa[0], scale), integrate_poly(&unit_kappa[1], scale)];
            let (end, jac) = end_and_jacobian(&theta, &dtheta, sign, length_m, coarse);
            let r = [end[0] - target[0], end[1] - target[1], end[2] - theta_target];
            let norm = abs(r[0]) + abs(r[1]) + abs(r[2]);
            // Newton converges quadratically or not at all from these starts: a residual that
            // is still large after a few steps, or grows, is given up early (most shots fail).
            if (iteration >= 4 && norm > 1e-2) || (iteration >= 2 && norm > 4.0 * last_norm) {
                return None;
            }
            last_norm = norm;
            if coarse && norm < 1e-8 {
                coarse = false;
                continue;
            }
            if !coarse && norm < 3e-11 {
                // The same solution from another start is not worth a second feasibility check.
                if found[..count].iter().any(|l| abs(l - length_m) < 1e-6) {
                    return None;
                }
                found[count] = length_m;
                count += 1;
                return Some(Connector { sign, length_m, kappa_a, bumps: [c[0], c[1], 0.0] });
            }
            let step = solve3(&jac, &r)?;
            // Damped in the length: it must stay above the chord's fraction and change by at
            // most 30 % per step.
            let dl = (-step[2]).clamp(-0.3 * length_m, 0.3 * length_m);
            c[0] -= step[0];
            c[1] -= step[1];
            length_m = (length_m + dl).max(0.5 * chord);
            if !(c.iter().all(|v| v.is_finite() && abs(*v) < 1e5)
                && length_m.is_finite()
                && length_m < 10.0 * chord + 1.0)
            {
                return None;
            }
        }
        None
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::curve::Piece;

    /// Every connector found ends at its target (1e-9 m, 1e-9 rad) with κ = 0 there and κ_a at
    /// its start: straight runs, S-shaped lateral moves, turns, from curved states, both ways.
    #[test]
    fn connectors_reach_their_targets() {
        let mut solved = 0;
        for kappa_a in [0.0, 2.0, -4.0] {
            for target in
                [[-0.8, -0.36, 0.0], [0.6, 0.2, 0.3], [-0.5, 0.4, -1.2], [1.0, 0.0, 0.0], [-0.7, 0.1, 0.5]]
            {
                for c in connectors(kappa_a, target) {
                    let p = Piece::new([0.0; 3], c.sign, c.length_m, c.kappa_a, 0.0, &c.bumps);
                    let e = p.end();
                    assert!(
                        (e[0] - target[0]).abs() < 1e-9 && (e[1] - target[1]).abs() < 1e-9,
                        "{e:?} vs {target:?}"
                    );
                    assert!((e[2] - target[2]).abs() < 1e-9);
                    assert!(
                        (p.curvature(0.0) - kappa_a).abs() < 1e-9 && p.curvature(p.length_m).abs() < 1e-9
                    );
                    solved += 1;
                }
            }
        }
        assert!(solved >= 8, "only {solved} connectors converged");
    }
}

//! One piece of the last axle's path: the heading θ(s) a polynomial in s whose curvature goes
//! from κ_a to κ_b by a degree-9 smoothstep (plus, for the analytic shot, three bump terms
//! u⁵(1 − u)⁵·uʲ), so every derivative of κ up to order 4 vanishes at both ends; the position is
//! the integral of the heading, by 8-point Gauss–Legendre on knots every ≤ 5 cm.

use alloc::vec::Vec;

use super::num::{GAUSS_8, ceil, sin_cos, wrap};
use crate::ntrailer::flat::FlatJet;
use crate::ntrailer::jet::{JET_LEN, Jet};

/// Degree of the heading polynomial in u = s/ℓ, plus one (κ has degree ≤ 12).
pub(crate) const THETA_COEFS: usize = 14;
/// The longest sub-interval of the quadrature \[m\].
const KNOT_STEP_M: f64 = 0.05;

/// The degree-9 smoothstep 126u⁵ − 420u⁶ + 540u⁷ − 315u⁸ + 70u⁹ (as in `s_curve`).
const SMOOTHSTEP9: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];
/// Binomial coefficients C(5, m) with alternating signs: (1 − u)⁵ = Σ BUMP[m]·uᵐ.
const ONE_MINUS_U5: [f64; 6] = [1.0, -5.0, 10.0, -10.0, 5.0, -1.0];

/// The curvature polynomial κ(u) = κ_a + (κ_b − κ_a)·S9(u) + Σ_j c_j·u^(5+j)·(1 − u)⁵.
pub(crate) fn curvature_poly(kappa_a: f64, kappa_b: f64, bumps: &[f64; 3]) -> [f64; THETA_COEFS - 1] {
    let mut k = [0.0; THETA_COEFS - 1];
    k[0] = kappa_a;
    for (i, c) in SMOOTHSTEP9.iter().enumerate() {
        k[i] += (kappa_b - kappa_a) * c;
    }
    for (j, c) in bumps.iter().enumerate() {
        for (m, b) in ONE_MINUS_U5.iter().enumerate() {
            k[5 + j + m] += c * b;
        }
    }
    k
}

/// ∫₀ᵘ of a polynomial in u, scaled by `scale`.
pub(crate) fn integrate_poly(p: &[f64; THETA_COEFS - 1], scale: f64) -> [f64; THETA_COEFS] {
    let mut out = [0.0; THETA_COEFS];
    for (k, c) in p.iter().enumerate() {
        out[k + 1] = scale * c / (k + 1) as f64;
    }
    out
}

/// The polynomial's value at u (Horner).
#[inline]
pub(crate) fn horner(p: &[f64], u: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, c| acc * u + c)
}

/// A piece of path: start pose of the last axle (x, y, θ_N), direction sign (+1 forward, −1
/// reverse: the axle then moves against its heading), length, and θ(u) − θ0 in u = s/ℓ.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Piece {
    pub start: [f64; 3],
    pub sign: f64,
    pub length_m: f64,
    pub theta: [f64; THETA_COEFS],
    pub kappa_start: f64,
    pub kappa_end: f64,
    /// Positions at s = k·h, h = ℓ / (knots − 1).
    knots: Vec<[f64; 2]>,
}

/// ∫ sign·(cos θ, sin θ) ds over [a, b] of a heading θ(s), composite 8-point Gauss–Legendre with
/// `parts` sub-intervals.
pub(crate) fn integrate_heading(
    theta: &impl Fn(f64) -> f64,
    sign: f64,
    a: f64,
    b: f64,
    parts: usize,
) -> [f64; 2] {
    let parts = parts.max(1);
    let h = (b - a) / parts as f64;
    let mut out = [0.0, 0.0];
    for p in 0..parts {
        let mid = a + (p as f64 + 0.5) * h;
        for (x, w) in GAUSS_8 {
            let (s, c) = sin_cos(theta(mid + 0.5 * h * x));
            out[0] += w * c;
            out[1] += w * s;
        }
    }
    [sign * 0.5 * h * out[0], sign * 0.5 * h * out[1]]
}

/// The sub-intervals for a stretch of `length_m`.
pub(crate) fn parts_for(length_m: f64) -> usize {
    let p = ceil(length_m.abs() / KNOT_STEP_M);
    if p.is_finite() && p >= 1.0 { (p as usize).min(100_000) } else { 1 }
}

impl Piece {
    /// The piece from `start` of length `length_m` with κ from `kappa_a` to `kappa_b` and the
    /// shot's bump coefficients `bumps` (zeros for a primitive).
    pub fn new(
        start: [f64; 3],
        sign: f64,
        length_m: f64,
        kappa_a: f64,
        kappa_b: f64,
        bumps: &[f64; 3],
    ) -> Self {
        let kappa = curvature_poly(kappa_a, kappa_b, bumps);
        // dθ/ds = sign·κ, so θ(u) − θ0 = sign·ℓ·∫₀ᵘ κ.
        let theta = integrate_poly(&kappa, sign * length_m);
        Self { start, sign, length_m, theta, kappa_start: kappa_a, kappa_end: kappa_b, knots: Vec::new() }
            .with_knots()
    }

    /// The same piece started at another pose.
    pub fn moved_to(&self, start: [f64; 3]) -> Self {
        Self {
            start,
            sign: self.sign,
            length_m: self.length_m,
            theta: self.theta,
            kappa_start: self.kappa_start,
            kappa_end: self.kappa_end,
            knots: Vec::new(),
        }
        .with_knots()
    }

    fn with_knots(mut self) -> Self {
        let parts = parts_for(self.length_m);
        let h = self.length_m / parts as f64;
        let mut p = [self.start[0], self.start[1]];
        self.knots.clear();
        self.knots.push(p);
        for k in 0..parts {
            let d = self.integrate(k as f64 * h, (k + 1) as f64 * h, 1);
            p = [p[0] + d[0], p[1] + d[1]];
            self.knots.push(p);
        }
        self
    }

    /// θ_N at s (the body's heading, not the path tangent).
    #[inline]
    pub fn heading(&self, s_m: f64) -> f64 {
        self.start[2] + horner(&self.theta, s_m / self.length_m)
    }

    /// The body curvature dθ_N/dσ at s, σ the distance along the heading (sign·s).
    pub fn curvature(&self, s_m: f64) -> f64 {
        let u = s_m / self.length_m;
        let d: f64 = (1..THETA_COEFS).rev().fold(0.0, |acc, k| acc * u + k as f64 * self.theta[k]);
        self.sign * d / self.length_m
    }

    /// dκ/dσ at s, the rate of the body curvature along the heading \[1/m²\] (sign-free: the
    /// magnitude is what the connector's acceptance needs).
    pub fn curvature_rate(&self, s_m: f64) -> f64 {
        let u = s_m / self.length_m;
        let d: f64 =
            (2..THETA_COEFS).rev().fold(0.0, |acc, k| acc * u + (k * (k - 1)) as f64 * self.theta[k]);
        d / (self.length_m * self.length_m)
    }

    fn integrate(&self, a: f64, b: f64, parts: usize) -> [f64; 2] {
        integrate_heading(&|s| self.heading(s), self.sign, a, b, parts)
    }

    /// The pose (x, y, θ_N) at s, θ wrapped to (−π, π].
    pub fn pose(&self, s_m: f64) -> [f64; 3] {
        let p = self.position(s_m);
        [p[0], p[1], wrap(self.heading(s_m))]
    }

    /// P_N at s (within \[0, ℓ\]; beyond, the polynomial is extrapolated).
    pub fn position(&self, s_m: f64) -> [f64; 2] {
        let parts = self.knots.len().saturating_sub(1).max(1);
        let h = self.length_m / parts as f64;
        let k = if s_m <= 0.0 { 0 } else { ((s_m / h) as usize).min(parts - 1) };
        let base = self.knots.get(k).copied().unwrap_or([self.start[0], self.start[1]]);
        let a = k as f64 * h;
        let d = self.integrate(a, s_m, 1);
        [base[0] + d[0], base[1] + d[1]]
    }

    /// The end pose.
    pub fn end(&self) -> [f64; 3] {
        let p = self.knots.last().copied().unwrap_or([self.start[0], self.start[1]]);
        [p[0], p[1], wrap(self.heading(self.length_m))]
    }

    /// The jets of x(s), y(s) with `len` coefficients: θ's Taylor coefficients at s by the
    /// shifted polynomial, x' = sign·cos θ, y' = sign·sin θ through [`Jet::sin_cos`].
    pub fn jet(&self, s_m: f64, len: usize) -> (Jet<f64>, Jet<f64>) {
        let len = len.clamp(1, JET_LEN);
        let u = s_m / self.length_m;
        let mut theta = Jet { coef: [0.0; JET_LEN], len: len - 1 };
        let mut scale = 1.0;
        for k in 0..len.saturating_sub(1) {
            // Coefficient k of θ(u + h/ℓ): Σ_j C(j, k)·p_j·u^(j−k), times ℓ^−k.
            let mut acc = 0.0;
            let mut binom = 1.0;
            for j in k..THETA_COEFS {
                acc += binom * self.theta[j] * pow(u, j - k);
                binom = binom * (j + 1) as f64 / (j + 1 - k) as f64;
            }
            theta.coef[k] = acc * scale;
            scale /= self.length_m;
        }
        theta.coef[0] += self.start[2];
        let (sin, cos) = theta.sin_cos();
        let p = self.position(s_m);
        let mut x = Jet { coef: [0.0; JET_LEN], len };
        let mut y = Jet { coef: [0.0; JET_LEN], len };
        x.coef[0] = p[0];
        y.coef[0] = p[1];
        for k in 1..len {
            x.coef[k] = self.sign * cos.coef[k - 1] / k as f64;
            y.coef[k] = self.sign * sin.coef[k - 1] / k as f64;
        }
        (x, y)
    }
}

fn pow(u: f64, e: usize) -> f64 {
    (0..e).fold(1.0, |acc, _| acc * u)
}

impl FlatJet<f64> for Piece {
    fn jet(&self, t_s: f64, len: usize) -> (Jet<f64>, Jet<f64>) {
        Piece::jet(self, t_s, len)
    }
}

/// A circular arc (or line) continuing a path beyond its ends: θ = θ_e + sign·κ·σ.
pub(crate) fn arc_jet(
    pose: [f64; 3],
    sign: f64,
    kappa: f64,
    sigma_m: f64,
    len: usize,
) -> (Jet<f64>, Jet<f64>) {
    let len = len.clamp(1, JET_LEN);
    let rate = sign * kappa;
    let theta = |s: f64| pose[2] + rate * s;
    let d = integrate_heading(&theta, sign, 0.0, sigma_m, parts_for(sigma_m));
    let mut th = Jet { coef: [0.0; JET_LEN], len: len - 1 };
    th.coef[0] = theta(sigma_m);
    if len > 2 {
        th.coef[1] = rate;
    }
    let (sin, cos) = th.sin_cos();
    let mut x = Jet { coef: [0.0; JET_LEN], len };
    let mut y = Jet { coef: [0.0; JET_LEN], len };
    x.coef[0] = pose[0] + d[0];
    y.coef[0] = pose[1] + d[1];
    for k in 1..len {
        x.coef[k] = sign * cos.coef[k - 1] / k as f64;
        y.coef[k] = sign * sin.coef[k - 1] / k as f64;
    }
    (x, y)
}

//! The S-shaped lane change ([`SCurve`]) as a flat output with jets, for the chain's flatness map.
//!
//! The S is a degree-9 polynomial in time between its ends, so its jets there are exact to any
//! order; at its two ends the derivatives from the fifth on jump (the shape is C⁴). For N = 2
//! trailers the map needs the fifth derivative only in ω̇0r, which then steps (a finite torque
//! step); for N ≥ 3 ω0r itself would step, so the S is for one or two trailers.

use super::flat::FlatJet;
use super::jet::{JET_LEN, Jet};
use crate::math::{Real, lit};
use crate::s_curve::{SCurve, SMOOTHSTEP9};

/// S⁽ᵏ⁾(p) for k < `len` (0 before p = 0, S = 1 and its derivatives 0 after p = 1).
fn smoothstep9_derivatives<T: Real>(p: T, len: usize) -> [T; JET_LEN] {
    let mut out = [T::zero(); JET_LEN];
    if p <= T::zero() {
        return out;
    }
    if p >= T::one() {
        out[0] = T::one();
        return out;
    }
    let mut coef = SMOOTHSTEP9;
    for slot in out.iter_mut().take(len.min(JET_LEN)) {
        *slot = coef.iter().rev().fold(T::zero(), |v, c| v * p + lit::<T>(*c));
        // Differentiate in place: c_i ← (i + 1)·c_{i+1}.
        for i in 0..coef.len() {
            coef[i] = if i + 1 < coef.len() { (i + 1) as f64 * coef[i + 1] } else { 0.0 };
        }
    }
    out
}

impl<T: Real> FlatJet<T> for SCurve<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        let len = len.min(JET_LEN);
        let v = self.speed_mps;
        let rate = v / self.length_m;
        let s = smoothstep9_derivatives((t_s - self.lead_in_s) * rate, len);
        let (sh, ch) = self.heading_rad.sin_cos_fast();
        let mut x = [T::zero(); JET_LEN];
        let mut y = [T::zero(); JET_LEN];
        let mut rate_k = T::one();
        for k in 0..len {
            // Longitudinal a(t) = v·t, lateral b(t) = h·S(p(t)) with p linear in t.
            let along = match k {
                0 => v * t_s,
                1 => v,
                _ => T::zero(),
            };
            let across = self.offset_m * s[k] * rate_k;
            rate_k *= rate;
            x[k] = along * ch - across * sh;
            y[k] = along * sh + across * ch;
        }
        x[0] += self.x0_m;
        y[0] += self.y0_m;
        (Jet::from_derivatives(&x[..len]), Jet::from_derivatives(&y[..len]))
    }
}

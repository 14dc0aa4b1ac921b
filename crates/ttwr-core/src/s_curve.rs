//! An S-shaped lane change as a flat output: a straight lead-in, a lateral offset over a length
//! following a degree-9 smoothstep (C⁴, so the flatness map's fourth derivative is continuous at
//! both ends), then a straight lead-out. The backing manoeuvre of `reverse-park` tracks it with
//! `direction = "reverse"` (docs/reverse.md, §4).

use crate::flat::output::{FlatOutput, FlatSample};
use crate::math::{Real, lit};

/// Coefficients of the degree-9 smoothstep S(p) = 126p⁵ − 420p⁶ + 540p⁷ − 315p⁸ + 70p⁹: S(0) = 0,
/// S(1) = 1, derivatives 1..=4 zero at both ends.
pub(crate) const SMOOTHSTEP9: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];

/// S(p) and its derivatives 0..=4 in p, with S = 0 before p = 0 and S = 1 after p = 1.
pub fn smoothstep9<T: Real>(p: T) -> [T; 5] {
    let z = T::zero();
    if p <= z {
        return [z; 5];
    }
    if p >= T::one() {
        return [T::one(), z, z, z, z];
    }
    let mut out = [z; 5];
    let mut coef = SMOOTHSTEP9;
    for slot in &mut out {
        let mut v = z;
        for c in coef.iter().rev() {
            v = v * p + lit::<T>(*c);
        }
        *slot = v;
        // Differentiate in place: c_i ← (i + 1)·c_{i+1}.
        for i in 0..coef.len() {
            coef[i] = if i + 1 < coef.len() { (i + 1) as f64 * coef[i + 1] } else { 0.0 };
        }
    }
    out
}

/// The S-curve: P1 starts at (`x0_m`, `y0_m`) and moves along `heading_rad` at the constant
/// longitudinal speed `speed_mps`; after `lead_in_s` it shifts `offset_m` to the left of the
/// heading (negative: right) over the longitudinal length `length_m`, then runs straight on.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct SCurve<T> {
    /// Start x \[m\].
    pub x0_m: T,
    /// Start y \[m\].
    pub y0_m: T,
    /// Direction of travel of P1 along the path \[rad\] (a reversing vehicle faces heading + π).
    pub heading_rad: T,
    /// Longitudinal speed along the heading [m/s], positive.
    pub speed_mps: T,
    /// Straight run before the S \[s\].
    pub lead_in_s: T,
    /// Longitudinal length of the S \[m\], positive.
    pub length_m: T,
    /// Lateral offset of the S \[m\], to the left of the heading.
    pub offset_m: T,
}

impl<T: Real> SCurve<T> {
    /// The time at which the S ends and the straight lead-out begins \[s\].
    pub fn s_end_s(&self) -> T {
        self.lead_in_s + self.length_m / self.speed_mps
    }
}

impl<T: Real> FlatOutput<T> for SCurve<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let z = T::zero();
        let v = self.speed_mps;
        let rate = v / self.length_m;
        let s = smoothstep9((t_s - self.lead_in_s) * rate);
        // Longitudinal a(t) = v·t, lateral b(t) = h·S(p(t)), p linear in t.
        let along = [v * t_s, v, z, z, z];
        let mut across = [z; 5];
        let mut rate_k = T::one();
        for (k, b) in across.iter_mut().enumerate() {
            *b = self.offset_m * s[k] * rate_k;
            rate_k *= rate;
        }
        let (sh, ch) = self.heading_rad.sin_cos_fast();
        let mut x = [z; 5];
        let mut y = [z; 5];
        for k in 0..5 {
            x[k] = along[k] * ch - across[k] * sh;
            y[k] = along[k] * sh + across[k] * ch;
        }
        x[0] += self.x0_m;
        y[0] += self.y0_m;
        FlatSample { x, y }
    }
}

impl<T: Real> SCurve<T> {
    /// Checks that every number is finite, the speed and length positive and the lead-in
    /// non-negative.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) naming the field.
    pub fn validate(&self) -> Result<(), crate::Error> {
        let finite = [
            ("x0_m", self.x0_m),
            ("y0_m", self.y0_m),
            ("heading_rad", self.heading_rad),
            ("offset_m", self.offset_m),
        ];
        if let Some((name, _)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(crate::Error::InvalidParameter { name });
        }
        for (name, v) in [("speed_mps", self.speed_mps), ("length_m", self.length_m)] {
            if !(v.is_finite() && v > T::zero()) {
                return Err(crate::Error::InvalidParameter { name });
            }
        }
        if !(self.lead_in_s.is_finite() && self.lead_in_s >= T::zero()) {
            return Err(crate::Error::InvalidParameter { name: "lead_in_s" });
        }
        Ok(())
    }
}

//! A forward-then-reverse manoeuvre with a stop, as a flat output in two segments: P1 drives
//! forward along `heading_rad`, brakes smoothly to rest at the cusp, stays there, then backs out
//! along the opposite direction, shifting sideways along an S (docs/reverse.md, §4).
//!
//! The speed laws are degree-9 smoothsteps, so the flat output is C⁴ everywhere; at the stop its
//! speed is zero and the flatness map is singular. [`ForwardReverse::stop_window`] is the time
//! interval around the stop where the reference speed is below `hold_speed_mps`: there the
//! stop-and-go controller ([`crate::stop_and_go`]) tracks the stop's pose at rest instead.

use crate::error::Error;
use crate::flat::output::{FlatOutput, FlatSample};
use crate::math::{Real, lit};
use crate::reference::Direction;
use crate::s_curve::smoothstep9;

/// The forward-then-reverse manoeuvre (every time in seconds from t = 0, every length in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct ForwardReverse<T> {
    /// Start x \[m\].
    pub x0_m: T,
    /// Start y \[m\].
    pub y0_m: T,
    /// Direction of the forward segment \[rad\]; the vehicle faces it throughout.
    pub heading_rad: T,
    /// Cruise speed of both segments [m/s].
    pub speed_mps: T,
    /// Forward cruise before braking \[s\].
    pub cruise_s: T,
    /// Braking from the cruise speed to rest \[s\].
    pub brake_s: T,
    /// Time at rest at the cusp \[s\].
    pub dwell_s: T,
    /// Reverse acceleration from rest to the cruise speed \[s\].
    pub accel_s: T,
    /// Longitudinal length of the reverse segment's S \[m\] (it starts when the acceleration ends).
    pub s_length_m: T,
    /// Lateral offset of the S \[m\], to the left of `heading_rad`.
    pub s_offset_m: T,
    /// Below this reference speed, around the stop, the reference is the stop's pose at rest
    /// [m/s].
    pub hold_speed_mps: T,
}

/// Where the stop-and-go controller holds the stop's pose: `[start_s, end_s]`, the pose
/// (x, y, θ1, ψ) at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopWindow<T> {
    /// Hand-over from the forward segment to the stop \[s\].
    pub start_s: T,
    /// Hand-over from the stop to the reverse segment \[s\].
    pub end_s: T,
    /// The stop's P1 x \[m\].
    pub x_m: T,
    /// The stop's P1 y \[m\].
    pub y_m: T,
    /// The trailer heading at the stop \[rad\].
    pub th1_rad: T,
    /// The hitch angle at the stop \[rad\] (the path is straight there: 0).
    pub psi_rad: T,
}

impl<T: Real> StopWindow<T> {
    /// The segment in force at `t_s`: `None` inside the window (at rest), else its direction.
    pub fn direction_at(&self, t_s: T) -> Option<Direction> {
        if t_s < self.start_s {
            Some(Direction::Forward)
        } else if t_s > self.end_s {
            Some(Direction::Reverse)
        } else {
            None
        }
    }
}

/// ∫₀^p S(s) ds of the degree-9 smoothstep, continued linearly (slope 1) after p = 1.
fn smoothstep9_integral<T: Real>(p: T) -> T {
    if p <= T::zero() {
        return T::zero();
    }
    let half: T = lit(0.5);
    if p >= T::one() {
        return half + (p - T::one());
    }
    // 21p⁶ − 60p⁷ + 67.5p⁸ − 35p⁹ + 7p¹⁰, the term-wise integral of S.
    let poly = (((lit::<T>(7.0) * p - lit(35.0)) * p + lit(67.5)) * p - lit(60.0)) * p + lit(21.0);
    let p2 = p * p;
    poly * p2 * p2 * p2
}

/// The τ ∈ (0, 1) where S(τ) = `level` (S is increasing), by bisection.
fn smoothstep9_inverse<T: Real>(level: T) -> T {
    let (mut lo, mut hi) = (T::zero(), T::one());
    let half: T = lit(0.5);
    for _ in 0..60 {
        let mid = (lo + hi) * half;
        if smoothstep9(mid)[0] < level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) * half
}

impl<T: Real> ForwardReverse<T> {
    /// Checks finite numbers, positive speed, times and S length, a non-negative cruise and
    /// dwell, and 0 < hold speed < cruise speed.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        let finite = [
            ("x0_m", self.x0_m),
            ("y0_m", self.y0_m),
            ("heading_rad", self.heading_rad),
            ("s_offset_m", self.s_offset_m),
        ];
        if let Some((name, _)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::InvalidParameter { name });
        }
        let positive = [
            ("speed_mps", self.speed_mps),
            ("brake_s", self.brake_s),
            ("accel_s", self.accel_s),
            ("s_length_m", self.s_length_m),
        ];
        if let Some((name, _)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > T::zero())) {
            return Err(Error::InvalidParameter { name });
        }
        for (name, v) in [("cruise_s", self.cruise_s), ("dwell_s", self.dwell_s)] {
            if !(v.is_finite() && v >= T::zero()) {
                return Err(Error::InvalidParameter { name });
            }
        }
        let h = self.hold_speed_mps;
        if !(h.is_finite() && h > T::zero() && h < self.speed_mps) {
            return Err(Error::InvalidParameter { name: "hold_speed_mps" });
        }
        Ok(())
    }

    /// When P1 comes to rest at the cusp \[s\].
    pub fn stop_s(&self) -> T {
        self.cruise_s + self.brake_s
    }

    /// When P1 starts to back out \[s\].
    pub fn restart_s(&self) -> T {
        self.stop_s() + self.dwell_s
    }

    /// The distance P1 drives forward before the cusp \[m\].
    pub fn forward_length_m(&self) -> T {
        self.speed_mps * (self.cruise_s + self.brake_s * lit(0.5))
    }

    /// The stop window: from where braking passes `hold_speed_mps` to where the reverse
    /// acceleration passes it again, with the cusp's pose.
    pub fn stop_window(&self) -> StopWindow<T> {
        let fraction = self.hold_speed_mps / self.speed_mps;
        // Braking: speed v·(1 − S(τ)); accelerating: v·S(τ).
        let start_s = self.cruise_s + self.brake_s * smoothstep9_inverse(T::one() - fraction);
        let end_s = self.restart_s() + self.accel_s * smoothstep9_inverse(fraction);
        let (sh, ch) = self.heading_rad.sin_cos_fast();
        let a = self.forward_length_m();
        StopWindow {
            start_s,
            end_s,
            x_m: self.x0_m + a * ch,
            y_m: self.y0_m + a * sh,
            th1_rad: self.heading_rad,
            psi_rad: T::zero(),
        }
    }

    /// The longitudinal coordinate a(t) along the heading and its time derivatives 1..=4.
    fn along(&self, t_s: T) -> [T; 5] {
        let z = T::zero();
        let v = self.speed_mps;
        if t_s <= self.cruise_s {
            return [v * t_s, v, z, z, z];
        }
        if t_s <= self.restart_s() {
            let tb = self.brake_s;
            let tau = (t_s - self.cruise_s) / tb;
            let s = smoothstep9(tau);
            let a =
                v * self.cruise_s + v * tb * (tau.min(T::one()) - smoothstep9_integral(tau.min(T::one())));
            return [
                a,
                v * (T::one() - s[0]),
                -v * s[1] / tb,
                -v * s[2] / (tb * tb),
                -v * s[3] / (tb * tb * tb),
            ];
        }
        let back = self.back(t_s);
        let a0 = self.forward_length_m();
        [a0 - back[0], -back[1], -back[2], -back[3], -back[4]]
    }

    /// The distance backed s(t) after the restart and its time derivatives 1..=4.
    fn back(&self, t_s: T) -> [T; 5] {
        let v = self.speed_mps;
        let ta = self.accel_s;
        let tau = (t_s - self.restart_s()) / ta;
        let s = smoothstep9(tau);
        [
            v * ta * smoothstep9_integral(tau),
            v * s[0],
            v * s[1] / ta,
            v * s[2] / (ta * ta),
            v * s[3] / (ta * ta * ta),
        ]
    }
}

impl<T: Real> FlatOutput<T> for ForwardReverse<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let z = T::zero();
        let along = self.along(t_s);
        let mut across = [z; 5];
        if t_s > self.restart_s() {
            // b(t) = h·S((s(t) − s0)/L), s0 = the distance backed during the acceleration:
            // Faà di Bruno's formula to the fourth order with p = (s − s0)/L.
            let s = self.back(t_s);
            let s0 = self.speed_mps * self.accel_s * lit(0.5);
            let inv_l = T::one() / self.s_length_m;
            let g = smoothstep9((s[0] - s0) * inv_l);
            let p = [s[1] * inv_l, s[2] * inv_l, s[3] * inv_l, s[4] * inv_l];
            let h = self.s_offset_m;
            let (three, four, six): (T, T, T) = (lit(3.0), lit(4.0), lit(6.0));
            across = [
                h * g[0],
                h * g[1] * p[0],
                h * (g[2] * p[0] * p[0] + g[1] * p[1]),
                h * (g[3] * p[0] * p[0] * p[0] + three * g[2] * p[0] * p[1] + g[1] * p[2]),
                h * (g[4] * p[0] * p[0] * p[0] * p[0]
                    + six * g[3] * p[0] * p[0] * p[1]
                    + g[2] * (three * p[1] * p[1] + four * p[0] * p[2])
                    + g[1] * p[3]),
            ];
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

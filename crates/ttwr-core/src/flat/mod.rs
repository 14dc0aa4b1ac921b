//! Flat outputs (6), (11): the trailer point P1 = (x_r(t), y_r(t)) and its time derivatives up to
//! the fourth, which the flatness map and ů_c need (ERRATA 2).

use crate::error::Error;
use crate::math::Real;
use crate::math::lit;

pub(crate) mod output;

pub use output::{FlatOutput, FlatSample};

/// Derivatives 0..=4 of cos(ω t + φ) and sin(ω t + φ).
#[inline(always)]
fn harmonic<T: Real>(omega: T, angle: T) -> ([T; 5], [T; 5]) {
    let (s, c) = angle.sin_cos_fast();
    let w2 = omega * omega;
    let w3 = w2 * omega;
    let w4 = w2 * w2;
    ([c, -omega * s, -w2 * c, w3 * s, w4 * c], [s, omega * c, -w2 * s, -w3 * c, w4 * s])
}

/// Leibniz rule for the derivatives 0..=4 of a product f·g.
#[inline(always)]
fn product<T: Real>(f: &[T; 5], g: &[T; 5]) -> [T; 5] {
    let two: T = lit(2.0);
    let three: T = lit(3.0);
    let four: T = lit(4.0);
    let six: T = lit(6.0);
    [
        f[0] * g[0],
        f[1] * g[0] + f[0] * g[1],
        f[2] * g[0] + two * f[1] * g[1] + f[0] * g[2],
        f[3] * g[0] + three * (f[2] * g[1] + f[1] * g[2]) + f[0] * g[3],
        f[4] * g[0] + four * (f[3] * g[1] + f[1] * g[3]) + six * f[2] * g[2] + f[0] * g[4],
    ]
}

/// The paper's reference (Sec. VII.B):
/// x_r = s·(R + cos(36t/T))·cos(6t/T), y_r = s·(R + cos(36t/T))·sin(6t/T), s = 0.02 m.
/// R is dimensionless (ERRATA 5): the path radius is s·(R ± 1) ≈ 0.40 ± 0.02 m.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct PaperPath<T> {
    /// R (dimensionless), Table II: 20.
    pub r: T,
    /// T \[s\], Table II: 50.
    pub period_s: T,
    /// The length scale s \[m\], 0.02 in the paper.
    pub scale_m: T,
}

impl<T: Real> Default for PaperPath<T> {
    fn default() -> Self {
        Self { r: lit(20.0), period_s: lit(50.0), scale_m: lit(0.02) }
    }
}

impl<T: Real> FlatOutput<T> for PaperPath<T> {
    #[inline(always)]
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let wobble_rate = lit::<T>(36.0) / self.period_s;
        let orbit_rate = lit::<T>(6.0) / self.period_s;
        let (cw, _) = harmonic(wobble_rate, wobble_rate * t_s);
        let radius = [
            self.scale_m * (self.r + cw[0]),
            self.scale_m * cw[1],
            self.scale_m * cw[2],
            self.scale_m * cw[3],
            self.scale_m * cw[4],
        ];
        let (co, so) = harmonic(orbit_rate, orbit_rate * t_s);
        FlatSample { x: product(&radius, &co), y: product(&radius, &so) }
    }
}

/// A circle of radius `radius_m` about (`cx_m`, `cy_m`) traversed at angular rate `rate_radps`
/// (counter-clockwise when positive) from phase `phase_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct Circle<T> {
    /// Centre x \[m\].
    pub cx_m: T,
    /// Centre y \[m\].
    pub cy_m: T,
    /// Radius \[m\].
    pub radius_m: T,
    /// Angular rate [rad/s].
    pub rate_radps: T,
    /// Phase at t = 0 \[rad\].
    #[cfg_attr(feature = "serde", serde(default = "T::zero"))]
    pub phase_rad: T,
}

impl<T: Real> FlatOutput<T> for Circle<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let (c, s) = harmonic(self.rate_radps, self.rate_radps * t_s + self.phase_rad);
        let mut x = c.map(|v| v * self.radius_m);
        let mut y = s.map(|v| v * self.radius_m);
        x[0] += self.cx_m;
        y[0] += self.cy_m;
        FlatSample { x, y }
    }
}

/// A straight line at constant velocity: P1(t) = (x0, y0) + t·(vx, vy).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct Line<T> {
    /// Start x \[m\].
    pub x0_m: T,
    /// Start y \[m\].
    pub y0_m: T,
    /// Velocity x [m/s].
    pub vx_mps: T,
    /// Velocity y [m/s].
    pub vy_mps: T,
}

impl<T: Real> FlatOutput<T> for Line<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let z = T::zero();
        FlatSample {
            x: [self.x0_m + self.vx_mps * t_s, self.vx_mps, z, z, z],
            y: [self.y0_m + self.vy_mps * t_s, self.vy_mps, z, z, z],
        }
    }
}

/// A figure-eight (lemniscate of Gerono): x = cx + a·sin(ωt), y = cy + (a/2)·sin(2ωt).
/// Its speed never vanishes (cos ωt and cos 2ωt are never zero together).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct Lemniscate<T> {
    /// Centre x \[m\].
    pub cx_m: T,
    /// Centre y \[m\].
    pub cy_m: T,
    /// Half-width a \[m\].
    pub half_width_m: T,
    /// ω [rad/s]: one figure-eight takes 2π/ω.
    pub rate_radps: T,
}

impl<T: Real> FlatOutput<T> for Lemniscate<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        let (_, s1) = harmonic(self.rate_radps, self.rate_radps * t_s);
        let two_rate = self.rate_radps * lit(2.0);
        let (_, s2) = harmonic(two_rate, two_rate * t_s);
        let half: T = lit(0.5);
        let mut x = s1.map(|v| v * self.half_width_m);
        let mut y = s2.map(|v| v * self.half_width_m * half);
        x[0] += self.cx_m;
        y[0] += self.cy_m;
        FlatSample { x, y }
    }
}

/// A user-supplied flat output from a closure returning the sample at t.
#[derive(Debug, Clone, Copy)]
pub struct FnFlat<F>(pub F);

impl<T, F: Fn(T) -> FlatSample<T>> FlatOutput<T> for FnFlat<F> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        (self.0)(t_s)
    }
}

/// The built-in flat outputs as one value type, convenient for configuration files and bindings
/// (with the `serde` feature: a table tagged by `kind` = `paper`, `circle`, `line`, `lemniscate`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "kind", rename_all = "kebab-case", bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub enum Trajectory<T> {
    /// [`PaperPath`].
    Paper(PaperPath<T>),
    /// [`Circle`].
    Circle(Circle<T>),
    /// [`Line`].
    Line(Line<T>),
    /// [`Lemniscate`].
    Lemniscate(Lemniscate<T>),
    /// [`SCurve`](crate::s_curve::SCurve), tagged `s-curve`.
    SCurve(crate::s_curve::SCurve<T>),
    /// [`ForwardReverse`](crate::forward_reverse::ForwardReverse), tagged `forward-reverse`: two
    /// segments with a stop, run by the stop-and-go controller.
    ForwardReverse(crate::forward_reverse::ForwardReverse<T>),
}

impl<T: Real> Default for Trajectory<T> {
    fn default() -> Self {
        Trajectory::Paper(PaperPath::default())
    }
}

impl<T: Real> Trajectory<T> {
    /// Checks that every number of the trajectory is finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        let fields: &[(&'static str, T)] = match self {
            Trajectory::Paper(p) => &[("r", p.r), ("period_s", p.period_s), ("scale_m", p.scale_m)],
            Trajectory::Circle(c) => &[
                ("cx_m", c.cx_m),
                ("cy_m", c.cy_m),
                ("radius_m", c.radius_m),
                ("rate_radps", c.rate_radps),
                ("phase_rad", c.phase_rad),
            ],
            Trajectory::Line(l) => {
                &[("x0_m", l.x0_m), ("y0_m", l.y0_m), ("vx_mps", l.vx_mps), ("vy_mps", l.vy_mps)]
            }
            Trajectory::Lemniscate(l) => &[
                ("cx_m", l.cx_m),
                ("cy_m", l.cy_m),
                ("half_width_m", l.half_width_m),
                ("rate_radps", l.rate_radps),
            ],
            Trajectory::SCurve(s) => return s.validate(),
            Trajectory::ForwardReverse(f) => return f.validate(),
        };
        match fields.iter().find(|(_, v)| !v.is_finite()) {
            Some((name, _)) => Err(Error::InvalidParameter { name }),
            None => Ok(()),
        }
    }
}

impl<T: Real> FlatOutput<T> for Trajectory<T> {
    #[inline(always)]
    fn sample(&self, t_s: T) -> FlatSample<T> {
        match self {
            Trajectory::Paper(p) => p.sample(t_s),
            Trajectory::Circle(c) => c.sample(t_s),
            Trajectory::Line(l) => l.sample(t_s),
            Trajectory::Lemniscate(l) => l.sample(t_s),
            Trajectory::SCurve(s) => s.sample(t_s),
            Trajectory::ForwardReverse(f) => f.sample(t_s),
        }
    }
}

//! Flat outputs with as many derivatives as a chain needs (order N + 3, up to 8), and the
//! flatness map of the chain: from the last trailer's axle midpoint P_N(t) to every body's
//! heading, the tractor's pose and its velocities ν_r = (v0r, ω0r) with their derivatives.
//!
//! Each trailer's axle moves along its heading (no side slip), so e(θ_i) = ±Ṗ_i/|Ṗ_i| and the
//! hitch P_{i−1} = P_i + L_i·e(θ_i): walking from the last trailer to the tractor, each body
//! costs one derivative of the flat output.

use nalgebra::SVector;

use super::jet::{JET_LEN, Jet};
use super::model::NTrailerModel;
use crate::error::Error;
use crate::flat::{Circle, FlatOutput, FlatSample, Lemniscate, Line, PaperPath, Trajectory};
use crate::math::{Real, lit, wrap_angle};
use crate::reference::Direction;

/// A flat output (x(t), y(t)) whose derivatives of every order up to `len − 1` are known
/// (`len` ≤ [`JET_LEN`]).
pub trait FlatJet<T> {
    /// The jets of x and y at `t_s` with `len` coefficients each.
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>);
}

impl<T, F: FlatJet<T> + ?Sized> FlatJet<T> for &F {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        (**self).jet(t_s, len)
    }
}

/// The jets of cos(ωt + φ) and sin(ωt + φ): d^k cos = ω^k cos(· + kπ/2).
fn harmonic_jet<T: Real>(omega: T, angle: T, len: usize) -> (Jet<T>, Jet<T>) {
    let (s, c) = angle.sin_cos_fast();
    let cos_cycle = [c, -s, -c, s];
    let sin_cycle = [s, c, -s, -c];
    let mut dc = [T::zero(); JET_LEN];
    let mut ds = [T::zero(); JET_LEN];
    let mut power = T::one();
    let len = len.min(JET_LEN);
    for k in 0..len {
        dc[k] = power * cos_cycle[k % 4];
        ds[k] = power * sin_cycle[k % 4];
        power *= omega;
    }
    (Jet::from_derivatives(&dc[..len]), Jet::from_derivatives(&ds[..len]))
}

/// c + a·f for a jet f.
fn affine<T: Real>(c: T, a: T, f: &Jet<T>) -> Jet<T> {
    let mut out = f.scale(a);
    if out.len > 0 {
        out.coef[0] += c;
    }
    out
}

impl<T: Real> FlatJet<T> for Circle<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        let (c, s) = harmonic_jet(self.rate_radps, self.rate_radps * t_s + self.phase_rad, len);
        (affine(self.cx_m, self.radius_m, &c), affine(self.cy_m, self.radius_m, &s))
    }
}

impl<T: Real> FlatJet<T> for Line<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        let len = len.min(JET_LEN);
        let mut x = [T::zero(); JET_LEN];
        let mut y = [T::zero(); JET_LEN];
        x[0] = self.x0_m + self.vx_mps * t_s;
        y[0] = self.y0_m + self.vy_mps * t_s;
        if len > 1 {
            x[1] = self.vx_mps;
            y[1] = self.vy_mps;
        }
        (Jet::from_derivatives(&x[..len]), Jet::from_derivatives(&y[..len]))
    }
}

impl<T: Real> FlatJet<T> for Lemniscate<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        let (_, s1) = harmonic_jet(self.rate_radps, self.rate_radps * t_s, len);
        let two_rate = self.rate_radps * lit(2.0);
        let (_, s2) = harmonic_jet(two_rate, two_rate * t_s, len);
        (affine(self.cx_m, self.half_width_m, &s1), affine(self.cy_m, self.half_width_m * lit(0.5), &s2))
    }
}

impl<T: Real> FlatJet<T> for PaperPath<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        let wobble_rate = lit::<T>(36.0) / self.period_s;
        let orbit_rate = lit::<T>(6.0) / self.period_s;
        let (cw, _) = harmonic_jet(wobble_rate, wobble_rate * t_s, len);
        let radius = affine(self.scale_m * self.r, self.scale_m, &cw);
        let (co, so) = harmonic_jet(orbit_rate, orbit_rate * t_s, len);
        (radius.mul(&co), radius.mul(&so))
    }
}

/// The flat outputs a chain can track: the analytic shapes, whose derivatives of every order
/// the flatness map of N trailers (order N + 3) can have. The piecewise shapes of [`Trajectory`]
/// (the s-curve, forward-reverse) are smooth only to the fourth order the single-trailer map
/// needs, so they are not offered here. With the `serde` feature a table tagged by `kind`, as
/// [`Trajectory`]'s.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "kind", rename_all = "kebab-case", bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub enum ChainPath<T> {
    /// [`PaperPath`].
    Paper(PaperPath<T>),
    /// [`Circle`].
    Circle(Circle<T>),
    /// [`Line`].
    Line(Line<T>),
    /// [`Lemniscate`].
    Lemniscate(Lemniscate<T>),
}

impl<T: Real> ChainPath<T> {
    /// The same shape as a [`Trajectory`] (what the single-trailer code and its checks take).
    pub fn trajectory(&self) -> Trajectory<T> {
        match *self {
            ChainPath::Paper(p) => Trajectory::Paper(p),
            ChainPath::Circle(c) => Trajectory::Circle(c),
            ChainPath::Line(l) => Trajectory::Line(l),
            ChainPath::Lemniscate(l) => Trajectory::Lemniscate(l),
        }
    }

    /// Checks that every number of the shape is finite.
    ///
    /// # Errors
    /// As [`Trajectory::validate`].
    pub fn validate(&self) -> Result<(), crate::Error> {
        self.trajectory().validate()
    }
}

impl<T: Real> FlatOutput<T> for ChainPath<T> {
    fn sample(&self, t_s: T) -> FlatSample<T> {
        self.trajectory().sample(t_s)
    }
}

impl<T: Real> FlatJet<T> for ChainPath<T> {
    fn jet(&self, t_s: T, len: usize) -> (Jet<T>, Jet<T>) {
        match self {
            ChainPath::Paper(p) => p.jet(t_s, len),
            ChainPath::Circle(c) => c.jet(t_s, len),
            ChainPath::Line(l) => l.jet(t_s, len),
            ChainPath::Lemniscate(l) => l.jet(t_s, len),
        }
    }
}

/// How a chain reference is generated: the minimum speed of the last axle and the direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainReferenceConfig<T> {
    /// Below this |u1r| (speed of P_N) [m/s] the reference is refused.
    pub min_speed_mps: T,
    /// Forward (u1r > 0) or reverse (the headings turn by π).
    pub direction: Direction,
}

impl<T: Real> Default for ChainReferenceConfig<T> {
    fn default() -> Self {
        Self { min_speed_mps: lit(1e-3), direction: Direction::Forward }
    }
}

/// The chain's reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainReference<T, const D: usize> {
    /// Time \[s\].
    pub t_s: T,
    /// The reference configuration (x_r, y_r, θ_Nr, …, θ_0r), headings in (−π, π].
    pub q: SVector<T, D>,
    /// The headings' rates θ̇_r per coordinate (entries 0, 1 are ẋ_r, ẏ_r) [rad/s].
    pub q_dot: SVector<T, D>,
    /// u1r, the signed speed of the last axle P_N [m/s].
    pub u1r: T,
    /// The tractor's axle midpoint P0r (x, y) \[m\].
    pub p0: [T; 2],
    /// (sin θ0r, cos θ0r).
    pub sin_cos_th0r: (T, T),
    /// v0r, the signed speed of P0 along e(θ0r) [m/s].
    pub v0r: T,
    /// v̇0r [m/s²].
    pub dv0r: T,
    /// ω0r = θ̇0r [rad/s].
    pub omega0r: T,
    /// ω̇0r [rad/s²].
    pub domega0r: T,
}

impl<T: Real, const D: usize> ChainReference<T, D> {
    /// Evaluates the chain's flatness map for `flat` at `t_s`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time or flat-output jet,
    /// [`Error::ReferenceSpeedTooLow`] where |u1r| ≤ `cfg.min_speed_mps` (every axle ahead moves
    /// at least as fast, |v_{i−1}| = |v_i| / cos ψ_i).
    pub fn at<const N: usize, F: FlatJet<T> + ?Sized>(
        model: &NTrailerModel<T, N, D>,
        flat: &F,
        t_s: T,
        cfg: &ChainReferenceConfig<T>,
    ) -> Result<Self, Error> {
        if !t_s.is_finite() {
            return Err(Error::NonFinite { what: "reference time" });
        }
        let (mut px, mut py) = flat.jet(t_s, N + 4);
        if !px.coef.iter().chain(py.coef.iter()).all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "flat-output jet" });
        }
        let sign = match cfg.direction {
            Direction::Forward => T::one(),
            Direction::Reverse => -T::one(),
        };
        let mut q = SVector::<T, D>::zeros();
        let mut q_dot = SVector::<T, D>::zeros();
        q[0] = px.value();
        q[1] = py.value();
        q_dot[0] = px.derivative(1);
        q_dot[1] = py.derivative(1);
        let u1r = sign * (q_dot[0] * q_dot[0] + q_dot[1] * q_dot[1]).sqrt();
        if u1r.abs() <= cfg.min_speed_mps {
            return Err(Error::ReferenceSpeedTooLow);
        }
        // From the last trailer (coordinate 2) to the one behind the tractor (D − 2).
        for k in 2..D - 1 {
            let (ex, ey, _) = heading_jets(&px, &py, sign);
            q[k] = ey.value().atan2(ex.value());
            // Only the rate's value is needed here: θ̇ = e_x·ė_y − e_y·ė_x at t (coefficient 1 of a
            // jet is the first derivative).
            q_dot[k] = ex.coef[0] * ey.coef[1] - ey.coef[0] * ex.coef[1];
            let length = model.length_at(k);
            px = px.add(&ex.scale(length));
            py = py.add(&ey.scale(length));
        }
        let (ex, ey, speed) = heading_jets(&px, &py, sign);
        let omega0 = turn_rate(&ex, &ey);
        let t0 = D - 1;
        q[t0] = wrap_angle(ey.value().atan2(ex.value()));
        q_dot[t0] = omega0.value();
        let out = Self {
            t_s,
            q,
            q_dot,
            u1r,
            p0: [px.value(), py.value()],
            sin_cos_th0r: (ey.value(), ex.value()),
            v0r: sign * speed.value(),
            dv0r: sign * speed.derivative(1),
            omega0r: omega0.value(),
            domega0r: omega0.derivative(1),
        };
        if !(out.q.iter().chain(out.q_dot.iter()).all(|v| v.is_finite())
            && [out.v0r, out.dv0r, out.omega0r, out.domega0r].iter().all(|v| v.is_finite()))
        {
            return Err(Error::NonFinite { what: "chain reference" });
        }
        Ok(out)
    }
}

/// The unit heading e = sign·Ṗ/|Ṗ| of an axle moving without side slip, as jets, and |Ṗ|.
fn heading_jets<T: Real>(px: &Jet<T>, py: &Jet<T>, sign: T) -> (Jet<T>, Jet<T>, Jet<T>) {
    let (vx, vy) = (px.dt(), py.dt());
    let speed = vx.mul(&vx).add(&vy.mul(&vy)).sqrt();
    (vx.div(&speed).scale(sign), vy.div(&speed).scale(sign), speed)
}

/// θ̇ = e_x·ė_y − e_y·ė_x for a unit vector e = (cos θ, sin θ).
fn turn_rate<T: Real>(ex: &Jet<T>, ey: &Jet<T>) -> Jet<T> {
    ex.mul(&ey.dt()).sub(&ey.mul(&ex.dt()))
}

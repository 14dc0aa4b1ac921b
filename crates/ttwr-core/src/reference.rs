//! The reference (7)–(10): the reference configuration q_r, inputs u_r and the derivatives the
//! controllers need (ERRATA 2), its configuration and the direction of travel. The flatness map
//! that computes it from a flat output is [`Reference::at`] (in `flatness.rs`).

use crate::error::Error;
use crate::math::Real;
use crate::math::{lit, wrap_angle};
use crate::{Configuration, Velocity};

/// Which way the trailer moves along the flat output: u1 = ±√(ẋ² + ẏ²) in (9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize), serde(rename_all = "kebab-case"))]
pub enum Direction {
    /// Forward, u1r > 0 (the paper's case).
    #[default]
    Forward,
    /// Reversing, u1r < 0: the trailer leads and θ1r = atan2(ẏ, ẋ) + π.
    Reverse,
}

/// Reads `"forward"` or `"reverse"`; anything else is an error that names the field.
#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Direction {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Unknown<'a>(&'a str);
        impl core::fmt::Display for Unknown<'_> {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "direction must be `forward` or `reverse`, not `{}`", self.0)
            }
        }
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Direction;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("a direction, `forward` or `reverse`")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Direction, E> {
                match v {
                    "forward" => Ok(Direction::Forward),
                    "reverse" => Ok(Direction::Reverse),
                    other => Err(E::custom(Unknown(other))),
                }
            }
        }
        deserializer.deserialize_str(Visitor)
    }
}

/// How a reference is generated: the trailer length of the controller's model, the minimum
/// admissible speed and the direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceConfig<T> {
    /// d \[m\], the (on-axle) trailer length the reference is feasible for.
    pub d_m: T,
    /// Below this |u1r| [m/s] the reference is rejected with [`Error::ReferenceSpeedTooLow`].
    pub min_speed_mps: T,
    /// Direction of motion.
    pub direction: Direction,
}

impl<T: Real> ReferenceConfig<T> {
    /// Forward motion with trailer length `d_m` and a minimum speed of 1 mm/s.
    pub fn new(d_m: T) -> Self {
        Self { d_m, min_speed_mps: lit(1e-3), direction: Direction::Forward }
    }

    /// Checks that d and the minimum speed are finite and positive.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.d_m.is_finite() && self.d_m > T::zero()) {
            return Err(Error::InvalidParameter { name: "d_m" });
        }
        if !(self.min_speed_mps.is_finite() && self.min_speed_mps > T::zero()) {
            return Err(Error::InvalidParameter { name: "min_speed_mps" });
        }
        Ok(())
    }
}

/// The reference at one instant: configuration, inputs and their time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<T> {
    /// Time \[s\].
    pub t_s: T,
    /// x_r \[m\].
    pub xr: T,
    /// y_r \[m\].
    pub yr: T,
    /// θ1r = atan2(ẏ, ẋ) (7) \[rad\], in (−π, π].
    pub th1r: T,
    /// sin θ1r = ±ẏ/|Ṗ1| (no trigonometry needed).
    pub sin_th1r: T,
    /// cos θ1r = ±ẋ/|Ṗ1|.
    pub cos_th1r: T,
    /// θ0r = θ1r + atan(d·ω1r/u1r) (8) \[rad\], in (−π, π].
    pub th0r: T,
    /// u1r = ±√(ẋ² + ẏ²) (9) [m/s].
    pub u1r: T,
    /// ω1r = θ̇1r = (ẋÿ − ẏẍ)/u1r² [rad/s]: the rotation rate of the error frame (ERRATA 3).
    pub omega1r: T,
    /// u2r = θ̇0r (10), corrected (ERRATA 2) [rad/s].
    pub u2r: T,
    /// u̇1r [m/s²].
    pub du1r: T,
    /// ω̇1r [rad/s²].
    pub domega1r: T,
    /// u̇2r [rad/s²] (needs the fourth derivative of the flat output).
    pub du2r: T,
    /// tan ψr = tan(θ0r − θ1r) = d·ω1r/u1r.
    pub tan_psi_r: T,
    /// d/dt tan ψr [1/s].
    pub dtan_psi_r: T,
    /// d²/dt² tan ψr [1/s²].
    pub ddtan_psi_r: T,
}

/// The reference configuration q_r and the sine and cosine of θ1r: the part of a [`Reference`]
/// that the tracking error (12)–(13) uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePose<T> {
    /// x_r \[m\].
    pub xr: T,
    /// y_r \[m\].
    pub yr: T,
    /// θ1r \[rad\], (7).
    pub th1r: T,
    /// sin θ1r.
    pub sin_th1r: T,
    /// cos θ1r.
    pub cos_th1r: T,
    /// θ0r = θ1r + ψr \[rad\], (8), wrapped to (−π, π\].
    pub th0r: T,
}

impl<T: Real> ReferencePose<T> {
    /// q_r = (x_r, y_r, θ1r, θ0r).
    #[inline]
    pub fn q(&self) -> Configuration<T> {
        Configuration::new(self.xr, self.yr, self.th1r, self.th0r)
    }
}

impl<T: Real> Reference<T> {
    /// A reference at rest at (x_r, y_r) with trailer heading `th1r_rad` and hitch angle
    /// `psi_r_rad`: u1r = 0 and every rate zero. The flatness map is singular at rest (θ1r and
    /// ψr are not determined by the flat output there), so a stop's pose is given, not derived:
    /// the hand-over of a stop-and-go reference (docs/reverse.md, §4).
    pub fn standstill(t_s: T, xr: T, yr: T, th1r_rad: T, psi_r_rad: T) -> Self {
        let z = T::zero();
        let th1r = wrap_angle(th1r_rad);
        let (sin_th1r, cos_th1r) = th1r.sin_cos_fast();
        Self {
            t_s,
            xr,
            yr,
            th1r,
            sin_th1r,
            cos_th1r,
            th0r: wrap_angle(th1r + psi_r_rad),
            u1r: z,
            omega1r: z,
            u2r: z,
            du1r: z,
            domega1r: z,
            du2r: z,
            tan_psi_r: psi_r_rad.tan(),
            dtan_psi_r: z,
            ddtan_psi_r: z,
        }
    }

    /// Whether this is a reference at rest: u1r and every rate zero ([`Reference::standstill`]).
    pub fn is_standstill(&self) -> bool {
        let z = T::zero();
        [
            self.u1r,
            self.omega1r,
            self.u2r,
            self.du1r,
            self.domega1r,
            self.du2r,
            self.dtan_psi_r,
            self.ddtan_psi_r,
        ]
        .iter()
        .all(|v| *v == z)
    }

    /// The pose part: q_r and the sine and cosine of θ1r.
    #[inline]
    pub fn pose(&self) -> ReferencePose<T> {
        ReferencePose {
            xr: self.xr,
            yr: self.yr,
            th1r: self.th1r,
            sin_th1r: self.sin_th1r,
            cos_th1r: self.cos_th1r,
            th0r: self.th0r,
        }
    }

    /// The reference configuration q_r = (x_r, y_r, θ1r, θ0r).
    #[inline]
    pub fn q(&self) -> Configuration<T> {
        Configuration::new(self.xr, self.yr, self.th1r, self.th0r)
    }

    /// The reference inputs u_r = (u1r, u2r).
    #[inline]
    pub fn u(&self) -> Velocity<T> {
        Velocity::new(self.u1r, self.u2r)
    }
}

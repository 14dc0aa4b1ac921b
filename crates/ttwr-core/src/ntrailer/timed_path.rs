//! A path traversed with a rest-to-rest time law: the chain starts at rest, accelerates,
//! cruises and stops at the path's end, where the reference holds (a parking manoeuvre that ends
//! in its bay, a segment of a plan that ends at a cusp).
//!
//! The path is a flat output P_N(λ) in any regular parameter λ (arc length, or a longitudinal
//! distance), given with jets ([`FlatJet`]); the time law λ(t) gives λ̇ and λ̈. The flatness map
//! evaluated in λ gives the configuration (geometry only) and the velocities per unit λ̇, so
//!
//! ```text
//! q̇_r = (dq_r/dλ)·λ̇,   v0r = v0ᵏ·λ̇,   v̇0r = (dv0ᵏ/dλ)·λ̇² + v0ᵏ·λ̈   (ω0r alike),
//! ```
//!
//! which stays defined at rest (λ̇ = 0), unlike the map in time (its speed divides).
//!
//! The time law: λ̇ rises from 0 to the cruise rate V over `ramp_s` as V·h(p), h(p) = 3p² − 2p³
//! (so λ̈ is continuous and ν̇_r too), cruises, and falls back symmetrically to stop exactly at
//! the end; the ramps are shortened to L/V each when the path is too short for two full ones.

use super::flat::{ChainReference, ChainReferenceConfig, FlatJet};
use super::model::NTrailerModel;
use super::source::ChainReferenceSource;
use crate::error::Error;
use crate::math::{Real, lit};
use crate::reference::Direction;

/// λ(t), λ̇(t), λ̈(t) of a rest-to-rest motion over `length` at cruise rate `rate` with ramps of
/// `ramp_s`, starting at `start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct RestToRest<T> {
    /// When the motion starts \[s\].
    pub start_s: T,
    /// Δλ from rest to rest (> 0).
    pub length: T,
    /// Cruise λ̇ (> 0, per second).
    pub rate_per_s: T,
    /// Duration of each ramp \[s\] (> 0).
    pub ramp_s: T,
}

impl<T: Real> RestToRest<T> {
    /// The ramp actually used: `ramp_s`, or L/V where the two ramps (each covering V·T/2)
    /// would overlap.
    fn ramp(&self) -> T {
        let longest = self.length / self.rate_per_s;
        if self.ramp_s < longest { self.ramp_s } else { longest }
    }

    /// The time the motion ends \[s\]: the cruise covers L − V·T in L/V − T, so the whole
    /// motion lasts L/V + T.
    pub fn end_s(&self) -> T {
        self.start_s + self.length / self.rate_per_s + self.ramp()
    }

    /// (λ − λ_start, λ̇, λ̈) at `t_s`.
    pub fn at(&self, t_s: T) -> (T, T, T) {
        let (ramp, v) = (self.ramp(), self.rate_per_s);
        let zero = T::zero();
        let (two, three, half) = (lit::<T>(2.0), lit::<T>(3.0), lit::<T>(0.5));
        let tau = t_s - self.start_s;
        let cruise_end = self.length / v;
        let total = cruise_end + ramp;
        // ∫h = p³ − p⁴/2 over a ramp; the first ramp covers V·T/2.
        let ramp_up = |p: T| {
            let p2 = p * p;
            (
                v * ramp * (p2 * p - p2 * p2 * half),
                v * (three * p2 - two * p2 * p),
                v * (lit::<T>(6.0) * p * (T::one() - p)) / ramp,
            )
        };
        if tau <= zero {
            return (zero, zero, zero);
        }
        if tau >= total {
            return (self.length, zero, zero);
        }
        if tau < ramp {
            return ramp_up(tau / ramp);
        }
        let ramp_length = v * ramp * half;
        if tau <= cruise_end {
            return (ramp_length + v * (tau - ramp), v, zero);
        }
        // The stop mirrors the start: λ = L − λ_up(T − τ).
        let (l_up, rate, acc) = ramp_up((total - tau) / ramp);
        (self.length - l_up, rate, -acc)
    }
}

/// A path P_N(λ) from `start` to `start + time_law.length`, driven in `direction` with a
/// rest-to-rest time law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedPath<T, P> {
    /// The path, a flat output in λ.
    pub path: P,
    /// λ at the start.
    pub start: T,
    /// The time law.
    pub time_law: RestToRest<T>,
    /// Forward or reverse (the headings turn by π).
    pub direction: Direction,
}

impl<T: Real, P> TimedPath<T, P> {
    /// Checks the time law: finite, positive length, rate and ramp; a finite start.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = |v: T| v.is_finite() && v > T::zero();
        let law = &self.time_law;
        for (name, ok) in [
            ("start", self.start.is_finite()),
            ("time_law.start_s", law.start_s.is_finite()),
            ("time_law.length", positive(law.length)),
            ("time_law.rate_per_s", positive(law.rate_per_s)),
            ("time_law.ramp_s", positive(law.ramp_s)),
        ] {
            if !ok {
                return Err(Error::InvalidParameter { name });
            }
        }
        Ok(())
    }
}

impl<T: Real, const N: usize, const D: usize, P: FlatJet<T>> ChainReferenceSource<T, N, D>
    for TimedPath<T, P>
{
    fn chain_reference(
        &self,
        model: &NTrailerModel<T, N, D>,
        t_s: T,
    ) -> Result<(ChainReference<T, D>, Direction), Error> {
        if !t_s.is_finite() {
            return Err(Error::NonFinite { what: "reference time" });
        }
        let (along, rate, acc) = self.time_law.at(t_s);
        // The map in λ: |dP/dλ| is the path's own parametrisation speed, bounded away from 0.
        let cfg = ChainReferenceConfig { min_speed_mps: lit(1e-9), direction: self.direction };
        let g = ChainReference::at(model, &self.path, self.start + along, &cfg)?;
        let r = ChainReference {
            t_s,
            q: g.q,
            q_dot: g.q_dot * rate,
            u1r: g.u1r * rate,
            p0: g.p0,
            sin_cos_th0r: g.sin_cos_th0r,
            v0r: g.v0r * rate,
            dv0r: g.dv0r * rate * rate + g.v0r * acc,
            omega0r: g.omega0r * rate,
            domega0r: g.domega0r * rate * rate + g.omega0r * acc,
        };
        Ok((r, self.direction))
    }
}

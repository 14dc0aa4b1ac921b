//! The recovery supervisor of the robust controller (docs/robust.md, §5).
//!
//! The kinematic law (15)–(18) is defined only for |e_θ1| < π/2 and |ψ| < π/2, and its gains
//! blow up well before those limits. The supervisor watches both angles. Outside an entry
//! region it switches to a recovery manoeuvre written directly in tractor velocities ν = (v0, ω0),
//! which are regular at every hitch angle; inside a smaller hand-over region it gives control
//! back to the tracking law. The gap between the two regions (hysteresis) stops it chattering.
//!
//! The manoeuvre drives forward at a constant speed v_rec and steers the trailer's heading to the
//! reference heading through the hitch angle (on-axle kinematics, θ̇1 = v0·sin ψ / d1):
//!
//!   ψ* = sat(−k_θ·e_θ1, ψ_max),   ω0 = v0·sin ψ / d1 + k_ψ·(ψ* − ψ),   v0 = v_rec,
//!
//! so that ψ̇ = k_ψ·(ψ* − ψ) (the hitch angle goes to ψ*, also from a jackknifed |ψ| > π/2: driving
//! forward straightens the trailer) and then ė_θ1 = v_rec·sin ψ*/d1 − ω1r turns the trailer towards
//! the reference heading.

use crate::math::{Real, lit, wrap_angle};
use nalgebra::Vector2;

/// Settings of the supervisor (defaults in [`SupervisorConfig::default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct SupervisorConfig<T> {
    /// Recovery starts when |e_θ1| exceeds this \[rad\] (default 1.2 ≈ 69°).
    pub enter_abs_e_theta1_rad: T,
    /// Recovery starts when |ψ| exceeds this \[rad\] (default 1.2).
    pub enter_abs_psi_rad: T,
    /// Tracking resumes when |e_θ1| is below this \[rad\] (default 0.35 ≈ 20°) …
    pub exit_abs_e_theta1_rad: T,
    /// … and |ψ| is below this \[rad\] (default 0.5 ≈ 29°).
    pub exit_abs_psi_rad: T,
    /// Forward speed of the manoeuvre v_rec [m/s] (default 0.05, the paper path's speed).
    pub speed_mps: T,
    /// Heading gain k_θ: ψ* per radian of e_θ1 (default 1).
    pub k_heading: T,
    /// Largest hitch angle the manoeuvre asks for ψ_max \[rad\] (default 0.8 ≈ 46°).
    pub max_psi_rad: T,
    /// Hitch-angle gain k_ψ [1/s] (default 2).
    pub k_psi_per_s: T,
}

impl<T: Real> Default for SupervisorConfig<T> {
    fn default() -> Self {
        Self {
            enter_abs_e_theta1_rad: lit(1.2),
            enter_abs_psi_rad: lit(1.2),
            exit_abs_e_theta1_rad: lit(0.35),
            exit_abs_psi_rad: lit(0.5),
            speed_mps: lit(0.05),
            k_heading: lit(1.0),
            max_psi_rad: lit(0.8),
            k_psi_per_s: lit(2.0),
        }
    }
}

/// Which law is in charge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupervisorMode {
    /// The kinematic tracking law (18).
    Tracking,
    /// The recovery manoeuvre.
    Recovering,
}

impl SupervisorMode {
    /// 0 for tracking, 1 for recovering (for logs).
    pub fn code(&self) -> u8 {
        match self {
            SupervisorMode::Tracking => 0,
            SupervisorMode::Recovering => 1,
        }
    }
}

impl<T: Real> SupervisorConfig<T> {
    /// The mode for the next update given the current one and the angles e_θ1 and ψ (wrapped).
    pub fn next_mode(&self, mode: SupervisorMode, e_theta1_rad: T, psi_rad: T) -> SupervisorMode {
        let (e, p) = (e_theta1_rad.abs(), psi_rad.abs());
        match mode {
            SupervisorMode::Tracking if e > self.enter_abs_e_theta1_rad || p > self.enter_abs_psi_rad => {
                SupervisorMode::Recovering
            }
            SupervisorMode::Recovering if e < self.exit_abs_e_theta1_rad && p < self.exit_abs_psi_rad => {
                SupervisorMode::Tracking
            }
            m => m,
        }
    }

    /// The recovery command ν_c = (v0, ω0) at trailer heading error `e_theta1_rad`, hitch angle
    /// `psi_rad` (with its sine `sin_psi`, which the caller has) and trailer length `d1_m`
    /// (on-axle kinematics).
    pub fn recovery_command(&self, e_theta1_rad: T, psi_rad: T, sin_psi: T, d1_m: T) -> Vector2<T> {
        let psi = wrap_angle(psi_rad);
        let target = (-self.k_heading * wrap_angle(e_theta1_rad)).clamp(-self.max_psi_rad, self.max_psi_rad);
        let v0 = self.speed_mps;
        let omega0 = v0 * sin_psi / d1_m + self.k_psi_per_s * (target - psi);
        Vector2::new(v0, omega0)
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the field: every value must be finite and
    /// positive, the angles below π/2, and each exit threshold below its entry threshold.
    pub fn validate(&self) -> Result<(), crate::Error> {
        let positive = |v: T| v.is_finite() && v > T::zero();
        let below_half_pi = |v: T| positive(v) && v < T::frac_pi_2();
        let checks = [
            ("supervisor.enter_abs_e_theta1_rad", below_half_pi(self.enter_abs_e_theta1_rad)),
            ("supervisor.enter_abs_psi_rad", below_half_pi(self.enter_abs_psi_rad)),
            (
                "supervisor.exit_abs_e_theta1_rad",
                positive(self.exit_abs_e_theta1_rad)
                    && self.exit_abs_e_theta1_rad < self.enter_abs_e_theta1_rad,
            ),
            (
                "supervisor.exit_abs_psi_rad",
                positive(self.exit_abs_psi_rad) && self.exit_abs_psi_rad < self.enter_abs_psi_rad,
            ),
            ("supervisor.speed_mps", positive(self.speed_mps)),
            ("supervisor.k_heading", positive(self.k_heading)),
            ("supervisor.max_psi_rad", below_half_pi(self.max_psi_rad)),
            ("supervisor.k_psi_per_s", positive(self.k_psi_per_s)),
        ];
        match checks.iter().find(|(_, ok)| !ok) {
            Some((name, _)) => Err(crate::Error::InvalidParameter { name }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hysteresis() {
        let s = SupervisorConfig::<f64>::default();
        let t = SupervisorMode::Tracking;
        let r = SupervisorMode::Recovering;
        assert_eq!(s.next_mode(t, 1.0, 0.3), t);
        assert_eq!(s.next_mode(t, 1.3, 0.3), r);
        assert_eq!(s.next_mode(t, 0.1, -1.3), r);
        assert_eq!(s.next_mode(r, 1.0, 0.3), r, "between the regions the mode stays");
        assert_eq!(s.next_mode(r, 0.3, 0.4), t);
        assert_eq!(s.next_mode(r, 0.3, 0.6), r);
    }

    #[test]
    fn recovery_steers_the_trailer_towards_the_reference_heading() {
        let s = SupervisorConfig::<f64>::default();
        let d1 = 0.17;
        // Trailer 60° left of the reference: ask for a right hitch angle, i.e. turn the tractor right.
        let nu = s.recovery_command(1.0, 0.0, 0.0, d1);
        assert!(nu[0] > 0.0 && nu[1] < 0.0);
        // Along the commanded motion ψ̇ = k_ψ(ψ* − ψ): check at a jackknifed ψ = −108°.
        let psi = -0.6 * core::f64::consts::PI;
        let nu = s.recovery_command(core::f64::consts::FRAC_PI_2, psi, psi.sin(), d1);
        let psi_dot = nu[1] - nu[0] * psi.sin() / d1;
        assert!((psi_dot - 2.0 * (-0.8 - psi)).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_field() {
        let mut s = SupervisorConfig::<f64>::default();
        assert!(s.validate().is_ok());
        s.exit_abs_psi_rad = 1.3;
        assert_eq!(s.validate(), Err(crate::Error::InvalidParameter { name: "supervisor.exit_abs_psi_rad" }));
    }
}
